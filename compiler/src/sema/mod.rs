//! Semantic analysis: name resolution and every model check, AST → [`ir::Model`].
//!
//! [`check`] reports all problems of a file at once. Cells are checked first (all of them,
//! in any order of definition), then arrays, which may name any cell of the file. A cell type
//! with errors is kept out of the model but remembered, so arrays using it do not cascade.

mod array;
mod cell;

use std::collections::HashMap;

use crate::ast;
use crate::diagnostics::{Diagnostic, Span};
use crate::ir;

/// Reserved names inside a cell.
pub const RESERVED: [&str; 5] = ["xL", "xR", "vL", "vR", "t"];

/// Check a parsed file. Returns the model of everything that checked, and all diagnostics.
pub fn check(file: &ast::File) -> (ir::Model, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for item in &file.items {
        let (name, kind) = match item {
            ast::Item::Cell(c) => (&c.name, "cell"),
            ast::Item::Array(a) => (&a.name, "array"),
        };
        if let Some(first) = seen.get(name.name.as_str()) {
            diags.push(
                Diagnostic::error("E0100", format!("`{}` is defined twice", name.name))
                    .at(name.span, format!("second {kind} named `{}`", name.name))
                    .also(*first, "first defined here")
                    .help("cells and arrays share one namespace: rename one of them"),
            );
        } else {
            seen.insert(&name.name, name.span);
        }
    }
    let mut model = ir::Model::default();
    let mut broken: Vec<&str> = Vec::new();
    for item in &file.items {
        if let ast::Item::Cell(c) = item {
            match cell::check_cell(c) {
                Ok(ct) => model.cells.push(ct),
                Err(mut d) => {
                    broken.push(&c.name.name);
                    diags.append(&mut d);
                }
            }
        }
    }
    for item in &file.items {
        if let ast::Item::Array(a) = item {
            let cx = array::Context {
                cells: &model.cells,
                broken: &broken,
            };
            match array::check_array(&cx, a) {
                Ok((arr, mut warnings)) => {
                    model.arrays.push(arr);
                    diags.append(&mut warnings);
                }
                Err(mut d) => diags.append(&mut d),
            }
        }
    }
    (model, diags)
}

/// The closest candidate to `name` (edit distance ≤ 2, or ≤ a third of its length).
pub(crate) fn suggest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, c)| d <= limit && d < c.chars().count().max(1))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = if ca == b[j] {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// Evaluate a constant expression of an array (a mass, a gain, a param override): numbers,
/// operators and functions only.
pub(crate) fn const_value(e: &ast::Expr, what: &str) -> Result<f64, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let ir = cell::lower(
        e,
        &mut |name, span| {
            Err(
                Diagnostic::error("E0206", format!("{what} must be a constant"))
                    .at(span, format!("`{name}` is not a number"))
                    .help("write a number or an expression of numbers, e.g. `2.5e-3` or `1/3`"),
            )
        },
        &mut diags,
    );
    if !diags.is_empty() {
        return Err(diags);
    }
    let v = ir.eval(&|_| f64::NAN);
    if !v.is_finite() {
        return Err(vec![Diagnostic::error(
            "E0118",
            format!("{what} evaluates to {v}"),
        )
        .at(e.span, "not a finite number")]);
    }
    Ok(v)
}
