//! The tangent of a [`SparseModel`], for forward sensitivities: `∂f/∂x·s + ∂f/∂p_j` and
//! `∂g/∂x·s + ∂g/∂p_j` from symbolic derivatives only — A and C, the remainder tapes'
//! Jacobians ([`cellarray_kernel::Tape::jacobian_by`], by state, by tunable param — a
//! tunable param is a symbol of the tapes —, by kinematic node and by delayed value), the
//! Jacobian of the
//! inverse-mass tape by the params, and for a mechanism the Jacobian of its tape (geometry,
//! mass matrix, bias) by the states and params, carried through the mass-matrix solve:
//! `M da = db − dM·a`. [`SparseModel::prepare_tangents`] evaluates them once at a point (a
//! Jacobian tape starts with its tape's own operations, so `f` and `g` there come with them),
//! for any number of directions. A delayed value is a symbol like the others: its derivative
//! along a direction is the caller's (the history of the delay lines' inputs' tangents, which
//! [`SparseModel::tangent_delay_inputs`] gives at each step, read back like the values, less
//! the slope times the delay time's derivative: [`SparseModel::delayed_slopes`],
//! [`SparseModel::delay_time_tangents`]).

use cellarray_kernel::mechanism::cholesky_substitute;
use cellarray_kernel::{Mechanism, RemainderInstance, Source, StateSpace, TapeJacobian, Target};

use super::{source_value, SparseModel};

/// A direction of the tangent: the states' `states`, a tunable param's unit vector (none:
/// no param moves), and the derivative along it of every delay line's delayed value
/// (`delayed`, one per line; empty for a model without delay lines).
#[derive(Clone, Copy, Debug)]
pub struct Direction<'a> {
    pub states: &'a [f64],
    pub param: Option<usize>,
    pub delayed: &'a [f64],
}

/// Which rows a tangent of the remainders goes to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Rows {
    Derivatives,
    Outputs,
    DelayInputs,
}

/// What a remainder's Jacobian entry is a derivative by.
#[derive(Clone, Copy, Debug)]
enum By {
    State(usize),
    Param(usize),
    /// A kinematic node's position or velocity (a mechanism's tape output).
    Aux(usize),
    /// A delay line's delayed value.
    Delay(usize),
}

/// The symbolic derivatives of a model at a prepared point.
#[derive(Clone, Debug, Default)]
pub(super) struct Tangents {
    /// Per remainder: its Jacobian by the symbols that are a state, a param, a kinematic
    /// node or a delayed value in some use of it.
    tapes: Vec<TapeJacobian>,
    work: Vec<f64>,
    /// Per instance, where its remainder's values start in `r`.
    r_offsets: Vec<usize>,
    /// The remainders' values at the prepared point.
    r: Vec<f64>,
    /// Per instance, its range of `terms`.
    ranges: Vec<(usize, usize)>,
    /// Per instance, where its Jacobian tape's outputs start in `values`.
    offsets: Vec<usize>,
    /// `(index into values, the instance's output, by what)`; entries by an input, the time
    /// or a fixed node are left out (their directions are zero).
    terms: Vec<(usize, usize, By)>,
    /// The remainders' Jacobian entries at the prepared point.
    values: Vec<f64>,
    /// `∂(1/m_k)/∂p_s` of each row `k` with a tunable mass, by param `s`.
    mass: TapeJacobian,
    mass_work: Vec<f64>,
    mass_values: Vec<f64>,
    /// The right-hand side before the inverse masses, at the rows that have one.
    unscaled: Vec<f64>,
    /// `∂tau_l/∂p_s` of each delay line whose time depends on the params, by param `s`.
    delay_times: TapeJacobian,
    delay_rows: Vec<usize>,
    delay_work: Vec<f64>,
    /// The right-hand side before the inverse masses (and the mass-matrix solve).
    full: Vec<f64>,
    /// `f` at the prepared point.
    f: Vec<f64>,
    mech: MechTangent,
}

/// A mechanism's part of the tangent.
#[derive(Clone, Debug, Default)]
struct MechTangent {
    /// The mechanism's tape's Jacobian by the states and params it reads (symbol `j < n`:
    /// state `j`, else param `j − n`); its work buffer holds the tape's own values too.
    jac: TapeJacobian,
    work: Vec<f64>,
    /// The derivative of every tape output along the current direction.
    dir: Vec<f64>,
    /// The forces on the kinematic nodes at the point, and along the direction.
    force: Vec<f64>,
    dforce: Vec<f64>,
    /// The coordinates' accelerations at the point.
    accel: Vec<f64>,
    /// The Cholesky factor of the mass matrix at the point, then the solve's right-hand side;
    /// `factored` is false when the matrix was not positive definite.
    chol: Vec<f64>,
    factored: bool,
}

impl Tangents {
    pub(super) fn new(ss: &StateSpace) -> Tangents {
        let nl = &ss.nonlinear;
        // the symbols of each remainder that some use of it reads from a state, a param, a
        // kinematic node or a delay line
        let mut by: Vec<Vec<u32>> = vec![Vec::new(); nl.remainders.len()];
        for inst in &nl.instances {
            for (s, src) in inst.syms.iter().enumerate() {
                let moves = matches!(
                    src,
                    Source::State(_) | Source::Param(_) | Source::Aux(_) | Source::Delay(_)
                );
                if moves {
                    by[inst.remainder].push(s as u32);
                }
            }
        }
        let tapes: Vec<TapeJacobian> = nl
            .remainders
            .iter()
            .zip(&mut by)
            .map(|(tape, syms)| {
                syms.sort_unstable();
                syms.dedup();
                tape.jacobian_by(syms)
            })
            .collect();
        let mut t = Tangents {
            work: vec![0.0; tapes.iter().map(|j| j.tape.slots()).max().unwrap_or(0)],
            full: vec![0.0; ss.states.len()],
            f: vec![0.0; ss.states.len()],
            ..Tangents::default()
        };
        for inst in &nl.instances {
            let jac = &tapes[inst.remainder];
            let start = t.terms.len();
            let offset = t.values.len();
            for (e, &(k, s)) in jac.entries.iter().enumerate() {
                let by = match inst.syms[s as usize] {
                    Source::State(c) => By::State(c),
                    Source::Param(i) => By::Param(i),
                    Source::Aux(i) => By::Aux(i),
                    Source::Delay(l) => By::Delay(l),
                    // inputs, the time and a fixed node do not move with x or p
                    _ => continue,
                };
                t.terms.push((offset + e, k, by));
            }
            t.ranges.push((start, t.terms.len()));
            t.offsets.push(offset);
            t.values.resize(offset + jac.tape.outputs.len(), 0.0);
            t.r_offsets.push(t.r.len());
            t.r.resize(t.r.len() + nl.remainders[inst.remainder].outputs.len(), 0.0);
        }
        t.tapes = tapes;
        if !ss.mass_scales.is_empty() {
            t.mass = ss.mass_scales.tape.jacobian();
            t.mass_work = vec![0.0; t.mass.tape.slots()];
            t.mass_values = vec![0.0; t.mass.entries.len()];
            t.unscaled = vec![0.0; ss.mass_scales.rows.len()];
        }
        if !ss.delay_times.is_empty() {
            t.delay_times = ss.delay_times.tape.jacobian();
            t.delay_rows = ss.delay_times.rows.clone();
            t.delay_work = vec![0.0; t.delay_times.tape.slots()];
        }
        let m = &ss.mechanism;
        if !m.is_empty() {
            let jac = m.tape.jacobian();
            t.mech = MechTangent {
                work: vec![0.0; jac.tape.slots()],
                dir: vec![0.0; m.tape.outputs.len()],
                force: vec![0.0; m.n_aux],
                dforce: vec![0.0; m.n_aux],
                accel: vec![0.0; m.n()],
                chol: vec![0.0; m.work_len().1],
                factored: false,
                jac,
            };
        }
        t
    }
}

impl MechTangent {
    /// The tape outputs' derivatives along `(s, e_param)` into `dir`; clears `dforce`.
    fn along(&mut self, s: &[f64], param: Option<usize>) {
        let n = s.len();
        self.dir.fill(0.0);
        for (&(k, sym), &slot) in self.jac.entries.iter().zip(&self.jac.tape.outputs) {
            let sym = sym as usize;
            let d = if sym < n {
                s[sym]
            } else if Some(sym - n) == param {
                1.0
            } else {
                continue;
            };
            self.dir[k] += self.work[slot] * d;
        }
        self.dforce.fill(0.0);
    }

    /// The tangent of [`Mechanism::finish`]: `out`'s coordinate velocity rows hold the
    /// tangent of the directly applied generalized forces; they become `da` from
    /// `M da = dQ + dh − dM·a`.
    fn finish(&mut self, m: &Mechanism, out: &mut [f64]) {
        let lay = m.layout();
        let n = m.n();
        let (l, b) = self.chol.split_at_mut(n * (n + 1) / 2);
        for (i, &(_, v)) in m.coords.iter().enumerate() {
            b[i] = out[v] + self.dir[lay.bias + i];
        }
        for (e, &(k, c)) in m.jac.iter().enumerate() {
            let arm = m.value(&self.work, lay.jac + e);
            b[c] += self.dforce[k] * arm + self.force[k] * self.dir[lay.jac + e];
        }
        for (i, bi) in b.iter_mut().enumerate().take(n) {
            for (j, a) in self.accel.iter().enumerate() {
                let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
                *bi -= self.dir[lay.mass + hi * (hi + 1) / 2 + lo] * a;
            }
        }
        if self.factored {
            cholesky_substitute(n, l, b);
        }
        for (i, &(_, v)) in m.coords.iter().enumerate() {
            out[v] = if self.factored { b[i] } else { f64::NAN };
        }
    }

    /// The tangent of [`Mechanism::add_outputs`], added to `out`.
    fn add_outputs(&self, m: &Mechanism, out: &mut [f64]) {
        let lay = m.layout();
        for (k, &row) in m.outputs.iter().enumerate() {
            out[row] += self.dir[lay.outputs + k];
        }
        for &(row, e) in &m.moments {
            let (node, _) = m.jac[e];
            let arm = m.value(&self.work, lay.jac + e);
            out[row] += self.dforce[node] * arm + self.force[node] * self.dir[lay.jac + e];
        }
    }
}

impl SparseModel {
    /// Evaluate the model's symbolic derivatives at `(t, x, u)` and the current params, for
    /// [`SparseModel::tangent_derivatives`] and [`SparseModel::tangent_outputs`], and `f`
    /// and `g` there ([`SparseModel::prepared_derivatives`], `prepared_outputs`).
    /// Allocation-free.
    pub fn prepare_tangents(&mut self, t: f64, x: &[f64], u: &[f64]) {
        if !self.delays.is_empty() {
            self.delays.update(t);
        }
        let tan = &mut self.tangents;
        let p = &self.params.values;
        let (dl, m) = (&self.delays.current, &self.mech.m);
        // the mechanism first: the remainders read its kinematic nodes
        if !m.is_empty() {
            let nx = x.len();
            let sym = |s: u32| match s as usize {
                s if s < nx => x[s],
                s => p[s - nx],
            };
            tan.mech.jac.tape.eval(&sym, &mut tan.mech.work);
            tan.mech.force.fill(0.0);
        }
        self.a.mul(x, &mut tan.full);
        self.b.mul_add(u, &mut tan.full);
        let aux = &tan.mech.work;
        for (i, inst) in self.instances.iter().enumerate() {
            let jac = &tan.tapes[inst.remainder];
            let sym = |s: u32| source_value(&inst.syms[s as usize], p, dl, m, aux, t, x, u);
            jac.tape.eval(&sym, &mut tan.work);
            let offset = tan.offsets[i];
            for (v, &o) in tan.values[offset..].iter_mut().zip(&jac.tape.outputs) {
                *v = tan.work[o];
            }
            // the Jacobian tape starts with the remainder's own operations: its values
            let r = &mut tan.r[tan.r_offsets[i]..];
            for (k, &o) in self.remainders[inst.remainder].outputs.iter().enumerate() {
                let v = tan.work[o];
                r[k] = v;
                for &(target, scale) in &inst.targets[k] {
                    match target {
                        Target::Deriv(row) => tan.full[row] += scale * v,
                        Target::Aux(node) => tan.mech.force[node] += scale * v,
                        _ => {}
                    }
                }
            }
        }
        if !tan.unscaled.is_empty() {
            for (o, &r) in tan.unscaled.iter_mut().zip(&self.params.scales.rows) {
                *o = tan.full[r];
            }
            tan.mass.tape.eval(&|s| p[s as usize], &mut tan.mass_work);
            for (v, &o) in tan.mass_values.iter_mut().zip(&tan.mass.tape.outputs) {
                *v = tan.mass_work[o];
            }
        }
        tan.f.copy_from_slice(&tan.full);
        self.params.scale_rows(&mut tan.f);
        if !m.is_empty() {
            let mt = &mut tan.mech;
            // (the factor of M stays in `chol` for the tangents' solves)
            mt.factored = m
                .finish(&mt.work, &mt.force, &mut tan.f, &mut mt.chol)
                .is_ok();
            for (a, &(_, v)) in mt.accel.iter_mut().zip(&m.coords) {
                *a = tan.f[v];
            }
        }
    }

    /// `f` at the point of the last [`SparseModel::prepare_tangents`] (what
    /// [`crate::Model::derivatives`] gives there), into `dx`.
    pub fn prepared_derivatives(&self, dx: &mut [f64]) {
        dx.copy_from_slice(&self.tangents.f);
    }

    /// `g` at the point `(x, u)` of the last [`SparseModel::prepare_tangents`] (what
    /// [`crate::Model::outputs`] gives there), into `y`.
    pub fn prepared_outputs(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.c.mul(x, y);
        self.d.mul_add(u, y);
        let tan = &self.tangents;
        for (inst, &offset) in self.instances.iter().zip(&tan.r_offsets) {
            for (k, targets) in inst.targets.iter().enumerate() {
                for &(target, scale) in targets {
                    if let Target::Output(row) = target {
                        y[row] += scale * tan.r[offset + k];
                    }
                }
            }
        }
        let m = &self.mech.m;
        if !m.is_empty() {
            m.add_outputs(&tan.mech.work, &tan.mech.force, y);
        }
    }

    /// A mechanism's tape outputs' derivatives along `dir` (first in every tangent: the
    /// remainders read its kinematic nodes).
    fn mechanism_along(&mut self, dir: Direction) {
        if !self.mech.m.is_empty() {
            self.tangents.mech.along(dir.states, dir.param);
        }
    }

    /// `∂f/∂x · s + ∂f/∂p · e + ∂f/∂(delayed) · d` along `dir`, at the point of the last
    /// [`SparseModel::prepare_tangents`], into `out`. Allocation-free.
    pub fn tangent_derivatives(&mut self, dir: Direction, out: &mut [f64]) {
        self.mechanism_along(dir);
        let (m, tan) = (&self.mech.m, &mut self.tangents);
        self.a.mul(dir.states, out);
        add_remainder_tangents(&self.instances, tan, dir, out, Rows::Derivatives);
        if !tan.unscaled.is_empty() {
            // d(f̃/m) = df̃/m + f̃ · d(1/m)
            self.params.scale_rows(out);
            if let Some(param) = dir.param {
                for (&(k, by), &v) in tan.mass.entries.iter().zip(&tan.mass_values) {
                    if by as usize == param {
                        out[self.params.scales.rows[k]] += tan.unscaled[k] * v;
                    }
                }
            }
        }
        if !m.is_empty() {
            tan.mech.finish(m, out);
        }
    }

    /// `∂g/∂x · s + ∂g/∂p · e + ∂g/∂(delayed) · d` along `dir`, at the point of the last
    /// [`SparseModel::prepare_tangents`], into `out`. Allocation-free.
    pub fn tangent_outputs(&mut self, dir: Direction, out: &mut [f64]) {
        self.mechanism_along(dir);
        let (m, tan) = (&self.mech.m, &mut self.tangents);
        self.c.mul(dir.states, out);
        add_remainder_tangents(&self.instances, tan, dir, out, Rows::Outputs);
        if !m.is_empty() {
            tan.mech.add_outputs(m, out);
        }
    }

    /// The tangent along `dir` of every delay line's input (what [`crate::Model::accept`]
    /// records), at the point of the last [`SparseModel::prepare_tangents`], into `out` (one
    /// per line). Allocation-free.
    pub fn tangent_delay_inputs(&mut self, dir: Direction, out: &mut [f64]) {
        self.mechanism_along(dir);
        out.fill(0.0);
        add_remainder_tangents(
            &self.instances,
            &mut self.tangents,
            dir,
            out,
            Rows::DelayInputs,
        );
    }

    /// The time derivative of every delay line's history at `t − tau` into `out` (one per
    /// line): a delayed value moves by `−slope · d tau`.
    pub fn delayed_slopes(&self, t: f64, out: &mut [f64]) {
        for (l, o) in out.iter_mut().enumerate() {
            *o = self.delays.slope(l, t);
        }
    }

    /// `∂tau_l/∂p_param` of every delay line at the current params into `out` (one per line;
    /// zero for a line whose time is a constant). Allocation-free.
    pub fn delay_time_tangents(&mut self, param: usize, out: &mut [f64]) {
        out.fill(0.0);
        let tan = &mut self.tangents;
        if tan.delay_rows.is_empty() {
            return;
        }
        let p = &self.params.values;
        tan.delay_times
            .tape
            .eval(&|s| p[s as usize], &mut tan.delay_work);
        let jac = &tan.delay_times;
        for (&(k, by), &slot) in jac.entries.iter().zip(&jac.tape.outputs) {
            if by as usize == param {
                out[tan.delay_rows[k]] += tan.delay_work[slot];
            }
        }
    }
}

/// The remainders' part of a tangent along `dir` (and the mechanism's kinematic nodes'
/// derivatives `tan.mech.dir`): into `out`'s derivative rows, output rows or delay lines,
/// and the forces on kinematic nodes into `tan.mech.dforce`.
fn add_remainder_tangents(
    instances: &[RemainderInstance],
    tan: &mut Tangents,
    dir: Direction,
    out: &mut [f64],
    rows: Rows,
) {
    for (inst, &(a, b)) in instances.iter().zip(&tan.ranges) {
        for &(e, k, by) in &tan.terms[a..b] {
            let d = match by {
                By::State(c) => dir.states[c],
                By::Param(i) if Some(i) == dir.param => 1.0,
                By::Param(_) => continue,
                By::Aux(i) => tan.mech.dir[i],
                By::Delay(l) => dir.delayed[l],
            };
            let v = tan.values[e] * d;
            for &(target, scale) in &inst.targets[k] {
                match (target, rows) {
                    (Target::Deriv(r), Rows::Derivatives)
                    | (Target::Output(r), Rows::Outputs)
                    | (Target::Delay(r), Rows::DelayInputs) => out[r] += scale * v,
                    (Target::Aux(node), _) => tan.mech.dforce[node] += scale * v,
                    _ => {}
                }
            }
        }
    }
}
