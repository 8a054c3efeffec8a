//! Sparse LU (faer) of a square matrix, factored once and then solved in place with a
//! preallocated workspace, so that each solve allocates nothing.
//!
//! faer's simplicial numeric LU panics when a pivot column is exactly zero (an exactly
//! singular matrix; https://github.com/sarah-quinones/faer-rs/issues/232) instead of returning an error. Every numeric
//! factorisation here runs under [`guarded`], which turns that panic into "singular" and
//! keeps it off stderr, so a singular `I − h/2·J` is an error the caller reports.
//!
//! This is one of three LU solvers, each for a reason: this one (faer's supernodal/simplicial
//! LU with a symbolic analysis reused across steps) serves the implicit integrators, whose
//! matrices are large and general; [`crate::analysis`] has its own allocation-free LU for
//! the static solves (see its `lu` module); and `cellarray-kernel`'s steady-state solve uses a
//! small dense LU per coupled group, because that crate is a leaf without faer.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

/// Wrap the process's panic hook, once, so that a panic raised inside [`guarded`] prints
/// nothing; every other panic goes to the hook that was installed before. Called by the
/// constructors, so that the one allocation it makes is not inside a step.
fn install_quiet_hook() {
    static QUIET_HOOK: Once = Once::new();
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info)
            }
        }));
    });
}

/// Run a numeric factorisation, mapping a panic inside it to `None`.
fn guarded<R>(f: impl FnOnce() -> R) -> Option<R> {
    install_quiet_hook();
    GUARDED.with(|g| g.set(true));
    let result = catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(false));
    result.ok()
}

pub struct SparseLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    stack: MemBuffer,
}

impl SparseLu {
    /// Factor the n×n matrix given by triplets (duplicates summed); `None` when singular
    /// (structurally, or with an exactly zero pivot).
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
        guarded(|| {
            symbolic.factorize_numeric_lu(
                &mut numeric,
                m.as_ref(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
        })?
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

/// A sparse LU whose sparsity pattern is fixed at construction and whose values change:
/// the symbolic analysis (ordering, elimination structure) is done once, each
/// [`PatternLu::factor`] is numeric only and allocates nothing after the first.
pub struct PatternLu {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Index into `values` of each pattern entry, in the caller's order.
    position: Vec<usize>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_stack: MemBuffer,
    solve_stack: MemBuffer,
}

impl PatternLu {
    /// The pattern `(row, col)` pairs, in the order values will be given; duplicates are
    /// not allowed. `None` when the pattern cannot be analysed.
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Option<PatternLu> {
        install_quiet_hook();
        let mut order: Vec<usize> = (0..pattern.len()).collect();
        order.sort_unstable_by_key(|&k| (pattern[k].1, pattern[k].0));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(pattern.len());
        let mut position = vec![0usize; pattern.len()];
        for (p, &k) in order.iter().enumerate() {
            let (i, j) = pattern[k];
            if i >= n || j >= n {
                return None;
            }
            col_ptr[j + 1] += 1;
            row_idx.push(i);
            position[k] = p;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let symbolic = {
            let s =
                faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
            factorize_symbolic_lu(s, Default::default()).ok()?
        };
        let factor_stack = MemBuffer::new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_stack = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Some(PatternLu {
            n,
            values: vec![0.0; row_idx.len()],
            col_ptr,
            row_idx,
            position,
            symbolic,
            numeric: NumericLu::new(),
            factor_stack,
            solve_stack,
        })
    }

    /// Factor the matrix with `values[k]` at `pattern[k]`; `false` when it is singular
    /// (structurally, or with an exactly zero pivot). After `false`, do not [`solve`](Self::solve)
    /// before the next successful `factor`.
    pub fn factor(&mut self, values: &[f64]) -> bool {
        for (k, &v) in values.iter().enumerate() {
            self.values[self.position[k]] = v;
        }
        let s = faer::sparse::SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let m = faer::sparse::SparseColMatRef::new(s, &self.values);
        let (symbolic, numeric, stack) =
            (&self.symbolic, &mut self.numeric, &mut self.factor_stack);
        matches!(
            guarded(|| symbolic.factorize_numeric_lu(
                numeric,
                m,
                Par::Seq,
                MemStack::new(stack),
                Default::default(),
            )),
            Some(Ok(_))
        )
    }

    /// Overwrite `b` with the solution of `M x = b` for the last factored `M`.
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = b.len();
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        // SAFETY: `numeric` is the output of `symbolic.factorize_numeric_lu` (see `factor`).
        let lu = unsafe { LuRef::new_unchecked(&self.symbolic, &self.numeric) };
        lu.solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.solve_stack),
        );
    }
}
