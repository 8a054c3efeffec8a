//! Studies of a model that need both the compiler and the runtime: they compile or transform
//! in the IR (`cellc`), stamp, and hand the stamped structure to `cellarray`.

pub mod analysis;
pub mod moment_arms;
pub mod similarity;
pub mod sweep;
