//! Diagnostics: errors and warnings as data, rendered in one place.
//!
//! Every stage reports problems as [`Diagnostic`] values (severity, a stable code, a message,
//! labelled source spans, help and notes). [`SourceMap`] owns the text of every file so that
//! [`SourceMap::render`] can show `file:line:col`, the source line and a caret through
//! codespan-reporting. Nothing here panics on any span: out-of-range spans are clamped.
//! Every code, with its title, explanation and an example, is listed in [`catalogue`].

pub mod catalogue;
mod cut;

pub use cut::MAX_LINE;

/// The most diagnostics [`SourceMap::render`] shows; a note counts the rest.
pub const MAX_SHOWN: usize = 100;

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

    /// A diagnostic as codespan shows it (labels clamped into their files).
    fn codespan(&self, d: &Diagnostic) -> cs::Diagnostic<FileId> {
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
        cs::Diagnostic::new(severity)
            .with_code(d.code)
            .with_message(d.message.clone())
            .with_labels(labels)
            .with_notes(d.notes.clone())
    }

    /// Render diagnostics as text the way a terminal shows them (colour optional): at most
    /// [`MAX_SHOWN`] (a note counts the rest), a line longer than [`MAX_LINE`] characters
    /// cut around its caret.
    pub fn render(&self, diagnostics: &[Diagnostic], color: bool) -> String {
        let mut buf = if color {
            term::termcolor::Buffer::ansi()
        } else {
            term::termcolor::Buffer::no_color()
        };
        let config = term::Config::default();
        for d in diagnostics.iter().take(MAX_SHOWN) {
            let diag = self.codespan(d);
            let at: Vec<(FileId, usize)> = diag
                .labels
                .iter()
                .map(|l| (l.file_id, l.range.start))
                .filter(|&(f, o)| cut::on_long_line(self.text(f), o))
                .collect();
            let shown = if at.is_empty() {
                term::emit(&mut buf, &config, &self.files, &diag)
            } else {
                let view = cut::CutFiles::new(&self.files, &at);
                let mut diag = diag;
                for l in &mut diag.labels {
                    l.range = view.map(l.file_id, l.range.clone());
                }
                term::emit(&mut buf, &config, &view, &diag)
            };
            if shown.is_err() {
                buf_write_plain(&mut buf, d);
            }
        }
        if let Some(rest) = diagnostics.get(MAX_SHOWN..).filter(|r| !r.is_empty()) {
            use std::io::Write;
            let errors = rest.iter().filter(|d| d.is_error()).count();
            let warnings = rest.len() - errors;
            let mut more = Vec::new();
            for (n, what) in [(errors, "error"), (warnings, "warning")] {
                if n > 0 {
                    more.push(format!("{n} more {what}{}", plural(n)));
                }
            }
            let _ = writeln!(
                buf,
                "note: … and {} (only the first {MAX_SHOWN} diagnostics are shown; fix these \
                 first)\n",
                more.join(" and ")
            );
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

/// A diagnostic as plain data for a front end that is not a terminal (the Python package,
/// an editor): where its primary label is (file, 1-based line and column in characters),
/// what it says, and its help and note lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    pub severity: Severity,
    /// The catalogue code; `None` for a failure that has none (a stamping error with no
    /// one place in the source).
    pub code: Option<&'static str>,
    pub message: String,
    /// The file of the primary label; `None` when no one place in the source is the cause.
    pub file: Option<String>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub notes: Vec<String>,
}

impl SourceMap {
    /// `d` located in these files ([`Located`]).
    pub fn locate(&self, d: &Diagnostic) -> Located {
        let at = d
            .primary_span()
            .map(|s| (self.name(s.file).to_string(), self.line_col(s.file, s.lo)));
        Located {
            severity: d.severity,
            code: Some(d.code),
            message: d.message.clone(),
            line: at.as_ref().map(|a| a.1 .0),
            column: at.as_ref().map(|a| a.1 .1),
            file: at.map(|a| a.0),
            notes: d.notes.clone(),
        }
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
