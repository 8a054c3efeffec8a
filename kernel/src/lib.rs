//! `cellarray-kernel`: the model format shared by the compiler (`cellc`) and the runtime
//! (`cellarray`), so that neither depends on the other.
//!
//! [`StateSpace`] is a stamped model: names, sparse A/B/C/D ([`Sparse`]), the initial state
//! and the nonlinear remainders as [`Tape`]s with per-cell bindings; [`symbols`] numbers a
//! cell's local symbols.

pub mod files;
pub mod func;
pub mod layout;
pub mod linearize;
pub mod mechanism;
pub mod model;
pub mod sparse;
pub mod steady;
pub mod symbols;
pub mod tape;
pub mod union_find;
pub mod words;

pub use func::{powf, CmpOp, Func};
pub use layout::{Layout, SubArray};
pub use linearize::{LinearizeError, Linearized, RemainderJacobians};
pub use mechanism::{AuxInfo, MechLayout, Mechanism, NotPositiveDefinite};
pub use model::{
    CellInfo, NodeInfo, Nonlinear, ParamTape, RemainderInstance, Slot, Source, StateSpace,
    Structure, Target, VariantInfo,
};
pub use sparse::Sparse;
pub use steady::SteadyError;
pub use symbols::{Local, LocalSymbols};
pub use tape::{Op, Tape, TapeJacobian};
pub use union_find::UnionFind;
pub use words::{agree, number, plural, suggest};
