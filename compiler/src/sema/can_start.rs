//! Whether a concrete cell can start: its delay times are positive, and every equation can
//! be evaluated at its initial state (ends at rest, inputs 0, t = 0). Both are checked where
//! the cell's params are set, so the error points at those settings.

use crate::diagnostics::{Diagnostic, Span};
use crate::ir::{CellType, CellVariant, Expr, Forces, Var};

/// The delay times `(tau expression)` of every `delay(…)` in `e`.
fn delays<'e>(e: &'e Expr, out: &mut Vec<&'e Expr>) {
    match e {
        Expr::Const(_) | Expr::Var(_) => {}
        Expr::Neg(a) => delays(a, out),
        Expr::Bin(_, a, b) => {
            delays(a, out);
            delays(b, out);
        }
        Expr::Call(_, args) => args.iter().for_each(|a| delays(a, out)),
        Expr::If(_, parts) => parts.iter().for_each(|a| delays(a, out)),
        Expr::Delay(parts) => {
            out.push(&parts[1]);
            delays(&parts[0], out);
        }
    }
}

/// Value of `e` for cell type `ct` with `params` at the initial state `init`.
fn initial_value(ct: &CellType, params: &[f64], init: &[f64], e: &Expr, depth: usize) -> f64 {
    e.eval(&|v| match v {
        Var::Param(i) => params.get(i).copied().unwrap_or(f64::NAN),
        Var::State(q) => init.get(q).copied().unwrap_or(0.0),
        // lets are acyclic (checked); the depth guard only bounds a bug's recursion
        Var::Let(i) if depth < 10_000 => {
            initial_value(ct, params, init, &ct.lets[i].value, depth + 1)
        }
        Var::Let(_) => f64::NAN,
        Var::Input(_) | Var::XL | Var::XR | Var::VL | Var::VR | Var::T => 0.0,
        // cells never read the mechanism
        Var::Mech(_) => f64::NAN,
    })
}

/// Errors of a cell variant used at `at` (the settings that made it).
pub(crate) fn check(ct: &CellType, v: &CellVariant, at: Span, what: &str) -> Vec<Diagnostic> {
    if ct.system.is_some() {
        return vec![];
    }
    let mut eqs: Vec<(String, &Expr)> = match &ct.forces {
        Forces::Tension(f) => vec![("force".into(), f)],
        Forces::Ends { left, right } => {
            vec![("force_left".into(), left), ("force_right".into(), right)]
        }
    };
    for (q, d) in ct.der.iter().enumerate() {
        if let Some(s) = ct.states.get(q) {
            eqs.push((format!("der({})", s.name), d));
        }
    }
    let mut errs = Vec::new();
    let mut taus = Vec::new();
    for (_, e) in &eqs {
        delays(e, &mut taus);
    }
    for l in &ct.lets {
        delays(&l.value, &mut taus);
    }
    for tau in taus {
        // a delay time may be set from a tunable param: checked here at its default
        let t = initial_value(ct, &v.params, &v.init, tau, 0);
        if !(t > 0.0 && t.is_finite()) {
            errs.push(
                Diagnostic::error(
                    "E0225",
                    format!("a delay time of {what} (`{}`) is {t}", ct.name),
                )
                .at(at, "with these settings")
                .also(ct.span, "cell type defined here")
                .help("`delay(value, tau)` needs a positive delay time in seconds"),
            );
            return errs;
        }
    }
    // where each equation is written: the force equation(s), then each `der`
    let spans = ct.eq_spans.forces.iter().chain(&ct.eq_spans.der);
    let spans: Vec<Span> = spans.copied().collect();
    for (k, (name, e)) in eqs.iter().enumerate() {
        let value = initial_value(ct, &v.params, &v.init, e, 0);
        if !value.is_finite() {
            errs.push(
                Diagnostic::error(
                    "E0226",
                    format!(
                        "equation `{name}` of {what} (`{}`) is {value} at its initial state",
                        ct.name
                    ),
                )
                .at(at, "with these settings")
                .also(spans.get(k).copied().unwrap_or(ct.span), "this equation")
                .note("evaluated with the ends at rest, inputs 0, t = 0 and the states' initial values")
                .help("guard the expression (e.g. `sqrt(max(x, 0))`, `if(…)`) or change the initial values"),
            );
        }
    }
    errs
}
