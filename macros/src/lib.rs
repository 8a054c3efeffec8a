//! `cellarray-macros`: the `cellarray!` proc macro, a thin shell over the `cellc` library.
//!
//! Empty until code generation lands; it exists so the workspace has its final shape.
