//! Compressed sparse row matrices: the runtime's form of A, B, C, D.

use cellarray_kernel::Sparse;

#[derive(Clone, Debug, PartialEq)]
pub struct Csr {
    pub rows: usize,
    pub cols: usize,
    pub indptr: Vec<usize>,
    pub indices: Vec<usize>,
    pub values: Vec<f64>,
}

impl Csr {
    /// From sorted coordinate entries.
    pub fn from_sparse(s: &Sparse) -> Csr {
        let mut indptr = vec![0usize; s.rows + 1];
        for &(i, _, _) in &s.entries {
            indptr[i + 1] += 1;
        }
        for i in 0..s.rows {
            indptr[i + 1] += indptr[i];
        }
        Csr {
            rows: s.rows,
            cols: s.cols,
            indptr,
            indices: s.entries.iter().map(|e| e.1).collect(),
            values: s.entries.iter().map(|e| e.2).collect(),
        }
    }

    /// From `(row, col, value)` triplets sorted by row then column (as stamping writes them).
    pub fn from_triplets(rows: usize, cols: usize, t: &[(usize, usize, f64)]) -> Csr {
        Csr::from_sparse(&Sparse {
            rows,
            cols,
            entries: t.to_vec(),
        })
    }

    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// `y = M x` (overwrites `y`).
    #[inline]
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (yi, w) in y.iter_mut().zip(self.indptr.windows(2)) {
            *yi = self.row_dot(w[0], w[1], x);
        }
    }

    /// `y += M x`.
    #[inline]
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for (yi, w) in y.iter_mut().zip(self.indptr.windows(2)) {
            *yi += self.row_dot(w[0], w[1], x);
        }
    }

    /// Σ values[k]·x[indices[k]] over one row, in storage order (so results match the
    /// generated code's straight-line sums exactly).
    #[inline]
    fn row_dot(&self, a: usize, b: usize, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (v, &j) in self.values[a..b].iter().zip(&self.indices[a..b]) {
            s += v * x[j];
        }
        s
    }

    /// Coordinate entries (row, col, value).
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.rows).flat_map(move |i| {
            (self.indptr[i]..self.indptr[i + 1]).map(move |k| (i, self.indices[k], self.values[k]))
        })
    }
}
