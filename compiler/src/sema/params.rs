//! Params of an array or a system (`param m = 0.01;`, `tunable param k = 2.0;`): their
//! declaration, the expressions of cell arguments and masses that use them, and what a cell
//! variant's params become when they are set from tunable ones.
//!
//! A plain model param is a named constant, folded in wherever it is used. A tunable one is
//! a parameter of the compiled model (one per declaration, named as declared): every value
//! computed from it — a cell param set from it, the cell params derived from that one, a
//! mass — is kept as an expression over the model's tunable params ([`ir::Var::Param`]`(j)`
//! is tunable param j), so that stamping can keep it out of the constant matrices.

use std::collections::HashMap;

use super::{cell, suggest};
use crate::ast;
use crate::diagnostics::{Diagnostic, Span};
use crate::ir::{self, CellType, CellTypeId, CellVariant, Expr, Named, Var};

/// One declared model param.
#[derive(Clone, Debug)]
struct Entry {
    name: String,
    span: Span,
    value: f64,
    /// Index among the tunable params, for a tunable one.
    tunable: Option<usize>,
}

/// The params an array's or a system's expressions may use.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scope {
    owner: String,
    entries: Vec<Entry>,
}

/// A value given in an array or a system: its value at the defaults, and its expression
/// over the tunable params when it depends on one.
#[derive(Clone, Debug)]
pub(crate) struct Value {
    pub value: f64,
    pub tunable: Option<Expr>,
}

impl Scope {
    /// Declare the params of `owner` (`array A`, `system S`) in order; each may use the
    /// plain params declared before it. Returns the scope and the tunable params.
    pub(crate) fn declare(
        owner: String,
        decls: &[&ast::ModelParam],
        errs: &mut Vec<Diagnostic>,
    ) -> (Scope, ir::TunableParams) {
        let mut scope = Scope {
            owner,
            entries: Vec::new(),
        };
        let mut tunables = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for d in decls {
            if let Some(first) = seen.get(d.name.name.as_str()) {
                errs.push(
                    Diagnostic::error(
                        "E0240",
                        format!(
                            "param `{}` is declared twice in {}",
                            d.name.name, scope.owner
                        ),
                    )
                    .at(d.name.span, "second declaration")
                    .also(*first, "first declared here"),
                );
                continue;
            }
            seen.insert(&d.name.name, d.name.span);
            let what = match d.tunable {
                Some(_) => format!("the default of tunable param `{}`", d.name.name),
                None => format!("param `{}`", d.name.name),
            };
            let Ok(v) = scope.value(&d.value, &what, false, errs) else {
                continue;
            };
            let tunable = d.tunable.map(|_| {
                tunables.push(Named {
                    name: d.name.name.clone(),
                    span: d.name.span,
                    value: v.value,
                });
                tunables.len() - 1
            });
            scope.entries.push(Entry {
                name: d.name.name.clone(),
                span: d.name.span,
                value: v.value,
                tunable,
            });
        }
        (scope, tunables)
    }

    /// Evaluate an expression of numbers and params. With `allow_tunable` false, a tunable
    /// param in it is an error (E0241): `what` must be a constant.
    pub(crate) fn value(
        &self,
        e: &ast::Expr,
        what: &str,
        allow_tunable: bool,
        errs: &mut Vec<Diagnostic>,
    ) -> Result<Value, ()> {
        let mut diags = Vec::new();
        let ir = cell::lower(
            e,
            &mut |name: &str, span: Span| match self.entries.iter().rposition(|p| p.name == name) {
                Some(i) if self.entries[i].tunable.is_some() && !allow_tunable => {
                    Err(self.not_tunable(i, what, span))
                }
                Some(i) => Ok(Expr::Var(Var::Param(i))),
                None if name == cell::PI_NAME => Ok(Expr::Const(std::f64::consts::PI)),
                None => Err(self.unknown(name, span, what)),
            },
            &mut diags,
        );
        if !diags.is_empty() {
            errs.append(&mut diags);
            return Err(());
        }
        let value = ir.eval(&|v| match v {
            Var::Param(i) => self.entries[i].value,
            _ => f64::NAN,
        });
        if !value.is_finite() {
            errs.push(
                Diagnostic::error("E0118", format!("{what} evaluates to {value}"))
                    .at(e.span, "not a finite number"),
            );
            return Err(());
        }
        let tunable = ir
            .reads(&|v| matches!(v, Var::Param(i) if self.entries[i].tunable.is_some()))
            .then(|| {
                ir.map_vars(&|v| match v {
                    Var::Param(i) => match self.entries[i].tunable {
                        Some(j) => Expr::Var(Var::Param(j)),
                        None => Expr::Const(self.entries[i].value),
                    },
                    other => Expr::Var(other),
                })
            });
        Ok(Value { value, tunable })
    }
}

impl Scope {
    /// A plain param (or `pi`) read by an expression that is not a constant (an energy, an
    /// output of the mechanism): its value; a tunable one is an error (E0241: these
    /// expressions are folded when the model is compiled); `None` for a name that is not a
    /// param.
    pub(crate) fn folded(
        &self,
        name: &str,
        span: Span,
        what: &str,
    ) -> Option<Result<Expr, Diagnostic>> {
        match self.entries.iter().rposition(|p| p.name == name) {
            Some(i) if self.entries[i].tunable.is_some() => {
                Some(Err(self.not_tunable(i, what, span)))
            }
            Some(i) => Some(Ok(Expr::Const(self.entries[i].value))),
            None if name == cell::PI_NAME => Some(Ok(Expr::Const(std::f64::consts::PI))),
            None => None,
        }
    }

    /// The names of the params, for suggestions.
    pub(crate) fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|p| p.name.as_str())
    }

    /// E0241: tunable param `i` read where `what` must be a constant.
    fn not_tunable(&self, i: usize, what: &str, span: Span) -> Diagnostic {
        let p = &self.entries[i];
        Diagnostic::error("E0241", format!("{what} must be a constant"))
            .at(span, format!("`{}` is a tunable param", p.name))
            .also(p.span, "declared tunable here")
            .help("a tunable param may set cell params and masses; use a number or a plain `param` here")
    }

    /// E0206: `name` is not a param of this scope.
    fn unknown(&self, name: &str, span: Span, what: &str) -> Diagnostic {
        let d = Diagnostic::error("E0206", format!("{what} must be a constant"))
            .at(span, format!("`{name}` is not a number"));
        let names = self.entries.iter().map(|p| p.name.as_str());
        match suggest(name, names) {
            Some(s) => d.help(format!("did you mean the param `{s}`?")),
            None if self.entries.is_empty() => {
                d.help("write a number or an expression of numbers, e.g. `2.5e-3` or `1/3`")
            }
            None => d.help(format!(
                "write a number, an expression of numbers or of the params of {}, or declare `param {name} = …;` there",
                self.owner
            )),
        }
    }
}

/// A cell param set by a cell argument: `(param index, value, where it was set)`.
pub(crate) type Setting = (usize, Value, Span);

/// The variant of cell type `ti` with these settings: params evaluated in order, the ones
/// that depend on tunable params kept as expressions, initial values (which must not
/// depend on a tunable param: E0241).
pub(crate) fn variant(
    ti: CellTypeId,
    ct: &CellType,
    settings: &[Setting],
    errs: &mut Vec<Diagnostic>,
) -> Option<CellVariant> {
    let values: Vec<(usize, f64)> = settings.iter().map(|s| (s.0, s.1.value)).collect();
    let params = ct.eval_params(&values);
    // Per param: the expression over tunable params, when it depends on one.
    let mut sym: Vec<Option<Expr>> = vec![None; ct.params.len()];
    let mut origin: Vec<Option<Span>> = vec![None; ct.params.len()];
    for i in 0..ct.params.len() {
        if let Some(s) = settings.iter().rev().find(|s| s.0 == i) {
            sym[i] = s.1.tunable.clone();
            origin[i] = s.1.tunable.as_ref().map(|_| s.2);
            continue;
        }
        let e = &ct.params[i].value;
        let from = |v: Var| matches!(v, Var::Param(j) if sym[j].is_some());
        if e.reads(&from) {
            let mut at = None;
            e.visit_vars(&mut |v| {
                if let Var::Param(j) = v {
                    at = at.or(origin[j]);
                }
            });
            origin[i] = at;
            sym[i] = Some(e.map_vars(&|v| match v {
                Var::Param(j) => sym[j].clone().unwrap_or(Expr::Const(params[j])),
                other => Expr::Var(other),
            }));
        }
    }
    let mut ok = true;
    for st in &ct.states {
        let mut culprit = None;
        st.value.visit_vars(&mut |v| {
            if let Var::Param(j) = v {
                if sym[j].is_some() && culprit.is_none() {
                    culprit = Some(j);
                }
            }
        });
        if let Some(j) = culprit {
            ok = false;
            errs.push(
                Diagnostic::error(
                    "E0241",
                    format!(
                        "the initial value of state `{}` of cell `{}` must be a constant",
                        st.name, ct.name
                    ),
                )
                .at(
                    origin[j].unwrap_or(ct.span),
                    format!("makes param `{}` tunable", ct.params[j].name),
                )
                .also(st.span, format!("the initial value of `{}` uses it", st.name))
                .help("set this param from a number or a plain `param`, or give the state an initial value that does not use it"),
            );
        }
    }
    if !ok {
        return None;
    }
    let init = ct
        .states
        .iter()
        .map(|st| {
            st.value.eval(&|v| match v {
                Var::Param(j) => params.get(j).copied().unwrap_or(f64::NAN),
                _ => f64::NAN,
            })
        })
        .collect();
    Some(CellVariant {
        cell_type: ti,
        params,
        init,
        tunable: sym
            .into_iter()
            .enumerate()
            .filter_map(|(i, e)| e.map(|e| (i, e)))
            .collect(),
    })
}
