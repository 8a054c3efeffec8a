//! Long source lines cut around the caret: a diagnostic on a line longer than [`MAX_LINE`]
//! characters shows a window of that line (`…` marks what is left out), while its
//! `file:line:col` stays the one of the whole line. The view is a codespan `Files` over a
//! copy of the file with the long lines of the diagnostic's labels replaced by windows.

use std::ops::Range;

use codespan_reporting::files::{Error, Files, SimpleFiles};

/// The most characters of one source line a diagnostic shows.
pub const MAX_LINE: usize = 160;

const ELLIPSIS: &str = "…";

/// The byte range of the line around `at` in `text`.
fn line_around(text: &str, at: usize) -> Range<usize> {
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    start..end
}

/// Whether `at` is on a line of `text` longer than [`MAX_LINE`] characters.
pub fn on_long_line(text: &str, at: usize) -> bool {
    let line = line_around(text, at);
    line.len() > MAX_LINE && text[line].chars().count() > MAX_LINE
}

/// One long line shown as a window.
struct Cut {
    /// The line in the original text, and the window's part of it.
    line: Range<usize>,
    window: Range<usize>,
    /// Where the window starts in the view's text (after the leading `…`).
    at: usize,
    /// Characters of the original line before the window.
    col0: usize,
}

/// A file's text with some long lines replaced by windows.
struct View {
    text: String,
    starts: Vec<usize>,
    cuts: Vec<Cut>,
}

/// The largest char boundary of `text` at or before `o`.
fn floor(text: &str, mut o: usize) -> usize {
    o = o.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// `chars` characters after byte `from` of `text` (or to the end), as a byte offset.
fn advance(text: &str, from: usize, chars: usize) -> usize {
    text[from..]
        .char_indices()
        .nth(chars)
        .map_or(text.len(), |(i, _)| from + i)
}

impl View {
    /// `text` with a window of each long line that holds one of `at` (byte offsets).
    fn new(text: &str, at: &[usize]) -> View {
        let mut cuts: Vec<Cut> = Vec::new();
        for &a in at {
            let line = line_around(text, a);
            if !on_long_line(text, a) || cuts.iter().any(|c| c.line == line) {
                continue;
            }
            let before = text[line.start..a].chars().count();
            let col0 = before.saturating_sub(MAX_LINE / 3);
            let start = advance(text, line.start, col0);
            let end = advance(text, start, MAX_LINE).min(line.end);
            cuts.push(Cut {
                line,
                window: start..end,
                at: 0,
                col0,
            });
        }
        cuts.sort_by_key(|c| c.line.start);
        let mut out = String::with_capacity(text.len());
        let mut from = 0;
        for c in &mut cuts {
            out.push_str(&text[from..c.line.start]);
            if c.window.start > c.line.start {
                out.push_str(ELLIPSIS);
            }
            c.at = out.len();
            out.push_str(&text[c.window.clone()]);
            if c.window.end < c.line.end {
                out.push_str(ELLIPSIS);
            }
            from = c.line.end;
        }
        out.push_str(&text[from..]);
        let starts = std::iter::once(0)
            .chain(out.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        View {
            text: out,
            starts,
            cuts,
        }
    }

    /// Where byte `o` of the original text is in the view (clamped into a window).
    fn map(&self, o: usize) -> usize {
        let mut shift: isize = 0;
        for c in &self.cuts {
            if o < c.line.start {
                break;
            }
            if o <= c.line.end {
                let inside = o.clamp(c.window.start, c.window.end);
                return c.at + (inside - c.window.start);
            }
            let shown = self.cut_len(c);
            shift += shown as isize - c.line.len() as isize;
        }
        (o as isize + shift) as usize
    }

    /// The length in the view of a cut line.
    fn cut_len(&self, c: &Cut) -> usize {
        let pre = if c.window.start > c.line.start {
            ELLIPSIS.len()
        } else {
            0
        };
        let post = if c.window.end < c.line.end {
            ELLIPSIS.len()
        } else {
            0
        };
        pre + c.window.len() + post
    }
}

/// The files of a source map with some lines cut, for one diagnostic.
pub struct CutFiles<'a> {
    base: &'a SimpleFiles<String, String>,
    views: Vec<(usize, View)>,
}

impl<'a> CutFiles<'a> {
    /// Views of the files of `at` (`(file, byte)` of each label) whose lines there are long.
    pub fn new(base: &'a SimpleFiles<String, String>, at: &[(usize, usize)]) -> CutFiles<'a> {
        let mut views = Vec::new();
        let mut files: Vec<usize> = at.iter().map(|a| a.0).collect();
        files.dedup();
        for f in files {
            let Ok(file) = base.get(f) else { continue };
            let offsets: Vec<usize> = at.iter().filter(|a| a.0 == f).map(|a| a.1).collect();
            views.push((f, View::new(file.source(), &offsets)));
        }
        CutFiles { base, views }
    }

    fn view(&self, id: usize) -> Option<&View> {
        self.views.iter().find(|v| v.0 == id).map(|v| &v.1)
    }

    /// A label's range in the view.
    pub fn map(&self, id: usize, r: Range<usize>) -> Range<usize> {
        match self.view(id) {
            Some(v) => {
                let lo = v.map(r.start);
                lo..v.map(r.end).max(lo)
            }
            None => r,
        }
    }
}

impl<'a> Files<'a> for CutFiles<'a> {
    type FileId = usize;
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, id: usize) -> Result<&'a str, Error> {
        Ok(self.base.get(id)?.name().as_str())
    }

    fn source(&'a self, id: usize) -> Result<&'a str, Error> {
        match self.view(id) {
            Some(v) => Ok(&v.text),
            None => Ok(self.base.get(id)?.source().as_str()),
        }
    }

    fn line_index(&'a self, id: usize, byte: usize) -> Result<usize, Error> {
        match self.view(id) {
            Some(v) => Ok(v.starts.partition_point(|&s| s <= byte).saturating_sub(1)),
            None => self.base.line_index(id, byte),
        }
    }

    fn line_range(&'a self, id: usize, line: usize) -> Result<Range<usize>, Error> {
        let Some(v) = self.view(id) else {
            return self.base.line_range(id, line);
        };
        let start = *v.starts.get(line).ok_or(Error::LineTooLarge {
            given: line,
            max: v.starts.len().saturating_sub(1),
        })?;
        let end = v.starts.get(line + 1).copied().unwrap_or(v.text.len());
        Ok(start..end)
    }

    fn column_number(&'a self, id: usize, line: usize, byte: usize) -> Result<usize, Error> {
        let range = self.line_range(id, line)?;
        let text = self.source(id)?;
        let byte = floor(text, byte.clamp(range.start, range.end));
        if let Some(c) = self.view(id).and_then(|v| {
            v.cuts
                .iter()
                .find(|c| range.contains(&c.at) || range.start == c.at)
        }) {
            let inside = byte.max(c.at);
            return Ok(c.col0 + text[c.at..inside].chars().count() + 1);
        }
        Ok(text[range.start..byte].chars().count() + 1)
    }
}
