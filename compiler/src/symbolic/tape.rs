//! A flat, evaluable form of a set of expressions: the nonlinear kernels' interpreter format.
//!
//! A [`Tape`] lists the nodes the outputs need, in dependency order, with slot indices in
//! place of ids; evaluating it is one pass over a caller-owned buffer (no allocation).

use super::{compare, powf, Id, Node, Pool};
use crate::ast::CmpOp;
use crate::ir::Func;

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
    /// The tape that computes `roots`; shared sub-expressions are computed once.
    pub fn new(pool: &Pool, roots: &[Id]) -> Tape {
        let max = roots.iter().map(|r| r.index() + 1).max().unwrap_or(0);
        let mut needed = vec![false; max];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if needed[id.index()] {
                continue;
            }
            needed[id.index()] = true;
            match pool.node(id) {
                Node::Const(_) | Node::Sym(_) => {}
                Node::Sum { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
                Node::Product(fs) => stack.extend(fs.iter().map(|t| t.0)),
                Node::Pow(a, b) => stack.extend([*a, *b]),
                Node::Call(_, args) => stack.extend(args.iter().copied()),
                Node::If(_, p) => stack.extend(p.iter().copied()),
            }
        }
        let mut slot = vec![usize::MAX; max];
        let mut ops = Vec::new();
        for i in 0..max {
            if !needed[i] {
                continue;
            }
            let s = |id: &Id| slot[id.index()];
            let op = match pool.node(Id(i as u32)) {
                Node::Const(c) => Op::Const(f64::from_bits(*c)),
                Node::Sym(x) => Op::Sym(*x),
                Node::Sum { constant, terms } => Op::Sum(
                    f64::from_bits(*constant),
                    terms
                        .iter()
                        .map(|(t, k)| (s(t), f64::from_bits(*k)))
                        .collect(),
                ),
                Node::Product(fs) => {
                    Op::Product(fs.iter().map(|(t, e)| (s(t), f64::from_bits(*e))).collect())
                }
                Node::Pow(a, b) => Op::Pow(s(a), s(b)),
                Node::Call(func, args) => {
                    Op::Call(*func, s(&args[0]), args.get(1).map_or(usize::MAX, s))
                }
                Node::If(op, p) => Op::If(*op, [s(&p[0]), s(&p[1]), s(&p[2]), s(&p[3])]),
            };
            slot[i] = ops.len();
            ops.push(op);
        }
        Tape {
            outputs: roots.iter().map(|r| slot[r.index()]).collect(),
            ops,
        }
    }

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
                    if compare(*op, work[*a], work[*b]) {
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
