//! Syntax: the `.cell` grammar (`grammar/cell.pest`), its AST, and the parser between them.

pub mod ast;
pub mod parser;

pub use parser::{parse_file, parse_fingerprint};
