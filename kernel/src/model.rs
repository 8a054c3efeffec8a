//! The stamped model as both sides see it: `dX = A X + B U + f(t, X, U)`,
//! `Y = C X + D U + g(t, X, U)`, with `f`, `g` given by nonlinear remainders.
//!
//! The compiler produces a [`StateSpace`]; the runtime turns it into a fast, allocation-free
//! model; [`StateSpace::derivatives`] and [`StateSpace::output`] are the plain reference
//! evaluation that both are tested against.
//!
//! Tunable params ([`StateSpace::params`]) never enter A, B, C, D: a term whose coefficient
//! depends on one is part of a remainder, which reads the param as [`Source::Param`], and the
//! velocity row of a node whose mass depends on one is scaled by an inverse mass computed
//! from the params ([`ParamTape`]); a delay line's time may depend on them the same way.

use crate::mechanism::Mechanism;
use crate::sparse::Sparse;
use crate::tape::Tape;

/// Where a nonlinear remainder reads one of its symbols.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    State(usize),
    /// Σ gain · U[col]
    Inputs(Vec<(usize, f64)>),
    Zero,
    Time,
    /// Tunable param i of the model ([`StateSpace::params`]).
    Param(usize),
    /// Delay line l ([`StateSpace::delays`]): its input as it was `tau` seconds ago.
    Delay(usize),
    /// Value i of the mechanism's kinematic nodes ([`crate::Mechanism`]): for i < n_aux
    /// the position of node i, else the velocity of node i − n_aux.
    Aux(usize),
}

/// Where a remainder output goes, scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    Deriv(usize),
    Output(usize),
    /// The input of delay line l: recorded, read back `tau` later.
    Delay(usize),
    /// The force on kinematic node k of the mechanism ([`crate::Mechanism`]).
    Aux(usize),
}

/// One use of a remainder by one primitive cell.
#[derive(Clone, Debug)]
pub struct RemainderInstance {
    pub remainder: usize,
    /// The source of each local symbol of the cell.
    pub syms: Vec<Source>,
    /// For each tape output, where it is added and with what factor.
    pub targets: Vec<Vec<(Target, f64)>>,
    /// The cell, for messages: "cell 3 (`Hill`)".
    pub label: String,
    /// The equation each tape output belongs to, for messages: "force_left", "der(w)".
    pub equations: Vec<String>,
}

impl RemainderInstance {
    /// The value of local symbol `s` at `(t, x, u)` with tunable params `p` and the current
    /// values `delayed` of the delay lines.
    #[allow(clippy::too_many_arguments)]
    pub fn symbol(
        &self,
        s: u32,
        t: f64,
        x: &[f64],
        u: &[f64],
        p: &[f64],
        delayed: &[f64],
        aux: &dyn Fn(usize) -> f64,
    ) -> f64 {
        match &self.syms[s as usize] {
            Source::Aux(i) => aux(*i),
            Source::State(j) => x[*j],
            Source::Inputs(cols) => cols.iter().map(|&(j, g)| g * u[j]).sum(),
            Source::Zero => 0.0,
            Source::Time => t,
            Source::Param(i) => p[*i],
            Source::Delay(l) => delayed[*l],
        }
    }

    /// Whether the cell reads a delay line.
    pub fn has_delays(&self) -> bool {
        self.syms.iter().any(|s| matches!(s, Source::Delay(_)))
    }
}

/// The nonlinear remainders of a model: one tape per distinct cell variant, used by cells.
#[derive(Clone, Debug, Default)]
pub struct Nonlinear {
    pub remainders: Vec<Tape>,
    pub instances: Vec<RemainderInstance>,
}

impl Nonlinear {
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }
}

/// Values computed from the tunable params by one tape (symbol i of the tape is param i):
/// output k belongs to `rows[k]`. Used for the inverse masses of nodes whose mass depends
/// on tunable params ([`StateSpace::mass_scales`]) and for delay times that do
/// ([`StateSpace::delay_times`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamTape {
    pub tape: Tape,
    pub rows: Vec<usize>,
}

impl ParamTape {
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The values at `params` into `out` (one per row), using `work` ([`Tape::slots`] long).
    pub fn eval(&self, params: &[f64], work: &mut [f64], out: &mut [f64]) {
        if self.rows.is_empty() {
            return;
        }
        self.tape.eval(&|s| params[s as usize], work);
        for (k, o) in out.iter_mut().enumerate().take(self.rows.len()) {
            *o = work[self.tape.outputs[k]];
        }
    }

    /// The values at `params` into `out[rows[k]]`, using `work` ([`Tape::slots`] long).
    pub fn scatter(&self, params: &[f64], work: &mut [f64], out: &mut [f64]) {
        if self.rows.is_empty() {
            return;
        }
        self.tape.eval(&|s| params[s as usize], work);
        for (k, &r) in self.rows.iter().enumerate() {
            out[r] = work[self.tape.outputs[k]];
        }
    }
}

/// A stamped model.
#[derive(Clone, Debug)]
pub struct StateSpace {
    pub model: String,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// How many of the inputs (the last ones) are control inputs; the others prescribe the
    /// motion of end or input nodes.
    pub n_controls: usize,
    pub a: Sparse,
    pub b: Sparse,
    pub c: Sparse,
    pub d: Sparse,
    /// Initial state.
    pub x0: Vec<f64>,
    pub nonlinear: Nonlinear,
    /// The network the matrices came from, for generators that loop over identical cells.
    pub structure: Structure,
    /// Tunable params, `(name, default)`, in model order: the model's own, then those of
    /// the arrays it uses as elements (`element.param`).
    pub params: Vec<(String, f64)>,
    /// Velocity rows scaled by an inverse mass that depends on tunable params: `dX[rows[k]]`
    /// (a velocity) is stamped as the sum of the forces on the node and multiplied by output
    /// k, the inverse mass, after everything else.
    pub mass_scales: ParamTape,
    /// The delay time of each delay line (`delay(value, tau)` in a cell), seconds, at the
    /// params' defaults.
    pub delays: Vec<f64>,
    /// The delay lines whose time depends on tunable params: line `rows[k]`'s time is
    /// output k ([`ParamTape::scatter`] over `delays`).
    pub delay_times: ParamTape,
    /// Generalized coordinates and the mass-matrix solve (empty for a 1-D network).
    pub mechanism: Mechanism,
}

/// Where a value is read: a state, an input, or nothing (0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    X(usize),
    U(usize),
    Zero,
}

/// A node of the flattened network.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeInfo {
    pub x: Slot,
    pub v: Slot,
    /// `1/mass` of a free node (whose `x`, `v` are states); `None` for prescribed nodes.
    pub inv_mass: Option<f64>,
}

/// One distinct cell variant: its affine equations over local symbols (numbered as in
/// [`crate::symbols`]: the ends, time, its states, its inputs) — equation 0 is `E_L`, 1 `E_R`,
/// then `dw_q/dt` — and its nonlinear remainder (index into [`Nonlinear::remainders`], and the
/// equation each remainder output adds to).
#[derive(Clone, Debug, PartialEq)]
pub struct VariantInfo {
    pub states: usize,
    pub inputs: usize,
    pub eqs: Vec<Vec<(u32, f64)>>,
    pub remainder: Option<(usize, Vec<usize>)>,
}

impl VariantInfo {
    /// Its local symbols up to its inputs (the structure does not count the tunable params
    /// and delay lines a remainder may read after them).
    pub fn symbols(&self) -> crate::LocalSymbols {
        crate::LocalSymbols {
            states: self.states,
            inputs: self.inputs,
            params: 0,
            delays: 0,
        }
    }
}

/// One primitive cell of the flattened network.
#[derive(Clone, Debug, PartialEq)]
pub struct CellInfo {
    pub variant: usize,
    pub left: usize,
    pub right: usize,
    /// State slot of each of its states.
    pub states: Vec<usize>,
    /// For each of its inputs: the model inputs driving it, with gains.
    pub inputs: Vec<Vec<(usize, f64)>>,
}

/// The network behind a stamped model: nodes, distinct cell variants, and cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Structure {
    pub nodes: Vec<NodeInfo>,
    pub variants: Vec<VariantInfo>,
    pub cells: Vec<CellInfo>,
}

impl StateSpace {
    /// `(row, col)` of every entry of `∂f/∂x` that may be nonzero: A's pattern and the
    /// states each remainder reads, for each derivative it feeds. Sorted, no duplicates.
    pub fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let mut pattern: Vec<(usize, usize)> = self.a.entries.iter().map(|e| (e.0, e.1)).collect();
        let mech = &self.mechanism;
        // every coordinate's position and rate, which the kinematic nodes depend on
        let coord_states: Vec<usize> = mech.coords.iter().flat_map(|&(q, v)| [q, v]).collect();
        let coord_rows: Vec<usize> = mech.coords.iter().map(|c| c.1).collect();
        // what the generalized forces read: the solve mixes them into every acceleration
        let mut mixed: Vec<usize> = coord_states.clone();
        for inst in &self.nonlinear.instances {
            let mut reads: Vec<usize> = inst
                .syms
                .iter()
                .filter_map(|s| {
                    if let Source::State(j) = s {
                        Some(*j)
                    } else {
                        None
                    }
                })
                .collect();
            if inst.syms.iter().any(|s| matches!(s, Source::Aux(_))) {
                reads.extend(&coord_states);
            }
            for targets in &inst.targets {
                for (t, _) in targets {
                    match t {
                        Target::Deriv(r) => {
                            pattern.extend(reads.iter().map(|&j| (*r, j)));
                            if coord_rows.contains(r) {
                                mixed.extend(&reads);
                            }
                        }
                        Target::Aux(_) => mixed.extend(&reads),
                        _ => {}
                    }
                }
            }
        }
        if !mech.is_empty() {
            mixed.extend(
                self.a
                    .entries
                    .iter()
                    .filter(|e| coord_rows.contains(&e.0))
                    .map(|e| e.1),
            );
            mixed.sort_unstable();
            mixed.dedup();
            for &r in &coord_rows {
                pattern.extend(mixed.iter().map(|&j| (r, j)));
            }
        }
        pattern.sort_unstable();
        pattern.dedup();
        pattern
    }

    /// For each output (or, with `outputs = false`, each derivative): the states and the
    /// inputs it may depend on, from C/D (A/B) and the remainders. Sorted.
    pub fn dependencies(&self, outputs: bool) -> Vec<(Vec<usize>, Vec<usize>)> {
        let (mx, mu) = if outputs {
            (&self.c, &self.d)
        } else {
            (&self.a, &self.b)
        };
        let mut deps: Vec<(Vec<usize>, Vec<usize>)> = vec![(Vec::new(), Vec::new()); mx.rows];
        if !self.mechanism.is_empty() {
            // the mass-matrix solve couples through the kinematic nodes: say everything
            let all = (
                (0..self.states.len()).collect::<Vec<_>>(),
                (0..self.inputs.len()).collect::<Vec<_>>(),
            );
            return vec![all; mx.rows];
        }
        for &(i, j, _) in &mx.entries {
            deps[i].0.push(j);
        }
        for &(i, j, _) in &mu.entries {
            deps[i].1.push(j);
        }
        for inst in &self.nonlinear.instances {
            let mut xs = Vec::new();
            let mut us = Vec::new();
            for s in &inst.syms {
                match s {
                    Source::State(j) => xs.push(*j),
                    Source::Inputs(cols) => us.extend(cols.iter().map(|c| c.0)),
                    _ => {}
                }
            }
            for targets in &inst.targets {
                for (t, _) in targets {
                    let row = match (t, outputs) {
                        (Target::Output(r), true) | (Target::Deriv(r), false) => *r,
                        _ => continue,
                    };
                    deps[row].0.extend(&xs);
                    deps[row].1.extend(&us);
                }
            }
        }
        for d in &mut deps {
            d.0.sort_unstable();
            d.0.dedup();
            d.1.sort_unstable();
            d.1.dedup();
        }
        deps
    }

    /// The default value of every tunable param.
    pub fn param_defaults(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.1).collect()
    }

    /// Whether evaluating the model reads more than `(t, x, u)`: tunable params or the
    /// values of delay lines. Generated code passes both in one vector `p`: the params,
    /// then the delay lines (line l at [`StateSpace::delay_index`]).
    pub fn has_params_or_delays(&self) -> bool {
        !self.params.is_empty() || !self.delays.is_empty()
    }

    /// The length of that vector `p`: the tunable params and the delay lines.
    pub fn n_params_and_delays(&self) -> usize {
        self.params.len() + self.delays.len()
    }

    /// Where the current value of delay line `l` sits in that vector `p`.
    pub fn delay_index(&self, l: usize) -> usize {
        self.params.len() + l
    }

    /// Whether the model is `dX = A X + B U`, `Y = C X + D U` exactly: no remainders, no
    /// mass that depends on a tunable param and no mechanism.
    pub fn is_linear(&self) -> bool {
        self.nonlinear.is_empty() && self.mass_scales.is_empty() && self.mechanism.is_empty()
    }

    /// Add the remainders' contributions to `dx` and `y`. Returns the mechanism's evaluated
    /// tape and the forces on its kinematic nodes (empty without a mechanism).
    fn eval_nonlinear(
        &self,
        p: &[f64],
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: Option<&mut [f64]>,
        y: Option<&mut [f64]>,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut dx = dx;
        let mut y = y;
        let mut work = Vec::new();
        let mut delayed = vec![0.0; self.delays.len()];
        let mech = &self.mechanism;
        let mut mwork = vec![0.0; mech.work_len().0];
        let mut force = vec![0.0; mech.n_aux];
        if !mech.is_empty() {
            mech.eval(x, p, &mut mwork);
        }
        for inst in &self.nonlinear.instances {
            let tape = &self.nonlinear.remainders[inst.remainder];
            self.eval_instance(inst, p, t, x, u, &mwork, &mut work, &mut delayed);
            for (k, targets) in inst.targets.iter().enumerate() {
                let v = work[tape.outputs[k]];
                for &(target, scale) in targets {
                    match (target, &mut dx, &mut y) {
                        (Target::Deriv(r), Some(dx), _) => dx[r] += scale * v,
                        (Target::Output(r), _, Some(y)) => y[r] += scale * v,
                        (Target::Aux(n), _, _) => force[n] += scale * v,
                        _ => {}
                    }
                }
            }
        }
        (mwork, force)
    }

    /// Evaluate one remainder instance into `work`. Without a history, a delayed value is
    /// taken at its steady state (the delay line's input now): the tape runs once to find
    /// the inputs of its delay lines (written to `delayed`), then again reading them, once
    /// more for each level of delays of delays.
    #[allow(clippy::too_many_arguments)]
    pub fn eval_instance(
        &self,
        inst: &RemainderInstance,
        p: &[f64],
        t: f64,
        x: &[f64],
        u: &[f64],
        mwork: &[f64],
        work: &mut Vec<f64>,
        delayed: &mut [f64],
    ) {
        let tape = &self.nonlinear.remainders[inst.remainder];
        let aux = |i: usize| self.mechanism.aux(mwork, i);
        work.resize(tape.slots(), 0.0);
        // a delay of a delay needs one more pass per level: at most one per line it reads
        let passes = 1 + inst
            .syms
            .iter()
            .filter(|s| matches!(s, Source::Delay(_)))
            .count();
        for _ in 0..passes {
            tape.eval(&|s| inst.symbol(s, t, x, u, p, delayed, &aux), work);
            for (k, targets) in inst.targets.iter().enumerate() {
                for &(target, _) in targets {
                    if let Target::Delay(l) = target {
                        delayed[l] = work[tape.outputs[k]];
                    }
                }
            }
        }
    }

    /// `dX/dt` at (t, x, u): the reference evaluation (interpreted tapes), params at
    /// their defaults.
    pub fn derivatives(&self, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        self.derivatives_with(&self.param_defaults(), t, x, u)
    }

    /// `dX/dt` at (t, x, u) with the tunable params `p`.
    /// A mass matrix that is not positive definite gives NaN accelerations, the other rows
    /// as always ([`StateSpace::try_derivatives_with`] says which coordinate).
    pub fn derivatives_with(&self, p: &[f64], t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        self.eval_derivatives(p, t, x, u).0
    }

    /// `dX/dt` with the tunable params `p`, or the coordinate whose pivot of the mass
    /// matrix failed.
    pub fn try_derivatives_with(
        &self,
        p: &[f64],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> Result<Vec<f64>, crate::NotPositiveDefinite> {
        let (dx, solved) = self.eval_derivatives(p, t, x, u);
        solved.map(|()| dx)
    }

    /// `dX/dt` (NaN accelerations where the solve failed) and whether the solve succeeded.
    fn eval_derivatives(
        &self,
        p: &[f64],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> (Vec<f64>, Result<(), crate::NotPositiveDefinite>) {
        let mut dx = vec![0.0; self.states.len()];
        self.a.mul_add(x, &mut dx);
        self.b.mul_add(u, &mut dx);
        let (mwork, force) = self.eval_nonlinear(p, t, x, u, Some(&mut dx), None);
        if !self.mass_scales.is_empty() {
            let mut work = vec![0.0; self.mass_scales.tape.slots()];
            let mut inv = vec![0.0; self.mass_scales.rows.len()];
            self.mass_scales.eval(p, &mut work, &mut inv);
            for (&r, m) in self.mass_scales.rows.iter().zip(&inv) {
                dx[r] *= m;
            }
        }
        let mut solved = Ok(());
        if !self.mechanism.is_empty() {
            let mut chol = vec![0.0; self.mechanism.work_len().1];
            solved = self.mechanism.finish(&mwork, &force, &mut dx, &mut chol);
        }
        (dx, solved)
    }

    /// `Y` at (t, x, u), params at their defaults.
    pub fn output(&self, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        self.output_with(&self.param_defaults(), t, x, u)
    }

    /// `Y` at (t, x, u) with the tunable params `p`.
    pub fn output_with(&self, p: &[f64], t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.outputs.len()];
        self.c.mul_add(x, &mut y);
        self.d.mul_add(u, &mut y);
        let (mwork, force) = self.eval_nonlinear(p, t, x, u, None, Some(&mut y));
        if !self.mechanism.is_empty() {
            self.mechanism.add_outputs(&mwork, &force, &mut y);
        }
        y
    }

    /// The JSON form of `cellc matrices` (0-based indices, zeros left out).
    pub fn to_json(&self) -> serde_json::Value {
        let m = |s: &Sparse| {
            serde_json::json!({
                "shape": [s.rows, s.cols],
                "entries": s.entries.iter().map(|&(i, j, v)| serde_json::json!([i, j, v])).collect::<Vec<_>>(),
            })
        };
        let mut json = serde_json::json!({
            "model": self.model,
            "states": self.states,
            "inputs": self.inputs,
            "outputs": self.outputs,
            "A": m(&self.a),
            "B": m(&self.b),
            "C": m(&self.c),
            "D": m(&self.d),
        });
        if !self.params.is_empty() {
            // `[[name, default], …]`; left out for a model without tunable params
            json["params"] = serde_json::json!(self.params);
        }
        json
    }
}
