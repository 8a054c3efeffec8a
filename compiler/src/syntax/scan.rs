//! The one hand-written scanner of `.cell` text, for the work done beside the grammar: the
//! size limits checked before parsing and the cutting of a broken file into its items.
//!
//! It knows only what the grammar's `COMMENT` and `string` rules say: `// …` to the end of
//! the line and `/* … */` (no nesting) are comments, `"…"` is a string; everything else is
//! handed out a character at a time.

/// One piece of the text, as the scanner hands it out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Piece {
    /// A comment, `// …` (up to and with its newline) or `/* … */` (an unclosed one runs
    /// to the end of the text).
    Comment,
    /// A string, `"` up to the next `"` (an unclosed one runs to the end of the text).
    Str,
    /// Any other character.
    Char(char),
}

/// Whether a `"` opens a [`Piece::Str`] or is handed out as a plain character.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Quotes {
    Strings,
    /// Quotes are plain characters and a string's text is scanned like any other: the size
    /// limits and the item cutter have always read strings this way, and their diagnostics
    /// are kept as they were (only an `import` path holding braces, brackets, comment marks
    /// or operators tells the two apart).
    Plain,
}

/// The pieces of `text` with the byte offset where each starts.
pub(super) fn scan(text: &str, quotes: Quotes) -> Scanner<'_> {
    Scanner {
        text,
        pos: 0,
        quotes,
    }
}

pub(super) struct Scanner<'a> {
    text: &'a str,
    pos: usize,
    quotes: Quotes,
}

impl Iterator for Scanner<'_> {
    type Item = (usize, Piece);

    fn next(&mut self) -> Option<(usize, Piece)> {
        let start = self.pos;
        let rest = &self.text[start..];
        let c = rest.chars().next()?;
        let (len, piece) = if let Some(body) = rest.strip_prefix("//") {
            let len = body.find('\n').map_or(rest.len(), |n| 2 + n + 1);
            (len, Piece::Comment)
        } else if let Some(body) = rest.strip_prefix("/*") {
            let len = body.find("*/").map_or(rest.len(), |n| 2 + n + 2);
            (len, Piece::Comment)
        } else if c == '"' && self.quotes == Quotes::Strings {
            let len = rest[1..].find('"').map_or(rest.len(), |n| 1 + n + 1);
            (len, Piece::Str)
        } else {
            (c.len_utf8(), Piece::Char(c))
        };
        self.pos = start + len;
        Some((start, piece))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pieces(text: &str, quotes: Quotes) -> Vec<(usize, Piece)> {
        scan(text, quotes).collect()
    }

    #[test]
    fn comments_and_strings_are_one_piece_each() {
        use Piece::*;
        assert_eq!(
            pieces("a// x\n\"{\"/* } */b", Quotes::Strings),
            vec![
                (0, Char('a')),
                (1, Comment),
                (6, Str),
                (9, Comment),
                (16, Char('b'))
            ]
        );
        assert_eq!(
            pieces("\"{\"", Quotes::Plain),
            vec![(0, Char('"')), (1, Char('{')), (2, Char('"'))]
        );
    }

    #[test]
    fn unclosed_pieces_run_to_the_end() {
        assert_eq!(pieces("/* x", Quotes::Strings), vec![(0, Piece::Comment)]);
        assert_eq!(pieces("// x", Quotes::Strings), vec![(0, Piece::Comment)]);
        assert_eq!(pieces("\"x\n", Quotes::Strings), vec![(0, Piece::Str)]);
        // `/*/` does not close itself
        assert_eq!(pieces("/*/", Quotes::Strings), vec![(0, Piece::Comment)]);
    }
}
