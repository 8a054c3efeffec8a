//! Integrators: fixed-step RK4, adaptive Dormand–Prince 5(4) with dense output, and the
//! implicit trapezoidal rule for stiff models (one LU for linear ones, Newton for
//! nonlinear ones; with the runtime's `implicit` feature). Each owns its buffers, sized at
//! construction: a step allocates nothing.

// Numerical loops walk several arrays with one index: the index loop is the clear form.
#![allow(clippy::needless_range_loop)]

mod dopri5;
#[cfg(feature = "implicit")]
mod newton;
mod rk4;
#[cfg(feature = "implicit")]
mod trapezoid;

pub use dopri5::{Dopri5, Dopri5Stats, Sampler};
#[cfg(feature = "implicit")]
pub use newton::{NewtonError, NewtonStats, NewtonTrapezoid};
pub use rk4::Rk4;
#[cfg(feature = "implicit")]
pub use trapezoid::{Trapezoid, TrapezoidError};

/// Input values at a time: `u(t)` written into a buffer of length `n_inputs`.
pub trait Inputs {
    fn eval(&mut self, t: f64, u: &mut [f64]);
}

impl<F: FnMut(f64, &mut [f64])> Inputs for F {
    fn eval(&mut self, t: f64, u: &mut [f64]) {
        self(t, u)
    }
}

/// Inputs held at zero.
pub struct Zero;

impl Inputs for Zero {
    fn eval(&mut self, _t: f64, u: &mut [f64]) {
        u.fill(0.0);
    }
}
