//! The implicit trapezoidal rule for stiff linear models: `(I − h/2·A) x₊ = (I + h/2·A) x
//! + h/2·B (u + u₊)`, with `I − h/2·A` factored once by a sparse LU and reused every step.

use super::Inputs;
use crate::{Csr, Model};

/// Why the trapezoidal rule cannot run. The message states the fact only; a front end adds
/// its own advice (another step, another method) in its own terms.
#[derive(Clone, Debug, PartialEq)]
pub enum TrapezoidError {
    /// The model has nonlinear remainders (those run under [`super::NewtonTrapezoid`]).
    Nonlinear,
    /// `I − h/2·A` is singular for this step.
    Singular,
}

impl std::fmt::Display for TrapezoidError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrapezoidError::Nonlinear => {
                f.write_str("the trapezoidal method needs a linear model here")
            }
            TrapezoidError::Singular => f.write_str("I - h/2·A is singular for this step"),
        }
    }
}

pub struct Trapezoid {
    lu: crate::sparse_lu::SparseLu,
    a: Csr,
    b: Csr,
    h: f64,
    rhs: Vec<f64>,
    ax: Vec<f64>,
    u0: Vec<f64>,
    u1: Vec<f64>,
}

impl Trapezoid {
    pub fn new(model: &dyn Model, h: f64) -> Result<Trapezoid, TrapezoidError> {
        let (a, b) = model.linear_parts().ok_or(TrapezoidError::Nonlinear)?;
        Trapezoid::from_matrices(a, b, h)
    }

    /// For `dx = A x + B u` given as matrices.
    pub fn from_matrices(a: &Csr, b: &Csr, h: f64) -> Result<Trapezoid, TrapezoidError> {
        let n = a.rows;
        // M = I - h/2 A
        let mut entries: Vec<(usize, usize, f64)> =
            a.triplets().map(|(i, j, v)| (i, j, -0.5 * h * v)).collect();
        entries.extend((0..n).map(|i| (i, i, 1.0)));
        let lu = crate::sparse_lu::SparseLu::new(n, entries).ok_or(TrapezoidError::Singular)?;
        Ok(Trapezoid {
            lu,
            a: a.clone(),
            b: b.clone(),
            h,
            rhs: vec![0.0; n],
            ax: vec![0.0; n],
            u0: vec![0.0; b.cols],
            u1: vec![0.0; b.cols],
        })
    }

    pub fn step(&mut self, inputs: &mut dyn Inputs, t: f64, x: &mut [f64]) {
        let h = self.h;
        inputs.eval(t, &mut self.u0);
        inputs.eval(t + h, &mut self.u1);
        for (a, b) in self.u0.iter_mut().zip(&self.u1) {
            *a += *b;
        }
        self.a.mul(x, &mut self.ax);
        for i in 0..x.len() {
            self.rhs[i] = x[i] + 0.5 * h * self.ax[i];
        }
        self.b.mul(&self.u0, &mut self.ax);
        for i in 0..x.len() {
            self.rhs[i] += 0.5 * h * self.ax[i];
        }
        self.lu.solve(&mut self.rhs);
        x.copy_from_slice(&self.rhs);
    }
}
