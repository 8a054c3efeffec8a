//! The tangent of a [`SparseModel`], for forward sensitivities: `∂f/∂x·s + ∂f/∂p_j` and
//! `∂g/∂x·s + ∂g/∂p_j` from symbolic derivatives only — A and C, the remainder tapes'
//! Jacobians ([`cellarray_kernel::Tape::jacobian`], by state and by tunable param, since a
//! tunable param is a symbol of the tapes) and the Jacobian of the inverse-mass tape by the
//! params. [`SparseModel::prepare_tangents`] evaluates them once at a point (the Jacobian
//! tapes, by the symbols that are a state or a param in some use of the tape, hold the
//! remainders' values too, so `f` and `g` there come with them), for any number of
//! directions. A model with a mechanism or with delay lines has no symbolic tangent
//! ([`NoTangents`]).

use cellarray_kernel::{Source, StateSpace, TapeJacobian, Target};

use super::{source_value, SparseModel};

/// Why a model has no symbolic tangent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoTangents {
    /// Its accelerations come from a mechanism's mass-matrix solve, which is not
    /// differentiated symbolically.
    Mechanism,
    /// A delayed value's derivative would need the history of the sensitivities.
    Delays,
}

impl std::fmt::Display for NoTangents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NoTangents::Mechanism => "the model has a mechanism",
            NoTangents::Delays => "the model has delay lines",
        })
    }
}

/// What a remainder's Jacobian entry is a derivative by.
#[derive(Clone, Copy, Debug)]
enum By {
    State(usize),
    Param(usize),
}

/// The symbolic derivatives of a model at a prepared point.
#[derive(Clone, Debug, Default)]
pub(super) struct Tangents {
    /// Per remainder: its Jacobian by the symbols that are a state or a param somewhere.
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
    /// `(index into values, the instance's output, by what)`, entries by an input, the time
    /// or nothing left out (their directions are zero).
    terms: Vec<(usize, usize, By)>,
    /// The remainders' Jacobian entries at the prepared point.
    values: Vec<f64>,
    /// `∂(1/m_k)/∂p_s` of each row `k` with a tunable mass, by param `s`.
    mass: TapeJacobian,
    mass_work: Vec<f64>,
    mass_values: Vec<f64>,
    /// The right-hand side before the inverse masses, at the rows that have one.
    unscaled: Vec<f64>,
    /// The right-hand side before the inverse masses, at the prepared point.
    full: Vec<f64>,
}

impl Tangents {
    pub(super) fn new(ss: &StateSpace) -> Tangents {
        let nl = &ss.nonlinear;
        // the symbols of each remainder that some use of it reads from a state or a param
        let mut by: Vec<Vec<u32>> = vec![Vec::new(); nl.remainders.len()];
        for inst in &nl.instances {
            for (s, src) in inst.syms.iter().enumerate() {
                if matches!(src, Source::State(_) | Source::Param(_)) {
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
                    // inputs, the time and a fixed node do not move with x or p; kinematic
                    // nodes and delayed values exist only where there are no tangents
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
        t
    }
}

impl SparseModel {
    /// Whether [`SparseModel::prepare_tangents`] and the tangents are available.
    pub fn tangents_available(&self) -> Result<(), NoTangents> {
        if !self.mech.is_empty() {
            Err(NoTangents::Mechanism)
        } else if !self.delays.is_empty() {
            Err(NoTangents::Delays)
        } else {
            Ok(())
        }
    }

    /// Evaluate the model's symbolic derivatives at `(t, x, u)` and the current params, for
    /// [`SparseModel::tangent_derivatives`] and [`SparseModel::tangent_outputs`].
    /// Allocation-free.
    ///
    /// # Panics
    /// When [`SparseModel::tangents_available`] is an error.
    pub fn prepare_tangents(&mut self, t: f64, x: &[f64], u: &[f64]) {
        if let Err(why) = self.tangents_available() {
            panic!("no symbolic tangents: {why}");
        }
        let tan = &mut self.tangents;
        let (p, dl, m) = (&self.params.values, &self.delays.current, &self.mech);
        self.a.mul(x, &mut tan.full);
        self.b.mul_add(u, &mut tan.full);
        for (i, inst) in self.instances.iter().enumerate() {
            let jac = &tan.tapes[inst.remainder];
            let sym = |s: u32| source_value(&inst.syms[s as usize], p, dl, &m.m, &m.work, t, x, u);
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
                    if let Target::Deriv(row) = target {
                        tan.full[row] += scale * v;
                    }
                }
            }
        }
        if tan.unscaled.is_empty() {
            return;
        }
        for (o, &r) in tan.unscaled.iter_mut().zip(&self.params.scales.rows) {
            *o = tan.full[r];
        }
        tan.mass.tape.eval(&|s| p[s as usize], &mut tan.mass_work);
        for (v, &o) in tan.mass_values.iter_mut().zip(&tan.mass.tape.outputs) {
            *v = tan.mass_work[o];
        }
    }

    /// `f` at the point of the last [`SparseModel::prepare_tangents`] (what
    /// [`crate::Model::derivatives`] gives there), into `dx`.
    pub fn prepared_derivatives(&self, dx: &mut [f64]) {
        dx.copy_from_slice(&self.tangents.full);
        self.params.scale_rows(dx);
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
    }

    /// `∂f/∂x · s` plus, with `param`, `∂f/∂p_param`, at the point of the last
    /// [`SparseModel::prepare_tangents`], into `out`. Allocation-free.
    pub fn tangent_derivatives(&self, s: &[f64], param: Option<usize>, out: &mut [f64]) {
        self.a.mul(s, out);
        self.add_remainder_tangents(s, param, out, true);
        let tan = &self.tangents;
        if tan.unscaled.is_empty() {
            return;
        }
        // d(f̃/m) = df̃/m + f̃ · d(1/m)
        self.params.scale_rows(out);
        let Some(param) = param else { return };
        for (&(k, by), &v) in tan.mass.entries.iter().zip(&tan.mass_values) {
            if by as usize == param {
                out[self.params.scales.rows[k]] += tan.unscaled[k] * v;
            }
        }
    }

    /// `∂g/∂x · s` plus, with `param`, `∂g/∂p_param`, at the point of the last
    /// [`SparseModel::prepare_tangents`], into `out`. Allocation-free.
    pub fn tangent_outputs(&self, s: &[f64], param: Option<usize>, out: &mut [f64]) {
        self.c.mul(s, out);
        self.add_remainder_tangents(s, param, out, false);
    }

    fn add_remainder_tangents(&self, s: &[f64], param: Option<usize>, out: &mut [f64], f: bool) {
        let tan = &self.tangents;
        for (inst, &(a, b)) in self.instances.iter().zip(&tan.ranges) {
            for &(e, k, by) in &tan.terms[a..b] {
                let d = match by {
                    By::State(c) => s[c],
                    By::Param(i) if Some(i) == param => 1.0,
                    By::Param(_) => continue,
                };
                let v = tan.values[e] * d;
                for &(target, scale) in &inst.targets[k] {
                    match target {
                        Target::Deriv(r) if f => out[r] += scale * v,
                        Target::Output(r) if !f => out[r] += scale * v,
                        _ => {}
                    }
                }
            }
        }
    }
}
