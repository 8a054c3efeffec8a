//! Diagnostics: errors and warnings as data, rendered in one place.
//!
//! Every stage reports problems as [`Diagnostic`] values (severity, a stable code, a message,
//! labelled source spans, help and notes). [`SourceMap`] owns the text of every file so that
//! [`SourceMap::render`] can show `file:line:col`, the source line and a caret through
//! codespan-reporting. Nothing here panics on any span: out-of-range spans are clamped.
//! Every code, with its title, explanation and an example, is listed in [`catalogue`].

pub mod catalogue;

use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term;

/// Index of a file in a [`SourceMap`].
pub type FileId = usize;

/// A byte range in one source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    pub file: FileId,
    pub lo: usize,
    pub hi: usize,
}

impl Span {
    pub fn new(file: FileId, lo: usize, hi: usize) -> Span {
        Span { file, lo, hi }
    }
    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.file, self.lo.min(other.lo), self.hi.max(other.hi))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub message: String,
    pub primary: bool,
}

/// One problem found in a model, with where it is and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    /// Stable code (`E0xxx`, `W0xxx`), listed in [`catalogue`].
    pub code: &'static str,
    pub message: String,
    pub labels: Vec<Label>,
    /// Lines shown after the source, each starting with `help:` or `note:`.
    pub notes: Vec<String>,
    /// The array or system a warning is about, when it is about one: a command on another
    /// model of the file leaves it out ([`crate::Compilation::render_for`]).
    pub model: Option<String>,
}

/// Counted words for messages ("1 cell", "2 cells"), shared with the runtime and the CLI.
pub use cellarray_kernel::{agree, number, plural};

impl Diagnostic {
    pub fn error(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
            model: None,
        }
    }
    pub fn warning(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message)
        }
    }
    /// The place the problem is (shown with `^^^`).
    pub fn at(mut self, span: Span, label: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: label.into(),
            primary: true,
        });
        self
    }
    /// A related place (shown with `---`).
    pub fn also(mut self, span: Span, label: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: label.into(),
            primary: false,
        });
        self
    }
    pub fn help(mut self, text: impl Into<String>) -> Diagnostic {
        self.notes.push(format!("help: {}", text.into()));
        self
    }
    pub fn note(mut self, text: impl Into<String>) -> Diagnostic {
        self.notes.push(format!("note: {}", text.into()));
        self
    }
    /// Says the diagnostic is about the array or system `name`.
    pub fn about(mut self, name: impl Into<String>) -> Diagnostic {
        self.model = Some(name.into());
        self
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
    /// The primary span, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.iter().find(|l| l.primary).map(|l| l.span)
    }
}

/// The text of every file a compilation read, by [`FileId`].
pub struct SourceMap {
    files: SimpleFiles<String, String>,
    count: usize,
}

impl Default for SourceMap {
    fn default() -> SourceMap {
        SourceMap {
            files: SimpleFiles::new(),
            count: 0,
        }
    }
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> FileId {
        self.count += 1;
        self.files.add(name.into(), text.into())
    }
    pub fn name(&self, file: FileId) -> &str {
        self.files
            .get(file)
            .map(|f| f.name().as_str())
            .unwrap_or("<unknown>")
    }
    /// Every file read, as `(name, text)`, in the order read.
    pub fn files(&self) -> impl Iterator<Item = (&str, &str)> + '_ {
        (0..self.count).map(|id| (self.name(id), self.text(id)))
    }
    pub fn text(&self, file: FileId) -> &str {
        self.files
            .get(file)
            .map(|f| f.source().as_str())
            .unwrap_or("")
    }
    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, file: FileId, offset: usize) -> (usize, usize) {
        let text = self.text(file);
        let offset = clamp_to_char(text, offset);
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }
    /// `file:line:col` of a span's start.
    pub fn location(&self, span: Span) -> String {
        let (l, c) = self.line_col(span.file, span.lo);
        format!("{}:{}:{}", self.name(span.file), l, c)
    }

    fn clamp(&self, span: Span) -> Option<(FileId, std::ops::Range<usize>)> {
        let f = self.files.get(span.file).ok()?;
        let text = f.source();
        let lo = clamp_to_char(text, span.lo);
        let hi = clamp_to_char(text, span.hi.max(lo));
        Some((span.file, lo..hi))
    }

    /// Render diagnostics as text the way a terminal shows them (colour optional).
    pub fn render(&self, diagnostics: &[Diagnostic], color: bool) -> String {
        let mut buf = if color {
            term::termcolor::Buffer::ansi()
        } else {
            term::termcolor::Buffer::no_color()
        };
        let config = term::Config::default();
        for d in diagnostics {
            let severity = match d.severity {
                Severity::Error => cs::Severity::Error,
                Severity::Warning => cs::Severity::Warning,
            };
            let labels = d
                .labels
                .iter()
                .filter_map(|l| {
                    let (file, range) = self.clamp(l.span)?;
                    let style = if l.primary {
                        cs::LabelStyle::Primary
                    } else {
                        cs::LabelStyle::Secondary
                    };
                    Some(cs::Label::new(style, file, range).with_message(l.message.clone()))
                })
                .collect();
            let diag = cs::Diagnostic::new(severity)
                .with_code(d.code)
                .with_message(d.message.clone())
                .with_labels(labels)
                .with_notes(d.notes.clone());
            if term::emit(&mut buf, &config, &self.files, &diag).is_err() {
                buf_write_plain(&mut buf, d);
            }
        }
        String::from_utf8_lossy(buf.as_slice()).into_owned()
    }

    pub fn len(&self) -> usize {
        self.count
    }
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

fn buf_write_plain(buf: &mut term::termcolor::Buffer, d: &Diagnostic) {
    use std::io::Write;
    let _ = writeln!(buf, "error[{}]: {}", d.code, d.message);
}

fn clamp_to_char(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}
