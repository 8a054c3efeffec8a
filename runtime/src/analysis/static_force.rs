//! The static force function `Y = (−C A⁻¹ B + D) U` (thesis eqs 183–185) of a linear bare
//! array. [`ForceFunction::new`] is the reference path, from the stamped matrices alone
//! (the analysis itself solves the smaller problem of [`super::statics`]; the tests check
//! that the two agree): sparse LU (faer) — `Aᵀ` is factored once and `Aᵀ λ_i = C_iᵀ` solved for each of the two
//! outputs, so that row i of the force function is `−λ_iᵀ B + D_i`. Cost: one sparse LU and
//! two triangular solves, whatever the number of inputs; no dense inverse.

use super::AnalysisError;
use crate::sparse_lu::SparseLu;
use crate::StateSpace;

/// The two rows of the static force function of a bare array, over all inputs
/// (`zL zR vL vR` then the controls). Only the `z` and control columns are meaningful
/// statically (end velocities are zero at rest).
#[derive(Clone, Debug, PartialEq)]
pub struct ForceFunction {
    pub inputs: Vec<String>,
    pub n_controls: usize,
    /// `∂F_L/∂U`: the tension's static gains.
    pub tension: Vec<f64>,
    /// `∂F_R/∂U`.
    pub right: Vec<f64>,
    /// `F_L`, `F_R` with every input at 0: the cells' constant offsets (0 for linear cells).
    pub offset: [f64; 2],
}

impl ForceFunction {
    /// Build from a stamped bare array (see the module docs of [`super`]).
    pub fn new(ss: &StateSpace) -> Result<ForceFunction, AnalysisError> {
        super::statics::check_bare_array(ss)?;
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

    /// Tension gains of the control inputs.
    pub fn tension_controls(&self) -> &[f64] {
        &self.tension[4..]
    }

    /// `F_R` gains of the control inputs.
    pub fn right_controls(&self) -> &[f64] {
        &self.right[4..]
    }

    /// Isometric tension at relaxed length, every control at 1.
    pub fn max_force(&self) -> f64 {
        self.offset[0] + self.tension_controls().iter().sum::<f64>()
    }

    /// Static tension at end displacements `zl`, `zr` with controls `u`.
    pub fn tension_at(&self, zl: f64, zr: f64, u: &[f64]) -> f64 {
        self.offset[0]
            + self.tension[0] * zl
            + self.tension[1] * zr
            + self
                .tension_controls()
                .iter()
                .zip(u)
                .map(|(g, u)| g * u)
                .sum::<f64>()
    }
}

/// Largest magnitude in the model's matrices (for the near-singularity guard).
fn norm(ss: &StateSpace) -> f64 {
    [&ss.a, &ss.b, &ss.c, &ss.d]
        .iter()
        .flat_map(|m| m.entries.iter().map(|e| e.2.abs()))
        .fold(0.0, f64::max)
}
