//! Syntax: the `.cell` grammar (`compiler/grammar/cell.pest`), its AST, and the parser between them.
//!
//! [`parser`] holds the entry points; `grammar` is the pest parser derived from the
//! grammar, `lower` turns pest's tree into the AST, `errors` words syntax errors, `recover`
//! parses a broken file item by item, and `limits` and the item cutter read the text
//! through the one scanner, `scan`; `format` lays text out canonically (`cellc fmt`) from
//! the same scanner's tokens, after `parser` says the text parses. Imports run one way: `parser` uses the others, and they
//! use only `grammar`, `ast` and `scan`.

pub mod ast;
mod errors;
pub mod format;
mod grammar;
mod limits;
mod lower;
pub mod parser;
mod recover;
mod scan;

pub use format::{format_source, FormatError};
pub use parser::{parse_cell_ref, parse_file, parse_fingerprint};
