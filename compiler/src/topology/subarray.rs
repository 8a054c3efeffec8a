//! Sub-arrays and the sub-array mirror (thesis §2.5.2.1, eq 8; docs/method.md §6).
//!
//! A *sub-array* of an array is a set S of its cells that is an array of its own between two
//! of the array's masses: its *left side* P and its *right side* Q. Every other mass S
//! touches (its inner masses) is touched by cells of S only and is not an end of the array;
//! cells of S only leave P and only enter Q; and S, with P as its left end and Q as its right
//! end, is a valid array (every mass on a path from P to Q). The whole array is a sub-array
//! (P, Q its ends); so is one cell, or cells in parallel.
//!
//! The thesis allows several masses on either side "so long as the number … on either side
//! are consistent", but which left mass trades places with which right mass is then a matter
//! of the numbering; this project mirrors sub-arrays with one mass on each side (the case the
//! thesis says keeps the static properties) and names the masses of a side with several.
//!
//! The *sub-array mirror* turns S end for end between P and Q: the block of G and H that holds
//! S is mirrored and transposed (eq 8), i.e. S's inner masses are read in reverse and each of
//! its cells swaps its left and right masses, while P stays on the left, Q on the right and
//! the rest of the array is untouched. Cell numbers and the set of mass numbers are kept,
//! so mirroring the same cells again gives the array back.

use super::{canon, Topology};

/// A checked sub-array: its cells (sorted, 0-based), its sides and its inner masses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SubArray {
    pub cells: Vec<usize>,
    /// P: the one mass on its left side.
    pub left: usize,
    /// Q: the one mass on its right side.
    pub right: usize,
    /// The masses only S touches, ascending.
    pub inner: Vec<usize>,
}

/// Why a set of cells is not a sub-array (0-based cells and masses).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SubArrayError {
    /// No cells given.
    Empty,
    /// A cell number the array does not have.
    NoSuchCell { cell: usize, cells: usize },
    /// A cell given twice.
    Repeated { cell: usize },
    /// A mass the set's cells both enter and leave that a cell outside the set (or the
    /// array's outside, for an end) also meets: the set does not hold all of what is there.
    Shared { mass: usize, outside: Option<usize> },
    /// More than one mass on one side.
    Sides { left: bool, masses: Vec<usize> },
    /// A mass of the set that lies on no path from its left side to its right side.
    NotAnArray { mass: usize },
}

impl std::fmt::Display for SubArrayError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |v: &[usize]| {
            v.iter()
                .map(|m| (m + 1).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            SubArrayError::Empty => f.write_str("no cells given: a sub-array has at least one"),
            SubArrayError::NoSuchCell { cell, cells } => {
                write!(
                    f,
                    "there is no cell {}: the array has cells 1 to {cells}",
                    cell + 1
                )
            }
            SubArrayError::Repeated { cell } => write!(f, "cell {} is given twice", cell + 1),
            SubArrayError::Shared {
                mass,
                outside: Some(c),
            } => write!(
                f,
                "mass {} is inside the set (its cells enter and leave it) but cell {} \
                 outside the set also meets it",
                mass + 1,
                c + 1
            ),
            SubArrayError::Shared {
                mass,
                outside: None,
            } => write!(
                f,
                "mass {} is an end of the array, so it cannot be inside the set \
                 (the set's cells enter and leave it)",
                mass + 1
            ),
            SubArrayError::Sides { left, masses } => write!(
                f,
                "the set meets the rest of the array at {} masses on its {} side ({}): \
                 only a sub-array with one mass on each side can be mirrored",
                masses.len(),
                if *left { "left" } else { "right" },
                list(masses)
            ),
            SubArrayError::NotAnArray { mass } => write!(
                f,
                "mass {} of the set lies on no path of the set's cells from its left side \
                 to its right side",
                mass + 1
            ),
        }
    }
}

impl std::error::Error for SubArrayError {}

impl SubArray {
    /// The sub-array on its own: P is mass 0, the inner masses 1…k in order, Q mass k + 1;
    /// its cells in the order of [`SubArray::cells`].
    pub fn topology(&self, t: &Topology) -> Topology {
        let local = |m: usize| {
            if m == self.left {
                0
            } else if m == self.right {
                self.inner.len() + 1
            } else {
                1 + self.inner.binary_search(&m).unwrap_or(0)
            }
        };
        Topology {
            masses: self.inner.len() + 2,
            left: self.cells.iter().map(|&n| local(t.left[n])).collect(),
            right: self.cells.iter().map(|&n| local(t.right[n])).collect(),
        }
    }

    /// The array mass of the sub-array's local mass `j` (the inverse of the numbering of
    /// [`SubArray::topology`]).
    fn global(&self, j: usize) -> usize {
        if j == 0 {
            self.left
        } else if j == self.inner.len() + 1 {
            self.right
        } else {
            self.inner[j - 1]
        }
    }
}

/// Check that `cells` (0-based, any order) are a sub-array of `t` with one mass on each side.
pub fn sub_array(t: &Topology, cells: &[usize]) -> Result<SubArray, SubArrayError> {
    if cells.is_empty() {
        return Err(SubArrayError::Empty);
    }
    let mut inside = vec![false; t.cells()];
    for &c in cells {
        if c >= t.cells() {
            return Err(SubArrayError::NoSuchCell {
                cell: c,
                cells: t.cells(),
            });
        }
        if std::mem::replace(&mut inside[c], true) {
            return Err(SubArrayError::Repeated { cell: c });
        }
    }
    let mut ins = vec![0usize; t.masses];
    let mut outs = vec![0usize; t.masses];
    let mut outside: Vec<Option<usize>> = vec![None; t.masses];
    let mut touched = vec![false; t.masses];
    for (n, &is_in) in inside.iter().enumerate() {
        let (l, r) = (t.left[n], t.right[n]);
        if is_in {
            outs[l] += 1;
            ins[r] += 1;
            touched[l] = true;
            touched[r] = true;
        } else {
            outside[l].get_or_insert(n);
            outside[r].get_or_insert(n);
        }
    }
    let (mut lefts, mut rights, mut inner) = (Vec::new(), Vec::new(), Vec::new());
    for m in (0..t.masses).filter(|&m| touched[m]) {
        let boundary = outside[m].is_some() || m == t.left_end() || m == t.right_end();
        match (boundary, ins[m] > 0, outs[m] > 0) {
            (false, _, _) => inner.push(m),
            (true, true, true) => {
                return Err(SubArrayError::Shared {
                    mass: m,
                    outside: outside[m],
                })
            }
            (true, false, _) => lefts.push(m),
            (true, _, false) => rights.push(m),
        }
    }
    for (left, side) in [(true, &lefts), (false, &rights)] {
        if side.len() != 1 {
            return Err(SubArrayError::Sides {
                left,
                masses: side.clone(),
            });
        }
    }
    let mut sorted = cells.to_vec();
    sorted.sort_unstable();
    let s = SubArray {
        cells: sorted,
        left: lefts[0],
        right: rights[0],
        inner,
    };
    if let Some(e) = s.topology(t).validate().into_iter().next() {
        // a valid array's inner masses all have cells in and out, so only paths can fail
        let mass = match e {
            super::TopologyError::OffPath { mass } | super::TopologyError::Unconnected { mass } => {
                s.global(mass)
            }
            _ => s.left,
        };
        return Err(SubArrayError::NotAnArray { mass });
    }
    Ok(s)
}

/// `t` with the sub-array `s` turned end for end between its sides (eq 8). Cells keep their
/// numbers; cells outside `s` are unchanged.
pub fn mirror_sub(t: &Topology, s: &SubArray) -> Topology {
    let m = canon::mirror(&s.topology(t));
    let mut out = t.clone();
    for (i, &n) in s.cells.iter().enumerate() {
        out.left[n] = s.global(m.left[i]);
        out.right[n] = s.global(m.right[i]);
    }
    out
}

/// Every sub-array of `t` with one mass on each side, as sorted cell sets, by increasing
/// bitmask of cells (`t` has at most 63 cells; the search visits all 2^N sets, so callers keep
/// N small).
pub fn sub_arrays(t: &Topology) -> Vec<SubArray> {
    let n = t.cells();
    assert!(n < 64, "sub_arrays enumerates subsets of at most 63 cells");
    let mut found = Vec::new();
    let mut cells = Vec::with_capacity(n);
    for mask in 1u64..(1u64 << n) {
        cells.clear();
        cells.extend((0..n).filter(|&c| mask >> c & 1 == 1));
        if let Ok(s) = sub_array(t, &cells) {
            found.push(s);
        }
    }
    found
}

/// A cell of a list and the byte range of the text that named it.
pub type NamedCell = (usize, std::ops::Range<usize>);

/// A list of cells as a user writes it, `2, 3, 5..7` (1-based; `a..b` takes a to b): the
/// 0-based cells, each with the byte range of the text that named it; an error is a message
/// and the byte offset it is about.
pub fn parse_cell_set(text: &str) -> Result<Vec<NamedCell>, (String, usize)> {
    let mut cells = Vec::new();
    let mut at = 0;
    for part in text.split(',') {
        let lead = part.len() - part.trim_start().len();
        let item = part.trim();
        let span = at + lead..at + lead + item.len();
        let number = |s: &str, off: usize| -> Result<usize, (String, usize)> {
            match s.trim().parse::<usize>() {
                Ok(n) if n >= 1 => Ok(n - 1),
                Ok(_) => Err(("cells are numbered from 1".to_string(), off)),
                Err(_) => Err((
                    format!(
                        "`{}` is not a cell number (write cells as `2, 3, 5..7`)",
                        s.trim()
                    ),
                    off,
                )),
            }
        };
        match item.split_once("..") {
            Some((a, b)) => {
                let lo = number(a, span.start)?;
                let hi = number(b, span.start + a.len() + 2)?;
                if hi < lo {
                    return Err((format!("the range `{item}` is empty"), span.start));
                }
                cells.extend((lo..=hi).map(|c| (c, span.clone())));
            }
            None => cells.push((number(item, span.start)?, span.clone())),
        }
        at += part.len() + 1;
    }
    Ok(cells)
}

/// The first of `cells` that meets the mass an error is about (for pointing at it), else the
/// first cell.
pub fn blamed_cell(t: &Topology, cells: &[usize], e: &SubArrayError) -> Option<usize> {
    let mass = match e {
        SubArrayError::Shared { mass, .. } | SubArrayError::NotAnArray { mass } => Some(*mass),
        SubArrayError::Sides { masses, .. } => masses.get(1).copied(),
        SubArrayError::NoSuchCell { cell, .. } | SubArrayError::Repeated { cell } => {
            return cells.iter().position(|c| c == cell).map(|_| *cell)
        }
        SubArrayError::Empty => None,
    };
    let meets = |c: &&usize| {
        mass.is_some_and(|m| t.left.get(**c) == Some(&m) || t.right.get(**c) == Some(&m))
    };
    cells.iter().find(meets).or(cells.first()).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(masses: usize, cells: &[(usize, usize)]) -> Topology {
        Topology {
            masses,
            left: cells.iter().map(|c| c.0).collect(),
            right: cells.iter().map(|c| c.1).collect(),
        }
    }

    #[test]
    fn mirroring_a_module_between_two_masses() {
        // the chain 0→1→3 in parallel with two cells 0→2 and one 2→3; mirror the block
        // 0⇉2→3, which becomes 0→2⇉3
        let a = t(4, &[(0, 1), (1, 3), (0, 2), (0, 2), (2, 3)]);
        let s = sub_array(&a, &[4, 2, 3]).unwrap();
        assert_eq!((s.left, s.right, s.inner.clone()), (0, 3, vec![2]));
        let m = mirror_sub(&a, &s);
        assert_eq!(m, t(4, &[(0, 1), (1, 3), (2, 3), (2, 3), (0, 2)]));
        assert_eq!(mirror_sub(&m, &sub_array(&m, &[2, 3, 4]).unwrap()), a);
        // here the block is the only asymmetric part, so the result is the whole mirror image
        assert!(matches!(canon::same(&a, &m), canon::Same::Mirror(_)));
        assert!(m.validate().is_empty());
    }

    #[test]
    fn the_reasons_a_set_is_refused() {
        let a = t(4, &[(0, 1), (1, 2), (2, 3), (1, 3)]);
        // mass 2 (0-based 1) is inside {0, 1} but cell 3 leaves it
        assert_eq!(
            sub_array(&a, &[0, 1]),
            Err(SubArrayError::Shared {
                mass: 1,
                outside: Some(3)
            })
        );
        assert!(matches!(
            sub_array(&a, &[1, 3]),
            Err(SubArrayError::Sides { left: false, .. })
        ));
        assert_eq!(sub_array(&a, &[]), Err(SubArrayError::Empty));
        assert_eq!(
            sub_array(&a, &[1, 1]),
            Err(SubArrayError::Repeated { cell: 1 })
        );
        assert!(sub_array(&a, &[1, 2, 3]).is_ok());
    }
}
