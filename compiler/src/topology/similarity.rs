//! How alike two arrays are: the thesis's similarity distance (§2.5.2; docs/method.md §6).
//!
//! Similar arrays "share common sub-array roots", and "the minimum number of steps (cell/mass
//! addition and mirror transforms) required to move from the root to each full array
//! provides a numerical similarity comparison". This module makes that exact:
//!
//! - a **root** of an array is a valid array made of some of its cells and the masses they
//!   touch: one of them no cell of the root enters (its left end), one no cell of it leaves
//!   (its right end), every one on a path between them. Its ends need not be the array's:
//!   the thesis's mass addition puts the new mass "as the first mass in the array", so an
//!   added mass may become an end (one cell is a root of every array);
//! - a **step** is one of the thesis's transforms: adding a mass (an empty row of G and column
//!   of H, eq 9's first step), adding a cell between two masses (a column of G and a row of
//!   H, eq 9), or mirroring a sub-array with one mass on each side ([`super::subarray`],
//!   eq 8; the whole array is one);
//! - the steps from a root to an array are its additions followed by its mirrors: the root
//!   grows into the array with some sub-arrays turned end for end, which are then turned
//!   back. A mirror in the middle of the additions is not counted as a shortcut;
//! - the **distance** d(A, B) is the least total number of steps from a common root to A and
//!   to B. Identical arrays are at 0 and mirror images at 1 (the root is A itself).
//!
//! For one array X, every array X' its mirrors reach (its *mirror orbit*, found breadth
//! first) and every root R of each X' give the cost `mirrors(X → X') + |X'| − |R|` of
//! reaching X from R, where |·| counts cells and masses; [`Roots`] keeps, per class of
//! identical roots (canonical certificate), the least of them. Then d(A, B) is the least sum
//! over the roots the two share: a maximum common sub-array problem solved exactly by
//! listing all 2^N cell sets, so arrays are limited to [`MAX_CELLS`] cells.

use std::collections::{HashMap, VecDeque};

use super::canon::{self, Certificate};
use super::subarray;
use super::{Topology, TopologyError};

/// The most cells an array may have for an exact distance (2^16 cell sets per array of its
/// mirror orbit).
pub const MAX_CELLS: usize = 16;

/// Why an array cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SimilarityError {
    /// More than [`MAX_CELLS`] cells.
    TooLarge { cells: usize },
    /// Not a valid array (its first defect).
    Invalid(TopologyError),
}

impl std::fmt::Display for SimilarityError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimilarityError::TooLarge { cells } => write!(
                f,
                "it has {cells} cells: the exact distance lists every set of cells, so it \
                 takes arrays of at most {MAX_CELLS} cells"
            ),
            SimilarityError::Invalid(e) => write!(f, "it is not a valid array: {e:?}"),
        }
    }
}

impl std::error::Error for SimilarityError {}

/// One step from a root towards an array (0-based, in the array's numbering).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    /// A new mass, not yet joined to anything.
    AddMass { mass: usize },
    /// A new cell from mass `left` to mass `right`.
    AddCell {
        cell: usize,
        left: usize,
        right: usize,
    },
    /// The sub-array of these cells turned end for end between masses `left` and `right`.
    Mirror {
        cells: Vec<usize>,
        left: usize,
        right: usize,
    },
}

/// The way from the common root to one array.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Route {
    /// The array with its mirrors undone: the root grown by the additions.
    pub grown: Topology,
    /// The cells of `grown` that are the root.
    pub root_cells: Vec<usize>,
    /// Additions, then mirrors; applied in order to the root they give the array.
    pub steps: Vec<Step>,
}

/// The distance of two arrays, the best common root and the steps from it to each.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Similarity {
    pub distance: usize,
    /// The root in its canonical numbering.
    pub root: Topology,
    pub a: Route,
    pub b: Route,
}

/// An array's mirror orbit and its roots, each with its least cost: what a distance needs of
/// one side, computed once when one array is compared with many.
#[derive(Clone, Debug)]
pub struct Roots {
    /// The mirror orbit: each array, and the sub-arrays mirrored to reach it from the first
    /// (the array itself), in order.
    orbit: Vec<(Topology, Vec<Vec<usize>>)>,
    /// Per class of roots: the least cost, the orbit member and the root's cells as a mask.
    best: HashMap<Certificate, (usize, usize, u64)>,
}

/// The size that additions change: cells plus masses.
fn size(t: &Topology) -> usize {
    t.cells() + t.masses
}

impl Roots {
    /// The orbit and roots of `t` (a valid array of at most [`MAX_CELLS`] cells).
    pub fn new(t: &Topology) -> Result<Roots, SimilarityError> {
        if t.cells() > MAX_CELLS {
            return Err(SimilarityError::TooLarge { cells: t.cells() });
        }
        if let Some(e) = t.validate().into_iter().next() {
            return Err(SimilarityError::Invalid(e));
        }
        let orbit = mirror_orbit(t);
        let mut best: HashMap<Certificate, (usize, usize, u64)> = HashMap::new();
        for (i, (x, path)) in orbit.iter().enumerate() {
            for mask in 1u64..(1u64 << x.cells()) {
                let Some(root) = root_of(x, mask) else {
                    continue;
                };
                let cost = path.len() + size(x) - size(&root);
                let cert = canon::certificate(&root);
                match best.get(&cert) {
                    Some(&(c, _, _)) if c <= cost => {}
                    _ => {
                        best.insert(cert, (cost, i, mask));
                    }
                }
            }
        }
        Ok(Roots { orbit, best })
    }

    /// The arrays the mirrors of the array reach (itself first), identical ones once.
    pub fn orbit(&self) -> impl Iterator<Item = &Topology> {
        self.orbit.iter().map(|(t, _)| t)
    }

    /// The steps from this array to the root class `cert` are at least this many.
    pub fn cost(&self, cert: &Certificate) -> Option<usize> {
        self.best.get(cert).map(|b| b.0)
    }

    /// The route from the root in orbit member `i`, cells `mask`, to the array.
    fn route(&self, i: usize, mask: u64) -> Route {
        let (grown, path) = &self.orbit[i];
        let in_root = |c: usize| mask >> c & 1 == 1;
        let mut touched = vec![false; grown.masses];
        for c in (0..grown.cells()).filter(|&c| in_root(c)) {
            touched[grown.left[c]] = true;
            touched[grown.right[c]] = true;
        }
        let mut steps: Vec<Step> = (0..grown.masses)
            .filter(|&m| !touched[m])
            .map(|mass| Step::AddMass { mass })
            .collect();
        steps.extend(
            (0..grown.cells())
                .filter(|&c| !in_root(c))
                .map(|cell| Step::AddCell {
                    cell,
                    left: grown.left[cell],
                    right: grown.right[cell],
                }),
        );
        let mut at = grown.clone();
        for cells in path.iter().rev() {
            let s = subarray::sub_array(&at, cells).expect("a mirrored sub-array stays one");
            steps.push(Step::Mirror {
                cells: cells.clone(),
                left: s.left,
                right: s.right,
            });
            at = subarray::mirror_sub(&at, &s);
        }
        Route {
            grown: grown.clone(),
            root_cells: (0..grown.cells()).filter(|&c| in_root(c)).collect(),
            steps,
        }
    }
}

/// The best common root of two arrays: its class and the sum of the costs, least sum first,
/// then the smallest certificate.
fn best_common<'r>(a: &'r Roots, b: &Roots) -> Option<(&'r Certificate, usize)> {
    let mut best: Option<(&Certificate, usize)> = None;
    for (cert, &(ca, _, _)) in &a.best {
        let Some(cb) = b.cost(cert) else {
            continue;
        };
        let d = ca + cb;
        if best.is_none_or(|(bc, bd)| (d, cert) < (bd, bc)) {
            best = Some((cert, d));
        }
    }
    best
}

/// The distance of two arrays whose roots are known.
pub fn distance_between(a: &Roots, b: &Roots) -> usize {
    best_common(a, b).map_or(usize::MAX, |(_, d)| d)
}

/// The distance of `t` to the array whose roots are `near` (`enumerate --near`, Python's
/// `topology_table(near=…)`); `None` when `t` cannot be compared (more than
/// [`MAX_CELLS`] cells).
pub fn distance_to(near: &Roots, t: &Topology) -> Option<usize> {
    Roots::new(t).ok().map(|r| distance_between(near, &r))
}

/// The distance of A and B, the best common root and the steps from it to each. The error
/// says which array (`true`: A) cannot be compared and why.
pub fn similarity(a: &Topology, b: &Topology) -> Result<Similarity, (bool, SimilarityError)> {
    let ra = Roots::new(a).map_err(|e| (true, e))?;
    let rb = Roots::new(b).map_err(|e| (false, e))?;
    Ok(similarity_of(&ra, &rb))
}

/// [`similarity`] of arrays whose roots are known. Two arrays always share a root: one cell.
pub fn similarity_of(ra: &Roots, rb: &Roots) -> Similarity {
    let (cert, distance) = best_common(ra, rb).expect("one cell is a root of every array");
    let (_, ia, ma) = ra.best[cert];
    let (_, ib, mb) = rb.best[cert];
    Similarity {
        distance,
        root: cert.topology(),
        a: ra.route(ia, ma),
        b: rb.route(ib, mb),
    }
}

/// The root of `x` made of the cells in `mask`, renumbered with its left end first and its
/// right end last, if it is a valid array: one mass that no cell of it enters (its left
/// end), one that no cell of it leaves (its right end), every mass on a path between them.
/// Its ends need not be `x`'s: a mass added later may become an end.
pub fn root_of(x: &Topology, mask: u64) -> Option<Topology> {
    let mut ins = vec![0u32; x.masses];
    let mut outs = vec![0u32; x.masses];
    for c in (0..x.cells()).filter(|&c| mask >> c & 1 == 1) {
        outs[x.left[c]] += 1;
        ins[x.right[c]] += 1;
    }
    let touched = |m: usize| ins[m] + outs[m] > 0;
    let mut sources = (0..x.masses).filter(|&m| touched(m) && ins[m] == 0);
    let mut sinks = (0..x.masses).filter(|&m| touched(m) && outs[m] == 0);
    let (Some(first), None, Some(last), None) =
        (sources.next(), sources.next(), sinks.next(), sinks.next())
    else {
        return None;
    };
    let inner: Vec<usize> = (0..x.masses)
        .filter(|&m| touched(m) && m != first && m != last)
        .collect();
    let number = |m: usize| {
        if m == first {
            0
        } else if m == last {
            inner.len() + 1
        } else {
            1 + inner.binary_search(&m).unwrap_or(0)
        }
    };
    let cells: Vec<usize> = (0..x.cells()).filter(|&c| mask >> c & 1 == 1).collect();
    let root = Topology {
        masses: inner.len() + 2,
        left: cells.iter().map(|&c| number(x.left[c])).collect(),
        right: cells.iter().map(|&c| number(x.right[c])).collect(),
    };
    root.validate().is_empty().then_some(root)
}

/// Breadth first over sub-array mirrors from `t`: every class reached once, with the mirrors
/// (cell sets) that reach it.
fn mirror_orbit(t: &Topology) -> Vec<(Topology, Vec<Vec<usize>>)> {
    let mut seen = std::collections::HashSet::new();
    seen.insert(canon::certificate(t));
    let mut orbit = vec![(t.clone(), Vec::new())];
    let mut queue = VecDeque::from([0usize]);
    while let Some(i) = queue.pop_front() {
        let (x, path) = orbit[i].clone();
        for s in subarray::sub_arrays(&x) {
            let y = subarray::mirror_sub(&x, &s);
            if seen.insert(canon::certificate(&y)) {
                let mut p = path.clone();
                p.push(s.cells.clone());
                orbit.push((y, p));
                queue.push_back(orbit.len() - 1);
            }
        }
    }
    orbit
}

/// Apply `route`'s steps to its root: the array they reach (for checking a route).
pub fn replay(route: &Route) -> Topology {
    let mut t = route.grown.clone();
    for step in &route.steps {
        if let Step::Mirror { cells, .. } = step {
            let s = subarray::sub_array(&t, cells).expect("a route's mirror is a sub-array");
            t = subarray::mirror_sub(&t, &s);
        }
    }
    t
}

/// Why two arrays' cells make a distance meaningless: it counts cells, so both arrays must be
/// of one and the same cell type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CellTypeMismatch {
    /// Array A (`true`) or B has cells of two types: `cell` (0-based) is `other`, its first
    /// cell `first`.
    Mixed {
        a: bool,
        cell: usize,
        first: String,
        other: String,
    },
    /// A's cells are of one type, B's of another.
    Differ { a: String, b: String },
}

impl std::fmt::Display for CellTypeMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CellTypeMismatch::Mixed {
                a,
                cell,
                first,
                other,
            } => write!(
                f,
                "array {} mixes cell types: cell 1 is `{first}` but cell {} is `{other}`; the distance counts cells and masses, so it compares arrays of one cell type",
                if *a { "A" } else { "B" },
                cell + 1
            ),
            CellTypeMismatch::Differ { a, b } => write!(
                f,
                "the arrays have different cell types: A's cells are `{a}`, B's are `{b}`; the distance counts cells and masses, so it compares arrays of one cell type"
            ),
        }
    }
}

impl std::error::Error for CellTypeMismatch {}

/// Check that both arrays' cells (their types by name, per cell) are of one type.
pub fn same_cell_type(a: &[&str], b: &[&str]) -> Result<(), CellTypeMismatch> {
    for (is_a, types) in [(true, a), (false, b)] {
        if let Some(cell) = types.iter().position(|t| *t != types[0]) {
            return Err(CellTypeMismatch::Mixed {
                a: is_a,
                cell,
                first: types[0].to_string(),
                other: types[cell].to_string(),
            });
        }
    }
    match (a.first(), b.first()) {
        (Some(x), Some(y)) if x != y => Err(CellTypeMismatch::Differ {
            a: x.to_string(),
            b: y.to_string(),
        }),
        _ => Ok(()),
    }
}

impl Step {
    /// The step in words, masses and cells 1-based: `add mass 3`, `add cell 4 from mass 1 to
    /// mass 3`, `mirror cells 2, 3 between masses 1 and 4`.
    pub fn describe(&self) -> String {
        match self {
            Step::AddMass { mass } => format!("add mass {}", mass + 1),
            Step::AddCell { cell, left, right } => format!(
                "add cell {} from mass {} to mass {}",
                cell + 1,
                left + 1,
                right + 1
            ),
            Step::Mirror { cells, left, right } => format!(
                "mirror cells {} between masses {} and {}",
                one_based(cells),
                left + 1,
                right + 1
            ),
        }
    }
}

/// `1, 2, 5`: 0-based numbers written 1-based.
pub fn one_based(v: &[usize]) -> String {
    v.iter()
        .map(|c| (c + 1).to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// An array as text: its fingerprint when layered (the form `enumerate` lists), else its
/// canonical certificate `M:l>r,…`.
pub fn array_text(t: &Topology) -> String {
    match super::Fingerprint::from_topology(t) {
        Some(l) => canon::tidy(&l.fingerprint).to_string(),
        None => canon::certificate(t).to_string(),
    }
}

impl Similarity {
    /// The JSON that `cellc similarity --format json` prints and Python reads: `distance`,
    /// `root` (its fingerprint or certificate), and per array `a`, `b`: `root_cells`
    /// (1-based cells of `grown`, the array with its mirrors undone), `grown`, `steps`.
    pub fn to_json(&self) -> serde_json::Value {
        let route = |r: &Route| {
            serde_json::json!({
                "grown": array_text(&r.grown),
                "root_cells": r.root_cells.iter().map(|c| c + 1).collect::<Vec<_>>(),
                "steps": r.steps.iter().map(Step::describe).collect::<Vec<_>>(),
            })
        };
        serde_json::json!({
            "distance": self.distance,
            "root": array_text(&self.root),
            "a": route(&self.a),
            "b": route(&self.b),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::Fingerprint;

    fn fp(text: &str) -> Topology {
        let (_, r) = crate::fingerprint_str("<fp>", text);
        r.expect("a fingerprint").to_topology()
    }

    #[test]
    fn identical_mirror_and_grown() {
        let a = fp("[# | 3 | 1 ; 2 | 1 | #]");
        let s = similarity(&a, &fp("[# | 1 | 3 ; 1 | 2 | #]")).unwrap();
        assert_eq!(s.distance, 1);
        assert_eq!(s.a.steps, vec![]);
        assert!(matches!(s.b.steps[..], [Step::Mirror { .. }]));
        assert_eq!(similarity(&a, &a).unwrap().distance, 0);
        // one cell to two in series: a mass and a cell
        let s = similarity(&fp("[# | 1 ; 1 | #]"), &fp("[# | 1 | 1 ; 1 | 1 | #]")).unwrap();
        assert_eq!(s.distance, 2);
        for (route, t) in [
            (&s.a, fp("[# | 1 ; 1 | #]")),
            (&s.b, fp("[# | 1 | 1 ; 1 | 1 | #]")),
        ] {
            assert!(matches!(
                canon::same(&replay(route), &t),
                canon::Same::Identical(_)
            ));
        }
        let _ = Fingerprint::from_topology(&s.root);
    }
}
