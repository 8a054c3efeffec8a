//! The array as a graph (masses = vertices, cells = edges): structural checks, the minimum
//! cell loss to uncontrollability (MCLU, by max-flow/min-cut with unit capacities) and the
//! sub-array that is left when cells break (cells left dangling carry nothing and go too).

use super::{AnalysisError, Layout, SubArray};

/// Ends connected, every mass joined (through cells, either way) to an end.
pub fn check(layout: &Layout) -> Result<(), AnalysisError> {
    GraphScratch::default().check(layout.masses, &layout.left, &layout.right)
}

/// MCLU: the fewest cells whose break leaves no chain of cells between the two ends — the
/// edge connectivity of the ends, as the maximum flow with unit capacity per cell (Dinic's
/// algorithm, see [`GraphScratch::mclu`]).
pub fn mclu(layout: &Layout) -> usize {
    GraphScratch::default().mclu(layout.masses, &layout.left, &layout.right)
}

/// The buffers of [`check`] and [`mclu`], reused: once grown to the largest array, the
/// searches allocate nothing.
#[derive(Clone, Debug, Default)]
pub struct GraphScratch {
    /// Undirected adjacency in compressed rows: for each mass, (other mass, cell).
    start: Vec<usize>,
    adj: Vec<(usize, usize)>,
    seen: Vec<bool>,
    stack: Vec<usize>,
    /// flow[n] ∈ {−1, 0, 1}: units through cell n from its left to its right mass.
    flow: Vec<i8>,
    prev: Vec<(usize, usize)>,
    queue: Vec<usize>,
}

impl GraphScratch {
    fn build(&mut self, masses: usize, left: &[usize], right: &[usize]) {
        self.start.clear();
        self.start.resize(masses + 1, 0);
        for (&a, &b) in left.iter().zip(right) {
            self.start[a + 1] += 1;
            self.start[b + 1] += 1;
        }
        for k in 0..masses {
            self.start[k + 1] += self.start[k];
        }
        self.adj.clear();
        self.adj.resize(2 * left.len(), (0, 0));
        // fill with `stack` as the cursor per mass
        self.stack.clear();
        self.stack.extend_from_slice(&self.start[..masses]);
        for (n, (&a, &b)) in left.iter().zip(right).enumerate() {
            self.adj[self.stack[a]] = (b, n);
            self.stack[a] += 1;
            self.adj[self.stack[b]] = (a, n);
            self.stack[b] += 1;
        }
    }

    /// See [`check`]; the array is given by its masses and each cell's left and right mass.
    pub fn check(
        &mut self,
        masses: usize,
        left: &[usize],
        right: &[usize],
    ) -> Result<(), AnalysisError> {
        if masses < 2 || left.iter().chain(right).any(|&k| k >= masses) {
            return Err(AnalysisError::EndsNotConnected);
        }
        self.build(masses, left, right);
        self.seen.clear();
        self.seen.resize(masses, false);
        self.stack.clear();
        self.stack.push(0);
        self.seen[0] = true;
        while let Some(a) = self.stack.pop() {
            for &(b, _) in &self.adj[self.start[a]..self.start[a + 1]] {
                if !self.seen[b] {
                    self.seen[b] = true;
                    self.stack.push(b);
                }
            }
        }
        if !self.seen[masses - 1] {
            return Err(AnalysisError::EndsNotConnected);
        }
        if let Some(mass) = (1..masses - 1).find(|&k| !self.seen[k]) {
            return Err(AnalysisError::FloatingMass { mass });
        }
        Ok(())
    }

    /// See [`mclu`]. Dinic's algorithm: a breadth-first search levels the masses by their
    /// distance from the left end in the residual graph, then a depth-first search (with a
    /// cursor per mass, iterative) pushes unit flows along level-increasing paths until none
    /// is left; repeat until the right end is out of reach. With unit capacities that is
    /// O(cells · √cells), and one phase (O(cells)) for cells in parallel.
    pub fn mclu(&mut self, masses: usize, left: &[usize], right: &[usize]) -> usize {
        if masses < 2 {
            return 0;
        }
        let (s, t) = (0, masses - 1);
        self.build(masses, left, right);
        self.flow.clear();
        self.flow.resize(left.len(), 0);
        let mut total = 0;
        // the direction of cell n seen from mass a: +1 left to right
        let dir = |n: usize, a: usize| -> i8 {
            if left[n] == a {
                1
            } else {
                -1
            }
        };
        loop {
            // levels (in `prev[.].0`; usize::MAX: unreached or a dead end)
            self.prev.clear();
            self.prev.resize(masses, (usize::MAX, 0));
            self.prev[s].0 = 0;
            self.queue.clear();
            self.queue.push(s);
            let mut head = 0;
            while head < self.queue.len() {
                let a = self.queue[head];
                head += 1;
                for &(b, n) in &self.adj[self.start[a]..self.start[a + 1]] {
                    if self.prev[b].0 == usize::MAX && self.flow[n] != dir(n, a) {
                        self.prev[b].0 = self.prev[a].0 + 1;
                        self.queue.push(b);
                    }
                }
            }
            if self.prev[t].0 == usize::MAX {
                return total;
            }
            // the cursor of each mass: the next arc to try (in `prev[.].1`)
            for a in 0..masses {
                self.prev[a].1 = self.start[a];
            }
            // the path from s: masses in `stack`, cells in `queue`
            self.stack.clear();
            self.stack.push(s);
            self.queue.clear();
            while let Some(&a) = self.stack.last() {
                if a == t {
                    for (k, &n) in self.queue.iter().enumerate() {
                        self.flow[n] += dir(n, self.stack[k]);
                    }
                    total += 1;
                    self.stack.truncate(1);
                    self.queue.clear();
                    continue;
                }
                let level = self.prev[a].0;
                let mut next = None;
                while self.prev[a].1 < self.start[a + 1] {
                    let (b, n) = self.adj[self.prev[a].1];
                    if self.flow[n] != dir(n, a) && self.prev[b].0 == level + 1 {
                        next = Some((b, n));
                        break;
                    }
                    self.prev[a].1 += 1;
                }
                match next {
                    Some((b, n)) => {
                        self.stack.push(b);
                        self.queue.push(n);
                    }
                    None => {
                        // a dead end for this phase
                        self.prev[a].0 = usize::MAX;
                        self.stack.pop();
                        self.queue.pop();
                        match self.stack.last() {
                            Some(&p) => self.prev[p].1 += 1,
                            None => break,
                        }
                    }
                }
            }
        }
    }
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
