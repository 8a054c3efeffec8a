//! One cell variant's equations in symbolic form, split into constant coefficients (stamped)
//! and a nonlinear remainder (a tape).
//!
//! Local symbols of a cell are numbered as in [`cellarray_kernel::symbols`]: the ends, `t`,
//! its states, its inputs, then the tunable params of the model it reads, then its delay
//! lines. Equations: 0 `E_L`, 1 `E_R`, then `dw_q/dt` for each state. A tunable param is a symbol like the others but not one the
//! affine split takes coefficients on: a term it multiplies stays in the remainder.

use std::collections::HashMap;

use cellarray_kernel::{Local, LocalSymbols};

use crate::ir::{CellType, Expr, Forces, Var};
use crate::symbolic::{Affine, Id, Pool, Tape};

pub use cellarray_kernel::symbols::{FIRST_STATE, T, VL, VR, XL, XR};

/// The stamped form of one cell variant.
#[derive(Clone, Debug)]
pub struct CellEquations {
    pub states: usize,
    pub inputs: usize,
    /// Affine part of each equation (`E_L`, `E_R`, `der` of each state).
    pub eqs: Vec<Affine>,
    /// The nonlinear remainders, when any: a tape and, per tape output, its equation.
    pub remainder: Option<(Tape, Vec<usize>)>,
    /// The model params the cell reads: local symbol `input_sym(inputs) + k` is param
    /// `params[k]`.
    pub params: Vec<usize>,
    /// The delay time of each `delay(…)` in the cell (at the params' defaults): local
    /// symbol `input_sym(inputs) + params.len() + d` reads line d, and the remainder output
    /// whose equation index is `2 + states + d` is its input.
    pub delays: Vec<f64>,
    /// Per delay line, its time as an expression over the model's tunable params when it
    /// depends on them (`Var::Param(j)` is tunable param j).
    pub delay_tunable: Vec<Option<Expr>>,
}

impl CellEquations {
    pub fn input_sym(&self, i: usize) -> u32 {
        self.symbols().id(Local::Input(i))
    }

    /// Its local symbols, counted.
    pub fn symbols(&self) -> LocalSymbols {
        LocalSymbols {
            states: self.states,
            inputs: self.inputs,
            params: self.params.len(),
            delays: self.delays.len(),
        }
    }
}

/// Fold a cell type's params into its equations and split them. `tunable` lists the params
/// that depend on the model's tunable params (expressions over them, see
/// [`crate::ir::CellVariant::tunable`]); they stay symbolic. A `kinematic` cell (one on a
/// mechanism's kinematic node, whose position is not a state) has no affine part: all of
/// every equation is remainder.
pub fn cell_equations(
    pool: &mut Pool,
    ct: &CellType,
    params: &[f64],
    tunable: &[(usize, Expr)],
    kinematic: bool,
) -> CellEquations {
    let q = ct.states.len();
    let first_param = FIRST_STATE + (q + ct.inputs.len()) as u32;
    let mut used: Vec<usize> = Vec::new();
    for (_, e) in tunable {
        e.visit_vars(&mut |v| {
            if let Var::Param(j) = v {
                used.push(j);
            }
        });
    }
    used.sort_unstable();
    used.dedup();
    let mut lets: HashMap<usize, Id> = HashMap::new();
    // the tunable params first: `Param(i)` of the cell then reads them
    let mut sym_params: HashMap<usize, Id> = HashMap::new();
    for (i, e) in tunable {
        let id = lower_model_expr(pool, e, &|j| {
            first_param + used.binary_search(&j).expect("collected above") as u32
        });
        sym_params.insert(*i, id);
    }
    let delays = std::cell::RefCell::new(Vec::new());
    let cx = Cx {
        ct,
        params,
        tunable,
        sym_params: &sym_params,
        first_delay: first_param + used.len() as u32,
        delays: &delays,
    };
    let mut eqs_ids: Vec<Id> = Vec::with_capacity(2 + q);
    let (l, r) = match &ct.forces {
        Forces::Tension(t) => {
            let t = lower(pool, &cx, t, &mut lets);
            (t, pool.neg(t))
        }
        Forces::Ends { left, right } => (
            lower(pool, &cx, left, &mut lets),
            lower(pool, &cx, right, &mut lets),
        ),
    };
    eqs_ids.push(l);
    eqs_ids.push(r);
    for d in &ct.der {
        let e = lower(pool, &cx, d, &mut lets);
        eqs_ids.push(e);
    }
    let eqs: Vec<Affine> = eqs_ids
        .iter()
        .map(|&e| pool.affine(e, &|s| !kinematic && s != T && s < first_param))
        // (delay outputs, after the params, are never coefficients either)
        .collect();
    let mut roots = Vec::new();
    let mut which = Vec::new();
    for (k, a) in eqs.iter().enumerate() {
        if let Some(rest) = a.rest {
            roots.push(rest);
            which.push(k);
        }
    }
    let first_delay = first_param + used.len() as u32;
    let mut delays = delays.into_inner();
    // delays that folded away (e.g. `0*delay(x, tau)` with a zero gain param) need no line
    let read = roots
        .iter()
        .any(|&r| pool.symbols(r).iter().any(|&s| s >= first_delay));
    if !read {
        delays.clear();
    }
    for (d, line) in delays.iter().enumerate() {
        roots.push(line.input);
        which.push(2 + q + d);
    }
    let remainder = (!roots.is_empty()).then(|| (pool.tape(&roots), which));
    CellEquations {
        states: q,
        inputs: ct.inputs.len(),
        eqs,
        remainder,
        params: used,
        delays: delays.iter().map(|d| d.tau).collect(),
        delay_tunable: delays.into_iter().map(|d| d.tunable).collect(),
    }
}

/// One `delay(value, tau)` of a cell, as lowered.
struct DelayLine {
    input: Id,
    /// The delay time, lowered (tunable params as symbols): two `delay`s with the same
    /// input and time are one line.
    tau_id: Id,
    /// Its value at the params' defaults.
    tau: f64,
    /// Over the model's tunable params, when it reads one.
    tunable: Option<Expr>,
}

struct Cx<'a> {
    ct: &'a CellType,
    params: &'a [f64],
    /// The cell params set from the model's tunable params, and their expressions.
    tunable: &'a [(usize, Expr)],
    sym_params: &'a HashMap<usize, Id>,
    /// Local symbol of the first delay line's output.
    first_delay: u32,
    /// Each `delay(…)` met so far.
    delays: &'a std::cell::RefCell<Vec<DelayLine>>,
}

/// An expression over the model's params, param j as symbol j.
pub(crate) fn model_expr(pool: &mut Pool, e: &Expr) -> Id {
    lower_model_expr(pool, e, &|j| j as u32)
}

/// An expression over the model's params (`Var::Param(j)` → symbol `sym(j)`).
fn lower_model_expr(pool: &mut Pool, e: &Expr, sym: &dyn Fn(usize) -> u32) -> Id {
    let mut go = |x: &Expr| lower_model_expr(pool, x, sym);
    match e {
        Expr::Const(c) => pool.constant(*c),
        Expr::Var(Var::Param(j)) => pool.sym(sym(*j)),
        // sema gives model expressions no other variables
        Expr::Var(_) => pool.constant(f64::NAN),
        Expr::Neg(a) => {
            let a = go(a);
            pool.neg(a)
        }
        Expr::Bin(op, a, b) => {
            let (a, b) = (go(a), go(b));
            bin(pool, *op, a, b)
        }
        Expr::Call(f, args) => {
            let ids: Vec<Id> = args.iter().map(go).collect();
            pool.call(*f, &ids)
        }
        Expr::If(op, parts) => {
            let [a, b, t, el] = &**parts;
            let (a, b, t, el) = (go(a), go(b), go(t), go(el));
            pool.if_(*op, a, b, t, el)
        }
        // a constant delayed is the constant
        Expr::Delay(parts) => go(&parts[0]),
    }
}

fn bin(pool: &mut Pool, op: crate::ast::BinOp, a: Id, b: Id) -> Id {
    use crate::ast::BinOp::*;
    match op {
        Add => pool.add(a, b),
        Sub => pool.sub(a, b),
        Mul => pool.mul(a, b),
        Div => pool.div(a, b),
        Pow => pool.pow(a, b),
    }
}

fn lower(pool: &mut Pool, cx: &Cx, e: &Expr, lets: &mut HashMap<usize, Id>) -> Id {
    let ct = cx.ct;
    let q = ct.states.len() as u32;
    match e {
        Expr::Const(c) => pool.constant(*c),
        Expr::Var(v) => match v {
            Var::Param(i) => match cx.sym_params.get(i) {
                Some(&id) => id,
                None => pool.constant(cx.params[*i]),
            },
            Var::Input(i) => pool.sym(FIRST_STATE + q + *i as u32),
            Var::State(i) => pool.sym(FIRST_STATE + *i as u32),
            Var::Let(i) => {
                if let Some(&id) = lets.get(i) {
                    return id;
                }
                let id = lower(pool, cx, &ct.lets[*i].value, lets);
                lets.insert(*i, id);
                id
            }
            Var::XL => pool.sym(XL),
            Var::XR => pool.sym(XR),
            Var::VL => pool.sym(VL),
            Var::VR => pool.sym(VR),
            Var::T => pool.sym(T),
            // cells never read the mechanism (sema)
            Var::Mech(_) => pool.constant(f64::NAN),
        },
        Expr::Neg(a) => {
            let a = lower(pool, cx, a, lets);
            pool.neg(a)
        }
        Expr::Bin(op, a, b) => {
            let a = lower(pool, cx, a, lets);
            let b = lower(pool, cx, b, lets);
            use crate::ast::BinOp::*;
            match op {
                Add => pool.add(a, b),
                Sub => pool.sub(a, b),
                Mul => pool.mul(a, b),
                Div => pool.div(a, b),
                Pow => pool.pow(a, b),
            }
        }
        Expr::Call(f, args) => {
            let ids: Vec<Id> = args.iter().map(|a| lower(pool, cx, a, lets)).collect();
            pool.call(*f, &ids)
        }
        Expr::If(op, parts) => {
            let [a, b, t, el] = &**parts;
            let a = lower(pool, cx, a, lets);
            let b = lower(pool, cx, b, lets);
            let t = lower(pool, cx, t, lets);
            let el = lower(pool, cx, el, lets);
            pool.if_(*op, a, b, t, el)
        }
        Expr::Delay(parts) => {
            let input = lower(pool, cx, &parts[0], lets);
            // sema allows numbers and the cell's params only in a delay time
            let tau_id = lower(pool, cx, &parts[1], lets);
            let tau = parts[1].eval(&|v| match v {
                Var::Param(i) => cx.params[i],
                _ => f64::NAN,
            });
            let tunable_expr = |i: usize| cx.tunable.iter().find(|t| t.0 == i).map(|t| &t.1);
            let tunable = parts[1]
                .reads(&|v| matches!(v, Var::Param(i) if tunable_expr(i).is_some()))
                .then(|| {
                    parts[1].map_vars(&|v| match v {
                        Var::Param(i) => match tunable_expr(i) {
                            Some(e) => e.clone(),
                            None => Expr::Const(cx.params[i]),
                        },
                        other => Expr::Var(other),
                    })
                });
            let mut delays = cx.delays.borrow_mut();
            // the same delayed expression twice is one line
            let d = match delays
                .iter()
                .position(|l| l.input == input && l.tau_id == tau_id)
            {
                Some(d) => d,
                None => {
                    delays.push(DelayLine {
                        input,
                        tau_id,
                        tau,
                        tunable,
                    });
                    delays.len() - 1
                }
            };
            pool.sym(cx.first_delay + d as u32)
        }
    }
}
