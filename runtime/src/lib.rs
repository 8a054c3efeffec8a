//! `cellarray`: the runtime that generated models and the `cellc` CLI share.
//!
//! - [`Model`]: what any model offers (sizes, names, derivatives, outputs, initial state).
//! - [`SparseModel`]: a model built from a stamped [`StateSpace`] (sparse A/B/C/D plus
//!   the nonlinear remainders, their tapes interpreted), allocation-free after construction.
//! - [`integrate`]: fixed-step RK4, adaptive Dormand–Prince 5(4) with dense output, and the
//!   implicit trapezoidal rule for stiff linear models.
//! - [`signal`]: input signals (step, ramp, pulse, sine, SMA sigmoid, CSV table, broadcast).
//! - [`simulate`]: run a model over time with signals, recording samples.
//! - [`mc`]: morphological computation MC_W, MC_A from trajectories (binning, kNN).
//! - [`start`]: a run's initial state from named values (checked), the posture JSON of
//!   `cellc trim` and `--final-state`, and the joint-limit watch every front end reports.
//!
//! The runtime knows nothing of the compiler; the model format comes from
//! `cellarray-kernel`.
//!
//! # Features
//!
//! All are on by default. A crate that only embeds models takes
//! `cellarray = { version = "…", default-features = false, features = ["macros"] }`: the
//! macro, [`Model`], [`SparseModel`], [`Csr`], the delay lines, RK4 and Dormand–Prince, the
//! signals — without faer or rayon in its build (the macro's compiler runs at build time
//! only and leaves out its FMU writer and zip).
//!
//! - `macros`: the [`cellarray!`] macro (`cellarray-macros`, and through it the `cellc`
//!   compiler as a build-time dependency).
//! - `implicit`: the implicit trapezoidal rule for linear models and its Newton form for
//!   nonlinear ones ([`integrate::Trapezoid`], [`integrate::NewtonTrapezoid`]),
//!   [`simulate`] (whose methods include the trapezoidal rule), and the sparse LU they
//!   factor with ([`sparse_lu`], faer).
//! - `analysis`: [`analysis`], static, stochastic and robustness analysis of bare arrays
//!   (its own LU; no dependencies).
//! - `mc`: [`mc`], morphological computation (rayon).
//!
//! Generated code compiles with or without `implicit`: a generated model always has
//! `step_trapezoid`, and without the feature the types it names are stand-ins whose
//! constructors fail, so that calling `step_trapezoid` panics with a message naming the
//! feature (`RK4` and everything else work as usual). The generated text is the same
//! either way, so `cellc emit --target rust` output does not depend on how the runtime is
//! built.

#[cfg(feature = "analysis")]
pub mod analysis;
pub mod csr;
pub mod delay;
pub mod integrate;
#[cfg(feature = "mc")]
pub mod mc;
#[cfg(feature = "implicit")]
pub mod method;
pub mod model;
pub mod signal;
#[cfg(feature = "implicit")]
pub mod simulate;
#[cfg(feature = "implicit")]
pub mod sparse_lu;
pub mod sparse_model;
pub mod start;
#[cfg(not(feature = "implicit"))]
mod without_implicit;

pub use cellarray_kernel::files;
pub use cellarray_kernel::StateSpace;
pub use csr::Csr;
pub use model::Model;
pub use sparse_model::SparseModel;

/// What [`Model::explain_non_finite`] names as the culprit when a model's mechanism (its mass
/// matrix or its geometry), not a cell equation, cannot be evaluated.
pub const MECHANISM: &str = "the mechanism";

/// Embed a `.cell` model at compile time:
/// `cellarray::cellarray!(file = "models/bench.cell", model = "Bench");` (the path relative
/// to the crate's `Cargo.toml`) or `cellarray::cellarray!(source = r#"…"#, model = "Thesis6");`,
/// optionally `strategy = "inline" | "csr"`. Expands to the same code as
/// `cellc emit --target rust`: a struct named after the model with `new`, `set_input`,
/// typed `set_<input>`, `output`, `output_<name>`, `step_rk4`, `step_trapezoid` (linear
/// models) and the [`Model`] trait. Model errors are compile errors that point at the model.
#[cfg(feature = "macros")]
#[macro_export]
macro_rules! cellarray {
    ($($args:tt)*) => {
        $crate::__private::cellarray_impl!($crate; $($args)*);
    };
}

/// What generated code names, by absolute path (`::cellarray::__private::…`), so that it
/// compiles under `#![no_implicit_prelude]` and whatever the user calls this crate.
#[doc(hidden)]
pub mod __private {
    pub use crate::csr::Csr;
    pub use crate::delay::DelayLines;
    pub use crate::integrate::Inputs;
    #[cfg(feature = "implicit")]
    pub use crate::integrate::{NewtonTrapezoid, Trapezoid};
    pub use crate::model::Model;
    #[cfg(not(feature = "implicit"))]
    pub use crate::without_implicit::{NewtonTrapezoid, Trapezoid};
    pub use cellarray_kernel::mechanism::cholesky_solve;
    #[cfg(feature = "macros")]
    pub use cellarray_macros::cellarray_impl;
}
