//! An array's connection graph and control wiring as the static analysis reads it
//! ([`Layout`]), and what is left of it when cells break ([`SubArray`]). The compiler builds
//! both from its IR; the runtime's analysis computes with them.

/// An array's connection graph and control wiring, 0-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Number of masses; mass 0 is the left end, mass `masses − 1` the right end.
    pub masses: usize,
    /// Left mass of each cell.
    pub left: Vec<usize>,
    /// Right mass of each cell.
    pub right: Vec<usize>,
    /// For each control input (in input order): the cells it drives.
    pub control_cells: Vec<Vec<usize>>,
    /// Optional: a kind per cell, empty if unknown. A kind stands for the cell's equations
    /// (the compiler's cell variant) and for how its private controls (those that drive it
    /// alone) reach it: their inputs and gains. Two cells of one kind between the same
    /// masses with the same shared controls (those that drive several cells) are
    /// interchangeable, so a break search tries only one of them.
    pub cell_kind: Vec<usize>,
}

impl Layout {
    pub fn cells(&self) -> usize {
        self.left.len()
    }

    /// One cell between the two ends, driven by nothing.
    pub fn lone_cell() -> Layout {
        Layout {
            masses: 2,
            left: vec![0],
            right: vec![1],
            control_cells: vec![],
            cell_kind: vec![],
        }
    }
}

/// What is left of an array when some cells break.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SubArray {
    /// Original index of each kept cell, in order.
    pub cells: Vec<usize>,
    /// Original index of each kept mass, in the new order: the left end first, the right
    /// end last.
    pub masses: Vec<usize>,
    /// The kept cells and masses renumbered; `control_cells` lists new cell indices (a
    /// control whose cells all broke keeps an empty list, so control indices are unchanged).
    pub layout: Layout,
}
