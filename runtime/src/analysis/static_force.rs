//! The static force function `Y = (−C A⁻¹ B + D) U` (thesis eqs 183–185) of a linear bare
//! array, as its two rows. The analysis builds it from the smaller static problem of
//! [`super::statics`]; the tests hold a reference path from the stamped matrices alone
//! (`tests/support/force_reference.rs`) and check that the two agree.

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
