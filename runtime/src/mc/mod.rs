//! Morphological computation: how much of a behaviour the body computes rather than the
//! controller (Ghazi-Zahedi et al., as in the Haeufle et al. supplement, eqs 1–7).
//!
//! From time series of a world state W (one or more columns) and an action A (one or more
//! columns), with the next world state W' = W(t + lag):
//!
//! - `MC_W = I(W'; W | A)` (eqs 4–5), in bits, and normalised by `log2|W|`;
//! - `MC_A` in bits, `I(W'; A | W)` (eqs 1–2), and its normalised, inverted form
//!   `1 − I(W'; A | W) / log2|W|` (eq 3).
//!
//! `|W|` is the size of the binned world alphabet, `bins^(world columns)`. Two estimators:
//! [`binning`] (uniform bins per column, plug-in entropies of eq 7) and [`knn`] (the
//! Kraskov–Stögbauer–Grassberger / Frenzel–Pompe conditional mutual information with the
//! max-norm, neighbours from a KD-tree). Data may come as several runs; pairs (W, W') are
//! formed inside each run only.

use cellarray_kernel::plural;
pub mod binning;
pub mod knn;

use std::fmt;

/// Which estimator, with its parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// Uniform bins per column between its minimum and maximum.
    Binning { bins: usize },
    /// `k` nearest neighbours in the joint space (W', W, A); `bins` only sets `|W|` for
    /// the normalised forms.
    Knn { k: usize, bins: usize },
}

/// One run: columns of equal length (one value per row).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Run {
    pub world: Vec<Vec<f64>>,
    pub action: Vec<Vec<f64>>,
}

/// What a bad input is.
#[derive(Clone, Debug, PartialEq)]
pub enum McError {
    NoWorld,
    NoAction,
    /// Columns of one run differ in length.
    Ragged {
        run: usize,
    },
    /// A value is NaN or infinite.
    NotFinite {
        run: usize,
        row: usize,
    },
    /// Fewer samples than the estimator needs.
    TooFewSamples {
        samples: usize,
        need: usize,
    },
    BadParameter(String),
}

impl fmt::Display for McError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            McError::NoWorld => f.write_str("no world columns"),
            McError::NoAction => f.write_str("no action columns"),
            McError::Ragged { run } => write!(f, "the columns of run {} differ in length", run + 1),
            McError::NotFinite { run, row } => {
                write!(f, "run {}, row {}: a value is not finite", run + 1, row + 1)
            }
            McError::TooFewSamples { samples, need } => write!(
                f,
                "{samples} sample{} (rows minus lag, over all runs); the estimate needs at least {need}",
                plural(*samples)
            ),
            McError::BadParameter(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for McError {}

/// Occupied cells of the binned spaces, to see when an estimate is starved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occupancy {
    /// Distinct binned world states W among the samples.
    pub world: usize,
    /// Distinct binned actions A.
    pub action: usize,
    /// Distinct joint cells (W', W, A).
    pub joint: usize,
}

/// The measures, in bits.
#[derive(Clone, Debug, PartialEq)]
pub struct McReport {
    /// Number of (W', W, A) samples.
    pub samples: usize,
    /// `I(W'; W | A)`, eqs 4–5.
    pub mc_w_bits: f64,
    /// `I(W'; W | A) / log2|W|`.
    pub mc_w_normalised: f64,
    /// `I(W'; A | W)`, eqs 1–2.
    pub mc_a_bits: f64,
    /// `1 − I(W'; A | W) / log2|W|`, eq 3.
    pub mc_a_normalised: f64,
    /// `|W| = bins^(world columns)`.
    pub world_states: f64,
    /// Binning only.
    pub occupancy: Option<Occupancy>,
}

/// The samples (W'_i, W_i, A_i), column by column.
pub struct Samples {
    pub next: Vec<Vec<f64>>,
    pub world: Vec<Vec<f64>>,
    pub action: Vec<Vec<f64>>,
}

impl Samples {
    pub fn len(&self) -> usize {
        self.world.first().map_or(0, |c| c.len())
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Check the runs and form the samples: W' = W(t + lag) inside each run.
pub fn samples(runs: &[Run], lag: usize) -> Result<Samples, McError> {
    let dw = runs.first().map_or(0, |r| r.world.len());
    let da = runs.first().map_or(0, |r| r.action.len());
    if dw == 0 {
        return Err(McError::NoWorld);
    }
    if da == 0 {
        return Err(McError::NoAction);
    }
    if lag == 0 {
        return Err(McError::BadParameter(
            "the lag must be at least 1 row".into(),
        ));
    }
    let mut s = Samples {
        next: vec![Vec::new(); dw],
        world: vec![Vec::new(); dw],
        action: vec![Vec::new(); da],
    };
    for (r, run) in runs.iter().enumerate() {
        if run.world.len() != dw || run.action.len() != da {
            return Err(McError::BadParameter(format!(
                "run {} has {} world and {} action columns, run 1 has {dw} and {da}",
                r + 1,
                run.world.len(),
                run.action.len()
            )));
        }
        let rows = run.world[0].len();
        if run.world.iter().chain(&run.action).any(|c| c.len() != rows) {
            return Err(McError::Ragged { run: r });
        }
        for c in run.world.iter().chain(&run.action) {
            if let Some(row) = c.iter().position(|v| !v.is_finite()) {
                return Err(McError::NotFinite { run: r, row });
            }
        }
        if rows <= lag {
            continue;
        }
        for (j, c) in run.world.iter().enumerate() {
            s.next[j].extend_from_slice(&c[lag..]);
            s.world[j].extend_from_slice(&c[..rows - lag]);
        }
        for (j, c) in run.action.iter().enumerate() {
            s.action[j].extend_from_slice(&c[..rows - lag]);
        }
    }
    Ok(s)
}

/// MC_W and MC_A of the runs with the chosen estimator.
pub fn estimate(runs: &[Run], lag: usize, est: Estimator) -> Result<McReport, McError> {
    let s = samples(runs, lag)?;
    let n = s.len();
    let bins = match est {
        Estimator::Binning { bins } | Estimator::Knn { bins, .. } => bins,
    };
    if bins < 2 {
        return Err(McError::BadParameter(format!(
            "bins must be at least 2, not {bins}"
        )));
    }
    let world_states = (bins as f64).powi(s.world.len() as i32);
    let log_w = world_states.log2();
    let (mc_w, mc_a, occupancy) = match est {
        Estimator::Binning { bins } => {
            if n < 2 {
                return Err(McError::TooFewSamples {
                    samples: n,
                    need: 2,
                });
            }
            let r = binning::mc(&s, bins);
            (r.0, r.1, Some(r.2))
        }
        Estimator::Knn { k, .. } => {
            if k == 0 {
                return Err(McError::BadParameter("k must be at least 1".into()));
            }
            if n <= k {
                return Err(McError::TooFewSamples {
                    samples: n,
                    need: k + 1,
                });
            }
            let (w, a) = knn::mc(&s, k);
            (w, a, None)
        }
    };
    Ok(McReport {
        samples: n,
        mc_w_bits: mc_w,
        mc_w_normalised: mc_w / log_w,
        mc_a_bits: mc_a,
        mc_a_normalised: 1.0 - mc_a / log_w,
        world_states,
        occupancy,
    })
}
