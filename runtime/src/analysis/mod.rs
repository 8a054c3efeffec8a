//! Static, stochastic and robustness analysis of a bare array (thesis ch. 5; docs/method.md §9–10).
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
//! sparse LU of the static problem and two transposed solves (one per output row), never a
//! dense inverse ([`statics`], [`ForceFunction`]). Everything else follows from its two
//! rows. The static problem is assembled from the stamped structure, so any affine model
//! works — linear cells, constant offsets, macro-cells — and broken-cell variants are solved
//! without re-stamping.

use cellarray_kernel::agree;
pub mod graph;
pub mod lu;
pub mod robust;
pub mod static_force;
pub mod statics;
pub mod stochastic;

pub use cellarray_kernel::layout::{Layout, SubArray};
pub use graph::{mclu, prune};
pub use robust::{robustness, Robustness, Wfff};
pub use static_force::ForceFunction;
pub use statics::{layered_topology, Network, StaticArray, Sweep, SweepRow, Workspace};
pub use stochastic::{broadcast_rows, pmf, recruitment, BroadcastRow, RecruitmentStep};

use crate::StateSpace;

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
                agree(*cells, " has", "s have")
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
    /// The tension at relaxed length with every control off (`F_Z`; 0 for linear cells).
    pub offset: f64,
}

/// Contraction (`−zR`, left end fixed) with every control at `u` and a constant load
/// `load` pulling the right end outwards: from `F_R(zR, u) = −load`.
pub fn contraction(ff: &ForceFunction, u: &[f64], load: f64) -> Result<f64, AnalysisError> {
    let active: f64 = ff.right_controls().iter().zip(u).map(|(g, u)| g * u).sum();
    contraction_at(ff.right[1], ff.offset[1] + active, load)
}

/// `−zR` from `F_R = k_R zR + f = −load`.
fn contraction_at(k_r: f64, f: f64, load: f64) -> Result<f64, AnalysisError> {
    if k_r.abs() <= 1e-300 || !k_r.is_finite() {
        return Err(AnalysisError::ZeroStiffness);
    }
    Ok((load + f) / k_r)
}

/// The four headline numbers, from the gains alone (allocates nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub stiffness: f64,
    pub max_force: f64,
    pub free_displacement: f64,
    pub travel: f64,
}

/// Stiffness, maximum force, free displacement and travel from the gains `tension`, `right`
/// (over `zL zR vL vR` and the controls) and the offsets.
pub fn summary(tension: &[f64], right: &[f64], offset: [f64; 2]) -> Result<Summary, AnalysisError> {
    let max_force = offset[0] + tension[4..].iter().sum::<f64>();
    let active = offset[1] + right[4..].iter().sum::<f64>();
    Ok(Summary {
        stiffness: tension[1],
        max_force,
        free_displacement: contraction_at(right[1], active, 0.0)?,
        travel: contraction_at(right[1], active, max_force / 2.0)?,
    })
}

/// Stiffness, maximum force, free displacement, travel and sensitivities.
pub fn properties(ff: &ForceFunction) -> Result<Properties, AnalysisError> {
    let s = summary(&ff.tension, &ff.right, ff.offset)?;
    Ok(Properties {
        stiffness: s.stiffness,
        max_force: s.max_force,
        free_displacement: s.free_displacement,
        travel: s.travel,
        sensitivity: ff.tension_controls().to_vec(),
        end_sensitivity: [ff.tension[0], ff.tension[1]],
        offset: ff.offset[0],
    })
}

/// Required actuator force and displacement (docs/method.md §9.3): with the array's output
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

/// Check that `layout`'s ends are connected with no floating mass and that `ss` is a bare
/// array of affine cells; then build its force function (sparse, from the structure).
pub fn force_function(ss: &StateSpace, layout: &Layout) -> Result<ForceFunction, AnalysisError> {
    graph::check(layout)?;
    let net = Network::from_state_space(ss)?;
    let mut ws = Workspace::new();
    ws.solve(&net, None)?;
    Ok(ws.force_function(&ss.inputs, ss.n_controls))
}
