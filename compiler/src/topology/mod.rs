//! Topology: which mass each cell connects, as incidence data, and its checks.
//!
//! [`Topology`] stores, per cell, its left and right mass (0-based; mass 0 is the left end,
//! the last mass the right end). The thesis's incidence matrices `G` (M×N, mass at the left of
//! a cell) and `H` (N×M, mass at the right) are views of it. [`fingerprint`] converts to and
//! from the layered fingerprint form.

pub mod canon;
pub mod enumerate;
pub mod fingerprint;
pub mod similarity;
pub mod subarray;

pub use fingerprint::{Fingerprint, FpEntryRef, FpError, FpMass, Layered};

/// An array's connection graph: `left[n]`, `right[n]` are the masses of cell `n`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Topology {
    pub masses: usize,
    pub left: Vec<usize>,
    pub right: Vec<usize>,
}

/// A structural defect of a topology (0-based indices).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TopologyError {
    /// Fewer than two masses: there are no distinct ends.
    TooFewMasses,
    /// A cell whose two ends are the same mass.
    SelfLoop { cell: usize },
    /// A mass no cell touches.
    Unconnected { mass: usize },
    /// A mass that lies on no left-to-right path from the left end to the right end.
    OffPath { mass: usize },
}

impl Topology {
    pub fn cells(&self) -> usize {
        self.left.len()
    }
    pub fn left_end(&self) -> usize {
        0
    }
    pub fn right_end(&self) -> usize {
        self.masses.saturating_sub(1)
    }

    /// `G` (M×N): `G[m][n] = 1` iff mass m is at the left of cell n (thesis eq 4).
    pub fn g(&self) -> Vec<Vec<u8>> {
        let mut g = vec![vec![0u8; self.cells()]; self.masses];
        for (n, &m) in self.left.iter().enumerate() {
            g[m][n] = 1;
        }
        g
    }

    /// `H` (N×M): `H[n][m] = 1` iff mass m is at the right of cell n (thesis eq 4).
    pub fn h(&self) -> Vec<Vec<u8>> {
        let mut h = vec![vec![0u8; self.masses]; self.cells()];
        for (n, &m) in self.right.iter().enumerate() {
            h[n][m] = 1;
        }
        h
    }

    /// Every structural defect, in mass/cell order.
    pub fn validate(&self) -> Vec<TopologyError> {
        let mut errs = Vec::new();
        if self.masses < 2 {
            errs.push(TopologyError::TooFewMasses);
            return errs;
        }
        for n in 0..self.cells() {
            if self.left[n] == self.right[n] {
                errs.push(TopologyError::SelfLoop { cell: n });
            }
        }
        let mut degree = vec![0usize; self.masses];
        for n in 0..self.cells() {
            degree[self.left[n]] += 1;
            degree[self.right[n]] += 1;
        }
        let forward = self.reach(self.left_end(), true);
        let backward = self.reach(self.right_end(), false);
        for m in 0..self.masses {
            if degree[m] == 0 {
                errs.push(TopologyError::Unconnected { mass: m });
            } else if !(forward[m] && backward[m]) {
                errs.push(TopologyError::OffPath { mass: m });
            }
        }
        errs
    }

    /// Masses reachable from `start` following cells left→right (`forward`) or right→left.
    fn reach(&self, start: usize, forward: bool) -> Vec<bool> {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); self.masses];
        for n in 0..self.cells() {
            let (a, b) = (self.left[n], self.right[n]);
            if forward {
                adj[a].push(b);
            } else {
                adj[b].push(a);
            }
        }
        let mut seen = vec![false; self.masses];
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(m) = stack.pop() {
            for &k in &adj[m] {
                if !seen[k] {
                    seen[k] = true;
                    stack.push(k);
                }
            }
        }
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dangling_and_unconnected_masses() {
        // 1 -> 2 -> 4 is the path; mass 3 hangs off mass 2; mass 5 touches nothing... but the
        // right end must be the last mass, so put the unconnected one in the middle.
        let t = Topology {
            masses: 5,
            left: vec![0, 1, 1],
            right: vec![1, 4, 2],
        };
        let e = t.validate();
        assert_eq!(
            e,
            vec![
                TopologyError::OffPath { mass: 2 },
                TopologyError::Unconnected { mass: 3 }
            ]
        );
    }
}
