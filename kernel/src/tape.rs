//! A flat, evaluable form of a set of expressions: the nonlinear kernels' interpreter format.
//!
//! A [`Tape`] lists the operations its outputs need, in dependency order, each reading the
//! slots of earlier ones; evaluating it is one pass over a caller-owned buffer (no
//! allocation). The compiler builds tapes from its expression DAG; the runtime runs them.

use crate::func::{powf, CmpOp, Func};

#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Const(f64),
    Sym(u32),
    /// `constant + Σ k·slot`
    Sum(f64, Vec<(usize, f64)>),
    /// `Π slot^e`
    Product(Vec<(usize, f64)>),
    Pow(usize, usize),
    Call(Func, usize, usize),
    If(CmpOp, [usize; 4]),
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Tape {
    pub ops: Vec<Op>,
    /// Slot of each output.
    pub outputs: Vec<usize>,
}

impl Tape {
    /// Slots needed in the work buffer of [`Tape::eval`].
    pub fn slots(&self) -> usize {
        self.ops.len()
    }

    /// Evaluate into `work` (length ≥ [`Tape::slots`]); outputs are `work[outputs[i]]`.
    pub fn eval(&self, syms: &dyn Fn(u32) -> f64, work: &mut [f64]) {
        for (i, op) in self.ops.iter().enumerate() {
            let v = match op {
                Op::Const(c) => *c,
                Op::Sym(s) => syms(*s),
                Op::Sum(c, terms) => terms.iter().fold(*c, |acc, &(t, k)| acc + k * work[t]),
                Op::Product(fs) => fs.iter().fold(1.0, |acc, &(t, e)| acc * powf(work[t], e)),
                Op::Pow(a, b) => work[*a].powf(work[*b]),
                Op::Call(f, a, b) => {
                    f.apply(work[*a], if *b == usize::MAX { f64::NAN } else { work[*b] })
                }
                Op::If(op, [a, b, t, e]) => {
                    if op.compare(work[*a], work[*b]) {
                        work[*t]
                    } else {
                        work[*e]
                    }
                }
            };
            work[i] = v;
        }
    }
}
