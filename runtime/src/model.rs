//! The interface every model offers: generated code, the sparse runtime model, user code.

/// A continuous-time model `dx/dt = f(t, x, u)`, `y = g(t, x, u)`.
///
/// `derivatives` and `outputs` take `&mut self` so that a model may keep work buffers; they
/// must not allocate.
pub trait Model {
    fn n_states(&self) -> usize;
    fn n_inputs(&self) -> usize;
    fn n_outputs(&self) -> usize;
    fn state_names(&self) -> Vec<String>;
    fn input_names(&self) -> Vec<String>;
    fn output_names(&self) -> Vec<String>;
    /// Write the initial state into `x0` (length `n_states`).
    fn initial_state(&self, x0: &mut [f64]);
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);
    /// `(row, col)` of every entry of `∂f/∂x` that may be nonzero.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;
    /// `∂f/∂x` at `(t, x, u)`: one value per entry of [`Model::jacobian_pattern`], in its
    /// order. Returns `false` when the model has no analytic Jacobian (callers then use
    /// finite differences over the pattern); must not allocate.
    fn jacobian(&mut self, _t: f64, _x: &[f64], _u: &[f64], _values: &mut [f64]) -> bool {
        false
    }
    /// Which cell equation is not finite at `(t, x, u)` (a square root of a negative number,
    /// a division by zero): `(cell, equation)`, for messages. Called only on the error path.
    fn explain_non_finite(&mut self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<(String, String)> {
        None
    }
    /// Called by the integrators at the start of every step with the state reached: a model
    /// with delay lines records their inputs here (a time not after the last recorded one
    /// is ignored). Must not allocate.
    fn accept(&mut self, _t: f64, _x: &[f64], _u: &[f64]) {}
    /// The shortest delay time of the model's delay lines, if it has any: adaptive
    /// integrators keep their steps well below it so the history is fine enough.
    fn min_delay(&self) -> Option<f64> {
        None
    }
    /// For a linear model (`f = A x + B u`): A and B, for implicit integrators.
    fn linear_parts(&self) -> Option<(&crate::Csr, &crate::Csr)> {
        None
    }
}
