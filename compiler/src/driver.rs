//! Entry points shared by the CLI and the proc macro: read a file or a string, parse, check,
//! and hand back the model with every diagnostic and the sources to render them.

use std::path::Path;

use crate::diagnostics::{Diagnostic, SourceMap};
use crate::ir::Model;
use crate::topology::Fingerprint;

/// The result of compiling one model file.
pub struct Compilation {
    pub sources: SourceMap,
    /// The checked model, when there were no errors (warnings allowed).
    pub model: Option<Model>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Compilation {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }
    /// All diagnostics rendered as a terminal shows them.
    pub fn render(&self, color: bool) -> String {
        self.sources.render(&self.diagnostics, color)
    }
}

/// Compile model text; `name` is the file name shown in diagnostics.
pub fn compile_str(name: &str, text: &str) -> Compilation {
    let mut sources = SourceMap::new();
    let file = sources.add(name, text);
    let (ast, mut diagnostics) = crate::syntax::parse_file(file, text);
    let prelude_file = sources.add("<prelude>", crate::sema::PRELUDE);
    let (prelude, _) = crate::syntax::parse_file(prelude_file, crate::sema::PRELUDE);
    let (model, mut more) = crate::sema::check(&ast, &prelude);
    diagnostics.append(&mut more);
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Compilation {
        sources,
        model: ok.then_some(model),
        diagnostics,
    }
}

/// Compile a model file from disk. A file that cannot be read is an error diagnostic.
pub fn compile_file(path: &Path) -> Compilation {
    let shown = path.display().to_string();
    match std::fs::read(path) {
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(text) => compile_str(&shown, &text),
            Err(e) => no_source(Diagnostic::error(
                "E0003",
                format!(
                    "{shown}: not UTF-8 text (invalid byte at offset {})",
                    e.utf8_error().valid_up_to()
                ),
            )),
        },
        Err(e) => no_source(
            Diagnostic::error("E0003", format!("cannot read {shown}: {e}"))
                .help("check the path; it is relative to the current directory"),
        ),
    }
}

fn no_source(d: Diagnostic) -> Compilation {
    Compilation {
        sources: SourceMap::new(),
        model: None,
        diagnostics: vec![d],
    }
}

/// Parse and validate a fingerprint given as text (e.g. on the command line).
pub fn fingerprint_str(
    name: &str,
    text: &str,
) -> (SourceMap, Result<Fingerprint, Vec<Diagnostic>>) {
    let mut sources = SourceMap::new();
    let file = sources.add(name, text);
    let r = crate::syntax::parse_fingerprint(file, text)
        .map_err(|d| vec![d])
        .and_then(|ast| Fingerprint::from_ast(&ast));
    (sources, r)
}
