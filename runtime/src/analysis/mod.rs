//! Static, stochastic and robustness analysis of a bare array (thesis ch. 5, DESIGN.md §2.8).
//!
//! Input: the stamped [`StateSpace`] of a bare array (inputs `zL zR vL vR` then the control
//! inputs, outputs `F_L F_R`) and its [`Layout`]: which masses each cell joins and which
//! cells each control input drives. The runtime knows nothing of the compiler, so whatever
//! needs a modified array re-stamped (a broken cell, a lone reference cell) is asked of the
//! caller through a closure (see [`robust`]).
//!
//! Conventions:
//! - Control inputs are activations `u ∈ [0, 1]`; "fully active" is every control at 1.
//! - Positions are displacements from the relaxed configuration; the left end is held at
//!   `zL = 0`.
//! - **Tension** is `F_L`, the force the array exerts on its left end. It is positive when
//!   the array pulls its two ends together: in the thesis's spring cell
//!   `force = k (xR − xL) + θ`, a positive θ at fixed ends gives `F_L = +θ` (the left end is
//!   pulled to the right, towards the right end), and stretching (`zR > 0`) raises it.
//!   Statically `F_R = −F_L`.
//! - Contractions (free displacement, travel) are positive when the array shortens
//!   (`zR < 0`).
//!
//! The static force function `Y = (−C A⁻¹ B + D) U` (thesis eq 185) is computed by one
//! sparse LU of `Aᵀ` and two solves (one per output row), never a dense inverse
//! ([`ForceFunction`]). Everything else follows from its two rows.

pub mod graph;
pub mod robust;
pub mod static_force;
pub mod stochastic;

pub use graph::{mclu, prune, SubArray};
pub use robust::{robustness, Robustness, Wfff};
pub use static_force::ForceFunction;
pub use stochastic::{broadcast_rows, pmf, recruitment, BroadcastRow, RecruitmentStep};

use crate::StateSpace;

/// An array's connection graph and control wiring, 0-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Number of masses; mass 0 is the left end, mass `masses − 1` the right end.
    pub masses: usize,
    /// Left mass of each cell.
    pub left: Vec<usize>,
    /// Right mass of each cell.
    pub right: Vec<usize>,
    /// For each control input (in input order): the cells it drives.
    pub control_cells: Vec<Vec<usize>>,
    /// Optional: a kind per cell (e.g. the compiler's cell variant), empty if unknown. Two
    /// cells of one kind between the same masses with the same controls are interchangeable,
    /// so a break search tries only one of them.
    pub cell_kind: Vec<usize>,
}

impl Layout {
    pub fn cells(&self) -> usize {
        self.left.len()
    }
}

/// Why an array cannot be analysed. Mass and cell numbers in messages are 1-based, as in
/// the `.cell` language.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// Not a bare array: the inputs or outputs are not `zL zR vL vR …` / `F_L F_R`.
    NotAnArray(String),
    /// Nonlinear remainders: the static force function is defined for linear models only.
    Nonlinear { cells: usize },
    /// No chain of cells joins the two ends.
    EndsNotConnected,
    /// An internal mass joined to neither end: its position is not determined.
    FloatingMass { mass: usize },
    /// `A` is singular for another reason (e.g. a zero-stiffness cell); the state named is
    /// one the solve could not determine, when known.
    Singular { state: Option<String> },
    /// The end-to-end stiffness is zero: the free displacement is unbounded.
    ZeroStiffness,
    /// The PMF would have more than this many support points.
    PmfTooLarge { limit: usize },
    /// The caller's re-stamp of a modified array failed.
    Rebuild(String),
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalysisError::NotAnArray(m) => write!(f, "not a bare array: {m}"),
            AnalysisError::Nonlinear { cells } => write!(
                f,
                "{cells} cell{} nonlinear remainders; static analysis needs a linear model",
                if *cells == 1 { " has" } else { "s have" }
            ),
            AnalysisError::EndsNotConnected => {
                write!(f, "the two ends are not connected: no chain of cells joins mass 1 to the last mass")
            }
            AnalysisError::FloatingMass { mass } => write!(
                f,
                "mass {} floats: no chain of cells joins it to either end, so the static problem is singular",
                mass + 1
            ),
            AnalysisError::Singular { state: Some(s) } => write!(
                f,
                "the static problem is singular: state `{s}` is not determined (a cell without stiffness?)"
            ),
            AnalysisError::Singular { state: None } => write!(
                f,
                "the static problem is singular (a cell without stiffness?)"
            ),
            AnalysisError::ZeroStiffness => write!(
                f,
                "the array has zero end-to-end stiffness: its free displacement is unbounded"
            ),
            AnalysisError::PmfTooLarge { limit } => write!(
                f,
                "the force distribution has more than {limit} distinct values; use Monte Carlo instead"
            ),
            AnalysisError::Rebuild(m) => write!(f, "re-stamping a modified array failed: {m}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

/// The static properties of an array that need only its own force function.
#[derive(Clone, Debug, PartialEq)]
pub struct Properties {
    /// Passive end-to-end stiffness `∂F_L/∂zR`, controls off.
    pub stiffness: f64,
    /// Isometric tension at relaxed length (`zL = zR = 0`), fully active.
    pub max_force: f64,
    /// Contraction, fully active, right end free (`F_R = 0`).
    pub free_displacement: f64,
    /// Contraction, fully active, against a constant load of `max_force / 2`.
    pub travel: f64,
    /// Static gain of the tension to each control input.
    pub sensitivity: Vec<f64>,
    /// Static gain of the tension to `zL` and `zR`.
    pub end_sensitivity: [f64; 2],
}

/// Contraction (`−zR`, left end fixed) with every control at `u` and a constant load
/// `load` pulling the right end outwards: from `F_R(zR, u) = −load`.
pub fn contraction(ff: &ForceFunction, u: &[f64], load: f64) -> Result<f64, AnalysisError> {
    let k = -ff.right[1];
    if k.abs() <= 1e-300 || !k.is_finite() {
        return Err(AnalysisError::ZeroStiffness);
    }
    let active: f64 = ff.right_controls().iter().zip(u).map(|(g, u)| g * u).sum();
    // F_R = right[1]·zR + active = −load
    let zr = (-load - active) / ff.right[1];
    Ok(-zr)
}

/// Stiffness, maximum force, free displacement, travel and sensitivities.
pub fn properties(ff: &ForceFunction) -> Result<Properties, AnalysisError> {
    let ones = vec![1.0; ff.n_controls];
    let max_force = ff.tension_controls().iter().sum();
    let free_displacement = contraction(ff, &ones, 0.0)?;
    let travel = contraction(ff, &ones, max_force / 2.0)?;
    Ok(Properties {
        stiffness: ff.tension[1],
        max_force,
        free_displacement,
        travel,
        sensitivity: ff.tension_controls().to_vec(),
        end_sensitivity: [ff.tension[0], ff.tension[1]],
    })
}

/// Required actuator force and displacement (DESIGN.md §2.8): with the array's output
/// normalised so that its maximum force is 1, the force one cell must produce alone
/// (`cell.max_force / array.max_force`) and the free displacement of one such cell alone
/// (`cell.free_displacement / array.max_force`). `cell` is the analysis of a one-cell array
/// of the array's (identical) cell with the same control gain.
pub fn raf_rad(array: &Properties, cell: &Properties) -> (f64, f64) {
    (
        cell.max_force / array.max_force,
        cell.free_displacement / array.max_force,
    )
}

/// Check that `ss` is a bare linear array consistent with `layout`, and that `layout`'s
/// ends are connected with no floating mass; then build its force function.
pub fn force_function(ss: &StateSpace, layout: &Layout) -> Result<ForceFunction, AnalysisError> {
    graph::check(layout)?;
    ForceFunction::new(ss)
}
