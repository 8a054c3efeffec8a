//! A sparse LU with partial pivoting whose every buffer lives in the struct, for the static
//! solves of the analysis: left-looking, one sparse triangular solve per column over the
//! columns' reach (Gilbert–Peierls, as in CSparse's `cs_lu`), with a preference for the
//! diagonal pivot (threshold 0.1) so that the natural order — each cell's own states first,
//! then the masses in array order — eliminates a cell's states locally and leaves the
//! banded mass Laplacian.
//!
//! Rows can be equilibrated first ([`Lu::equilibrate_rows`]).
//!
//! The matrix is given as triplets (duplicates summed). `clear`, `push`, `factor` and the
//! solves reuse their buffers: once a matrix of a given size and fill has been factored,
//! factoring and solving another no larger allocates nothing.
//!
//! Why not the faer LU of [`crate::sparse_lu`]: the analysis refactors a new matrix for
//! every topology of an enumeration and every broken-cell variant, and needs that to
//! allocate nothing and to keep the diagonal pivots of the natural order (faer's LU
//! allocates per factorisation and picks its own order); and the `analysis` feature must
//! not pull faer into a build that only analyses.

/// Marks "no pivot yet" in `pinv`.
const NONE: usize = usize::MAX;

/// Diagonal preference: the diagonal is the pivot if it is at least this fraction of the
/// largest candidate.
const DIAGONAL_TOLERANCE: f64 = 0.1;

/// A pivot smaller than this fraction of its column's largest entry counts as zero.
const SINGULAR: f64 = 1e-13;

#[derive(Clone, Debug, Default)]
pub struct Lu {
    n: usize,
    triplets: Vec<(usize, usize, f64)>,
    row_scale: Vec<f64>,
    // A in compressed columns, duplicates summed
    ap: Vec<usize>,
    ai: Vec<usize>,
    ax: Vec<f64>,
    // L (unit lower; pivot row first in each column) and U (diagonal last in each column)
    lp: Vec<usize>,
    li: Vec<usize>,
    lx: Vec<f64>,
    up: Vec<usize>,
    ui: Vec<usize>,
    ux: Vec<f64>,
    /// Row i of A is row `pinv[i]` of `L U`.
    pinv: Vec<usize>,
    // scratch
    x: Vec<f64>,
    xi: Vec<usize>,
    mark: Vec<u32>,
    stamp: u32,
    tmp: Vec<f64>,
}

impl Lu {
    pub fn new() -> Lu {
        Lu::default()
    }

    /// Start a new n×n matrix.
    pub fn clear(&mut self, n: usize) {
        self.n = n;
        self.triplets.clear();
    }

    /// Add `v` at (row `i`, column `j`).
    pub fn push(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(i < self.n && j < self.n);
        self.triplets.push((i, j, v));
    }

    /// Scale every row to a largest entry of magnitude 1 (so that the diagonal preference
    /// picks each cell's own state equation, whatever the units of the equations). The
    /// factors are in [`Lu::row_scale`]; scale the right-hand sides' rows by them too.
    pub fn equilibrate_rows(&mut self) {
        self.row_scale.clear();
        self.row_scale.resize(self.n, 0.0);
        for &(i, _, v) in &self.triplets {
            self.row_scale[i] = self.row_scale[i].max(v.abs());
        }
        for r in &mut self.row_scale {
            *r = if *r > 0.0 && r.is_finite() {
                1.0 / *r
            } else {
                1.0
            };
        }
        for t in &mut self.triplets {
            t.2 *= self.row_scale[t.0];
        }
    }

    /// The factors of the last [`Lu::equilibrate_rows`].
    pub fn row_scale(&self) -> &[f64] {
        &self.row_scale
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    fn compress(&mut self) {
        let n = self.n;
        self.ap.clear();
        self.ap.resize(n + 1, 0);
        for &(_, j, _) in &self.triplets {
            self.ap[j + 1] += 1;
        }
        for j in 0..n {
            self.ap[j + 1] += self.ap[j];
        }
        let nz = self.triplets.len();
        self.ai.clear();
        self.ai.resize(nz, 0);
        self.ax.clear();
        self.ax.resize(nz, 0.0);
        // next free slot per column: reuse `xi` as the cursor
        self.xi.clear();
        self.xi.extend_from_slice(&self.ap[..n]);
        for &(i, j, v) in &self.triplets {
            let p = self.xi[j];
            self.ai[p] = i;
            self.ax[p] = v;
            self.xi[j] += 1;
        }
        // sum duplicates in place: `mark_pos[i]` = position of row i in the current column
        self.xi.clear();
        self.xi.resize(n, NONE);
        let mut w = 0;
        let mut start = 0;
        for j in 0..n {
            let col_start = w;
            for p in start..self.ap[j + 1] {
                let i = self.ai[p];
                let q = self.xi[i];
                if q != NONE && q >= col_start {
                    self.ax[q] += self.ax[p];
                } else {
                    self.xi[i] = w;
                    self.ai[w] = i;
                    self.ax[w] = self.ax[p];
                    w += 1;
                }
            }
            start = self.ap[j + 1];
            self.ap[j + 1] = w;
        }
        self.ai.truncate(w);
        self.ax.truncate(w);
    }

    fn next_stamp(&mut self) {
        if self.stamp == u32::MAX {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 0;
        }
        self.stamp += 1;
    }

    /// Factor the matrix pushed since [`Lu::clear`]. `Err(j)`: column j (an unknown) has no
    /// usable pivot — the matrix is singular there.
    pub fn factor(&mut self) -> Result<(), usize> {
        self.compress();
        let n = self.n;
        self.lp.clear();
        self.li.clear();
        self.lx.clear();
        self.up.clear();
        self.ui.clear();
        self.ux.clear();
        self.pinv.clear();
        self.pinv.resize(n, NONE);
        self.x.clear();
        self.x.resize(n, 0.0);
        self.xi.clear();
        self.xi.resize(2 * n, 0);
        if self.mark.len() < n {
            self.mark.clear();
            self.mark.resize(n, 0);
            self.stamp = 0;
        }
        for k in 0..n {
            self.lp.push(self.li.len());
            self.up.push(self.ui.len());
            self.next_stamp();
            let top = self.reach(k);
            // x = L \ A(:, k) over the reach
            for p in top..n {
                self.x[self.xi[p]] = 0.0;
            }
            let mut scale = 0.0f64;
            for p in self.ap[k]..self.ap[k + 1] {
                self.x[self.ai[p]] = self.ax[p];
                scale = scale.max(self.ax[p].abs());
            }
            for px in top..n {
                let j = self.xi[px];
                let jj = self.pinv[j];
                if jj == NONE {
                    continue;
                }
                let xj = self.x[j];
                for p in self.lp[jj] + 1..self.lp[jj + 1] {
                    self.x[self.li[p]] -= self.lx[p] * xj;
                }
            }
            // pivot: the largest candidate, or the diagonal when close enough
            let mut ipiv = NONE;
            let mut a = -1.0f64;
            for px in top..n {
                let i = self.xi[px];
                if self.pinv[i] == NONE {
                    let t = self.x[i].abs();
                    if t > a {
                        a = t;
                        ipiv = i;
                    }
                } else {
                    self.ui.push(self.pinv[i]);
                    self.ux.push(self.x[i]);
                }
            }
            if ipiv == NONE || a.is_nan() || a <= SINGULAR * scale || !a.is_finite() {
                return Err(k);
            }
            if self.pinv[k] == NONE && self.x[k].abs() >= a * DIAGONAL_TOLERANCE {
                ipiv = k;
            }
            let pivot = self.x[ipiv];
            self.ui.push(k);
            self.ux.push(pivot);
            self.pinv[ipiv] = k;
            self.li.push(ipiv);
            self.lx.push(1.0);
            for px in top..n {
                let i = self.xi[px];
                if self.pinv[i] == NONE {
                    self.li.push(i);
                    self.lx.push(self.x[i] / pivot);
                }
                self.x[i] = 0.0;
            }
        }
        self.lp.push(self.li.len());
        self.up.push(self.ui.len());
        for p in 0..self.li.len() {
            self.li[p] = self.pinv[self.li[p]];
        }
        Ok(())
    }

    /// The rows reachable from column k of A through the columns of L done so far, in
    /// topological order in `xi[top..n]` (depth-first search with an explicit stack in
    /// `xi[0..]` and resume points in `xi[n..2n]`).
    fn reach(&mut self, k: usize) -> usize {
        let n = self.n;
        let mut top = n;
        for p in self.ap[k]..self.ap[k + 1] {
            let i = self.ai[p];
            if self.mark[i] == self.stamp {
                continue;
            }
            // depth-first search from i
            let mut head = 0usize;
            self.xi[0] = i;
            loop {
                let j = self.xi[head];
                let jj = self.pinv[j];
                if self.mark[j] != self.stamp {
                    self.mark[j] = self.stamp;
                    self.xi[n + head] = if jj == NONE { 0 } else { self.lp[jj] };
                }
                let end = if jj == NONE { 0 } else { self.lp[jj + 1] };
                let mut done = true;
                let mut q = self.xi[n + head];
                while q < end {
                    let r = self.li[q];
                    q += 1;
                    if self.mark[r] != self.stamp {
                        self.xi[n + head] = q;
                        head += 1;
                        self.xi[head] = r;
                        done = false;
                        break;
                    }
                }
                if done {
                    top -= 1;
                    self.xi[top] = j;
                    if head == 0 {
                        break;
                    }
                    head -= 1;
                }
            }
        }
        top
    }

    /// Overwrite `b` with the solution of `A x = b` (after a successful [`Lu::factor`]).
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        self.tmp.clear();
        self.tmp.resize(n, 0.0);
        for (i, &bi) in b.iter().enumerate() {
            self.tmp[self.pinv[i]] = bi;
        }
        for k in 0..n {
            let xk = self.tmp[k];
            for p in self.lp[k] + 1..self.lp[k + 1] {
                self.tmp[self.li[p]] -= self.lx[p] * xk;
            }
        }
        for k in (0..n).rev() {
            let d = self.up[k + 1] - 1;
            self.tmp[k] /= self.ux[d];
            let xk = self.tmp[k];
            for p in self.up[k]..d {
                self.tmp[self.ui[p]] -= self.ux[p] * xk;
            }
        }
        b.copy_from_slice(&self.tmp);
    }

    /// Overwrite `b` with the solution of `Aᵀ x = b`.
    pub fn solve_transpose(&mut self, b: &mut [f64]) {
        let n = self.n;
        // Aᵀ = Uᵀ Lᵀ P: Uᵀ y = b, Lᵀ z = y, x = Pᵀ z
        for k in 0..n {
            let d = self.up[k + 1] - 1;
            let mut s = b[k];
            for p in self.up[k]..d {
                s -= self.ux[p] * b[self.ui[p]];
            }
            b[k] = s / self.ux[d];
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            for p in self.lp[k] + 1..self.lp[k + 1] {
                s -= self.lx[p] * b[self.li[p]];
            }
            b[k] = s;
        }
        self.tmp.clear();
        self.tmp.extend_from_slice(b);
        for (i, bi) in b.iter_mut().enumerate() {
            *bi = self.tmp[self.pinv[i]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in [0, 1).
    fn rng(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn dense_mul(n: usize, t: &[(usize, usize, f64)], x: &[f64], transpose: bool) -> Vec<f64> {
        let mut y = vec![0.0; n];
        for &(i, j, v) in t {
            if transpose {
                y[j] += v * x[i];
            } else {
                y[i] += v * x[j];
            }
        }
        y
    }

    #[test]
    fn solves_random_sparse_systems_both_ways_and_reuses_buffers() {
        let mut seed = 7u64;
        let mut lu = Lu::new();
        for trial in 0..200 {
            let n = 1 + trial % 17;
            let mut t = Vec::new();
            for i in 0..n {
                // a weak diagonal (zero for some rows) forces off-diagonal pivots
                if trial % 3 != 0 || i % 2 == 0 {
                    t.push((i, i, rng(&mut seed) - 0.5));
                }
                for _ in 0..3 {
                    let j = (rng(&mut seed) * n as f64) as usize;
                    t.push((i, j, 2.0 * rng(&mut seed) - 1.0));
                }
                // duplicates
                t.push((i, (i + 1) % n, 1.0));
                t.push((i, (i + 1) % n, 0.5));
            }
            lu.clear(n);
            for &(i, j, v) in &t {
                lu.push(i, j, v);
            }
            if lu.factor().is_err() {
                continue;
            }
            let x: Vec<f64> = (0..n).map(|k| k as f64 - 3.0).collect();
            for transpose in [false, true] {
                let b = dense_mul(n, &t, &x, transpose);
                let mut sol = b.clone();
                if transpose {
                    lu.solve_transpose(&mut sol);
                } else {
                    lu.solve(&mut sol);
                }
                // the residual of a backward-stable solve is tiny even when A is
                // ill-conditioned; a wrong factor or permutation gives O(1)
                let r = dense_mul(n, &t, &sol, transpose);
                let size = sol.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                let err = r
                    .iter()
                    .zip(&b)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    err < 1e-9 * size,
                    "trial {trial} n {n} transpose {transpose}: {err}"
                );
            }
        }
    }

    #[test]
    fn names_the_column_of_a_singular_matrix() {
        let mut lu = Lu::new();
        lu.clear(3);
        // column 1 is twice column 0
        for (i, j, v) in [
            (0, 0, 1.0),
            (1, 0, 2.0),
            (0, 1, 2.0),
            (1, 1, 4.0),
            (2, 2, 1.0),
        ] {
            lu.push(i, j, v);
        }
        assert_eq!(lu.factor(), Err(1));
        lu.clear(2);
        lu.push(0, 0, 1.0);
        assert_eq!(lu.factor(), Err(1), "an empty column");
    }
}
