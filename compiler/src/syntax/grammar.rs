//! The pest parser derived from `compiler/grammar/cell.pest`: [`CellParser`] and its
//! [`Rule`]s, which the parser, the lowering, the error wording and the recovery all read
//! (kept apart from them so that none of those imports another for the grammar).

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/cell.pest"]
pub(super) struct CellParser;
