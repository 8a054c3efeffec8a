//! The array as a graph (masses = vertices, cells = edges): structural checks, the minimum
//! cell loss to uncontrollability (MCLU, by max-flow/min-cut with unit capacities) and the
//! sub-array that is left when cells break (cells left dangling carry nothing and go too).

use std::collections::VecDeque;

use super::{AnalysisError, Layout};

/// Ends connected, every mass joined (through cells, either way) to an end.
pub fn check(layout: &Layout) -> Result<(), AnalysisError> {
    let m = layout.masses;
    if m < 2 {
        return Err(AnalysisError::EndsNotConnected);
    }
    let adj = adjacency(layout, None);
    let seen = |start: usize| {
        let mut seen = vec![false; m];
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(a) = stack.pop() {
            for &(b, _) in &adj[a] {
                if !seen[b] {
                    seen[b] = true;
                    stack.push(b);
                }
            }
        }
        seen
    };
    let from_left = seen(0);
    if !from_left[m - 1] {
        return Err(AnalysisError::EndsNotConnected);
    }
    if let Some(mass) = (1..m - 1).find(|&k| !from_left[k]) {
        return Err(AnalysisError::FloatingMass { mass });
    }
    Ok(())
}

/// Undirected adjacency: for each mass, (other mass, cell); `removed` cells left out.
fn adjacency(layout: &Layout, removed: Option<&[bool]>) -> Vec<Vec<(usize, usize)>> {
    let mut adj = vec![Vec::new(); layout.masses];
    for n in 0..layout.cells() {
        if removed.is_some_and(|r| r[n]) {
            continue;
        }
        let (a, b) = (layout.left[n], layout.right[n]);
        adj[a].push((b, n));
        adj[b].push((a, n));
    }
    adj
}

/// MCLU: the fewest cells whose break leaves no chain of cells between the two ends — the
/// edge connectivity of the ends, as the maximum flow with unit capacity per cell
/// (Edmonds–Karp: one breadth-first augmenting path per unit, O(MCLU · cells)).
pub fn mclu(layout: &Layout) -> usize {
    let (s, t) = (0, layout.masses.saturating_sub(1));
    if layout.masses < 2 {
        return 0;
    }
    let adj = adjacency(layout, None);
    // flow[n] ∈ {−1, 0, 1}: units through cell n from left to right mass
    let mut flow = vec![0i8; layout.cells()];
    let mut total = 0;
    let mut prev: Vec<Option<(usize, usize)>> = vec![None; layout.masses];
    let mut queue = VecDeque::new();
    loop {
        prev.iter_mut().for_each(|p| *p = None);
        prev[s] = Some((s, usize::MAX));
        queue.clear();
        queue.push_back(s);
        while let Some(a) = queue.pop_front() {
            if a == t {
                break;
            }
            for &(b, n) in &adj[a] {
                // residual capacity from a to b through cell n
                let dir: i8 = if layout.left[n] == a { 1 } else { -1 };
                if prev[b].is_none() && flow[n] != dir {
                    prev[b] = Some((a, n));
                    queue.push_back(b);
                }
            }
        }
        if prev[t].is_none() {
            return total;
        }
        let mut b = t;
        while b != s {
            let (a, n) = prev[b].expect("on the path");
            flow[n] += if layout.left[n] == a { 1 } else { -1 };
            b = a;
        }
        total += 1;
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

/// Break the cells marked in `broken`; then drop every cell that no longer lies on a
/// left-to-right chain from the left end to the right end (it dangles, carrying nothing).
/// `None` when the ends are no longer connected.
pub fn prune(layout: &Layout, broken: &[bool]) -> Option<SubArray> {
    let m = layout.masses;
    let n = layout.cells();
    let reach = |forward: bool| {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); m];
        for c in (0..n).filter(|&c| !broken[c]) {
            let (a, b) = (layout.left[c], layout.right[c]);
            if forward {
                adj[a].push(b);
            } else {
                adj[b].push(a);
            }
        }
        let start = if forward { 0 } else { m - 1 };
        let mut seen = vec![false; m];
        seen[start] = true;
        let mut stack = vec![start];
        while let Some(a) = stack.pop() {
            for &b in &adj[a] {
                if !seen[b] {
                    seen[b] = true;
                    stack.push(b);
                }
            }
        }
        seen
    };
    let fwd = reach(true);
    if !fwd[m - 1] {
        return None;
    }
    let bwd = reach(false);
    let cells: Vec<usize> = (0..n)
        .filter(|&c| !broken[c] && fwd[layout.left[c]] && bwd[layout.right[c]])
        .collect();
    let mut used = vec![false; m];
    for &c in &cells {
        used[layout.left[c]] = true;
        used[layout.right[c]] = true;
    }
    let masses: Vec<usize> = (0..m).filter(|&k| used[k]).collect();
    let mut new_mass = vec![usize::MAX; m];
    for (i, &k) in masses.iter().enumerate() {
        new_mass[k] = i;
    }
    let mut new_cell = vec![usize::MAX; n];
    for (i, &c) in cells.iter().enumerate() {
        new_cell[c] = i;
    }
    Some(SubArray {
        layout: Layout {
            masses: masses.len(),
            left: cells.iter().map(|&c| new_mass[layout.left[c]]).collect(),
            right: cells.iter().map(|&c| new_mass[layout.right[c]]).collect(),
            control_cells: layout
                .control_cells
                .iter()
                .map(|cs| {
                    cs.iter()
                        .filter(|&&c| new_cell[c] != usize::MAX)
                        .map(|&c| new_cell[c])
                        .collect()
                })
                .collect(),
            cell_kind: if layout.cell_kind.is_empty() {
                Vec::new()
            } else {
                cells.iter().map(|&c| layout.cell_kind[c]).collect()
            },
        },
        cells,
        masses,
    })
}
