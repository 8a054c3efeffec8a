//! `cellarray`: the runtime that generated models and the `cellc` CLI share.
//!
//! - [`Model`]: what any model offers (sizes, names, derivatives, outputs, initial state).
//! - [`SparseModel`]: a model built from a stamped [`StateSpace`] (sparse A/B/C/D plus
//!   interpreted nonlinear kernels), allocation-free after construction.
//! - [`integrate`]: fixed-step RK4, adaptive Dormand–Prince 5(4) with dense output, and the
//!   implicit trapezoidal rule for stiff linear models.
//! - [`signal`]: input signals (step, ramp, pulse, sine, SMA sigmoid, CSV table, broadcast).
//! - [`simulate`]: run a model over time with signals, recording samples.
//! - [`mc`]: morphological computation MC_W, MC_A from trajectories (binning, kNN).
//!
//! The runtime knows nothing of the compiler; the model format comes from
//! `cellarray-kernel`.

pub mod analysis;
pub mod csr;
pub mod delay;
pub mod integrate;
pub mod mc;
pub mod model;
pub mod signal;
pub mod simulate;
pub mod sparse_lu;
pub mod sparse_model;

pub use cellarray_kernel::StateSpace;
pub use csr::Csr;
pub use model::Model;
pub use sparse_model::SparseModel;

/// Embed a `.cell` model at compile time:
/// `cellarray::cellarray!(file = "models/bench.cell", model = "Bench");` (the path relative
/// to the crate's `Cargo.toml`) or `cellarray::cellarray!(source = r#"…"#, model = "Thesis6");`,
/// optionally `strategy = "inline" | "csr"`. Expands to the same code as
/// `cellc emit --target rust`: a struct named after the model with `new`, `set_input`,
/// typed `set_<input>`, `output`, `output_<name>`, `step_rk4`, `step_trapezoid` (linear
/// models) and the [`Model`] trait. Model errors are compile errors that point at the model.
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
    pub use crate::integrate::{Inputs, NewtonTrapezoid, Trapezoid};
    pub use crate::model::Model;
    pub use cellarray_macros::cellarray_impl;
}
