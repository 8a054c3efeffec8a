//! Named, parameterised cell types (`cell MEF = Haeufle2014(Fmax = 1420);`): a new cell type
//! that is a copy of its base with the given params' defaults replaced. The params computed
//! from those (`param l_MTU0 = lCEopt + l_SEE0;`) keep their expressions, so they follow.
//! `… input lambda;` turns params of the base into inputs of the new type (appended to its
//! inputs): its equations read the input where they read the param — for a value the
//! base's author made constant that a model needs to drive, like the muscle's desired
//! length λ of the equilibrium-point controller.

use super::params::Scope;
use super::{suggest, unknown_param};
use crate::ast;
use crate::diagnostics::Diagnostic;
use crate::ir::{self, Expr, Named};

/// The cell type `name` made from `base` (already checked, in `model`).
pub(crate) fn preset(
    model: &ir::Module,
    broken: &[String],
    name: &ast::Ident,
    base: &ast::CellRef,
    inputs: &[ast::Ident],
) -> Result<ir::CellType, Vec<Diagnostic>> {
    let bname = &base.cell.name;
    let Some(ct) = model.cell(bname) else {
        if broken.contains(bname) {
            return Err(vec![]);
        }
        let mut d = Diagnostic::error("E0244", format!("unknown cell type `{bname}`"))
            .at(base.cell.span, "no cell of this name");
        d = match suggest(bname, model.cells.iter().map(|c| c.name.as_str())) {
            Some(x) => d.help(format!("did you mean `{x}`?")),
            None if model.array(bname).is_some() => d.help(format!(
                "`{bname}` is an array: a named cell type copies a cell; place the array as an element instead"
            )),
            None if model.system(bname).is_some() => d.help(format!(
                "`{bname}` is a system: make it a cell with `cell {} = system {bname};`",
                name.name
            )),
            None => d.help("the base of `cell NAME = BASE(param = value, …);` is a cell type"),
        };
        return Err(vec![d]);
    };
    if ct.system.is_some() {
        let d = Diagnostic::error(
            "E0245",
            format!("`{bname}` is a macro-cell: it has no params to set"),
        )
        .at(base.cell.span, "a system used as a cell")
        .also(ct.span, "defined here");
        let d = match ct.system.map(|s| &model.systems[s].name) {
            Some(s) => d.help(format!(
                "set the params where system `{s}` places its elements, or give `{s}` tunable params"
            )),
            None => d,
        };
        return Err(vec![d]);
    }
    let mut errs = Vec::new();
    let mut new = ct.clone();
    new.name = name.name.clone();
    new.span = name.span;
    for (p, e) in &base.params {
        let Some(i) = ct.params.iter().position(|q| q.name == p.name) else {
            errs.push(unknown_param(ct, p));
            continue;
        };
        let what = format!("the value of `{}`", p.name);
        if let Ok(v) = Scope::default().value(e, &what, false, &mut errs) {
            new.params[i] = Named {
                name: ct.params[i].name.clone(),
                span: p.span,
                value: Expr::Const(v.value),
            };
        }
    }
    for id in inputs {
        as_input(&mut new, id, &mut errs);
    }
    if errs.is_empty() {
        let vals = new.eval_params(&[]);
        if let Some((p, v)) = new.params.iter().zip(&vals).find(|(_, v)| !v.is_finite()) {
            errs.push(
                Diagnostic::error(
                    "E0118",
                    format!(
                        "param `{}` of cell `{}` evaluates to {v}",
                        p.name, name.name
                    ),
                )
                .at(base.span, "with these settings"),
            );
        }
    }
    if errs.is_empty() {
        Ok(new)
    } else {
        Err(errs)
    }
}

/// Turn param `id` of `ct` into a new input: every equation that reads the param reads the
/// input. A param other params, initial values or delay times are computed from must stay
/// constant.
fn as_input(ct: &mut ir::CellType, id: &ast::Ident, errs: &mut Vec<Diagnostic>) {
    use crate::ir::Var;
    let Some(i) = ct.params.iter().position(|q| q.name == id.name) else {
        let mut d = Diagnostic::error(
            "E0246",
            format!(
                "cell `{}` has no param `{}` to make an input",
                ct.name, id.name
            ),
        )
        .at(id.span, "not a param of the base");
        if let Some(x) = suggest(&id.name, ct.params.iter().map(|p| p.name.as_str())) {
            d = d.help(format!("did you mean `{x}`?"));
        }
        errs.push(d);
        return;
    };
    if ct.inputs.iter().any(|n| n.name == id.name) {
        errs.push(
            Diagnostic::error("E0246", format!("`{}` is already an input", id.name))
                .at(id.span, "named twice"),
        );
        return;
    }
    let reads = |e: &Expr| e.reads(&|v| v == Var::Param(i));
    let constant_use = ct
        .params
        .iter()
        .map(|p| (p.name.as_str(), &p.value))
        .chain(ct.states.iter().map(|s| (s.name.as_str(), &s.value)))
        .find(|(_, e)| reads(e));
    if let Some((what, _)) = constant_use {
        errs.push(
            Diagnostic::error(
                "E0246",
                format!(
                    "param `{}` of `{}` cannot become an input: `{what}` is computed from it                      when the model is built",
                    id.name, ct.name
                ),
            )
            .at(id.span, "needed as a constant")
            .help("only a param that the equations alone read can be driven as an input"),
        );
        return;
    }
    let k = ct.inputs.len();
    ct.inputs.push(Named {
        name: id.name.clone(),
        span: id.span,
        value: (),
    });
    let swap =
        |e: &Expr| e.map_vars(&|v| Expr::Var(if v == Var::Param(i) { Var::Input(k) } else { v }));
    for l in &mut ct.lets {
        l.value = swap(&l.value);
    }
    ct.der = ct.der.iter().map(swap).collect();
    ct.forces = match &ct.forces {
        ir::Forces::Tension(t) => ir::Forces::Tension(swap(t)),
        ir::Forces::Ends { left, right } => ir::Forces::Ends {
            left: swap(left),
            right: swap(right),
        },
    };
}
