//! `cellarray`: the runtime that generated models and the `cellc` CLI share.
//!
//! For now it holds nothing but the crate itself; integrators, signals and analysis arrive
//! with the simulation work. It never depends on the compiler crate.
