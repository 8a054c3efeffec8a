//! Sparse LU (faer) of a square matrix, factored once and then solved in place with a
//! preallocated workspace, so that each solve allocates nothing.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par};

pub struct SparseLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    stack: MemBuffer,
}

impl SparseLu {
    /// Factor the n×n matrix given by triplets (duplicates summed); `None` when singular.
    pub fn new(n: usize, entries: Vec<(usize, usize, f64)>) -> Option<SparseLu> {
        let t: Vec<Triplet<usize, usize, f64>> = entries
            .into_iter()
            .map(|(i, j, v)| Triplet::new(i, j, v))
            .collect();
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).ok()?;
        let symbolic = factorize_symbolic_lu(m.symbolic(), Default::default()).ok()?;
        let mut numeric = NumericLu::<usize, f64>::new();
        let mut buf = MemBuffer::new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        );
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                m.as_ref(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .ok()?;
        let stack = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Some(SparseLu {
            symbolic,
            numeric,
            stack,
        })
    }

    /// Overwrite `b` with the solution of `M x = b`.
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = b.len();
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        // SAFETY: `numeric` is the output of `symbolic.factorize_numeric_lu` (see `new`).
        let lu = unsafe { LuRef::new_unchecked(&self.symbolic, &self.numeric) };
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.stack));
    }
}
