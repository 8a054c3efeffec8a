//! Forward sensitivities of a run ([`crate::control::fit`]): the model with `∂x/∂p_j`
//! integrated beside `x`, one block per tunable param, so that one run gives the outputs
//! and their derivatives by every param.
//!
//! The augmented state is `[x; S_1; …; S_P]` with `dS_j/dt = ∂f/∂x · S_j + ∂f/∂p_j` and
//! `S_j(0) = 0` (the initial state does not depend on the params); the augmented outputs are
//! `[y; ∂y/∂p_1; …]` with `∂y/∂p_j = ∂g/∂x · S_j + ∂g/∂p_j`. The right-hand sides are the
//! model's symbolic tangent ([`SparseModel::prepare_tangents`]: A, C, the remainder tapes'
//! Jacobians by state, param and kinematic node, the inverse-mass tape's by param, a
//! mechanism's tape's through its mass-matrix solve), evaluated once per point for `f` and
//! every block, so the sensitivities are those of the discrete run, free of the step-size
//! noise that differences of whole runs carry. A model with delay lines is not augmented (the
//! delayed states' sensitivities would need their own history): the fit differences whole
//! runs for it.

use cellarray::{Model, SparseModel};

/// `model` with the sensitivities by its tunable params `params` (indices) beside its state.
pub struct Sensitivities<'m> {
    model: &'m mut SparseModel,
    params: Vec<usize>,
    x0: Vec<f64>,
}

impl<'m> Sensitivities<'m> {
    /// # Panics
    /// When the model has no symbolic tangent ([`SparseModel::tangents_available`]).
    pub fn new(model: &'m mut SparseModel, params: Vec<usize>) -> Self {
        if let Err(why) = model.tangents_available() {
            panic!("no sensitivities: {why}");
        }
        let mut x0 = vec![0.0; model.n_states()];
        model.initial_state(&mut x0);
        Sensitivities { model, params, x0 }
    }

    /// `f` (`outputs` false) or `g` and their tangents along every block, into `out`.
    fn blocks(&mut self, t: f64, xa: &[f64], u: &[f64], out: &mut [f64], outputs: bool) {
        let n = self.model.n_states();
        let k = if outputs { self.model.n_outputs() } else { n };
        if k == 0 {
            return;
        }
        let x = &xa[..n];
        self.model.prepare_tangents(t, x, u);
        let (base, blocks) = out.split_at_mut(k);
        if outputs {
            self.model.prepared_outputs(x, u, base);
        } else {
            self.model.prepared_derivatives(base);
        }
        for (j, o) in blocks.chunks_exact_mut(k).enumerate() {
            let s = &xa[n * (j + 1)..n * (j + 2)];
            let p = Some(self.params[j]);
            if outputs {
                self.model.tangent_outputs(s, p, o);
            } else {
                self.model.tangent_derivatives(s, p, o);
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
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn explain_non_finite(&mut self, t: f64, x: &[f64], u: &[f64]) -> Option<(String, String)> {
        let n = self.model.n_states();
        self.model.explain_non_finite(t, &x[..n], u)
    }
    fn accept(&mut self, t: f64, x: &[f64], u: &[f64]) {
        let n = self.model.n_states();
        self.model.accept(t, &x[..n], u)
    }
}
