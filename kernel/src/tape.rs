//! A flat, evaluable form of a set of expressions: the nonlinear remainders' interpreter format.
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

/// The derivatives of a tape's outputs with respect to its symbols, as another tape.
///
/// Built by forward-mode source transformation: the original operations come first, then
/// for each symbol the derivative of every operation that depends on it, so that structural
/// zeros cost nothing. `entries[i] = (k, s)` says that `tape.outputs[i]` is `∂ output k / ∂
/// symbol s`; pairs not listed are identically zero.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TapeJacobian {
    pub tape: Tape,
    pub entries: Vec<(usize, u32)>,
}

impl Tape {
    /// Symbols the tape reads, sorted, without duplicates.
    pub fn symbols(&self) -> Vec<u32> {
        let mut syms: Vec<u32> = self
            .ops
            .iter()
            .filter_map(|op| if let Op::Sym(s) = op { Some(*s) } else { None })
            .collect();
        syms.sort_unstable();
        syms.dedup();
        syms
    }

    /// The symbolic Jacobian of the outputs with respect to every symbol read.
    pub fn jacobian(&self) -> TapeJacobian {
        self.jacobian_by(&self.symbols())
    }

    /// The symbolic Jacobian of the outputs with respect to the symbols `syms` only (those
    /// the tape does not read give no entries).
    pub fn jacobian_by(&self, syms: &[u32]) -> TapeJacobian {
        let mut b = Builder {
            ops: self.ops.clone(),
            zero: None,
        };
        let mut entries = Vec::new();
        let mut outputs = Vec::new();
        for &s in syms {
            let mut d: Vec<Option<usize>> = vec![None; self.ops.len()];
            for (i, op) in self.ops.iter().enumerate() {
                d[i] = b.derive(op, i, s, &d);
            }
            for (k, &o) in self.outputs.iter().enumerate() {
                if let Some(slot) = d[o] {
                    entries.push((k, s));
                    outputs.push(slot);
                }
            }
        }
        TapeJacobian {
            tape: Tape {
                ops: b.ops,
                outputs,
            },
            entries,
        }
    }
}

/// Appends derivative operations to a copy of a tape.
struct Builder {
    ops: Vec<Op>,
    zero: Option<usize>,
}

impl Builder {
    fn push(&mut self, op: Op) -> usize {
        self.ops.push(op);
        self.ops.len() - 1
    }

    fn zero(&mut self) -> usize {
        match self.zero {
            Some(z) => z,
            None => {
                let z = self.push(Op::Const(0.0));
                self.zero = Some(z);
                z
            }
        }
    }

    /// `k · Π factors`, simplified when it is a single factor with k = 1.
    fn scaled_product(&mut self, k: f64, factors: Vec<(usize, f64)>) -> usize {
        let p = if factors.len() == 1 && factors[0].1 == 1.0 {
            factors[0].0
        } else {
            self.push(Op::Product(factors))
        };
        if k == 1.0 {
            p
        } else {
            self.push(Op::Sum(0.0, vec![(p, k)]))
        }
    }

    /// The slot of `∂ op_i / ∂ s` given the derivatives `d` of earlier slots (`None`: zero).
    fn derive(&mut self, op: &Op, i: usize, s: u32, d: &[Option<usize>]) -> Option<usize> {
        match op {
            Op::Const(_) => None,
            Op::Sym(x) => (*x == s).then(|| self.push(Op::Const(1.0))),
            Op::Sum(_, terms) => {
                let dt: Vec<(usize, f64)> = terms
                    .iter()
                    .filter_map(|&(t, k)| d[t].map(|dt| (dt, k)))
                    .collect();
                match dt.as_slice() {
                    [] => None,
                    [(slot, k)] if *k == 1.0 => Some(*slot),
                    _ => Some(self.push(Op::Sum(0.0, dt))),
                }
            }
            Op::Product(fs) => {
                let mut terms = Vec::new();
                for (j, &(slot, e)) in fs.iter().enumerate() {
                    let Some(dj) = d[slot] else { continue };
                    let mut factors: Vec<(usize, f64)> = fs
                        .iter()
                        .enumerate()
                        .filter(|&(m, _)| m != j)
                        .map(|(_, &f)| f)
                        .collect();
                    if e != 1.0 {
                        factors.push((slot, e - 1.0));
                    }
                    factors.push((dj, 1.0));
                    terms.push((self.scaled_product(1.0, factors), e));
                }
                match terms.as_slice() {
                    [] => None,
                    [(slot, k)] if *k == 1.0 => Some(*slot),
                    _ => Some(self.push(Op::Sum(0.0, terms))),
                }
            }
            Op::Pow(a, b) => {
                let (a, b) = (*a, *b);
                let mut terms = Vec::new();
                if let Some(da) = d[a] {
                    // b · a^(b−1) · da
                    let bm1 = self.push(Op::Sum(-1.0, vec![(b, 1.0)]));
                    let p = self.push(Op::Pow(a, bm1));
                    terms.push((
                        self.push(Op::Product(vec![(b, 1.0), (p, 1.0), (da, 1.0)])),
                        1.0,
                    ));
                }
                if let Some(db) = d[b] {
                    // a^b · ln a · db
                    let ln = self.push(Op::Call(Func::Ln, a, usize::MAX));
                    terms.push((
                        self.push(Op::Product(vec![(i, 1.0), (ln, 1.0), (db, 1.0)])),
                        1.0,
                    ));
                }
                match terms.as_slice() {
                    [] => None,
                    [(slot, _)] => Some(*slot),
                    _ => Some(self.push(Op::Sum(0.0, terms))),
                }
            }
            Op::Call(f, a, b) => self.derive_call(*f, *a, *b, i, d),
            Op::If(cmp, [a, b, t, e]) => {
                let (dt, de) = (d[*t], d[*e]);
                if dt.is_none() && de.is_none() {
                    return None;
                }
                let z = self.zero();
                Some(self.push(Op::If(*cmp, [*a, *b, dt.unwrap_or(z), de.unwrap_or(z)])))
            }
        }
    }

    /// The slot of `∂ op_i / ∂ s` for `op_i = f(a[, b])` (`b` is `usize::MAX` for a unary
    /// function), given the derivatives `d` of earlier slots.
    fn derive_call(
        &mut self,
        f: Func,
        a: usize,
        b: usize,
        i: usize,
        d: &[Option<usize>],
    ) -> Option<usize> {
        let da = d[a];
        let db = if b == usize::MAX { None } else { d[b] };
        if da.is_none() && db.is_none() {
            return None;
        }
        Some(match f {
            Func::Min | Func::Max => {
                let z = self.zero();
                let cmp = if f == Func::Min { CmpOp::Le } else { CmpOp::Ge };
                self.push(Op::If(cmp, [a, b, da.unwrap_or(z), db.unwrap_or(z)]))
            }
            _ => {
                let da = da.expect("unary function with a derivative");
                match f {
                    Func::Exp => self.scaled_product(1.0, vec![(i, 1.0), (da, 1.0)]),
                    Func::Ln => self.scaled_product(1.0, vec![(da, 1.0), (a, -1.0)]),
                    Func::Sqrt => self.scaled_product(0.5, vec![(da, 1.0), (i, -1.0)]),
                    Func::Sin => {
                        let c = self.push(Op::Call(Func::Cos, a, usize::MAX));
                        self.scaled_product(1.0, vec![(c, 1.0), (da, 1.0)])
                    }
                    Func::Cos => {
                        let s = self.push(Op::Call(Func::Sin, a, usize::MAX));
                        self.scaled_product(-1.0, vec![(s, 1.0), (da, 1.0)])
                    }
                    Func::Tan => {
                        let c = self.push(Op::Call(Func::Cos, a, usize::MAX));
                        self.scaled_product(1.0, vec![(c, -2.0), (da, 1.0)])
                    }
                    Func::Tanh => {
                        let sq = self.push(Op::Product(vec![(i, 2.0)]));
                        let one_minus = self.push(Op::Sum(1.0, vec![(sq, -1.0)]));
                        self.scaled_product(1.0, vec![(one_minus, 1.0), (da, 1.0)])
                    }
                    Func::Abs => {
                        let z = self.zero();
                        let neg = self.push(Op::Sum(0.0, vec![(da, -1.0)]));
                        self.push(Op::If(CmpOp::Ge, [a, z, da, neg]))
                    }
                    Func::Min | Func::Max => unreachable!(),
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation kind, each output compared with central differences.
    #[allow(clippy::needless_range_loop)]
    #[test]
    fn jacobian_matches_central_differences() {
        use Op::*;
        // syms: 0 = a, 1 = b
        let ops = vec![
            Sym(0),                                       // 0 a
            Sym(1),                                       // 1 b
            Const(0.7),                                   // 2
            Sum(0.3, vec![(0, 2.0), (1, -1.5)]),          // 3 0.3 + 2a - 1.5b
            Product(vec![(0, 2.0), (1, -0.5)]),           // 4 a² / sqrt(b)
            Pow(0, 1),                                    // 5 a^b
            Pow(1, 2),                                    // 6 b^0.7
            Call(Func::Exp, 3, usize::MAX),               // 7
            Call(Func::Ln, 4, usize::MAX),                // 8
            Call(Func::Sqrt, 5, usize::MAX),              // 9
            Call(Func::Sin, 4, usize::MAX),               // 10
            Call(Func::Cos, 3, usize::MAX),               // 11
            Call(Func::Tan, 0, usize::MAX),               // 12
            Call(Func::Tanh, 6, usize::MAX),              // 13
            Call(Func::Abs, 3, usize::MAX),               // 14
            Call(Func::Min, 0, 1),                        // 15
            Call(Func::Max, 4, 2),                        // 16
            If(CmpOp::Gt, [0, 1, 9, 10]),                 // 17
            If(CmpOp::Lt, [0, 2, 2, 13]),                 // 18
            Product(vec![(7, 1.0), (8, 1.0), (17, 3.0)]), // 19
        ];
        let tape = Tape {
            ops,
            outputs: (3..20).collect(),
        };
        let jac = tape.jacobian();
        let eval = |t: &Tape, a: f64, b: f64| {
            let mut w = vec![0.0; t.slots()];
            t.eval(&|s| if s == 0 { a } else { b }, &mut w);
            t.outputs.iter().map(|&o| w[o]).collect::<Vec<f64>>()
        };
        for &(a, b) in &[(0.9, 1.3), (1.4, 0.6), (0.5, 2.1)] {
            let dj = eval(&jac.tape, a, b);
            let mut full = vec![[0.0f64; 2]; tape.outputs.len()];
            for (i, &(k, s)) in jac.entries.iter().enumerate() {
                full[k][s as usize] = dj[i];
            }
            let h = 1e-6;
            for s in 0..2 {
                let (ap, bp, am, bm) = if s == 0 {
                    (a + h, b, a - h, b)
                } else {
                    (a, b + h, a, b - h)
                };
                let (fp, fm) = (eval(&tape, ap, bp), eval(&tape, am, bm));
                for k in 0..tape.outputs.len() {
                    let fd = (fp[k] - fm[k]) / (2.0 * h);
                    let err = (fd - full[k][s]).abs();
                    assert!(
                        err <= 1e-6 * (1.0 + fd.abs()),
                        "output {k} wrt {s} at ({a}, {b}): symbolic {} vs differences {fd}",
                        full[k][s]
                    );
                }
            }
        }
        // a constant output has no entries
        assert!(jac.entries.iter().all(|&(k, _)| tape.outputs[k] != 2));
    }
}
