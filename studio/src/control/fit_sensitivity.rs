//! Forward sensitivities of a run ([`crate::control::fit`]): the model with `∂x/∂p_j`
//! integrated beside `x`, one block per tunable param, so that one run gives the outputs
//! and their derivatives by every param.
//!
//! The augmented state is `[x; S_1; …; S_P]` with `dS_j/dt = ∂f/∂x · S_j + ∂f/∂p_j` and
//! `S_j(0) = 0` (the initial state does not depend on the params); the augmented outputs are
//! `[y; ∂y/∂p_1; …]` with `∂y/∂p_j = ∂g/∂x · S_j + ∂g/∂p_j`.
//!
//! The right-hand sides are the model's symbolic tangent ([`SparseModel::prepare_tangents`]:
//! A, C, the remainder tapes' Jacobians by state and by param, the inverse-mass tape's by
//! param), evaluated once per point for every block. A model with a mechanism has no
//! symbolic tangent (its mass-matrix solve is not differentiated); there each right-hand side
//! is the directional derivative of the model's own `f` (or `g`) along `(S_j, e_j)`, taken as
//! a central difference of two evaluations with the param moved by `±h_j` and the state by
//! `±h_j S_j` (`O(h²)`). Either way the sensitivities are those of the discrete run, free of
//! the step-size noise that differences of whole runs carry. A model with delay lines is not
//! augmented (the delayed states' sensitivities would need their own history): the fit
//! differences whole runs for it.

use cellarray::{Model, SparseModel};

/// `model` with the sensitivities by its tunable params `params` (indices) beside its state;
/// `steps[j]` is the difference step of param `params[j]` where the tangent is differenced.
pub struct Sensitivities<'m> {
    model: &'m mut SparseModel,
    /// The model's symbolic tangent is used (else `f` is differenced along each block).
    symbolic: bool,
    params: Vec<usize>,
    steps: Vec<f64>,
    x0: Vec<f64>,
    plus: Vec<f64>,
    minus: Vec<f64>,
    f_plus: Vec<f64>,
    f_minus: Vec<f64>,
}

impl<'m> Sensitivities<'m> {
    pub fn new(model: &'m mut SparseModel, params: Vec<usize>, steps: Vec<f64>) -> Self {
        let n = model.n_states();
        let mut x0 = vec![0.0; n];
        model.initial_state(&mut x0);
        let big = n.max(model.n_outputs());
        Sensitivities {
            symbolic: model.tangents_available().is_ok(),
            model,
            params,
            steps,
            x0,
            plus: vec![0.0; n],
            minus: vec![0.0; n],
            f_plus: vec![0.0; big],
            f_minus: vec![0.0; big],
        }
    }

    /// The directional derivative of `f` (`outputs` false) or `g` (true) along the block
    /// `s` of param `j`, into `out`.
    fn along(&mut self, j: usize, t: f64, x: &[f64], s: &[f64], u: &[f64], outputs: bool) {
        let (p, h) = (self.params[j], self.steps[j]);
        let base = self.model.params()[p];
        for i in 0..x.len() {
            self.plus[i] = x[i] + h * s[i];
            self.minus[i] = x[i] - h * s[i];
        }
        let k = if outputs {
            self.model.n_outputs()
        } else {
            x.len()
        };
        self.model.set_param_index(p, base + h);
        self.eval(t, true, u, outputs, k);
        self.model.set_param_index(p, base - h);
        self.eval(t, false, u, outputs, k);
        self.model.set_param_index(p, base);
    }

    fn eval(&mut self, t: f64, plus: bool, u: &[f64], outputs: bool, k: usize) {
        let (x, out) = if plus {
            (&self.plus, &mut self.f_plus[..k])
        } else {
            (&self.minus, &mut self.f_minus[..k])
        };
        if outputs {
            self.model.outputs(t, x, u, out);
        } else {
            self.model.derivatives(t, x, u, out);
        }
    }

    fn blocks(&mut self, t: f64, xa: &[f64], u: &[f64], out: &mut [f64], outputs: bool) {
        let n = self.model.n_states();
        let k = if outputs { self.model.n_outputs() } else { n };
        let x = &xa[..n];
        if self.symbolic {
            if k == 0 {
                return;
            }
            // f (or g) comes with the tangent's evaluation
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
            return;
        }
        if outputs {
            self.model.outputs(t, x, u, &mut out[..k]);
        } else {
            self.model.derivatives(t, x, u, &mut out[..k]);
        }
        for j in 0..self.params.len() {
            let s = &xa[n * (j + 1)..n * (j + 2)];
            self.along(j, t, x, s, u, outputs);
            let h2 = 2.0 * self.steps[j];
            for (i, o) in out[k * (j + 1)..k * (j + 2)].iter_mut().enumerate() {
                *o = (self.f_plus[i] - self.f_minus[i]) / h2;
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
