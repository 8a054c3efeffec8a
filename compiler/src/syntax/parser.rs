//! Parsing: the entry points from `.cell` text to the [`ast`](super::ast).
//!
//! The text is checked against the size limits (`limits`), parsed by pest
//! against `compiler/grammar/cell.pest`, and the parse tree lowered to the AST
//! (`lower`). Syntax errors become [`Diagnostic`]s
//! (`errors`); a file that does not parse is cut into its items and each
//! parsed alone (`recover`), so every broken item is reported and the items
//! that do parse still reach the semantic checks.

use pest::Parser;

use super::ast::*;
use super::errors::syntax_error;
use super::grammar::{CellParser, Rule};
use super::limits::check_limits;
use super::lower::Builder;
use super::recover::parse_items_separately;
use crate::diagnostics::{Diagnostic, FileId};

pub use super::limits::{MAX_NESTING, MAX_OPERATORS};

/// Parse a whole `.cell` file. Returns the items that parsed and every syntax error.
pub fn parse_file(file: FileId, text: &str) -> (File, Vec<Diagnostic>) {
    if let Some(d) = check_limits(file, text) {
        return (File::default(), vec![d]);
    }
    let b = Builder::new(file, 0);
    match CellParser::parse(Rule::file, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("file rule");
            let mut file = File::default();
            let mut diags = Vec::new();
            for p in top.into_inner().filter(|p| p.as_rule() != Rule::EOI) {
                b.top(p, &mut file, &mut diags);
            }
            (file, diags)
        }
        Err(_) => parse_items_separately(file, text),
    }
}

/// Parse a cell reference given on its own (e.g. on the command line): `Spring` or
/// `Spring(k = 2*3)`, as after `cell =` in an array.
pub fn parse_cell_ref(file: FileId, text: &str) -> Result<CellRef, Diagnostic> {
    if let Some(d) = check_limits(file, text) {
        return Err(d);
    }
    let b = Builder::new(file, 0);
    match CellParser::parse(Rule::cell_ref_input, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("cell_ref_input rule");
            b.cell_ref(top.into_inner().next().expect("cell_ref"))
        }
        Err(e) => Err(syntax_error(file, 0, e, text)),
    }
}

/// Parse a fingerprint given on its own (e.g. on the command line).
pub fn parse_fingerprint(file: FileId, text: &str) -> Result<FingerprintAst, Diagnostic> {
    if let Some(d) = check_limits(file, text) {
        return Err(d);
    }
    let b = Builder::new(file, 0);
    match CellParser::parse(Rule::fingerprint_input, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("fingerprint_input rule");
            let fp = top.into_inner().next().expect("fingerprint");
            Ok(b.fingerprint(fp))
        }
        Err(e) => Err(syntax_error(file, 0, e, text)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_of_power_and_minus() {
        let (f, d) = parse_file(0, "cell C { force = -x^2*3 + 1; }");
        assert!(d.is_empty(), "{d:?}");
        let Item::Cell(c) = &f.items[0] else { panic!() };
        let CellStmt::Force { value, .. } = &c.stmts[0] else {
            panic!()
        };
        // (-(x^2))*3 + 1
        let ExprKind::Bin(BinOp::Add, l, _) = &value.kind else {
            panic!("{value:?}")
        };
        let ExprKind::Bin(BinOp::Mul, n, _) = &l.kind else {
            panic!("{l:?}")
        };
        let ExprKind::Neg(p) = &n.kind else {
            panic!("{n:?}")
        };
        assert!(matches!(p.kind, ExprKind::Bin(BinOp::Pow, _, _)));
    }

    #[test]
    fn every_broken_item_is_reported() {
        let src = "cell A { force = ; }\ncell B { force = 1 }\ncell C { force = 1; }";
        let (f, d) = parse_file(0, src);
        assert_eq!(d.len(), 2, "{d:?}");
        assert_eq!(f.items.len(), 1);
    }
}
