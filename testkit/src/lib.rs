//! Helpers shared by the tests and benchmarks of several workspace crates; a dev-dependency
//! only, never published. A helper that one crate's tests use stays in that crate's `tests/`
//! folder instead.
//!
//! - [`format`]: the formatter's promises (idempotent, same equations) on one text.
//! - [`golden`]: the one golden-file harness (compare, show a diff, `UPDATE_GOLDEN=1`
//!   rewrites).
//! - [`csv`]: reading the CSV files that `cellc simulate`, SciPy scripts and fmpy write.
//! - [`alloc`]: a counting global allocator for the allocation-free tests.
//! - [`bench_model`]: the N-cell array the benchmarks share.
//! - [`fmu_calls`]: the C harness of FMI 2.0 calls on a generated FMU (misuse, and random
//!   sequences against the standard's state tables), for the FMU tests and the fuzzer.
//! - [`arm`]: a two-link arm with elements along a path and on its coordinates (a
//!   mechanism built as IR), for the code generators' and the runtime's tests.
#![allow(clippy::disallowed_methods)] // test helpers read and write fixtures

pub mod alloc;
pub mod arm;
pub mod bench_model;
pub mod csv;
pub mod fmu_calls;
pub mod format;
pub mod golden;
