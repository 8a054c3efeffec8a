//! The symbolic engine: a hash-consed expression DAG built for cell equations.
//!
//! Expressions live in a [`Pool`] and are named by [`Id`]; structurally equal expressions get
//! the same id. Construction simplifies as it goes: constants fold, sums flatten into
//! `c + Σ kᵢ·tᵢ` with like terms combined, constant factors distribute over sums (so
//! `k*(xR - xL)`, `k*xR - k*xL` and `(xR-xL)*k` are one node), products collect powers.
//! [`Pool::affine`] splits an expression into constant coefficients on chosen symbols plus a
//! nonlinear remainder (the thesis's `coe`/`cow` and its `f(t, J, Θ)`), [`Pool::diff`]
//! differentiates, and [`Tape`] is a flat, evaluable form of any set of expressions.

pub use cellarray_kernel::{Op, Tape};

use std::collections::HashMap;

use crate::ast::CmpOp;
use crate::ir::Func;
use cellarray_kernel::powf;

/// An expression in a [`Pool`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A node of the DAG. Floats are stored as bits so nodes can be hashed.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    Const(u64),
    Sym(u32),
    /// `constant + Σ coef·term`; terms sorted by id, none constant or a sum, coefs nonzero.
    Sum {
        constant: u64,
        terms: Box<[(Id, u64)]>,
    },
    /// `Π factor^exponent`; factors sorted, none constant, a sum with one term, or a product.
    Product(Box<[(Id, u64)]>),
    /// `base ^ exponent` with a non-constant exponent.
    Pow(Id, Id),
    Call(Func, Box<[Id]>),
    /// `if(a op b, then, else)`.
    If(CmpOp, [Id; 4]),
}

/// A constant as stored in a [`Node`]: its bits, with one zero (see [`to_key`]).
fn from_key(bits: u64) -> f64 {
    f64::from_bits(bits)
}
/// The bits a constant is stored (and hashed) as in a [`Node`].
fn to_key(v: f64) -> u64 {
    // one zero, so that 0.0 and -0.0 hash alike
    if v == 0.0 {
        0
    } else {
        v.to_bits()
    }
}

/// The affine split of an expression over chosen symbols.
#[derive(Clone, Debug, PartialEq)]
pub struct Affine {
    /// `(symbol, coefficient)`, sorted by symbol, coefficients nonzero.
    pub coefs: Vec<(u32, f64)>,
    /// Everything else (constants included); `None` when zero.
    pub rest: Option<Id>,
}

/// An arena of hash-consed expression nodes.
#[derive(Default, Clone)]
pub struct Pool {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
}

impl Pool {
    pub fn new() -> Pool {
        Pool::default()
    }

    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(n.clone());
        self.index.insert(n, id);
        id
    }

    pub fn constant(&mut self, v: f64) -> Id {
        self.intern(Node::Const(to_key(v)))
    }
    pub fn sym(&mut self, s: u32) -> Id {
        self.intern(Node::Sym(s))
    }
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(c) => Some(from_key(*c)),
            _ => None,
        }
    }

    /// `(constant, terms)` view of any expression.
    fn sum_view(&self, id: Id) -> (f64, Vec<(Id, f64)>) {
        match self.node(id) {
            Node::Const(c) => (from_key(*c), vec![]),
            Node::Sum { constant, terms } => (
                from_key(*constant),
                terms.iter().map(|&(t, k)| (t, from_key(k))).collect(),
            ),
            _ => (0.0, vec![(id, 1.0)]),
        }
    }

    fn make_sum(&mut self, constant: f64, mut terms: Vec<(Id, f64)>) -> Id {
        terms.sort_by_key(|t| t.0);
        let mut merged: Vec<(Id, f64)> = Vec::with_capacity(terms.len());
        for (t, k) in terms {
            match merged.last_mut() {
                Some(last) if last.0 == t => last.1 += k,
                _ => merged.push((t, k)),
            }
        }
        merged.retain(|t| t.1 != 0.0);
        match (constant == 0.0, merged.as_slice()) {
            (_, []) => self.constant(constant),
            (true, [(t, k)]) if *k == 1.0 => *t,
            _ => self.intern(Node::Sum {
                constant: to_key(constant),
                terms: merged.into_iter().map(|(t, k)| (t, to_key(k))).collect(),
            }),
        }
    }

    pub fn add(&mut self, x: Id, y: Id) -> Id {
        let (c1, mut t1) = self.sum_view(x);
        let (c2, t2) = self.sum_view(y);
        t1.extend(t2);
        self.make_sum(c1 + c2, t1)
    }
    pub fn sub(&mut self, x: Id, y: Id) -> Id {
        let ny = self.neg(y);
        self.add(x, ny)
    }
    pub fn neg(&mut self, x: Id) -> Id {
        self.scale(x, -1.0)
    }
    /// `k · x`, distributing over sums.
    pub fn scale(&mut self, x: Id, k: f64) -> Id {
        if k == 1.0 {
            return x;
        }
        let (c, t) = self.sum_view(x);
        if k == 0.0 && c.is_finite() && t.is_empty() {
            return self.constant(0.0);
        }
        self.make_sum(c * k, t.into_iter().map(|(id, kk)| (id, kk * k)).collect())
    }

    /// `(coefficient, factors)` view: `3·x²·y` → `(3, [(x, 2), (y, 1)])`.
    fn product_view(&self, id: Id) -> (f64, Vec<(Id, f64)>) {
        match self.node(id) {
            Node::Const(c) => (from_key(*c), vec![]),
            Node::Sum { constant, terms } if from_key(*constant) == 0.0 && terms.len() == 1 => {
                let (t, k) = terms[0];
                let (k2, fs) = self.product_view(t);
                (from_key(k) * k2, fs)
            }
            Node::Product(fs) => (1.0, fs.iter().map(|&(t, e)| (t, from_key(e))).collect()),
            _ => (1.0, vec![(id, 1.0)]),
        }
    }

    fn make_product(&mut self, k: f64, mut fs: Vec<(Id, f64)>) -> Id {
        fs.sort_by_key(|t| t.0);
        let mut merged: Vec<(Id, f64)> = Vec::with_capacity(fs.len());
        for (t, e) in fs {
            match merged.last_mut() {
                Some(last) if last.0 == t => last.1 += e,
                _ => merged.push((t, e)),
            }
        }
        merged.retain(|t| t.1 != 0.0);
        let core = match merged.as_slice() {
            [] => return self.constant(k),
            [(t, e)] if *e == 1.0 => *t,
            _ => self.intern(Node::Product(
                merged.into_iter().map(|(t, e)| (t, to_key(e))).collect(),
            )),
        };
        self.scale(core, k)
    }

    pub fn mul(&mut self, x: Id, y: Id) -> Id {
        if let Some(c) = self.as_const(x) {
            return self.scale(y, c);
        }
        if let Some(c) = self.as_const(y) {
            return self.scale(x, c);
        }
        let (k1, mut f1) = self.product_view(x);
        let (k2, f2) = self.product_view(y);
        f1.extend(f2);
        self.make_product(k1 * k2, f1)
    }

    pub fn div(&mut self, x: Id, y: Id) -> Id {
        if let Some(c) = self.as_const(y) {
            return self.scale(x, 1.0 / c);
        }
        let inv = self.powf(y, -1.0);
        self.mul(x, inv)
    }

    /// `x ^ e` for a constant exponent.
    pub fn powf(&mut self, x: Id, e: f64) -> Id {
        if let Some(c) = self.as_const(x) {
            return self.constant(c.powf(e));
        }
        if e == 1.0 {
            return x;
        }
        if e == 0.0 {
            return self.constant(1.0);
        }
        let (k, fs) = self.product_view(x);
        if e.fract() == 0.0 {
            // (k Π fᵢ^eᵢ)^n = kⁿ Π fᵢ^(eᵢ n) holds for integer n
            let fs = fs.into_iter().map(|(t, ee)| (t, ee * e)).collect();
            return self.make_product(k.powf(e), fs);
        }
        self.make_product(1.0, vec![(x, e)])
    }

    pub fn pow(&mut self, x: Id, y: Id) -> Id {
        if let Some(e) = self.as_const(y) {
            return self.powf(x, e);
        }
        if self.as_const(x) == Some(1.0) {
            return x;
        }
        self.intern(Node::Pow(x, y))
    }

    pub fn call(&mut self, func: Func, args: &[Id]) -> Id {
        let consts: Option<Vec<f64>> = args.iter().map(|&a| self.as_const(a)).collect();
        if let Some(c) = consts {
            let a = c.first().copied().unwrap_or(f64::NAN);
            let bb = c.get(1).copied().unwrap_or(f64::NAN);
            return self.constant(func.apply(a, bb));
        }
        if matches!(func, Func::Min | Func::Max) && args.len() == 2 && args[0] == args[1] {
            return args[0];
        }
        self.intern(Node::Call(func, args.into()))
    }

    pub fn if_(&mut self, op: CmpOp, a: Id, b_: Id, then: Id, els: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b_)) {
            return if op.compare(x, y) { then } else { els };
        }
        if then == els {
            return then;
        }
        self.intern(Node::If(op, [a, b_, then, els]))
    }

    /// Split `e` into constant coefficients on the symbols `linear` accepts plus a remainder.
    pub fn affine(&mut self, e: Id, linear: &dyn Fn(u32) -> bool) -> Affine {
        let (c, terms) = self.sum_view(e);
        let mut coefs = Vec::new();
        let mut rest = Vec::new();
        for (t, k) in terms {
            match self.node(t) {
                Node::Sym(s) if linear(*s) => coefs.push((*s, k)),
                _ => rest.push((t, k)),
            }
        }
        coefs.sort_by_key(|x| x.0);
        let rest = if rest.is_empty() && c == 0.0 {
            None
        } else {
            Some(self.make_sum(c, rest))
        };
        Affine { coefs, rest }
    }

    /// Symbols an expression depends on, sorted.
    pub fn symbols(&self, e: Id) -> Vec<u32> {
        let mut seen = vec![false; e.index() + 1];
        let mut out = Vec::new();
        let mut stack = vec![e];
        while let Some(id) = stack.pop() {
            if seen[id.index()] {
                continue;
            }
            seen[id.index()] = true;
            match self.node(id) {
                Node::Const(_) => {}
                Node::Sym(s) => out.push(*s),
                Node::Sum { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
                Node::Product(fs) => stack.extend(fs.iter().map(|t| t.0)),
                Node::Pow(a, bb) => stack.extend([*a, *bb]),
                Node::Call(_, args) => stack.extend(args.iter().copied()),
                Node::If(_, p) => stack.extend(p.iter().copied()),
            }
        }
        out.sort_unstable();
        out
    }

    /// The derivative `∂e/∂s`.
    pub fn diff(&mut self, e: Id, s: u32) -> Id {
        let mut memo = HashMap::new();
        self.diff_memo(e, s, &mut memo)
    }

    fn diff_memo(&mut self, e: Id, s: u32, memo: &mut HashMap<Id, Id>) -> Id {
        if let Some(&d) = memo.get(&e) {
            return d;
        }
        let zero = self.constant(0.0);
        let d = match self.node(e).clone() {
            Node::Const(_) => zero,
            Node::Sym(x) => self.constant(if x == s { 1.0 } else { 0.0 }),
            Node::Sum { terms, .. } => {
                let mut acc = zero;
                for &(t, k) in terms.iter() {
                    let dt = self.diff_memo(t, s, memo);
                    let dt = self.scale(dt, from_key(k));
                    acc = self.add(acc, dt);
                }
                acc
            }
            Node::Product(fs) => {
                // Σᵢ eᵢ fᵢ^(eᵢ-1) f'ᵢ Π_{j≠i} fⱼ^eⱼ
                let mut acc = zero;
                for i in 0..fs.len() {
                    let (fi, ei) = (fs[i].0, from_key(fs[i].1));
                    let dfi = self.diff_memo(fi, s, memo);
                    if self.as_const(dfi) == Some(0.0) {
                        continue;
                    }
                    let mut others: Vec<(Id, f64)> = fs
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, &(t, ee))| (t, from_key(ee)))
                        .collect();
                    others.push((fi, ei - 1.0));
                    let rest = self.make_product(ei, others);
                    let term = self.mul(rest, dfi);
                    acc = self.add(acc, term);
                }
                acc
            }
            Node::Pow(x, y) => {
                // d(x^y) = x^y (y' ln x + y x'/x)
                let dx = self.diff_memo(x, s, memo);
                let dy = self.diff_memo(y, s, memo);
                let lnx = self.call(Func::Ln, &[x]);
                let a = self.mul(dy, lnx);
                let yx = self.mul(y, dx);
                let c = self.div(yx, x);
                let inner = self.add(a, c);
                self.mul(e, inner)
            }
            Node::Call(func, args) => {
                let x = args[0];
                let dx = self.diff_memo(x, s, memo);
                match func {
                    Func::Min | Func::Max => {
                        let y = args[1];
                        let dy = self.diff_memo(y, s, memo);
                        let op = if func == Func::Min {
                            CmpOp::Le
                        } else {
                            CmpOp::Ge
                        };
                        self.if_(op, x, y, dx, dy)
                    }
                    _ if self.as_const(dx) == Some(0.0) => zero,
                    Func::Exp => self.mul(e, dx),
                    Func::Ln => self.div(dx, x),
                    Func::Sqrt => {
                        let two = self.scale(e, 2.0);
                        self.div(dx, two)
                    }
                    Func::Sin => {
                        let c = self.call(Func::Cos, &[x]);
                        self.mul(c, dx)
                    }
                    Func::Cos => {
                        let sn = self.call(Func::Sin, &[x]);
                        let m = self.mul(sn, dx);
                        self.neg(m)
                    }
                    Func::Tan => {
                        let c = self.call(Func::Cos, &[x]);
                        let c2 = self.powf(c, -2.0);
                        self.mul(c2, dx)
                    }
                    Func::Tanh => {
                        let t2 = self.powf(e, 2.0);
                        let one = self.constant(1.0);
                        let d = self.sub(one, t2);
                        self.mul(d, dx)
                    }
                    Func::Abs => {
                        let sign = {
                            let one = self.constant(1.0);
                            let m1 = self.constant(-1.0);
                            self.if_(CmpOp::Ge, x, zero, one, m1)
                        };
                        self.mul(sign, dx)
                    }
                }
            }
            Node::If(op, [a, bb, t, el]) => {
                let dt = self.diff_memo(t, s, memo);
                let de = self.diff_memo(el, s, memo);
                self.if_(op, a, bb, dt, de)
            }
        };
        memo.insert(e, d);
        d
    }

    /// The tape that computes `roots`; shared sub-expressions are computed once.
    pub fn tape(&self, roots: &[Id]) -> Tape {
        let pool = self;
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
        let mut powers = Powers::default();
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
                    let fs: Vec<(usize, f64)> =
                        fs.iter().map(|(t, e)| (s(t), f64::from_bits(*e))).collect();
                    powers.product(&fs, &mut ops)
                }
                Node::Pow(a, b) => Op::Pow(s(a), s(b)),
                Node::Call(Func::Sqrt, args) => {
                    // one root per slot, shared with the products' halves
                    let (a, next) = (s(&args[0]), ops.len());
                    let root = *powers.sqrt.entry(a).or_insert(next);
                    if root != next {
                        slot[i] = root;
                        continue;
                    }
                    Op::Call(Func::Sqrt, a, usize::MAX)
                }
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

    /// Evaluate one expression (see [`Tape`] for repeated evaluation).
    pub fn eval(&self, e: Id, syms: &dyn Fn(u32) -> f64) -> f64 {
        let mut vals: Vec<f64> = Vec::with_capacity(e.index() + 1);
        for n in &self.nodes[..=e.index()] {
            let v = self.eval_node(n, &vals, syms);
            vals.push(v);
        }
        vals[e.index()]
    }

    fn eval_node(&self, n: &Node, vals: &[f64], syms: &dyn Fn(u32) -> f64) -> f64 {
        match n {
            Node::Const(c) => from_key(*c),
            Node::Sym(s) => syms(*s),
            Node::Sum { constant, terms } => {
                terms.iter().fold(from_key(*constant), |acc, &(t, k)| {
                    acc + from_key(k) * vals[t.index()]
                })
            }
            Node::Product(fs) => fs
                .iter()
                .fold(1.0, |acc, &(t, e)| acc * powf(vals[t.index()], from_key(e))),
            Node::Pow(x, y) => vals[x.index()].powf(vals[y.index()]),
            Node::Call(func, args) => {
                let a = vals[args[0].index()];
                let bb = args.get(1).map_or(f64::NAN, |x| vals[x.index()]);
                func.apply(a, bb)
            }
            Node::If(op, [a, bb, t, e]) => {
                if op.compare(vals[a.index()], vals[bb.index()]) {
                    vals[t.index()]
                } else {
                    vals[e.index()]
                }
            }
        }
    }

    /// A readable rendering (for diagnostics and `--format text`).
    pub fn display(&self, e: Id, names: &dyn Fn(u32) -> String) -> String {
        match self.node(e) {
            Node::Const(c) => fmt_num(from_key(*c)),
            Node::Sym(s) => names(*s),
            Node::Sum { constant, terms } => {
                let mut s = String::new();
                for (i, &(t, k)) in terms.iter().enumerate() {
                    let k = from_key(k);
                    let body = self.display_factor(t, names);
                    let (sign, mag) = if k < 0.0 { ("-", -k) } else { ("+", k) };
                    if i == 0 {
                        if sign == "-" {
                            s.push('-');
                        }
                    } else {
                        s.push_str(&format!(" {sign} "));
                    }
                    if mag == 1.0 {
                        s.push_str(&body);
                    } else {
                        s.push_str(&format!("{}*{}", fmt_num(mag), body));
                    }
                }
                let c = from_key(*constant);
                if c != 0.0 {
                    s.push_str(&format!(
                        " {} {}",
                        if c < 0.0 { "-" } else { "+" },
                        fmt_num(c.abs())
                    ));
                }
                s
            }
            Node::Product(fs) => fs
                .iter()
                .map(|&(t, e)| {
                    let base = self.display_factor(t, names);
                    if from_key(e) == 1.0 {
                        base
                    } else {
                        format!("{}^{}", base, fmt_num(from_key(e)))
                    }
                })
                .collect::<Vec<_>>()
                .join("*"),
            Node::Pow(x, y) => format!(
                "{}^{}",
                self.display_factor(*x, names),
                self.display_factor(*y, names)
            ),
            Node::Call(func, args) => format!(
                "{}({})",
                func.name(),
                args.iter()
                    .map(|&a| self.display(a, names))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Node::If(op, [a, bb, t, el]) => format!(
                "if({} {} {}, {}, {})",
                self.display(*a, names),
                op.text(),
                self.display(*bb, names),
                self.display(*t, names),
                self.display(*el, names)
            ),
        }
    }

    fn display_factor(&self, e: Id, names: &dyn Fn(u32) -> String) -> String {
        let s = self.display(e, names);
        match self.node(e) {
            Node::Sum { .. } | Node::Product(_) => format!("({s})"),
            Node::Const(c) if from_key(*c) < 0.0 => format!("({s})"),
            _ => s,
        }
    }
}

/// Largest |exponent| written as multiplications (and one `sqrt` for a half) in a tape.
const MAX_EXPANDED_POWER: f64 = 4.5;

/// Strength reduction of a product's constant powers as [`Pool::tape`] lowers it: an integer
/// exponent n with 1 ≤ |n| ≤ 4 becomes n copies of the factor (`x³ = x·x·x`), a half-integer
/// one up to 4.5 those copies and one `sqrt` (`x^2.5 = x·x·√x`), and every negative one goes
/// into a single denominator (`x·y⁻³ = x · (y·y·y)⁻¹`, spelled `1.0 / …` by both codegens
/// and by [`powf`]). Other exponents stay powers. The interpreter and the generated code read
/// the same tape, so both skip `pow`; [`Tape::jacobian`] differentiates the reduced form.
/// The results differ from `pow`'s by rounding only (a few ulp); `√-0 = -0` and `√-∞ = NaN`
/// where `pow` gives `+0` and `+∞`.
#[derive(Default)]
struct Powers {
    /// `√slot` already on the tape.
    sqrt: HashMap<usize, usize>,
    /// Denominators `Π slots` already on the tape.
    denominators: HashMap<Vec<usize>, usize>,
}

impl Powers {
    /// The op computing `Π fᵢ^eᵢ`, pushing the `sqrt`s and the denominator it reads first.
    fn product(&mut self, fs: &[(usize, f64)], ops: &mut Vec<Op>) -> Op {
        let mut num: Vec<(usize, f64)> = Vec::with_capacity(fs.len());
        let mut den: Vec<usize> = Vec::new();
        // the denominator takes the place of the first negative power (factors keep their order)
        let mut den_at = None;
        for &(t, e) in fs {
            let twice = 2.0 * e;
            if twice.fract() != 0.0 || e.abs() > MAX_EXPANDED_POWER || e == 0.0 {
                num.push((t, e));
                continue;
            }
            let whole = e.abs().trunc() as usize;
            let mut copies = vec![t; whole];
            if e.fract() != 0.0 {
                let root = *self.sqrt.entry(t).or_insert_with(|| {
                    ops.push(Op::Call(Func::Sqrt, t, usize::MAX));
                    ops.len() - 1
                });
                copies.push(root);
            }
            if e > 0.0 {
                num.extend(copies.into_iter().map(|c| (c, 1.0)));
            } else {
                den_at.get_or_insert(num.len());
                den.extend(copies);
            }
        }
        let d = match den.as_slice() {
            [] => return Op::Product(num),
            [d] => *d,
            _ => *self.denominators.entry(den.clone()).or_insert_with(|| {
                ops.push(Op::Product(den.iter().map(|&d| (d, 1.0)).collect()));
                ops.len() - 1
            }),
        };
        num.insert(den_at.unwrap_or(num.len()), (d, -1.0));
        Op::Product(num)
    }
}

fn fmt_num(v: f64) -> String {
    format!("{v}")
}

#[cfg(test)]
mod tests {
    use super::*;

    // symbols: 0 = xL, 1 = xR, 2 = w
    fn lin(s: u32) -> bool {
        s < 3
    }

    #[test]
    fn three_spellings_of_a_spring_are_one_node() {
        let mut p = Pool::new();
        let (xl, xr) = (p.sym(0), p.sym(1));
        let k = p.constant(20.0);
        let d = p.sub(xr, xl);
        let a = p.mul(k, d);
        let kxr = p.mul(k, xr);
        let kxl = p.mul(k, xl);
        let b_ = p.sub(kxr, kxl);
        let c = p.mul(d, k);
        assert_eq!(a, b_);
        assert_eq!(a, c);
        let s = p.affine(a, &lin);
        assert_eq!(s.coefs, vec![(0, -20.0), (1, 20.0)]);
        assert_eq!(s.rest, None);
    }

    #[test]
    fn nonlinear_remainder_is_exact() {
        let mut p = Pool::new();
        let (xl, xr) = (p.sym(0), p.sym(1));
        let x = p.sub(xr, xl);
        let x2 = p.powf(x, 2.0);
        let k = p.constant(3.0);
        let lin_part = p.mul(k, x);
        let e = p.add(x2, lin_part);
        let one = p.constant(1.0);
        let e = p.add(e, one);
        let s = p.affine(e, &lin);
        assert_eq!(s.coefs, vec![(0, -3.0), (1, 3.0)]);
        let rest = s.rest.unwrap();
        let vals = [0.3, 1.1];
        let v = p.eval(rest, &|s| vals[s as usize]);
        assert!((v - ((1.1f64 - 0.3).powi(2) + 1.0)).abs() < 1e-15);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut p = Pool::new();
        let (x, y) = (p.sym(0), p.sym(1));
        let ex = p.call(Func::Exp, &[x]);
        let xy = p.mul(x, y);
        let s = p.call(Func::Sin, &[xy]);
        let q = p.div(s, ex);
        let sq = p.call(Func::Sqrt, &[y]);
        let e = p.add(q, sq);
        let half = p.constant(1.5);
        let e = p.pow(e, half);
        let pt = [0.7, 1.3];
        for var in 0..2u32 {
            let d = p.diff(e, var);
            let h = 1e-6;
            let at = |dx: f64| p.eval(e, &|s| pt[s as usize] + if s == var { dx } else { 0.0 });
            let fd = (at(h) - at(-h)) / (2.0 * h);
            let an = p.eval(d, &|s| pt[s as usize]);
            assert!((fd - an).abs() < 1e-7, "d/d{var}: {an} vs {fd}");
        }
    }

    #[test]
    fn constant_powers_become_products_and_roots() {
        // x³ · y⁻³ · z^2.5 · w^-0.5 · v^1.7: no pow but the last, same values
        let mut p = Pool::new();
        let (x, y, z, w, v) = (p.sym(0), p.sym(1), p.sym(2), p.sym(3), p.sym(4));
        let parts = [(x, 3.0), (y, -3.0), (z, 2.5), (w, -0.5), (v, 1.7)];
        let mut e = p.constant(2.0);
        for (b, ex) in parts {
            let f = p.powf(b, ex);
            e = p.mul(e, f);
        }
        let tape = p.tape(&[e]);
        let kept: Vec<f64> = tape
            .ops
            .iter()
            .flat_map(|op| match op {
                Op::Product(fs) => fs.iter().map(|f| f.1).collect(),
                _ => vec![],
            })
            .filter(|&ex| ex != 1.0 && ex != -1.0)
            .collect();
        assert_eq!(kept, vec![1.7], "only the non-half exponent stays a power");
        let roots = tape
            .ops
            .iter()
            .filter(|op| matches!(op, Op::Call(Func::Sqrt, ..)))
            .count();
        assert_eq!(roots, 2);
        let pt = [1.3, 0.7, 2.1, 0.4, 1.9];
        let mut work = vec![0.0; tape.slots()];
        tape.eval(&|s| pt[s as usize], &mut work);
        let want =
            2.0 * pt[0].powi(3) * pt[1].powi(-3) * pt[2].powf(2.5) / pt[3].sqrt() * pt[4].powf(1.7);
        let got = work[tape.outputs[0]];
        assert!(
            (got - want).abs() <= 8.0 * f64::EPSILON * want.abs(),
            "{got} vs {want}"
        );
        // the tape's Jacobian of the reduced form against the DAG's derivatives
        let jac = tape.jacobian();
        let mut jw = vec![0.0; jac.tape.slots()];
        jac.tape.eval(&|s| pt[s as usize], &mut jw);
        for (k, &(_, s)) in jac.entries.iter().enumerate() {
            let d = p.diff(e, s);
            let want = p.eval(d, &|s| pt[s as usize]);
            let got = jw[jac.tape.outputs[k]];
            assert!(
                (got - want).abs() <= 1e-13 * want.abs(),
                "d/d{s}: {got} vs {want}"
            );
        }
        assert_eq!(jac.entries.len(), 5);
    }

    #[test]
    fn like_terms_cancel() {
        let mut p = Pool::new();
        let x = p.sym(0);
        let y = p.sym(1);
        let xy = p.mul(x, y);
        let yx = p.mul(y, x);
        let z = p.sub(xy, yx);
        assert_eq!(p.as_const(z), Some(0.0));
        let xx = p.mul(x, x);
        let x2 = p.powf(x, 2.0);
        assert_eq!(xx, x2);
    }
}
