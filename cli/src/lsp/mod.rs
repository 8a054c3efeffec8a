//! `cellc lsp`: a Language Server Protocol server on stdio, built on `lsp-server`'s message
//! types and `lsp-types` (the crates rust-analyzer uses) over the compiler's own
//! [`cellc::ide::Analysis`]: diagnostics on open and on every change (across imported
//! files), document symbols, hover, definition, references, completion and formatting.
//! Bad input is answered in the protocol's form and the server keeps running ([`wire`]).

mod convert;
mod wire;

use std::collections::HashMap;
use std::io::{BufReader, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};

use cellc::diagnostics::Span;
use cellc::ide::{Analysis, CompletionKind, SymbolKind};
use lsp_server::{ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::Url;

use crate::common::{Failure, Outcome};

pub const HELP: &str = "Speaks the Language Server Protocol on stdin/stdout; an editor starts it \
                        (see the README's \"Editors\" section).\nExample (VS Code, Neovim, Helix, \
                        Emacs): command `cellc`, arguments `lsp`.";

#[derive(clap::Args)]
pub struct LspArgs {}

pub fn run(_: LspArgs) -> Outcome {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    serve(&mut BufReader::new(stdin.lock()), &mut stdout.lock()).map_err(|e| {
        eprintln!("error: cellc lsp: {e}");
        Failure::User
    })
}

/// Serve one client on `input`/`output` until it says `exit` or closes the input.
pub fn serve(input: &mut impl std::io::BufRead, output: &mut impl Write) -> std::io::Result<()> {
    let mut server = Server::default();
    loop {
        let frame = match wire::read(input) {
            Ok(f) => f,
            // the input ended inside a message
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e),
        };
        match frame {
            wire::Frame::Eof => return Ok(()),
            wire::Frame::Bad(code, message) => wire::write_bad(output, code, &message)?,
            wire::Frame::Message(Message::Request(r)) => {
                let response = server.request(r);
                wire::write(output, response.into())?;
            }
            wire::Frame::Message(Message::Notification(n)) => {
                if n.method == lsp::notification::Exit::METHOD {
                    return Ok(());
                }
                for m in server.notification(n) {
                    wire::write(output, m.into())?;
                }
            }
            wire::Frame::Message(Message::Response(_)) => {}
        }
    }
}

/// One open document: its text and the analysis of it.
struct Doc {
    analysis: Analysis,
}

#[derive(Default)]
struct Server {
    docs: HashMap<Url, Doc>,
    /// The files each document's last diagnostics went to (cleared when they have none).
    published: HashMap<Url, Vec<Url>>,
}

type Answer = Result<serde_json::Value, (ErrorCode, String)>;

fn params<P: serde::de::DeserializeOwned>(v: serde_json::Value) -> Result<P, (ErrorCode, String)> {
    serde_json::from_value(v)
        .map_err(|e| (ErrorCode::InvalidParams, format!("invalid params: {e}")))
}

fn json(v: impl serde::Serialize) -> Answer {
    serde_json::to_value(v).map_err(|e| (ErrorCode::InternalError, e.to_string()))
}

impl Server {
    fn request(&mut self, r: Request) -> Response {
        let id: RequestId = r.id.clone();
        let answer = catch_unwind(AssertUnwindSafe(|| self.answer(r))).unwrap_or_else(|_| {
            Err((
                ErrorCode::InternalError,
                "internal error (a bug in cellc): the request failed".into(),
            ))
        });
        match answer {
            Ok(v) => Response {
                id,
                result: Some(v),
                error: None,
            },
            Err((code, message)) => Response::new_err(id, code as i32, message),
        }
    }

    fn answer(&mut self, r: Request) -> Answer {
        use lsp::request as rq;
        match r.method.as_str() {
            rq::Initialize::METHOD => json(initialize_result()),
            rq::Shutdown::METHOD => Ok(serde_json::Value::Null),
            rq::HoverRequest::METHOD => self.hover(params(r.params)?),
            rq::GotoDefinition::METHOD => self.definition(params(r.params)?),
            rq::References::METHOD => self.references(params(r.params)?),
            rq::DocumentSymbolRequest::METHOD => self.symbols(params(r.params)?),
            rq::Completion::METHOD => self.completion(params(r.params)?),
            rq::Formatting::METHOD => self.formatting(params(r.params)?),
            m => Err((
                ErrorCode::MethodNotFound,
                format!("cellc lsp does not handle `{m}`"),
            )),
        }
    }

    fn notification(&mut self, n: Notification) -> Vec<Notification> {
        use lsp::notification as nt;
        let out = catch_unwind(AssertUnwindSafe(|| match n.method.as_str() {
            nt::DidOpenTextDocument::METHOD => {
                match params::<lsp::DidOpenTextDocumentParams>(n.params) {
                    Ok(p) => self.open(p.text_document.uri, &p.text_document.text),
                    Err(_) => Vec::new(),
                }
            }
            nt::DidChangeTextDocument::METHOD => {
                match params::<lsp::DidChangeTextDocumentParams>(n.params) {
                    Ok(mut p) => match p.content_changes.pop() {
                        Some(c) => self.open(p.text_document.uri, &c.text),
                        None => Vec::new(),
                    },
                    Err(_) => Vec::new(),
                }
            }
            nt::DidCloseTextDocument::METHOD => {
                match params::<lsp::DidCloseTextDocumentParams>(n.params) {
                    Ok(p) => self.close(&p.text_document.uri),
                    Err(_) => Vec::new(),
                }
            }
            _ => Vec::new(),
        }));
        out.unwrap_or_default()
    }

    /// Analyse document `uri` with `text` and give its diagnostics, per file.
    fn open(&mut self, uri: Url, text: &str) -> Vec<Notification> {
        let path = uri.to_file_path().ok();
        let dir = path
            .as_deref()
            .and_then(std::path::Path::parent)
            .map_or_else(
                || std::env::current_dir().unwrap_or_default(),
                std::path::Path::to_path_buf,
            );
        let name = path
            .as_ref()
            .map_or_else(|| uri.to_string(), |p| p.display().to_string());
        let analysis = Analysis::new(&name, text, &dir, path.as_deref());
        let mut by_file: Vec<(Url, Vec<lsp::Diagnostic>)> = vec![(uri.clone(), Vec::new())];
        for d in &analysis.compilation.diagnostics {
            let span = d
                .primary_span()
                .filter(|s| self_url(&analysis, &uri, s.file).is_some());
            let file_uri = span
                .and_then(|s| self_url(&analysis, &uri, s.file))
                .unwrap_or_else(|| uri.clone());
            let text = analysis
                .compilation
                .sources
                .text(span.map_or(0, |s| s.file));
            let related = d
                .labels
                .iter()
                .filter(|l| !l.primary)
                .filter_map(|l| {
                    Some(lsp::DiagnosticRelatedInformation {
                        location: location(&analysis, &uri, l.span)?,
                        message: l.message.clone(),
                    })
                })
                .collect();
            let diag = convert::diagnostic(d, text, span, related);
            match by_file.iter_mut().find(|(u, _)| *u == file_uri) {
                Some((_, ds)) => ds.push(diag),
                None => by_file.push((file_uri, vec![diag])),
            }
        }
        let now: Vec<Url> = by_file.iter().map(|(u, _)| u.clone()).collect();
        for old in self.published.remove(&uri).unwrap_or_default() {
            if !now.contains(&old) {
                by_file.push((old, Vec::new()));
            }
        }
        self.published.insert(uri.clone(), now);
        self.docs.insert(uri, Doc { analysis });
        by_file
            .into_iter()
            .map(|(uri, diagnostics)| publish(uri, diagnostics))
            .collect()
    }

    fn close(&mut self, uri: &Url) -> Vec<Notification> {
        self.docs.remove(uri);
        let files = self.published.remove(uri).unwrap_or_default();
        files.into_iter().map(|u| publish(u, Vec::new())).collect()
    }

    fn doc(&self, uri: &Url) -> Result<&Doc, (ErrorCode, String)> {
        self.docs.get(uri).ok_or_else(|| {
            (
                ErrorCode::InvalidParams,
                format!("{uri} is not open (send didOpen first)"),
            )
        })
    }

    /// The document and the definition at a position of it.
    fn def_at(
        &self,
        p: &lsp::TextDocumentPositionParams,
    ) -> Result<(&Doc, Option<usize>), (ErrorCode, String)> {
        let doc = self.doc(&p.text_document.uri)?;
        let text = doc.analysis.compilation.sources.text(0);
        let at = convert::offset(text, p.position);
        Ok((doc, doc.analysis.index.def_at(0, at)))
    }

    fn hover(&self, p: lsp::HoverParams) -> Answer {
        let (doc, def) = self.def_at(&p.text_document_position_params)?;
        let Some(def) = def else {
            return Ok(serde_json::Value::Null);
        };
        let a = &doc.analysis;
        let c = &a.compilation;
        let module = c.module.as_ref().filter(|_| !c.has_errors());
        let mut text = cellc::ide::hover(&a.index, def, &c.sources, module);
        if a.index.defs[def].kind == SymbolKind::Path {
            text.push_str(&path_arms(a, def).unwrap_or_default());
        }
        json(lsp::Hover {
            contents: lsp::HoverContents::Markup(lsp::MarkupContent {
                kind: lsp::MarkupKind::Markdown,
                value: text,
            }),
            range: None,
        })
    }

    fn definition(&self, p: lsp::GotoDefinitionParams) -> Answer {
        let uri = p.text_document_position_params.text_document.uri.clone();
        let (doc, def) = self.def_at(&p.text_document_position_params)?;
        let Some(def) = def else {
            return Ok(serde_json::Value::Null);
        };
        let a = &doc.analysis;
        let d = &a.index.defs[def];
        let target = match d.target {
            Some(file) => location(a, &uri, Span::new(file, 0, 0)),
            None => location(a, &uri, d.span),
        };
        json(target.map(lsp::GotoDefinitionResponse::Scalar))
    }

    fn references(&self, p: lsp::ReferenceParams) -> Answer {
        let uri = p.text_document_position.text_document.uri.clone();
        let (doc, def) = self.def_at(&p.text_document_position)?;
        let Some(def) = def else {
            return json(Vec::<lsp::Location>::new());
        };
        let a = &doc.analysis;
        let skip = usize::from(!p.context.include_declaration);
        let spans = a.index.references(def);
        let locations: Vec<lsp::Location> = spans
            .into_iter()
            .skip(skip)
            .filter_map(|s| location(a, &uri, s))
            .collect();
        json(locations)
    }

    fn symbols(&self, p: lsp::DocumentSymbolParams) -> Answer {
        let doc = self.doc(&p.text_document.uri)?;
        let ix = &doc.analysis.index;
        let text = doc.analysis.compilation.sources.text(0);
        let symbol = |i: usize, children: Option<Vec<lsp::DocumentSymbol>>| {
            let d = &ix.defs[i];
            #[allow(deprecated)] // `deprecated` is a required field of the type
            lsp::DocumentSymbol {
                name: d.name.clone(),
                detail: Some(format!("{:?}", d.kind).to_lowercase()),
                kind: convert::symbol_kind(d.kind),
                tags: None,
                deprecated: None,
                range: convert::range(text, d.full.lo.min(d.span.lo), d.full.hi.max(d.span.hi)),
                selection_range: convert::range(text, d.span.lo, d.span.hi),
                children,
            }
        };
        let top: Vec<lsp::DocumentSymbol> = (0..ix.defs.len())
            .filter(|&i| ix.defs[i].parent.is_none() && ix.defs[i].span.file == 0)
            .map(|i| {
                let kids: Vec<_> = ix.children(i).map(|(j, _)| symbol(j, None)).collect();
                symbol(i, Some(kids))
            })
            .collect();
        json(lsp::DocumentSymbolResponse::Nested(top))
    }

    fn completion(&self, p: lsp::CompletionParams) -> Answer {
        let doc = self.doc(&p.text_document_position.text_document.uri)?;
        let a = &doc.analysis;
        let text = a.compilation.sources.text(0);
        let at = convert::offset(text, p.text_document_position.position);
        let items: Vec<lsp::CompletionItem> = cellc::ide::completions(&a.index, 0, text, at)
            .into_iter()
            .map(|c| lsp::CompletionItem {
                label: c.label,
                kind: Some(match c.kind {
                    CompletionKind::Keyword => lsp::CompletionItemKind::KEYWORD,
                    CompletionKind::Function => lsp::CompletionItemKind::FUNCTION,
                    CompletionKind::Item => lsp::CompletionItemKind::CLASS,
                    CompletionKind::Param => lsp::CompletionItemKind::FIELD,
                    CompletionKind::Local => lsp::CompletionItemKind::VARIABLE,
                }),
                detail: Some(c.detail),
                ..Default::default()
            })
            .collect();
        json(lsp::CompletionResponse::Array(items))
    }

    fn formatting(&self, p: lsp::DocumentFormattingParams) -> Answer {
        let doc = self.doc(&p.text_document.uri)?;
        let text = doc.analysis.compilation.sources.text(0);
        match cellc::syntax::format_source(0, text) {
            Ok(f) if f == text => json(Vec::<lsp::TextEdit>::new()),
            Ok(f) => json(vec![lsp::TextEdit::new(convert::whole(text), f)]),
            Err(cellc::syntax::FormatError::Syntax(d)) => Err((
                ErrorCode::RequestFailed,
                format!(
                    "the file has {} syntax error(s); fix them to format it",
                    d.len()
                ),
            )),
            Err(cellc::syntax::FormatError::Internal(e)) => Err((ErrorCode::InternalError, e)),
        }
    }
}

/// The URI of file `file` of an analysis of document `doc`.
fn self_url(a: &Analysis, doc: &Url, file: cellc::diagnostics::FileId) -> Option<Url> {
    match a.path_of(file) {
        None => Some(doc.clone()),
        Some(p) if p.as_os_str() == "<prelude>" => None,
        Some(p) => Url::from_file_path(&p).ok(),
    }
}

fn location(a: &Analysis, doc: &Url, s: Span) -> Option<lsp::Location> {
    let uri = self_url(a, doc, s.file)?;
    let text = a.compilation.sources.text(s.file);
    Some(lsp::Location::new(uri, convert::range(text, s.lo, s.hi)))
}

fn publish(uri: Url, diagnostics: Vec<lsp::Diagnostic>) -> Notification {
    Notification::new(
        lsp::notification::PublishDiagnostics::METHOD.to_string(),
        lsp::PublishDiagnosticsParams {
            uri,
            diagnostics,
            version: None,
        },
    )
}

/// For a path of a mechanism: each element along it with the path's length and moment arms
/// at the initial posture (from the stamped model, as `cellc moment-arms` takes them).
fn path_arms(a: &Analysis, def: usize) -> Option<String> {
    let ix = &a.index;
    let system = &ix.defs[ix.defs[def].parent?].name;
    let module = a
        .compilation
        .module
        .as_ref()
        .filter(|_| !a.compilation.has_errors())?;
    let ss = cellc::stamp::stamp(module, system).ok()?;
    let m = &ss.mechanism;
    let (coord, &(state, _)) = (m.names.first()?, m.coords.first()?);
    let q0 = *ss.x0.get(state)?;
    let table = cellarray_studio::studies::moment_arms::moment_arms(&ss, coord, &[q0], &[]).ok()?;
    let mut out = String::from("\nat the initial posture:\n");
    let row = &table.rows.first()?.1;
    for ((element, path), (length, arms)) in table.elements.iter().zip(row) {
        if *path != ix.defs[def].name {
            continue;
        }
        let arms: Vec<String> = table
            .coords
            .iter()
            .zip(arms)
            .map(|(c, r)| format!("{c}: {:.6} m", r + 0.0))
            .collect();
        out.push_str(&format!(
            "- element `{element}`: length {length:.6} m, moment arms {}\n",
            arms.join(", ")
        ));
    }
    Some(out)
}

fn initialize_result() -> lsp::InitializeResult {
    lsp::InitializeResult {
        capabilities: lsp::ServerCapabilities {
            text_document_sync: Some(lsp::TextDocumentSyncCapability::Kind(
                lsp::TextDocumentSyncKind::FULL,
            )),
            hover_provider: Some(lsp::HoverProviderCapability::Simple(true)),
            definition_provider: Some(lsp::OneOf::Left(true)),
            references_provider: Some(lsp::OneOf::Left(true)),
            document_symbol_provider: Some(lsp::OneOf::Left(true)),
            document_formatting_provider: Some(lsp::OneOf::Left(true)),
            completion_provider: Some(lsp::CompletionOptions {
                trigger_characters: Some(vec!["(".into(), ",".into()]),
                ..Default::default()
            }),
            ..Default::default()
        },
        server_info: Some(lsp::ServerInfo {
            name: "cellc".into(),
            version: Some(env!("CARGO_PKG_VERSION").into()),
        }),
    }
}
