//! Semantic analysis: name resolution and every model check, AST → [`ir::Module`].
//!
//! [`check`] reports all problems of a file at once. Equation cells are checked first; then
//! arrays, systems and macro-cells in dependency order (an array needs its cell types, a
//! system its elements, a macro-cell its system), whatever their order in the file; a
//! dependency cycle is an error. An item with errors is remembered as broken so that items
//! using it do not report follow-on errors. Built-in cells (`Spring`, `Damper`, `Torque`)
//! come from a prelude and give way to user definitions of the same name. Named cell types
//! (`cell MEF = Haeufle2014(Fmax = 1420);`, `preset`) are checked once their base is.

mod array;
pub(crate) mod can_start;
mod cell;
mod params;
mod preset;
pub mod size;
mod system;

use std::collections::{HashMap, HashSet};

use crate::ast;
use crate::diagnostics::{Diagnostic, Span};
use crate::ir;

/// Reserved names inside a cell: its fixed local symbols (the ends' positions and
/// velocities, and time).
pub const RESERVED: [&str; 5] = cellarray_kernel::symbols::FIXED_NAMES;

/// The built-in cells, available in every file unless it defines the same names.
pub const PRELUDE: &str = "\
// Built-in elements (the prelude): a linear spring, a linear damper, and a torque (or, on a
// prismatic joint, a force) set by an input, placed `along` a coordinate.
cell Spring { param k = 1.0; force = k*(xR - xL); }
cell Damper { param b = 1.0; force = b*(vR - vL); }
cell Torque { input tau; force_left = -tau; force_right = tau; }
";

/// Check a parsed file against the prelude. Returns the model of everything that checked,
/// and all diagnostics. An array or system whose expanded size (cells and masses, every
/// macro-cell expanded) passes `max_cells` is refused ([`size`]).
pub fn check(
    file: &ast::File,
    prelude: &ast::File,
    max_cells: u64,
) -> (ir::Module, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let items = items(file, prelude, &mut diags);
    let mut sizes = size::Sizes::new(max_cells);

    let mut model = ir::Module::default();
    // items that did not parse were reported by the parser
    let mut broken: Vec<String> = file.broken.clone();
    let mut done: HashSet<*const ast::Item> = HashSet::new();
    for &item in &items {
        if let ast::Item::Cell(c) = item {
            done.insert(item);
            match cell::check_cell(c) {
                Ok(ct) => model.cells.push(ct),
                Err(mut d) => {
                    broken.push(c.name.name.clone());
                    diags.append(&mut d);
                }
            }
        }
    }
    let defined: HashSet<&str> = items.iter().map(|i| i.name().name.as_str()).collect();
    loop {
        let mut progress = false;
        for &item in &items {
            if done.contains(&(item as *const _)) {
                continue;
            }
            let ready = dependencies(item).iter().all(|d| {
                !defined.contains(d.as_str())
                    || broken.contains(d)
                    || model.cells.iter().any(|c| &c.name == d)
                    || model.arrays.iter().any(|a| &a.name == d)
                    || model.systems.iter().any(|s| &s.name == d)
            });
            if !ready {
                continue;
            }
            done.insert(item);
            progress = true;
            let name = item.name().name.clone();
            let result = check_item(&mut model, &mut sizes, &broken, item);
            match result {
                Ok(mut warnings) => diags.append(&mut warnings),
                Err(mut d) => {
                    broken.push(name);
                    diags.append(&mut d);
                }
            }
        }
        if !progress {
            break;
        }
    }
    for &item in &items {
        if !done.contains(&(item as *const _)) {
            let n = item.name();
            let deps = dependencies(item);
            let via = deps
                .iter()
                .find(|d| defined.contains(d.as_str()) && !broken.contains(d));
            diags.push(
                Diagnostic::error("E0120", format!("`{}` depends on itself", n.name))
                    .at(n.span, match via {
                        Some(v) => format!("uses `{v}`, which in turn needs `{}`", n.name),
                        None => "part of a cycle".to_string(),
                    })
                    .help("an array, system or macro-cell cannot contain itself, directly or through others"),
            );
        }
    }
    (model, diags)
}

/// The items of `file` and those of `prelude` it does not define itself; a name defined
/// twice in `file` is an error.
fn items<'a>(
    file: &'a ast::File,
    prelude: &'a ast::File,
    diags: &mut Vec<Diagnostic>,
) -> Vec<&'a ast::Item> {
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for item in &file.items {
        let name = item.name();
        if let Some(first) = seen.get(name.name.as_str()) {
            diags.push(
                Diagnostic::error("E0100", format!("`{}` is defined twice", name.name))
                    .at(
                        name.span,
                        format!("second {} named `{}`", item.kind(), name.name),
                    )
                    .also(*first, "first defined here")
                    .help("cells, arrays and systems share one namespace: rename one of them"),
            );
        } else {
            seen.insert(&name.name, name.span);
        }
    }
    file.items
        .iter()
        .chain(
            prelude
                .items
                .iter()
                .filter(|p| !seen.contains_key(p.name().name.as_str())),
        )
        .collect()
}

/// Check an array, system, macro-cell or preset whose dependencies are checked, adding it to
/// `model`; its warnings, or its errors.
fn check_item(
    model: &mut ir::Module,
    sizes: &mut size::Sizes,
    broken: &[String],
    item: &ast::Item,
) -> Result<Vec<Diagnostic>, Vec<Diagnostic>> {
    match item {
        ast::Item::Array(a) => {
            let cx = array::Context {
                cells: &model.cells,
                broken,
                sizes,
            };
            array::check_array(&cx, a).map(|(arr, size, w)| {
                model.arrays.push(arr);
                sizes.push_array(size);
                w
            })
        }
        ast::Item::System(s) => {
            system::check_system(model, sizes, broken, s).map(|(sys, size, warnings)| {
                model.systems.push(sys);
                sizes.push_system(size);
                warnings
            })
        }
        ast::Item::CellAlias { name, system, .. } => {
            system::macro_cell(model, broken, name, system).map(|ct| {
                model.cells.push(ct);
                Vec::new()
            })
        }
        ast::Item::CellPreset {
            name, base, inputs, ..
        } => preset::preset(model, broken, name, base, inputs).map(|ct| {
            model.cells.push(ct);
            Vec::new()
        }),
        ast::Item::Cell(_) => unreachable!("cells are checked first"),
    }
}

/// Names an array, system or macro-cell refers to.
fn dependencies(item: &ast::Item) -> Vec<String> {
    match item {
        ast::Item::Cell(_) => vec![],
        ast::Item::Array(a) => a
            .stmts
            .iter()
            .filter_map(|s| match s {
                ast::ArrayStmt::DefaultCell(r, _) | ast::ArrayStmt::CellOverride(_, r, _) => {
                    Some(r.cell.name.clone())
                }
                _ => None,
            })
            .collect(),
        ast::Item::System(s) => s
            .stmts
            .iter()
            .filter_map(|st| match st {
                ast::SystemStmt::Element { target, .. } => Some(target.cell.name.clone()),
                _ => None,
            })
            .collect(),
        ast::Item::CellAlias { system, .. } => vec![system.name.clone()],
        ast::Item::CellPreset { base, .. } => vec![base.cell.name.clone()],
    }
}

/// E0205: a param setting names a param the cell does not have.
pub(crate) fn unknown_param(ct: &ir::CellType, p: &ast::Ident) -> Diagnostic {
    let d = Diagnostic::error(
        "E0205",
        format!("cell `{}` has no param `{}`", ct.name, p.name),
    )
    .at(p.span, "unknown param");
    match suggest(&p.name, ct.params.iter().map(|q| q.name.as_str())) {
        Some(s) => d.help(format!("did you mean `{s}`?")),
        None if ct.params.is_empty() => d.note(format!("cell `{}` has no params", ct.name)),
        None => d.note(format!(
            "its params are {}",
            ct.params
                .iter()
                .map(|q| format!("`{}`", q.name))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

pub(crate) use cellarray_kernel::suggest;

/// The value of a constant expression given on its own (a cell param set on the command
/// line): numbers, operators and functions, no names. `what` names it in the diagnostics
/// (E0206 for a name, as for any value that must be a constant).
pub fn constant(e: &ast::Expr, what: &str) -> Result<f64, Vec<Diagnostic>> {
    let mut errs = Vec::new();
    match params::Scope::default().value(e, what, false, &mut errs) {
        Ok(v) if errs.is_empty() => Ok(v.value),
        _ => Err(errs),
    }
}
