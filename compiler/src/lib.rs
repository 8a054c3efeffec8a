//! `cellc`: the cellarray model compiler as a library.
//!
//! Data flows one way: text → [`syntax`] (pest parse tree → AST with spans) → [`sema`]
//! (name resolution and checks) → [`ir`] (cell types as equations, arrays as topologies)
//! with [`topology`] holding incidence matrices and fingerprints. Problems at any stage are
//! [`diagnostics::Diagnostic`]s, rendered in one place. The CLI and the proc macro call the
//! same entry points in [`driver`]; `cellc emit` and `cellarray!` run the same pipeline,
//! [`driver::emit`]. [`ide`] answers an editor's questions (the language server `cellc lsp`).
//!
//! Feature `fmu` (on by default): the FMI 2.0 source FMU writer ([`codegen::fmu`]) and the
//! zip it needs. The `cellarray!` macro builds this crate without it.

pub mod codegen;
pub mod diagnostics;
pub mod driver;
pub mod ide;
/// The one opener and writer of a user's files (re-exported for the front ends).
pub use cellarray_kernel::files;
pub mod ir;
pub mod sema;
pub mod stamp;
pub mod symbolic;
pub mod syntax;
pub use syntax::ast;
pub mod topology;
pub mod transform;

pub use driver::{
    compile_file, compile_file_with, compile_str, compile_str_in, fingerprint_str, Compilation,
    CompileOptions,
};
