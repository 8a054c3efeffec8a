//! What a fit ([`crate::control::fit`]) found, and its statistics at the optimum: the fitted
//! values, their standard errors and correlations from the Jacobian (`cov = s² (JᵀJ)⁻¹`, with
//! `s² = 1` when every column states its noise level, else the residual variance
//! `χ²/(m − n)`), warnings (ill-conditioned, at a bound, not converged), the residual RMS of
//! each column; as text and as JSON.

use nalgebra::DMatrix;
use serde_json::json;

use crate::control::fit::{FitRequest, Gradient, Solver, Why};
use crate::control::fit_data::Measurements;
use crate::control::fit_solve::{End, Found};

/// One fitted variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub name: String,
    pub start: f64,
    pub value: f64,
    /// NaN when the data do not determine it.
    pub std_error: f64,
    pub lo: f64,
    pub hi: f64,
    pub gradient: Gradient,
    /// `Some("lower")` or `Some("upper")` when it ended on that bound.
    pub bound: Option<&'static str>,
}

/// One measured column against the model at the optimum.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnFit {
    pub name: String,
    pub target: String,
    /// The RMS of the residuals, in the column's units.
    pub rms: f64,
    pub measured: Vec<f64>,
    pub fitted: Vec<f64>,
}

/// The answer of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    pub estimates: Vec<Estimate>,
    /// Correlations of the estimates (NaN where undetermined).
    pub correlations: Vec<Vec<f64>>,
    /// The condition number of the Jacobian with unit columns (∞: singular).
    pub condition: f64,
    /// The weighted sum of squared residuals at the optimum.
    pub chi2: f64,
    pub degrees_of_freedom: usize,
    pub noise_given: bool,
    pub columns: Vec<ColumnFit>,
    pub t: Vec<f64>,
    pub iterations: usize,
    /// Model runs (a run with sensitivities counts once).
    pub runs: usize,
    pub end: End,
    pub solver: Solver,
    pub warnings: Vec<String>,
}

impl FitResult {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        request: &FitRequest,
        data: &Measurements,
        found: &Found,
        gradients: &[Gradient],
        r: &[f64],
        j: &DMatrix<f64>,
        fitted: Vec<Vec<f64>>,
        runs: usize,
    ) -> FitResult {
        let (m, n) = (r.len(), found.p.len());
        let chi2: f64 = r.iter().map(|v| v * v).sum();
        let dof = m.saturating_sub(n);
        let noise_given = data.noise_given();
        let s2 = if noise_given {
            1.0
        } else {
            chi2 / dof.max(1) as f64
        };
        let (cov, condition) = covariance(j);
        let std: Vec<f64> = (0..n).map(|i| (s2 * cov[(i, i)]).sqrt()).collect();
        let correlations = (0..n)
            .map(|a| {
                (0..n)
                    .map(|b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt())
                    .collect()
            })
            .collect();
        let estimates: Vec<Estimate> = request
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| Estimate {
                name: v.name.clone(),
                start: v.start,
                value: found.p[i],
                std_error: std[i],
                lo: v.lo,
                hi: v.hi,
                gradient: gradients[i],
                bound: bound(found.p[i], v.lo, v.hi),
            })
            .collect();
        let columns = data
            .columns
            .iter()
            .zip(fitted)
            .map(|(c, f)| ColumnFit {
                name: c.name.clone(),
                target: c.target_name.clone(),
                rms: rms(&c.values, &f),
                measured: c.values.clone(),
                fitted: f,
            })
            .collect();
        let mut result = FitResult {
            estimates,
            correlations,
            condition,
            chi2,
            degrees_of_freedom: dof,
            noise_given,
            columns,
            t: data.t.clone(),
            iterations: found.iterations,
            runs,
            end: found.end,
            solver: request.solver,
            warnings: Vec::new(),
        };
        result.warnings = result.warn();
        result
    }

    /// The estimate of `name`.
    pub fn estimate(&self, name: &str) -> Option<&Estimate> {
        self.estimates.iter().find(|e| e.name == name)
    }

    fn warn(&self) -> Vec<String> {
        let mut w = Vec::new();
        match self.end {
            End::Stopped => w.push("interrupted: these are the best values found so far".into()),
            End::IterationLimit => w.push(
                "the search reached its iteration limit before converging (raise --max-iterations)"
                    .into(),
            ),
            End::Converged => {}
        }
        for e in &self.estimates {
            if let Some(side) = e.bound {
                w.push(format!(
                    "`{}` ended at its {side} bound {}: its standard error assumes it free, and \
                     the best fit may lie beyond",
                    e.name, e.value
                ));
            }
            if e.std_error.is_nan() {
                w.push(format!("`{}` is not determined by the data", e.name));
            }
        }
        if self.condition > 1e8 {
            w.push(format!(
                "the problem is ill-conditioned (condition number {:.1e}): the data hardly tell \
                 some variables apart, and their errors are large",
                self.condition
            ));
        }
        let n = self.estimates.len();
        for a in 0..n {
            for b in a + 1..n {
                if self.correlations[a][b].abs() > 0.99 {
                    w.push(format!(
                        "`{}` and `{}` are correlated {:.4}: the data fix a combination of them",
                        self.estimates[a].name, self.estimates[b].name, self.correlations[a][b]
                    ));
                }
            }
        }
        w
    }

    /// The report as text.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "fit ({}): {} after {} iterations, {} model runs\n",
            solver_name(self.solver),
            match self.end {
                End::Converged => "converged",
                End::IterationLimit => "iteration limit",
                End::Stopped => "interrupted",
            },
            self.iterations,
            self.runs
        );
        s += &format!(
            "chi² = {:.6e} over {} degrees of freedom (standard errors {})\n\n",
            self.chi2,
            self.degrees_of_freedom,
            if self.noise_given {
                "from the stated noise levels"
            } else {
                "scaled by the residuals"
            }
        );
        s += &format!(
            "{:<16} {:>14} {:>12} {:>14}  derivatives\n",
            "variable", "value", "std error", "start"
        );
        for e in &self.estimates {
            s += &format!(
                "{:<16} {:>14.8e} {:>12.4e} {:>14.6e}  {}\n",
                e.name,
                e.value,
                e.std_error,
                e.start,
                gradient_name(e.gradient)
            );
        }
        if self.estimates.len() > 1 {
            s += "\ncorrelations\n";
            for (e, row) in self.estimates.iter().zip(&self.correlations) {
                let cells: Vec<String> = row.iter().map(|c| format!("{c:>8.4}")).collect();
                s += &format!("{:<16} {}\n", e.name, cells.join(" "));
            }
        }
        s += &format!(
            "\n{:<16} {:<16} {:>14}\n",
            "column", "measures", "residual RMS"
        );
        for c in &self.columns {
            s += &format!("{:<16} {:<16} {:>14.6e}\n", c.name, c.target, c.rms);
        }
        s += &format!("condition number {:.3e}\n", self.condition);
        for w in &self.warnings {
            s += &format!("warning: {w}\n");
        }
        s
    }

    /// The report as JSON (undetermined numbers are `null`).
    pub fn to_json(&self) -> serde_json::Value {
        let estimates: Vec<_> = self
            .estimates
            .iter()
            .map(|e| {
                json!({
                    "name": e.name, "value": e.value, "std_error": e.std_error,
                    "start": e.start, "lo": finite(e.lo), "hi": finite(e.hi),
                    "derivatives": gradient_name(e.gradient), "at_bound": e.bound,
                })
            })
            .collect();
        let columns: Vec<_> = self
            .columns
            .iter()
            .map(|c| json!({"name": c.name, "measures": c.target, "rms": c.rms}))
            .collect();
        json!({
            "solver": solver_name(self.solver),
            "end": format!("{:?}", self.end).to_lowercase(),
            "iterations": self.iterations,
            "runs": self.runs,
            "chi2": self.chi2,
            "degrees_of_freedom": self.degrees_of_freedom,
            "noise_given": self.noise_given,
            "condition": finite(self.condition),
            "variables": estimates,
            "correlations": self.correlations,
            "columns": columns,
            "warnings": self.warnings,
        })
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

pub fn solver_name(s: Solver) -> &'static str {
    match s {
        Solver::LevenbergMarquardt => "levenberg-marquardt",
        Solver::NelderMead => "nelder-mead",
    }
}

/// How a variable's derivatives were taken, in words.
pub fn gradient_name(g: Gradient) -> &'static str {
    match g {
        Gradient::Sensitivity => "sensitivities",
        Gradient::Differences(Why::Placeholder) => "differences (a signal placeholder)",
        Gradient::Differences(Why::Asked) => "differences (asked for)",
    }
}

fn bound(v: f64, lo: f64, hi: f64) -> Option<&'static str> {
    let near = |b: f64| (v - b).abs() <= 1e-9 * b.abs().max(1e-12);
    if near(lo) {
        Some("lower")
    } else if near(hi) {
        Some("upper")
    } else {
        None
    }
}

fn rms(measured: &[f64], fitted: &[f64]) -> f64 {
    let s: f64 = measured
        .iter()
        .zip(fitted)
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    (s / measured.len().max(1) as f64).sqrt()
}

/// `(JᵀJ)⁻¹` (NaN rows and columns for the variables the data do not determine) and the
/// condition number of `J` with its columns scaled to unit length.
fn covariance(j: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let n = j.ncols();
    if j.iter().any(|v| !v.is_finite()) {
        return (DMatrix::from_element(n, n, f64::NAN), f64::INFINITY);
    }
    let norms: Vec<f64> = (0..n).map(|c| j.column(c).norm()).collect();
    let mut scaled = j.clone();
    for (c, &v) in norms.iter().enumerate() {
        if v > 0.0 {
            scaled.column_mut(c).scale_mut(1.0 / v);
        }
    }
    let svd = scaled.svd(false, true);
    let s = &svd.singular_values;
    let (smax, smin) = (s.max(), s.min());
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let mut cov = DMatrix::from_element(n, n, f64::NAN);
    if let Some(vt) = &svd.v_t {
        if smin > 1e-13 * smax && norms.iter().all(|&v| v > 0.0) {
            for a in 0..n {
                for b in 0..n {
                    let sum: f64 = (0..s.len())
                        .map(|k| vt[(k, a)] * vt[(k, b)] / (s[k] * s[k]))
                        .sum();
                    cov[(a, b)] = sum / (norms[a] * norms[b]);
                }
            }
        }
    }
    (cov, condition)
}
