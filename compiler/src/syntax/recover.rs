//! Recovery from a file that does not parse: it is cut into its top-level items (by brace
//! matching) and each is parsed alone, so every broken item is reported, its name is known
//! as broken (no cascade of "unknown name" errors), and the items that do parse are kept.

use pest::Parser;

use super::ast::File;
use super::errors::syntax_error;
use super::grammar::{CellParser, Rule};
use super::lower::Builder;
use super::scan::{scan, Piece, Quotes};
use crate::diagnostics::{Diagnostic, FileId};

pub(super) fn parse_items_separately(file: FileId, text: &str) -> (File, Vec<Diagnostic>) {
    let mut parsed = File::default();
    let mut diags = Vec::new();
    for (lo, hi) in split_items(text) {
        let chunk = &text[lo..hi];
        let b = Builder::new(file, lo);
        match CellParser::parse(Rule::file, chunk) {
            Ok(mut pairs) => {
                for p in pairs.next().expect("file rule").into_inner() {
                    if p.as_rule() == Rule::EOI {
                        continue;
                    }
                    b.top(p, &mut parsed, &mut diags);
                }
            }
            Err(e) => {
                diags.push(syntax_error(file, lo, e, chunk));
                parsed.broken.extend(item_names(chunk));
            }
        }
    }
    if diags.is_empty() {
        // The chunks parse but the whole did not: report the whole file's error.
        if let Err(e) = CellParser::parse(Rule::file, text) {
            diags.push(syntax_error(file, 0, e, text));
        }
    }
    (parsed, diags)
}

/// The names of the items a chunk that did not parse defines (`cell NAME …`, `array NAME …`,
/// `system NAME …` at the top level of the chunk): a chunk may hold brace-less items such
/// as `cell X = system S;` before the braced item that ends it.
fn item_names(chunk: &str) -> Vec<String> {
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let word_len = |s: &str| s.find(|c: char| !is_word(c)).unwrap_or(s.len());
    let mut names = Vec::new();
    let mut depth = 0usize;
    // an item starts at the chunk's start or after a top-level `;` or `}`
    let mut at_start = true;
    // where the word being read began
    let mut word: Option<usize> = None;
    let mut end_word = |lo: usize, hi: usize, depth: usize, at_start: &mut bool| {
        if depth == 0 && *at_start && matches!(&chunk[lo..hi], "cell" | "array" | "system") {
            let after = chunk[hi..].trim_start();
            let m = word_len(after);
            if m > 0 {
                names.push(after[..m].to_string());
            }
        }
        *at_start = false;
    };
    for (i, piece) in scan(chunk, Quotes::Strings) {
        if matches!(piece, Piece::Char(c) if is_word(c)) {
            word.get_or_insert(i);
            continue;
        }
        if let Some(lo) = word.take() {
            end_word(lo, i, depth, &mut at_start);
        }
        match piece {
            Piece::Comment => {}
            Piece::Str => at_start = false,
            Piece::Char('{') => depth += 1,
            Piece::Char('}') => {
                depth = depth.saturating_sub(1);
                at_start = depth == 0;
            }
            Piece::Char(';') if depth == 0 => at_start = true,
            Piece::Char(c) if c.is_whitespace() => {}
            Piece::Char(_) => at_start = false,
        }
    }
    if let Some(lo) = word {
        end_word(lo, chunk.len(), depth, &mut at_start);
    }
    names
}

/// Byte ranges of the top-level items: each ends where brace depth returns to zero.
/// Comments are skipped; an unbalanced tail becomes one last chunk.
fn split_items(text: &str) -> Vec<(usize, usize)> {
    let mut chunks = Vec::new();
    let mut depth = 0usize;
    let mut start = 0usize;
    for (i, piece) in scan(text, Quotes::Plain) {
        match piece {
            Piece::Char('{') => depth += 1,
            Piece::Char('}') if depth > 0 => {
                depth -= 1;
                if depth == 0 {
                    chunks.push((start, i + 1));
                    start = i + 1;
                }
            }
            _ => {}
        }
    }
    if text[start..].trim().chars().next().is_some() {
        chunks.push((start, text.len()));
    }
    chunks
}
