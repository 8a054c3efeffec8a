//! What generated code's `step_trapezoid` names when the runtime is built without its
//! `implicit` feature: stand-ins for [`Trapezoid`] and [`NewtonTrapezoid`] with the
//! constructors and `step` that generated code calls. The constructors always fail (and
//! nothing else can make one: the types are uninhabited), so `step_trapezoid` panics with
//! a message that names the feature, while the rest of the model works as usual.
//!
//! They are reachable only through `__private`, for generated code; the public
//! `integrate` module has no trapezoidal rule without the feature.

use std::fmt;

use crate::integrate::Inputs;
use crate::{Csr, Model};

/// Why a stand-in cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unavailable;

impl fmt::Display for Unavailable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "step_trapezoid needs the `implicit` feature of the `cellarray` runtime, which this build leaves out",
        )
    }
}

impl std::error::Error for Unavailable {}

/// No value of this type exists.
#[derive(Debug)]
enum Never {}

/// Stands in for the linear trapezoidal rule.
#[derive(Debug)]
pub struct Trapezoid(Never);

impl Trapezoid {
    pub fn from_matrices(_a: &Csr, _b: &Csr, _h: f64) -> Result<Trapezoid, Unavailable> {
        Err(Unavailable)
    }

    pub fn step(&mut self, _inputs: &mut dyn Inputs, _t: f64, _x: &mut [f64]) {
        match self.0 {}
    }
}

/// Stands in for the Newton form of the trapezoidal rule.
#[derive(Debug)]
pub struct NewtonTrapezoid(Never);

impl NewtonTrapezoid {
    pub fn new(_model: &dyn Model) -> Result<NewtonTrapezoid, Unavailable> {
        Err(Unavailable)
    }

    pub fn step(
        &mut self,
        _model: &mut dyn Model,
        _inputs: &mut dyn Inputs,
        _t: f64,
        _h: f64,
        _x: &mut [f64],
    ) -> Result<(), Unavailable> {
        match self.0 {}
    }
}
