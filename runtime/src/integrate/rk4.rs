//! The classical fourth-order Runge–Kutta method with a fixed step.

use super::Inputs;
use crate::Model;

pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    u: Vec<f64>,
}

impl Rk4 {
    pub fn new(n_states: usize, n_inputs: usize) -> Rk4 {
        let z = || vec![0.0; n_states];
        Rk4 {
            k1: z(),
            k2: z(),
            k3: z(),
            k4: z(),
            tmp: z(),
            u: vec![0.0; n_inputs],
        }
    }

    /// Advance `x` from `t` to `t + h`.
    pub fn step(
        &mut self,
        model: &mut dyn Model,
        inputs: &mut dyn Inputs,
        t: f64,
        x: &mut [f64],
        h: f64,
    ) {
        let n = x.len();
        inputs.eval(t, &mut self.u);
        model.accept(t, x, &self.u);
        model.derivatives(t, x, &self.u, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        inputs.eval(t + 0.5 * h, &mut self.u);
        model.derivatives(t + 0.5 * h, &self.tmp, &self.u, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        model.derivatives(t + 0.5 * h, &self.tmp, &self.u, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        inputs.eval(t + h, &mut self.u);
        model.derivatives(t + h, &self.tmp, &self.u, &mut self.k4);
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
    }
}
