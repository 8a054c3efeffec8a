//! Morphological computation across a control hierarchy: for a world W and the actions
//! A_1 … A_L taken at each level (lowest first), `MC_W^sel(l) = I(W'; W | A_l)` and the
//! accumulated forms in both readings — `I(W'; W | A_1 … A_l)` (the level with all levels
//! below it) and `I(W'; W | A_l … A_L)` (with all above it) — and their bound `I(W'; W)`
//! (a constant action), each estimated per run and summarised over the runs (mean, sample
//! standard deviation), with the binning and kNN estimators of `cellarray::mc`.
//!
//! Whether an estimate means anything is decided by a stated rule, not by its value:
//! - binning: at least [`MIN_PER_CELL`] samples per occupied joint cell (W', W, A);
//! - kNN: at least `k · 2^d` samples in the joint space of dimension d, so that a
//!   k-neighbourhood can be local in every direction (halved once per dimension).
//!
//! A level whose columns are all constant in a run says nothing about the world (its MC
//! equals the bound): it is reported, not estimated silently.

use cellarray::mc::{estimate, Estimator, McError, Run};

/// Why a hierarchy study cannot be made.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyError {
    /// A run has no column of this name.
    NoColumn(String),
    /// The estimator failed.
    Estimate(McError),
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StudyError::NoColumn(name) => write!(f, "no column `{name}`"),
            StudyError::Estimate(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for StudyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            StudyError::Estimate(e) => Some(e),
            StudyError::NoColumn(_) => None,
        }
    }
}

/// Fewest samples per occupied joint cell for a binned estimate to count.
pub const MIN_PER_CELL: f64 = 5.0;

/// One run: named columns of equal length.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl Series {
    fn columns(&self, names: &[String]) -> Result<Vec<Vec<f64>>, StudyError> {
        names
            .iter()
            .map(|n| {
                self.names
                    .iter()
                    .position(|m| m == n)
                    .map(|i| self.columns[i].clone())
                    .ok_or_else(|| StudyError::NoColumn(n.clone()))
            })
            .collect()
    }
}

/// One summarised estimate, bits.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub mean: f64,
    pub sd: f64,
    /// Samples per run (the smallest over the runs).
    pub samples: usize,
    /// Whether the rule says the estimate means something (in every run).
    pub meaningful: bool,
    /// Why not, when not.
    pub reason: Option<String>,
}

/// The study of one task with one estimator and lag.
#[derive(Clone, Debug)]
pub struct Study {
    pub estimator: Estimator,
    pub lag: usize,
    pub bound: Estimate,
    /// Per level (lowest first): selected, with all below, with all above.
    pub levels: Vec<(String, [Estimate; 3])>,
    /// Levels that were constant in some run.
    pub constant: Vec<String>,
}

fn summarise(values: &[(f64, usize, Option<String>)]) -> Estimate {
    let n = values.len() as f64;
    let mean = values.iter().map(|v| v.0).sum::<f64>() / n;
    let sd = if values.len() > 1 {
        (values.iter().map(|v| (v.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    let reason = values.iter().find_map(|v| v.2.clone());
    Estimate {
        mean,
        sd,
        samples: values.iter().map(|v| v.1).min().unwrap_or(0),
        meaningful: reason.is_none(),
        reason,
    }
}

/// `I(W'; W | A)` of one run, with the rule's verdict.
fn one(
    run: &Series,
    world: &[String],
    action: &[String],
    lag: usize,
    est: Estimator,
) -> Result<(f64, usize, Option<String>), StudyError> {
    let w = run.columns(world)?;
    let a = if action.is_empty() {
        vec![vec![0.0; w[0].len()]]
    } else {
        run.columns(action)?
    };
    let d = 2 * w.len() + a.len();
    let r = estimate(
        &[Run {
            world: w,
            action: a,
        }],
        lag,
        est,
    )
    .map_err(StudyError::Estimate)?;
    let reason = match est {
        Estimator::Binning { .. } => {
            let cells = r.occupancy.map_or(1, |o| o.joint).max(1);
            let per = r.samples as f64 / cells as f64;
            (per < MIN_PER_CELL)
                .then(|| format!("{per:.1} samples per occupied cell (fewer than {MIN_PER_CELL})"))
        }
        Estimator::Knn { k, .. } => {
            let need = k as f64 * 2f64.powi(d as i32);
            ((r.samples as f64) < need).then(|| {
                format!(
                    "{} samples for a {d}-dimensional joint space (the rule asks k·2^d = {need:.0})",
                    r.samples
                )
            })
        }
    };
    Ok((r.mc_w_bits, r.samples, reason))
}

/// The study over `runs`: `levels` are `(name, columns)` lowest first.
pub fn study(
    runs: &[Series],
    world: &[String],
    levels: &[(String, Vec<String>)],
    lag: usize,
    est: Estimator,
) -> Result<Study, StudyError> {
    let mut constant = Vec::new();
    for (name, cols) in levels {
        for run in runs {
            let all_constant = run.columns(cols)?.iter().all(|c| {
                c.iter()
                    .all(|v| (v - c[0]).abs() <= 1e-12 * c[0].abs().max(1.0))
            });
            if all_constant && !constant.contains(name) {
                constant.push(name.clone());
            }
        }
    }
    let per_run = |action: &[String]| -> Result<Estimate, StudyError> {
        let v = runs
            .iter()
            .map(|r| one(r, world, action, lag, est))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(summarise(&v))
    };
    let bound = per_run(&[])?;
    let mut out = Vec::new();
    for (l, (name, cols)) in levels.iter().enumerate() {
        let below: Vec<String> = levels[..=l].iter().flat_map(|x| x.1.clone()).collect();
        let above: Vec<String> = levels[l..].iter().flat_map(|x| x.1.clone()).collect();
        out.push((
            name.clone(),
            [per_run(cols)?, per_run(&below)?, per_run(&above)?],
        ));
    }
    Ok(Study {
        estimator: est,
        lag,
        bound,
        levels: out,
        constant,
    })
}
