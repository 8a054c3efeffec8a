//! Forward sensitivities of a run ([`crate::control::fit`]): the model with `∂x/∂p_j`
//! integrated beside `x`, one block per tunable param, so that one run gives the outputs
//! and their derivatives by every param.
//!
//! The augmented state is `[x; S_1; …; S_P]` with `dS_j/dt = ∂f/∂x · S_j + ∂f/∂p_j +
//! ∂f/∂d · D_j` and `S_j(0) = 0` (the initial state does not depend on the params); the
//! augmented outputs are `[y; ∂y/∂p_1; …]` with `∂y/∂p_j = ∂g/∂x · S_j + ∂g/∂p_j + ∂g/∂d · D_j`.
//! The right-hand sides are the model's symbolic tangent ([`SparseModel::prepare_tangents`]:
//! A, C, the remainder tapes' Jacobians by state, param, kinematic node and delayed value,
//! the inverse-mass tape's by param, a mechanism's tape's through its mass-matrix solve),
//! evaluated once per point for `f` and every block, so the sensitivities are those of the
//! discrete run, free of the step-size noise that differences of whole runs carry.
//!
//! The trapezoid rule's Newton iteration gets the model's Jacobian in every block
//! ([`Model::jacobian_pattern`] below).
//!
//! `d` are the delay lines' delayed values, `d_l(t) = v_l(t − tau_l)`. Their derivatives are
//! `D_{j,l}(t) = V_{j,l}(t − tau_l) − v̇_l(t − tau_l) · ∂tau_l/∂p_j`, where `V_{j,l}` is the
//! tangent of line l's input along block j: recorded at every accepted step in delay lines of
//! its own ([`DelayLines`], one per line and block, the same times as the model's) and read
//! back by the same interpolation, and `v̇_l` is the slope of the model's own history there.

use cellarray::delay::DelayLines;
use cellarray::sparse_model::Direction;
use cellarray::{Model, SparseModel};

/// `model` with the sensitivities by its tunable params `params` (indices) beside its state.
pub struct Sensitivities<'m> {
    model: &'m mut SparseModel,
    params: Vec<usize>,
    x0: Vec<f64>,
    /// Line `j·L + l`: the tangent of line l's input along block j.
    lines: DelayLines,
    /// Per block: `∂tau_l/∂p_j` of every line.
    dtau: Vec<f64>,
    /// Per block: the delayed values' derivatives at the current time.
    delayed: Vec<f64>,
    slopes: Vec<f64>,
    inputs: Vec<f64>,
}

impl<'m> Sensitivities<'m> {
    pub fn new(model: &'m mut SparseModel, params: Vec<usize>) -> Self {
        let mut x0 = vec![0.0; model.n_states()];
        model.initial_state(&mut x0);
        let tau = model.delay_times().to_vec();
        let nl = tau.len();
        let mut dtau = vec![0.0; nl * params.len()];
        for (j, &p) in params.iter().enumerate() {
            model.delay_time_tangents(p, &mut dtau[j * nl..(j + 1) * nl]);
        }
        let all: Vec<f64> = params.iter().flat_map(|_| tau.iter().copied()).collect();
        Sensitivities {
            model,
            x0,
            lines: DelayLines::new(&all),
            delayed: vec![0.0; nl * params.len()],
            slopes: vec![0.0; nl],
            inputs: vec![0.0; nl],
            dtau,
            params,
        }
    }

    /// The model's tangent prepared at `(t, x, u)`, and the delayed values' derivatives there.
    fn prepare(&mut self, t: f64, x: &[f64], u: &[f64]) {
        self.model.prepare_tangents(t, x, u);
        let nl = self.slopes.len();
        if nl == 0 {
            return;
        }
        self.lines.update(t);
        self.model.delayed_slopes(t, &mut self.slopes);
        for (k, d) in self.delayed.iter_mut().enumerate() {
            *d = self.lines.current[k] - self.slopes[k % nl] * self.dtau[k];
        }
    }

    /// Block `j`'s direction: its sensitivities `s`, its param, its delayed derivatives.
    fn direction<'a>(
        params: &[usize],
        delayed: &'a [f64],
        nl: usize,
        j: usize,
        s: &'a [f64],
    ) -> Direction<'a> {
        Direction {
            states: s,
            param: Some(params[j]),
            delayed: &delayed[j * nl..(j + 1) * nl],
        }
    }

    /// `f` (`outputs` false) or `g` and their tangents along every block, into `out`.
    fn blocks(&mut self, t: f64, xa: &[f64], u: &[f64], out: &mut [f64], outputs: bool) {
        let n = self.model.n_states();
        let k = if outputs { self.model.n_outputs() } else { n };
        if k == 0 {
            return;
        }
        let x = &xa[..n];
        self.prepare(t, x, u);
        let (base, blocks) = out.split_at_mut(k);
        if outputs {
            self.model.prepared_outputs(x, u, base);
        } else {
            self.model.prepared_derivatives(base);
        }
        let nl = self.slopes.len();
        for (j, o) in blocks.chunks_exact_mut(k).enumerate() {
            let s = &xa[n * (j + 1)..n * (j + 2)];
            let dir = Self::direction(&self.params, &self.delayed, nl, j, s);
            if outputs {
                self.model.tangent_outputs(dir, o);
            } else {
                self.model.tangent_derivatives(dir, o);
            }
        }
    }
}

impl Model for Sensitivities<'_> {
    fn n_states(&self) -> usize {
        self.model.n_states() * (1 + self.params.len())
    }
    fn n_inputs(&self) -> usize {
        self.model.n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.model.n_outputs() * (1 + self.params.len())
    }
    fn state_names(&self) -> Vec<String> {
        let names = self.model.state_names();
        let mut all = names.clone();
        for &p in &self.params {
            let by = &self.model.param_names()[p];
            all.extend(names.iter().map(|s| format!("d({s})/d({by})")));
        }
        all
    }
    fn input_names(&self) -> Vec<String> {
        self.model.input_names()
    }
    fn output_names(&self) -> Vec<String> {
        let names = self.model.output_names();
        let mut all = names.clone();
        for &p in &self.params {
            let by = &self.model.param_names()[p];
            all.extend(names.iter().map(|s| format!("d({s})/d({by})")));
        }
        all
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.fill(0.0);
        x0[..self.x0.len()].copy_from_slice(&self.x0);
    }
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.blocks(t, x, u, dx, false);
    }
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.blocks(t, x, u, y, true);
    }
    /// The model's pattern in every block: the Jacobian of the augmented system without
    /// the sensitivities' own dependence on `x` (`∂(∂f/∂x·S_j)/∂x`), which the trapezoid
    /// rule's Newton iteration then treats as a simplified Newton does (the blocks are
    /// linear in `S_j`, so they converge with `x`).
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let n = self.model.n_states();
        let base = self.model.jacobian_pattern();
        (0..=self.params.len())
            .flat_map(|b| base.iter().map(move |&(r, c)| (b * n + r, b * n + c)))
            .collect()
    }
    fn jacobian(&mut self, t: f64, xa: &[f64], u: &[f64], values: &mut [f64]) -> bool {
        let n = self.model.n_states();
        let m = values.len() / (1 + self.params.len());
        let (first, rest) = values.split_at_mut(m);
        if !self.model.jacobian(t, &xa[..n], u, first) {
            return false;
        }
        for block in rest.chunks_exact_mut(m) {
            block.copy_from_slice(first);
        }
        true
    }
    fn explain_non_finite(&mut self, t: f64, x: &[f64], u: &[f64]) -> Option<(String, String)> {
        let n = self.model.n_states();
        self.model.explain_non_finite(t, &x[..n], u)
    }
    fn accept(&mut self, t: f64, xa: &[f64], u: &[f64]) {
        let n = self.model.n_states();
        let x = &xa[..n];
        self.model.accept(t, x, u);
        let nl = self.slopes.len();
        if nl == 0 {
            return;
        }
        // the tangents of the lines' inputs, recorded beside the model's own
        self.prepare(t, x, u);
        for j in 0..self.params.len() {
            let s = &xa[n * (j + 1)..n * (j + 2)];
            let dir = Self::direction(&self.params, &self.delayed, nl, j, s);
            self.model.tangent_delay_inputs(dir, &mut self.inputs);
            for (l, &v) in self.inputs.iter().enumerate() {
                self.lines.record(j * nl + l, t, v);
            }
        }
    }
    fn min_delay(&self) -> Option<f64> {
        self.model.min_delay()
    }
}
