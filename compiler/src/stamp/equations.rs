//! One cell variant's equations in symbolic form, split into constant coefficients (stamped)
//! and a nonlinear remainder (a kernel).
//!
//! Local symbols of a cell: 0 `xL`, 1 `xR`, 2 `vL`, 3 `vR`, 4 `t`, then its states, then its
//! inputs. Equations: 0 `E_L`, 1 `E_R`, then `dw_q/dt` for each state.

use std::collections::HashMap;

use crate::ir::{CellType, Expr, Forces, Var};
use crate::symbolic::{Affine, Id, Pool, Tape};

pub const XL: u32 = 0;
pub const XR: u32 = 1;
pub const VL: u32 = 2;
pub const VR: u32 = 3;
pub const T: u32 = 4;
pub const FIRST_STATE: u32 = 5;

/// The stamped form of one cell variant.
#[derive(Clone, Debug)]
pub struct CellEquations {
    pub states: usize,
    pub inputs: usize,
    /// Affine part of each equation (`E_L`, `E_R`, `der` of each state).
    pub eqs: Vec<Affine>,
    /// The nonlinear remainders, when any: a tape and, per tape output, its equation.
    pub kernel: Option<(Tape, Vec<usize>)>,
}

impl CellEquations {
    pub fn input_sym(&self, i: usize) -> u32 {
        FIRST_STATE + (self.states + i) as u32
    }
}

/// Fold a cell type's params into its equations and split them.
pub fn cell_equations(pool: &mut Pool, ct: &CellType, params: &[f64]) -> CellEquations {
    let q = ct.states.len();
    let mut lets: HashMap<usize, Id> = HashMap::new();
    let mut eqs_ids: Vec<Id> = Vec::with_capacity(2 + q);
    let (l, r) = match &ct.forces {
        Forces::Tension(t) => {
            let t = lower(pool, ct, params, t, &mut lets);
            (t, pool.neg(t))
        }
        Forces::Ends { left, right } => (
            lower(pool, ct, params, left, &mut lets),
            lower(pool, ct, params, right, &mut lets),
        ),
    };
    eqs_ids.push(l);
    eqs_ids.push(r);
    for d in &ct.der {
        let e = lower(pool, ct, params, d, &mut lets);
        eqs_ids.push(e);
    }
    let eqs: Vec<Affine> = eqs_ids
        .iter()
        .map(|&e| pool.affine(e, &|s| s != T))
        .collect();
    let mut roots = Vec::new();
    let mut which = Vec::new();
    for (k, a) in eqs.iter().enumerate() {
        if let Some(rest) = a.rest {
            roots.push(rest);
            which.push(k);
        }
    }
    let kernel = (!roots.is_empty()).then(|| (pool.tape(&roots), which));
    CellEquations {
        states: q,
        inputs: ct.inputs.len(),
        eqs,
        kernel,
    }
}

fn lower(
    pool: &mut Pool,
    ct: &CellType,
    params: &[f64],
    e: &Expr,
    lets: &mut HashMap<usize, Id>,
) -> Id {
    let q = ct.states.len() as u32;
    match e {
        Expr::Const(c) => pool.constant(*c),
        Expr::Var(v) => match v {
            Var::Param(i) => pool.constant(params[*i]),
            Var::Input(i) => pool.sym(FIRST_STATE + q + *i as u32),
            Var::State(i) => pool.sym(FIRST_STATE + *i as u32),
            Var::Let(i) => {
                if let Some(&id) = lets.get(i) {
                    return id;
                }
                let id = lower(pool, ct, params, &ct.lets[*i].value, lets);
                lets.insert(*i, id);
                id
            }
            Var::XL => pool.sym(XL),
            Var::XR => pool.sym(XR),
            Var::VL => pool.sym(VL),
            Var::VR => pool.sym(VR),
            Var::T => pool.sym(T),
        },
        Expr::Neg(a) => {
            let a = lower(pool, ct, params, a, lets);
            pool.neg(a)
        }
        Expr::Bin(op, a, b) => {
            let a = lower(pool, ct, params, a, lets);
            let b = lower(pool, ct, params, b, lets);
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
            let ids: Vec<Id> = args
                .iter()
                .map(|a| lower(pool, ct, params, a, lets))
                .collect();
            pool.call(*f, &ids)
        }
        Expr::If(op, parts) => {
            let [a, b, t, el] = &**parts;
            let a = lower(pool, ct, params, a, lets);
            let b = lower(pool, ct, params, b, lets);
            let t = lower(pool, ct, params, t, lets);
            let el = lower(pool, ct, params, el, lets);
            pool.if_(*op, a, b, t, el)
        }
    }
}
