//! The size limits checked before parsing: how deep parentheses nest and how many operators
//! one statement holds.

use super::scan::{scan, Piece, Quotes};
use crate::diagnostics::{Diagnostic, FileId, Span};

/// Deepest parenthesis nesting, and most operators in one statement, that a model may use.
/// Parsing and lowering recurse on both; the limits keep them far from any stack's end
/// (the proc macro runs on rustc's threads) while no real model comes near them.
pub const MAX_NESTING: usize = 100;
pub const MAX_OPERATORS: usize = 1000;

pub(super) fn check_limits(file: FileId, text: &str) -> Option<Diagnostic> {
    let mut depth = 0usize;
    let mut ops = 0usize;
    for (i, piece) in scan(text, Quotes::Plain) {
        let Piece::Char(c) = piece else { continue };
        match c {
            '(' | '[' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Diagnostic::error(
                            "E0004",
                            format!("nesting deeper than {MAX_NESTING} levels"),
                        )
                        .at(Span::new(file, i, i + 1), "too deep")
                        .help("split the expression with `let`"),
                    );
                }
            }
            ')' | ']' => depth = depth.saturating_sub(1),
            '+' | '-' | '*' | '/' | '^' => {
                ops += 1;
                if ops > MAX_OPERATORS {
                    return Some(
                        Diagnostic::error(
                            "E0004",
                            format!("more than {MAX_OPERATORS} operators in one statement"),
                        )
                        .at(Span::new(file, i, i + 1), "too long")
                        .help("split the expression into several `let`s"),
                    );
                }
            }
            ';' | '{' | '}' => ops = 0,
            _ => {}
        }
    }
    None
}
