//! The reference path for the static force function of a linear bare array, from the
//! stamped matrices alone (the runtime's analysis solves the smaller static problem of
//! `cellarray::analysis::statics`; the tests check that the two agree): a sparse LU of
//! `Aᵀ`, factored once, and `Aᵀ λ_i = C_iᵀ` solved for each of the two outputs, so that row
//! i of the force function is `−λ_iᵀ B + D_i` (thesis eqs 183–185). Cost: one sparse LU and
//! two triangular solves, whatever the number of inputs; no dense inverse.
//!
//! Needs the runtime's `analysis` and `implicit` (its sparse LU) features.

use cellarray::analysis::{AnalysisError, ForceFunction};
use cellarray::sparse_lu::SparseLu;
use cellarray::StateSpace;

/// The force function of a stamped bare array, from `A`, `B`, `C`, `D` alone.
pub fn force_function(ss: &StateSpace) -> Result<ForceFunction, AnalysisError> {
    cellarray::analysis::statics::check_bare_array(ss)?;
    if !ss.nonlinear.is_empty() {
        return Err(AnalysisError::Nonlinear {
            cells: ss.nonlinear.instances.len(),
        });
    }
    let nx = ss.states.len();
    let nu = ss.inputs.len();
    let mut tension = vec![0.0; nu];
    let mut right = vec![0.0; nu];
    for &(i, j, v) in &ss.d.entries {
        if i == 0 {
            tension[j] += v;
        } else {
            right[j] += v;
        }
    }
    if nx > 0 {
        // empty rows or columns of A make it structurally singular: name the state
        let mut row_used = vec![false; nx];
        let mut col_used = vec![false; nx];
        for &(i, j, _) in &ss.a.entries {
            row_used[i] = true;
            col_used[j] = true;
        }
        if let Some(s) = (0..nx).find(|&s| !row_used[s] || !col_used[s]) {
            return Err(AnalysisError::Singular {
                state: Some(ss.states[s].clone()),
            });
        }
        let at: Vec<(usize, usize, f64)> =
            ss.a.entries.iter().map(|&(i, j, v)| (j, i, v)).collect();
        let mut lu = SparseLu::new(nx, at).ok_or(AnalysisError::Singular { state: None })?;
        // B in column form: for each state row, its entries
        let mut lambda = vec![0.0; nx];
        for (row, out) in [(0usize, &mut tension), (1usize, &mut right)] {
            lambda.iter_mut().for_each(|v| *v = 0.0);
            for &(i, j, v) in &ss.c.entries {
                if i == row {
                    lambda[j] += v;
                }
            }
            lu.solve(&mut lambda);
            if let Some(s) = lambda.iter().position(|v| !v.is_finite()) {
                return Err(AnalysisError::Singular {
                    state: Some(ss.states[s].clone()),
                });
            }
            for &(i, j, v) in &ss.b.entries {
                out[j] -= lambda[i] * v;
            }
        }
    }
    let scale = tension
        .iter()
        .chain(&right)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() || scale > 1e12 * (1.0 + norm(ss)) {
        return Err(AnalysisError::Singular { state: None });
    }
    Ok(ForceFunction {
        inputs: ss.inputs.clone(),
        n_controls: ss.n_controls,
        tension,
        right,
        offset: [0.0; 2],
    })
}

/// Largest magnitude in the model's matrices (for the near-singularity guard).
fn norm(ss: &StateSpace) -> f64 {
    [&ss.a, &ss.b, &ss.c, &ss.d]
        .iter()
        .flat_map(|m| m.entries.iter().map(|e| e.2.abs()))
        .fold(0.0, f64::max)
}
