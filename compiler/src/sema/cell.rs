//! Checking one `cell` definition: declarations, name resolution in its equations, and the
//! structural rules (every state has a `der`, a force is given, params are constants that use
//! only earlier params, reserved names stay reserved).

use std::collections::HashMap;

use super::{suggest, RESERVED};
use crate::ast::{self, CellStmt, ExprKind, ForceKind};
use crate::diagnostics::{plural, Diagnostic, Span};
use crate::ir::{self, Expr, Forces, Func, Named, Var};

/// What the names of an expression stand for where it is written.
pub(crate) trait Names {
    /// The value a name stands for (a variable, or a constant such as a folded param).
    fn name(&mut self, name: &str, span: Span) -> Result<Expr, Diagnostic>;
    /// A call the context gives a meaning of its own (the mechanism's `x(P)`, `length(p)`…),
    /// or `None` for the built-in functions.
    fn call(
        &mut self,
        _f: &ast::Ident,
        _args: &[ast::Expr],
        _span: Span,
    ) -> Option<Result<Expr, Diagnostic>> {
        None
    }
}

impl<F: FnMut(&str, Span) -> Result<Expr, Diagnostic>> Names for F {
    fn name(&mut self, name: &str, span: Span) -> Result<Expr, Diagnostic> {
        self(name, span)
    }
}

/// `pi`, the one built-in constant (a declaration of that name shadows it).
pub(crate) const PI_NAME: &str = "pi";

/// Lower an AST expression, resolving names with `resolve`. Errors are pushed to `diags`; the
/// returned tree then has `NaN` in place of the broken parts.
pub(crate) fn lower(e: &ast::Expr, resolve: &mut dyn Names, diags: &mut Vec<Diagnostic>) -> Expr {
    match &e.kind {
        ExprKind::Num(v) => Expr::Const(*v),
        ExprKind::Var(name) => match resolve.name(name, e.span) {
            Ok(v) => v,
            Err(d) => {
                diags.push(d);
                Expr::Const(f64::NAN)
            }
        },
        ExprKind::Neg(a) => Expr::Neg(Box::new(lower(a, resolve, diags))),
        ExprKind::Bin(op, a, b) => Expr::Bin(
            *op,
            Box::new(lower(a, resolve, diags)),
            Box::new(lower(b, resolve, diags)),
        ),
        ExprKind::Cmp(..) => {
            diags.push(
                Diagnostic::error("E0117", "a comparison can only be the condition of `if(…)`")
                    .at(e.span, "comparison here")
                    .help("write `if(a < b, value_if_true, value_if_false)`"),
            );
            Expr::Const(f64::NAN)
        }
        ExprKind::Call(f, args) => {
            if let Some(r) = resolve.call(f, args, e.span) {
                return r.unwrap_or_else(|d| {
                    diags.push(d);
                    Expr::Const(f64::NAN)
                });
            }
            if f.name == "if" {
                return lower_if(e, args, resolve, diags);
            }
            if f.name == "delay" {
                return lower_delay(e, args, resolve, diags);
            }
            let Some((func, arity)) = Func::lookup(&f.name) else {
                let mut d = Diagnostic::error("E0114", format!("unknown function `{}`", f.name))
                    .at(f.span, "not a built-in function");
                let names = Func::ALL.iter().map(|x| x.0).chain(["if", "delay"]);
                d = match suggest(&f.name, names) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.note("functions: exp ln sqrt sin cos tan tanh abs min max if delay"),
                };
                diags.push(d);
                return Expr::Const(f64::NAN);
            };
            if args.len() != arity {
                diags.push(
                    Diagnostic::error(
                        "E0115",
                        format!(
                            "`{}` takes {arity} argument{}, not {}",
                            f.name,
                            plural(arity),
                            args.len()
                        ),
                    )
                    .at(e.span, "wrong number of arguments"),
                );
                return Expr::Const(f64::NAN);
            }
            Expr::Call(
                func,
                args.iter().map(|a| lower(a, resolve, diags)).collect(),
            )
        }
    }
}

/// `if(a < b, then, else)`: three arguments, the first a comparison.
fn lower_if(
    e: &ast::Expr,
    args: &[ast::Expr],
    resolve: &mut dyn Names,
    diags: &mut Vec<Diagnostic>,
) -> Expr {
    if args.len() != 3 {
        diags.push(
            Diagnostic::error(
                "E0115",
                format!("`if` takes 3 arguments, not {}", args.len()),
            )
            .at(e.span, "wrong number of arguments")
            .help("write `if(a < b, value_if_true, value_if_false)`"),
        );
        return Expr::Const(f64::NAN);
    }
    let ExprKind::Cmp(op, a, b) = &args[0].kind else {
        diags.push(
            Diagnostic::error("E0116", "the condition of `if` must be a comparison")
                .at(args[0].span, "not a comparison")
                .help("compare with one of `<`, `<=`, `>`, `>=`, `==`, `!=`"),
        );
        return Expr::Const(f64::NAN);
    };
    let parts = [
        lower(a, resolve, diags),
        lower(b, resolve, diags),
        lower(&args[1], resolve, diags),
        lower(&args[2], resolve, diags),
    ];
    Expr::If(*op, Box::new(parts))
}

/// `delay(value, tau)`: two arguments, `tau` a constant and, when written as a number, a
/// positive time.
fn lower_delay(
    e: &ast::Expr,
    args: &[ast::Expr],
    resolve: &mut dyn Names,
    diags: &mut Vec<Diagnostic>,
) -> Expr {
    if args.len() != 2 {
        diags.push(
            Diagnostic::error(
                "E0115",
                format!("`delay` takes 2 arguments, not {}", args.len()),
            )
            .at(e.span, "wrong number of arguments")
            .help("write `delay(value, tau)`: `value` as it was `tau` seconds ago"),
        );
        return Expr::Const(f64::NAN);
    }
    let value = lower(&args[0], resolve, diags);
    let tau = lower(&args[1], resolve, diags);
    if tau.reads(&|v| !matches!(v, Var::Param(_))) {
        diags.push(
            Diagnostic::error("E0119", "the delay time of `delay` must be a constant")
                .at(args[1].span, "changes during a simulation")
                .help("use numbers and params only, e.g. `delay(lCE, 0.01)`"),
        );
        return Expr::Const(f64::NAN);
    }
    // a delay time written as a number is checked here, at the `delay`; one set
    // through params is checked where the params get their values (E0225 too)
    if !tau.reads(&|_| true) {
        let t = tau.eval(&|_| f64::NAN);
        if !(t > 0.0 && t.is_finite()) {
            diags.push(
                Diagnostic::error("E0225", format!("a delay time of {t} s"))
                    .at(args[1].span, "not a positive time")
                    .help("`delay(value, tau)` needs a positive delay time in seconds"),
            );
            return Expr::Const(f64::NAN);
        }
    }
    Expr::Delay(Box::new([value, tau]))
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Param,
    Input,
    State,
    Let,
}

#[derive(Clone, Copy)]
struct Decl {
    kind: Kind,
    index: usize,
    span: Span,
}

/// Where an expression stands, which decides what it may read.
#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    Param(usize),
    StateInit,
    Let(usize),
    Equation,
}

fn with_article(w: &str) -> String {
    let an = w.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {w}", if an { "an" } else { "a" })
}

fn kind_word(k: Kind) -> &'static str {
    match k {
        Kind::Param => "param",
        Kind::Input => "input",
        Kind::State => "state",
        Kind::Let => "let",
    }
}

pub(crate) fn check_cell(c: &ast::CellDef) -> Result<ir::CellType, Vec<Diagnostic>> {
    let mut ck = Checker {
        c,
        names: HashMap::new(),
        counts: [0; 4],
        diags: Vec::new(),
    };
    // Pass 1: declarations.
    let decls = ck.declarations();
    // Pass 2: expressions.
    let params: Vec<Named<Expr>> = decls
        .params
        .iter()
        .enumerate()
        .map(|(i, (n, e))| ck.named(n, e, Ctx::Param(i)))
        .collect();
    let states: Vec<Named<Expr>> = decls
        .states
        .iter()
        .map(|(n, e)| match e {
            Some(e) => ck.named(n, e, Ctx::StateInit),
            None => Named {
                name: n.name.clone(),
                span: n.span,
                value: Expr::Const(0.0),
            },
        })
        .collect();
    let lets: Vec<Named<Expr>> = decls
        .lets
        .iter()
        .enumerate()
        .map(|(i, (n, e))| ck.named(n, e, Ctx::Let(i)))
        .collect();
    let (der, forces) = ck.equations(&states);
    let eq_spans = ir::EquationSpans {
        forces: forces.iter().flatten().map(|e| e.1).collect(),
        der: der
            .iter()
            .map(|d| d.as_ref().map_or(c.name.span, |e| e.1))
            .collect(),
    };
    let forces = ck.forces(forces);

    let ct = ir::CellType {
        name: c.name.name.clone(),
        span: c.name.span,
        params,
        inputs: decls
            .inputs
            .iter()
            .map(|n| Named {
                name: n.name.clone(),
                span: n.span,
                value: (),
            })
            .collect(),
        states,
        steady: decls.steady,
        lets,
        forces: forces.unwrap_or(Forces::Tension(Expr::Const(0.0))),
        der: der
            .into_iter()
            .map(|d| d.map_or(Expr::Const(0.0), |x| x.0))
            .collect(),
        system: None,
        eq_spans,
    };
    let mut diags = ck.diags;
    if diags.is_empty() {
        // Default param values must be finite numbers.
        let vals = ct.eval_params(&[]);
        for (p, v) in ct.params.iter().zip(&vals) {
            if !v.is_finite() {
                diags.push(
                    Diagnostic::error("E0118", format!("param `{}` evaluates to {v}", p.name))
                        .at(p.span, "not a finite number")
                        .help("check for a division by zero or a function outside its domain"),
                );
            }
        }
    }
    if diags.is_empty() {
        Ok(ct)
    } else {
        Err(diags)
    }
}

/// What a cell declares, in order (only the declarations that were accepted).
struct Declared<'a> {
    params: Vec<(&'a ast::Ident, &'a ast::Expr)>,
    inputs: Vec<&'a ast::Ident>,
    states: Vec<(&'a ast::Ident, Option<&'a ast::Expr>)>,
    /// The `steady` states, by index.
    steady: Vec<usize>,
    lets: Vec<(&'a ast::Ident, &'a ast::Expr)>,
}

/// An equation and where it is given.
type Equation = (Expr, Span);

/// The checks of one cell, one method per part, collecting diagnostics in order.
struct Checker<'a> {
    c: &'a ast::CellDef,
    names: HashMap<String, Decl>,
    /// How many of each [`Kind`] are declared so far.
    counts: [usize; 4],
    diags: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    /// Declare `id` as a `kind`; its index among that kind, or `None` (reported) for a
    /// reserved or repeated name.
    fn declare(&mut self, id: &ast::Ident, kind: Kind) -> Option<usize> {
        if RESERVED.contains(&id.name.as_str()) {
            self.diags.push(
                Diagnostic::error("E0101", format!("`{}` is a reserved name", id.name))
                    .at(id.span, format!("cannot declare a {} named `{}`", kind_word(kind), id.name))
                    .note("`xL`, `xR`, `vL`, `vR` are the cell's end positions and velocities and `t` is time")
                    .help("choose another name"),
            );
            return None;
        }
        if let Some(first) = self.names.get(id.name.as_str()) {
            self.diags.push(
                Diagnostic::error(
                    "E0102",
                    format!(
                        "`{}` is declared twice in cell `{}`",
                        id.name, self.c.name.name
                    ),
                )
                .at(id.span, format!("second declaration of `{}`", id.name))
                .also(
                    first.span,
                    format!(
                        "first declared here as {}",
                        with_article(kind_word(first.kind))
                    ),
                ),
            );
            return None;
        }
        let slot = &mut self.counts[kind as usize];
        let index = *slot;
        *slot += 1;
        self.names.insert(
            id.name.clone(),
            Decl {
                kind,
                index,
                span: id.span,
            },
        );
        Some(index)
    }

    /// Pass 1: every `param`, `input`, `state` and `let`.
    fn declarations(&mut self) -> Declared<'a> {
        let c = self.c;
        let mut d = Declared {
            params: Vec::new(),
            inputs: Vec::new(),
            states: Vec::new(),
            steady: Vec::new(),
            lets: Vec::new(),
        };
        for s in &c.stmts {
            match s {
                CellStmt::Param {
                    name,
                    value,
                    tunable,
                    ..
                } => {
                    if let Some(t) = tunable {
                        self.diags.push(
                            Diagnostic::error(
                                "E0242",
                                format!("param `{}` of cell `{}` cannot be tunable", name.name, c.name.name),
                            )
                            .at(*t, "`tunable` in a cell")
                            .note("a tunable param belongs to the array or system being compiled, so that every cell set from it shares one model parameter")
                            .help(format!(
                                "write `param {n} = …;` here, declare `tunable param {n} = …;` in the array or system, and set it: `cell = {c}({n} = {n});`",
                                n = name.name,
                                c = c.name.name
                            )),
                        );
                    }
                    if self.declare(name, Kind::Param).is_some() {
                        d.params.push((name, value));
                    }
                }
                CellStmt::Input { names: ns, .. } => {
                    for n in ns {
                        if self.declare(n, Kind::Input).is_some() {
                            d.inputs.push(n);
                        }
                    }
                }
                CellStmt::State {
                    name,
                    init,
                    steady: s,
                    ..
                } => {
                    if self.declare(name, Kind::State).is_some() {
                        if *s {
                            d.steady.push(d.states.len());
                        }
                        d.states.push((name, init.as_ref()));
                    }
                }
                CellStmt::Let { name, value, .. } => {
                    if self.declare(name, Kind::Let).is_some() {
                        d.lets.push((name, value));
                    }
                }
                _ => {}
            }
        }
        d
    }

    /// Lower `e`, which stands at `ctx` in the definition of `owner`.
    fn lower_in(&mut self, e: &ast::Expr, ctx: Ctx, owner: &str) -> Expr {
        let (names, cell_name) = (&self.names, &self.c.name.name);
        let mut resolve = |name: &str, span: Span| {
            if name == PI_NAME && !names.contains_key(name) {
                return Ok(Expr::Const(std::f64::consts::PI));
            }
            resolve(names, cell_name, ctx, owner, name, span).map(Expr::Var)
        };
        lower(e, &mut resolve, &mut self.diags)
    }

    /// The declaration `n = e`, lowered.
    fn named(&mut self, n: &ast::Ident, e: &ast::Expr, ctx: Ctx) -> Named<Expr> {
        Named {
            name: n.name.clone(),
            span: n.span,
            value: self.lower_in(e, ctx, &n.name),
        }
    }

    /// The `der(…)` equation of each state and the three force slots (tension, left,
    /// right), each given at most once; E0110 for a state without `der`.
    fn equations(
        &mut self,
        states: &[Named<Expr>],
    ) -> (Vec<Option<Equation>>, [Option<Equation>; 3]) {
        let mut der: Vec<Option<Equation>> = vec![None; states.len()];
        let mut forces: [Option<Equation>; 3] = [None, None, None];
        for s in &self.c.stmts {
            match s {
                CellStmt::Der { state, value, span } => {
                    let e = self.lower_in(value, Ctx::Equation, "der");
                    self.der(state, (e, *span), &mut der, states);
                }
                CellStmt::Force {
                    kind,
                    kind_span,
                    value,
                    span,
                } => {
                    let e = self.lower_in(value, Ctx::Equation, "force");
                    let slot = &mut forces[*kind as usize];
                    if let Some((_, first)) = slot {
                        self.diags.push(
                            Diagnostic::error(
                                "E0109",
                                format!("`{}` is given twice", force_word(*kind)),
                            )
                            .at(*kind_span, "second equation")
                            .also(*first, "first equation"),
                        );
                    } else {
                        *slot = Some((e, *span));
                    }
                }
                _ => {}
            }
        }
        for (q, st) in states.iter().enumerate() {
            if der[q].is_none() {
                self.diags.push(
                    Diagnostic::error(
                        "E0110",
                        format!("state `{}` has no `der` equation", st.name),
                    )
                    .at(st.span, "declared here")
                    .help(format!(
                        "add `der({}) = …;` to cell `{}`",
                        st.name, self.c.name.name
                    )),
                );
            }
        }
        (der, forces)
    }

    /// One `der(state) = …`: recorded in `der` if `state` names a state not given yet.
    fn der(
        &mut self,
        state: &ast::Ident,
        eq: Equation,
        der: &mut [Option<Equation>],
        states: &[Named<Expr>],
    ) {
        let span = eq.1;
        match self.names.get(state.name.as_str()) {
            Some(d) if d.kind == Kind::State => {
                if let Some((_, first)) = &der[d.index] {
                    self.diags.push(
                        Diagnostic::error("E0109", format!("`der({})` is given twice", state.name))
                            .at(span, "second equation")
                            .also(*first, "first equation"),
                    );
                } else {
                    der[d.index] = Some(eq);
                }
            }
            Some(d) => self.diags.push(
                Diagnostic::error(
                    "E0108",
                    format!("`der({})`: `{}` is not a state", state.name, state.name),
                )
                .at(
                    state.span,
                    format!("`{}` is a {}", state.name, kind_word(d.kind)),
                )
                .also(d.span, "declared here")
                .help("only states have derivatives; declare it with `state …;`"),
            ),
            None if RESERVED.contains(&state.name.as_str()) => self.diags.push(
                Diagnostic::error(
                    "E0108",
                    format!("`der({})`: `{}` is not a state", state.name, state.name),
                )
                .at(state.span, "a reserved name, not a state")
                .note("the motion of a cell's ends is set by the array, not by the cell"),
            ),
            None => {
                let mut d = Diagnostic::error(
                    "E0107",
                    format!("`der({})` of an unknown state", state.name),
                )
                .at(state.span, "no state of this name");
                let st = states.iter().map(|s| s.name.as_str());
                d = match suggest(&state.name, st) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help(format!("declare it with `state {} = 0.0;`", state.name)),
                };
                self.diags.push(d);
            }
        }
    }

    /// The cell's forces: a tension alone, or both end forces.
    fn forces(&mut self, forces: [Option<Equation>; 3]) -> Option<Forces> {
        let (c, cell_name) = (self.c, &self.c.name.name);
        let [tension, left, right] = forces;
        match (tension, left, right) {
            (Some((t, _)), None, None) => Some(Forces::Tension(t)),
            (None, Some((l, _)), Some((r, _))) => Some(Forces::Ends { left: l, right: r }),
            (None, None, None) => {
                self.diags.push(
                    Diagnostic::error("E0111", format!("cell `{cell_name}` gives no force"))
                        .at(c.name.span, "no `force` equation in this cell")
                        .help("add `force = …;` (a tension: E_L = force, E_R = -force) or both `force_left = …;` and `force_right = …;`"),
                );
                None
            }
            (Some((_, t)), l, r) => {
                let other = l.or(r).map(|x| x.1).unwrap_or(c.name.span);
                self.diags.push(
                    Diagnostic::error(
                        "E0112",
                        format!("cell `{cell_name}` mixes `force` with `force_left`/`force_right`"),
                    )
                    .at(other, "end force here")
                    .also(t, "tension here")
                    .help("give either `force` (a tension) or both end forces, not both kinds"),
                );
                None
            }
            (None, l, r) => {
                let (have, missing, span) = match (l, r) {
                    (Some((_, s)), None) => ("force_left", "force_right", s),
                    (None, Some((_, s))) => ("force_right", "force_left", s),
                    _ => unreachable!("both or neither handled above"),
                };
                self.diags.push(
                    Diagnostic::error(
                        "E0113",
                        format!("cell `{cell_name}` gives `{have}` but no `{missing}`"),
                    )
                    .at(span, format!("`{have}` here"))
                    .help(format!(
                        "add `{missing} = …;`, or write a tension as `force = …;`"
                    )),
                );
                None
            }
        }
    }
}

/// The variable `name` (at `span`) stands for, read at `ctx` in the definition of `owner` in
/// cell `cell_name`: the end variables and time only in equations and lets, params only
/// earlier params, lets only earlier lets.
fn resolve(
    names: &HashMap<String, Decl>,
    cell_name: &str,
    ctx: Ctx,
    owner: &str,
    name: &str,
    span: Span,
) -> Result<Var, Diagnostic> {
    if let "xL" | "xR" | "vL" | "vR" | "t" = name {
        if matches!(ctx, Ctx::Param(_) | Ctx::StateInit) {
            return Err(not_constant(owner, ctx, name, span));
        }
        return Ok(match name {
            "xL" => Var::XL,
            "xR" => Var::XR,
            "vL" => Var::VL,
            "vR" => Var::VR,
            _ => Var::T,
        });
    }
    let Some(d) = names.get(name).copied() else {
        let mut err = Diagnostic::error(
            "E0106",
            format!("unknown name `{name}` in cell `{cell_name}`"),
        )
        .at(span, "not declared in this cell");
        let cands = names.keys().map(String::as_str).chain(RESERVED);
        err = match suggest(name, cands) {
            Some(s) => err.help(format!("did you mean `{s}`?")),
            None => err.help(format!("declare it, e.g. `param {name} = 1.0;`")),
        };
        return Err(err);
    };
    match (ctx, d.kind) {
        (Ctx::Param(i), Kind::Param) if d.index == i => Err(Diagnostic::error(
            "E0104",
            format!("param `{owner}` depends on itself"),
        )
        .at(span, format!("`{name}` used in its own definition"))
        .help("a param is a constant: give it a value that does not refer to itself")),
        (Ctx::Param(i), Kind::Param) if d.index > i => Err(Diagnostic::error(
            "E0103",
            format!("param `{owner}` uses `{name}`, which is defined after it"),
        )
        .at(span, "used before its definition")
        .also(d.span, format!("`{name}` is defined here"))
        .help(format!("move `param {name}` above `param {owner}`"))),
        (Ctx::Param(_) | Ctx::StateInit, Kind::Param) => Ok(Var::Param(d.index)),
        (Ctx::Param(_) | Ctx::StateInit, _) => Err(not_constant(owner, ctx, name, span)),
        (Ctx::Let(i), Kind::Let) if d.index == i => Err(Diagnostic::error(
            "E0104",
            format!("`let {owner}` depends on itself"),
        )
        .at(span, format!("`{name}` used in its own definition"))),
        (Ctx::Let(i), Kind::Let) if d.index > i => Err(Diagnostic::error(
            "E0103",
            format!("`let {owner}` uses `{name}`, which is defined after it"),
        )
        .at(span, "used before its definition")
        .also(d.span, format!("`{name}` is defined here"))
        .help(format!("move `let {name}` above `let {owner}`"))),
        (_, k) => Ok(match k {
            Kind::Param => Var::Param(d.index),
            Kind::Input => Var::Input(d.index),
            Kind::State => Var::State(d.index),
            Kind::Let => Var::Let(d.index),
        }),
    }
}

fn force_word(k: ForceKind) -> &'static str {
    match k {
        ForceKind::Tension => "force",
        ForceKind::Left => "force_left",
        ForceKind::Right => "force_right",
    }
}

fn not_constant(owner: &str, ctx: Ctx, name: &str, span: Span) -> Diagnostic {
    let what = if ctx == Ctx::StateInit {
        format!("the initial value of state `{owner}`")
    } else {
        format!("param `{owner}`")
    };
    Diagnostic::error("E0105", format!("{what} must be a constant"))
        .at(span, format!("`{name}` changes during a simulation"))
        .help("params and initial values may use numbers and params only; use `let` for expressions of the motion")
}
