//! The formatter: the one canonical layout of `.cell` text (`cellc fmt`, the language
//! server's formatting).
//!
//! It works on the text's tokens, not on the AST, so every comment is kept where it is and
//! nothing but whitespace ever changes: the tokens (and comments) of the output are those of
//! the input, in order, which [`format_source`] checks before it hands the text back. The
//! layout: four spaces per `{`, one statement per line, `{`/`;`/`}` end lines, a blank line
//! after each top-level block, at most one blank line kept where the source had some; spaces
//! around `=`, `+`, binary `-`, comparisons, `->`, `|` and after `,`; none around `*`, `/`, `^`,
//! `.`, `..`, `:`, inside brackets or before a call's `(`. A line break the author put inside
//! a statement is kept (the next line indented one level more, plus one per open bracket);
//! a comment at the end of a line keeps its distance from the code before it.

use super::parser::parse_file;
use super::scan::{scan, Piece, Quotes};
use crate::diagnostics::{Diagnostic, FileId};

/// Why [`format_source`] gave no text.
#[derive(Clone, Debug)]
pub enum FormatError {
    /// The text has syntax errors (the formatter does not touch a file that does not parse).
    Syntax(Vec<Diagnostic>),
    /// The formatter would have changed a token: a bug, the text is left alone.
    Internal(String),
}

/// The canonical layout of `text` (file `file`, for the diagnostics of a file that does not
/// parse). Formatting the result again changes nothing.
pub fn format_source(file: FileId, text: &str) -> Result<String, FormatError> {
    let (_, diags) = parse_file(file, text);
    if diags.iter().any(Diagnostic::is_error) {
        return Err(FormatError::Syntax(diags));
    }
    let input = tokens(text);
    let out = Printer::default().print(&input);
    let same = |a: &[Token], b: &[Token]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.text == y.text)
    };
    if same(&input, &tokens(&out)) {
        Ok(out)
    } else {
        Err(FormatError::Internal(
            "the formatter would have changed the model's tokens; the file is left as it was \
             (please report this with the file)"
                .into(),
        ))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// An identifier, a keyword, a number or a fingerprint entry: a run of word characters.
    Word,
    Punct,
    Str,
    LineComment,
    BlockComment,
}

#[derive(Clone, Copy, Debug)]
struct Token<'a> {
    text: &'a str,
    kind: Kind,
    /// Line breaks between the previous token (or comment) and this one.
    breaks: usize,
    /// The whitespace before it, when it is on the previous token's line.
    gap: &'a str,
}

const TWO_CHAR: [&str; 6] = ["->", "..", "<=", ">=", "==", "!="];

fn is_word(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The tokens of `text`, comments included (a `//` comment without its line break).
fn tokens(text: &str) -> Vec<Token<'_>> {
    let pieces: Vec<(usize, Piece)> = scan(text, Quotes::Strings).collect();
    let end = |j: usize| pieces.get(j).map_or(text.len(), |p| p.0);
    let mut out = Vec::new();
    let (mut i, mut breaks, mut prev_end) = (0, 0, 0);
    while i < pieces.len() {
        let (start, piece) = pieces[i];
        let (kind, next) = match piece {
            Piece::Char(c) if c.is_whitespace() => {
                if c == '\n' {
                    breaks += 1;
                    prev_end = start + 1;
                }
                i += 1;
                continue;
            }
            Piece::Comment if text[start..].starts_with("//") => (Kind::LineComment, i + 1),
            Piece::Comment => (Kind::BlockComment, i + 1),
            Piece::Str => (Kind::Str, i + 1),
            Piece::Char(c) if is_word(c) || c == '.' && starts_number(text, start) => {
                (Kind::Word, word_end(&pieces, i))
            }
            Piece::Char(_) => {
                let two = TWO_CHAR.iter().any(|t| text[start..].starts_with(t));
                (Kind::Punct, i + 1 + usize::from(two))
            }
        };
        let whole = &text[start..end(next)];
        let body = if kind == Kind::LineComment {
            whole.trim_end()
        } else {
            whole
        };
        out.push(Token {
            text: body,
            kind,
            breaks,
            gap: &text[prev_end.min(start)..start],
        });
        breaks = usize::from(kind == Kind::LineComment && whole.ends_with('\n'));
        prev_end = end(next);
        i = next;
    }
    out
}

fn starts_number(text: &str, at: usize) -> bool {
    text[at + 1..].starts_with(|c: char| c.is_ascii_digit())
}

/// The piece after the word starting at piece `i`: a number as the grammar reads one
/// (`1.5e-3`, `.5`, `2.` but `1` of `1..3`), then any word characters glued to it.
fn word_end(pieces: &[(usize, Piece)], mut i: usize) -> usize {
    let ch = |j: usize| match pieces.get(j) {
        Some((_, Piece::Char(c))) => Some(*c),
        _ => None,
    };
    let digits = |mut j: usize| {
        while ch(j).is_some_and(|c| c.is_ascii_digit()) {
            j += 1;
        }
        j
    };
    let first = ch(i).unwrap_or(' ');
    if first.is_ascii_digit() || first == '.' {
        i = digits(i);
        if ch(i) == Some('.') && ch(i + 1) != Some('.') {
            i = digits(i + 1);
        }
        if matches!(ch(i), Some('e' | 'E')) {
            let j = i + usize::from(matches!(ch(i + 1), Some('+' | '-')));
            if ch(j + 1).is_some_and(|c| c.is_ascii_digit()) {
                i = digits(j + 1);
            }
        }
    }
    while ch(i).is_some_and(is_word) {
        i += 1;
    }
    i
}

/// Keywords after which an expression or a `(` starts (a space before the `(`, a `-` after
/// them is a sign).
const LEADING_KEYWORDS: [&str; 7] = ["at", "axis", "world", "ref", "gain", "rate", "mass"];

/// What the layout asks for before the next token.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Default)]
enum Need {
    #[default]
    Free,
    Line,
    BlankLine,
}

#[derive(Default)]
struct Printer {
    out: String,
    depth: usize,
    /// The open `(` and `[`, innermost last.
    brackets: Vec<char>,
    need: Need,
    /// The last code token (not a comment).
    prev: Option<(Kind, String)>,
    /// Whether a statement has begun and not ended.
    in_stmt: bool,
}

impl Printer {
    fn print(mut self, tokens: &[Token]) -> String {
        for t in tokens {
            match t.kind {
                Kind::LineComment | Kind::BlockComment => self.comment(t),
                _ => self.code(t),
            }
        }
        let mut out = self.out.trim_end().to_string();
        if !out.is_empty() {
            out.push('\n');
        }
        out
    }

    fn comment(&mut self, t: &Token) {
        if t.breaks == 0 && !self.out.is_empty() {
            let gap = if t.gap.is_empty() { " " } else { t.gap };
            self.out.push_str(gap);
        } else if !self.out.is_empty() || t.breaks > 0 {
            let blank = t.breaks >= 2 && !self.after_open() || self.need == Need::BlankLine;
            self.newline(blank, self.indent_for(None));
            self.need = Need::Free;
        }
        self.out.push_str(t.text);
        if t.kind == Kind::LineComment {
            self.need = self.need.max(Need::Line);
        }
    }

    fn code(&mut self, t: &Token) {
        let closes_block = t.text == "}";
        if closes_block {
            self.depth = self.depth.saturating_sub(1);
        }
        if self.prev.is_none() && self.out.is_empty() {
            // first token of the file
        } else if self.need > Need::Free || closes_block && !self.prev_is("{") {
            let blank = self.need == Need::BlankLine
                || t.breaks >= 2 && !self.in_stmt && !self.after_open() && !closes_block;
            self.newline(blank, self.indent_for(Some(t)));
        } else if t.breaks > 0 && !matches!(t.text, ";" | "," | "{" | "}") {
            self.newline(false, self.indent_for(Some(t)));
        } else if self.space_before(t) {
            self.out.push(' ');
        }
        self.out.push_str(t.text);
        self.after(t);
    }

    /// Update the nesting and what the next token needs after code token `t`.
    fn after(&mut self, t: &Token) {
        let top = self.brackets.is_empty();
        match t.text {
            "(" | "[" if t.kind == Kind::Punct => {
                self.brackets.push(t.text.chars().next().unwrap_or('('))
            }
            ")" | "]" if t.kind == Kind::Punct => {
                self.brackets.pop();
            }
            "{" => self.depth += 1,
            _ => {}
        }
        let ends = t.kind == Kind::Punct && matches!(t.text, "{" | "}") || t.text == ";" && top;
        self.need = match t.text {
            "}" if self.depth == 0 => Need::BlankLine,
            _ if ends => Need::Line,
            _ => Need::Free,
        };
        self.in_stmt = !ends;
        self.prev = Some((t.kind, t.text.to_string()));
    }

    fn prev_is(&self, text: &str) -> bool {
        self.prev.as_ref().is_some_and(|(_, p)| p == text)
    }

    fn after_open(&self) -> bool {
        self.prev_is("{")
    }

    /// The indentation of a line starting with `t` (`None`: a comment).
    fn indent_for(&self, t: Option<&Token>) -> usize {
        if !self.in_stmt {
            return self.depth;
        }
        let closes = t.is_some_and(|t| matches!(t.text, ")" | "]"));
        let open = self.brackets.len();
        if closes {
            self.depth + open.saturating_sub(1)
        } else {
            self.depth + open.max(1)
        }
    }

    fn newline(&mut self, blank: bool, indent: usize) {
        let trimmed = self.out.trim_end_matches([' ', '\t']).len();
        self.out.truncate(trimmed);
        if !self.out.is_empty() {
            self.out.push('\n');
            if blank {
                self.out.push('\n');
            }
        }
        for _ in 0..indent {
            self.out.push_str("    ");
        }
    }

    /// Whether a space goes between the previous code token and `t` on one line.
    fn space_before(&self, t: &Token) -> bool {
        let Some((pk, p)) = &self.prev else {
            return true;
        };
        let p = p.as_str();
        let in_brackets = self.brackets.last() == Some(&'[');
        if t.kind == Kind::Punct && t.text == ";" && in_brackets {
            return true;
        }
        if *pk == Kind::Punct && p == ";" && in_brackets {
            return true;
        }
        if matches!(t.text, ";" | "," | ")" | "]" | "." | ".." | ":") && t.kind == Kind::Punct {
            return false;
        }
        if *pk == Kind::Punct && matches!(p, "(" | "[" | "." | ".." | ":" | "&" | "*" | "/" | "^") {
            return false;
        }
        if *pk == Kind::Punct && p == "-" && self.minus_is_sign() {
            return false;
        }
        match t.text {
            "*" | "/" | "^" => false,
            "(" => *pk != Kind::Word || LEADING_KEYWORDS.contains(&p),
            _ => true,
        }
    }

    /// Whether the `-` just printed is a sign: it does not follow an operand.
    fn minus_is_sign(&self) -> bool {
        let before = self.out.trim_end_matches([' ', '\t']);
        let before = before.strip_suffix('-').unwrap_or(before).trim_end();
        let last = before.chars().next_back();
        let word_start = before.trim_end_matches(is_word);
        let word = &before[word_start.len()..];
        match last {
            None => true,
            Some(c) if is_word(c) => LEADING_KEYWORDS.contains(&word),
            Some(c) => !matches!(c, ')' | ']' | '"'),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(text: &str) -> String {
        match format_source(0, text) {
            Ok(s) => s,
            Err(e) => panic!("{e:?}"),
        }
    }

    #[test]
    fn a_cell_gets_the_canonical_layout() {
        let src = "cell   C{param k=2*3 ;input u;state x = - 1;der(x)=-k*x+u;force=k*(xR-xL) ^ 2;}";
        assert_eq!(
            fmt(src),
            "cell C {\n    param k = 2*3;\n    input u;\n    state x = -1;\n    der(x) = -k*x + u;\n    \
             force = k*(xR - xL)^2;\n}\n"
        );
    }

    #[test]
    fn comments_stay_where_they_are() {
        let src = "// head\ncell C { // after brace\n  /* own */ param k = 1;   // trailing\n\n\n  force = k; }\n// tail\n";
        let out = fmt(src);
        assert_eq!(
            out,
            "// head\ncell C { // after brace\n    /* own */ param k = 1;   // trailing\n\n    force = k;\n}\n\n// tail\n"
        );
        assert_eq!(fmt(&out), out);
    }

    #[test]
    fn fingerprints_ranges_and_connects() {
        let src = "array A { cell = S(k=1,c=2); fingerprint = [ # |3|&1f; 2|1|# ]; connect 1 : 2->3; group g = [0..2, 4] gain -2; }";
        assert_eq!(
            fmt(src),
            "array A {\n    cell = S(k = 1, c = 2);\n    fingerprint = [# | 3 | &1f ; 2 | 1 | #];\n    \
             connect 1:2 -> 3;\n    group g = [0..2, 4] gain -2;\n}\n"
        );
    }

    #[test]
    fn numbers_are_never_split() {
        let out = fmt("cell C { param k = 1.5e-3 + .5 - 2.E+4; force = k; }");
        assert!(out.contains("param k = 1.5e-3 + .5 - 2.E+4;"), "{out}");
    }

    #[test]
    fn line_breaks_inside_a_statement_are_kept() {
        let src = "cell M = Base(a = 1,\nb = 2)\ninput l;";
        assert_eq!(fmt(src), "cell M = Base(a = 1,\n    b = 2)\n    input l;\n");
    }

    #[test]
    fn a_file_with_syntax_errors_is_refused() {
        assert!(matches!(
            format_source(0, "cell C { force = ; }"),
            Err(FormatError::Syntax(d)) if !d.is_empty()
        ));
    }
}
