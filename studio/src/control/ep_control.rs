//! Equilibrium-point control of a mechanism driven by Haeufle-type muscles: a sequence of
//! equilibrium points (EPs) — a posture, a co-contraction level and a switching time each —
//! becomes piecewise-constant commands (each muscle's open-loop stimulation `M.u` and desired
//! CE length `M.lambda`), found with [`crate::control::trim`] at every EP; and a movement is a run of
//! the model under those commands from rest at the first EP.
//!
//! Naming convention (that of `examples/arm26.cell`): muscle `M` has the inputs `M.u` and
//! `M.lambda` and the state `M.lCE`; the reflex gain is the tunable param `kp`. The EPs'
//! coordinates are resolved as `cellc trim` resolves them ([`crate::control::trim_request`]).

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method, SimError};
use cellarray::sparse_model::UnknownParam;
use cellarray::{SparseModel, StateSpace};

use crate::control::trim::{trim, Trim, TrimError};
use crate::control::trim_request::{Hold, RequestError, TrimRequest};

/// Why EP commands cannot be found or a movement run. `Display` gives the message.
#[derive(Clone, Debug, PartialEq)]
pub enum EpError {
    /// The switching times do not increase: `later` comes after `earlier`.
    SwitchingTimes { later: f64, earlier: f64 },
    /// An EP holds a coordinate the model does not have.
    NoCoordinate { model: String, name: String },
    /// A muscle's stimulation input `M.u` is not in the model.
    NoInput { model: String, name: String },
    /// EP `ep` (from 1) is not a trim request the model can take.
    Request { ep: usize, error: RequestError },
    /// No stimulations in [0, 1] hold EP `ep` (from 1): state `state` stays `residual`.
    Infeasible {
        ep: usize,
        state: String,
        residual: f64,
    },
    /// State `state` is not finite at EP `ep` (from 1).
    NotFinite { ep: usize, state: String },
    /// A movement's param is not a tunable param of the model.
    Param(UnknownParam),
    /// The movement's run failed.
    Simulation(SimError),
}

impl std::fmt::Display for EpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EpError::SwitchingTimes { later, earlier } => {
                write!(f, "switching times must increase: {later} after {earlier}")
            }
            EpError::NoCoordinate { model, name } => {
                write!(f, "{model} has no coordinate `{name}`")
            }
            EpError::NoInput { model, name } => write!(f, "{model} has no input `{name}`"),
            EpError::Request { ep, error } => write!(f, "EP {ep}: {error:?}"),
            EpError::Infeasible {
                ep,
                state,
                residual,
            } => write!(
                f,
                "EP {ep}: no stimulations in [0, 1] hold it (`{state}` stays {residual:.3e})"
            ),
            EpError::NotFinite { ep, state } => write!(f, "EP {ep}: `{state}` is not finite"),
            EpError::Param(e) => write!(f, "{e}"),
            EpError::Simulation(e) => write!(f, "{e:?}"),
        }
    }
}

impl std::error::Error for EpError {}

/// One equilibrium point: coordinates held at values (rad or m), the co-contraction level
/// (the desired stimulation of every muscle) and the time the controller switches to it.
#[derive(Clone, Debug)]
pub struct Ep {
    pub posture: Vec<(String, f64)>,
    pub u_des: f64,
    pub t: f64,
}

/// The commands of a sequence of EPs: per EP, its switching time and rest point.
#[derive(Clone, Debug)]
pub struct Commands {
    pub muscles: Vec<String>,
    pub times: Vec<f64>,
    pub rests: Vec<Trim>,
}

/// The rest point of every EP (stimulations in [0, 1], the other inputs 0, params `params`).
pub fn commands(
    ss: &StateSpace,
    muscles: &[String],
    eps: &[Ep],
    params: &[f64],
) -> Result<Commands, EpError> {
    if let Some(w) = eps.windows(2).find(|w| w[1].t <= w[0].t) {
        return Err(EpError::SwitchingTimes {
            later: w[1].t,
            earlier: w[0].t,
        });
    }
    let mut rests = Vec::new();
    for (k, ep) in eps.iter().enumerate() {
        let req = TrimRequest {
            hold: ep
                .posture
                .iter()
                .map(|(q, v)| Hold {
                    name: q.clone(),
                    value: *v,
                    degrees: false,
                })
                .collect(),
            free: muscles.iter().map(|m| format!("{m}.u")).collect(),
            bounds: (0.0, 1.0),
            u_des: ep.u_des,
            inputs: Vec::new(),
            params: Vec::new(),
        };
        let mut p = req.problem(ss).map_err(|e| match e {
            RequestError::UnknownHold { k } => EpError::NoCoordinate {
                model: ss.model.clone(),
                name: req.hold[k].name.clone(),
            },
            RequestError::NoMatch { k } => EpError::NoInput {
                model: ss.model.clone(),
                name: req.free[k].clone(),
            },
            error => EpError::Request { ep: k + 1, error },
        })?;
        p.params = params.to_vec();
        let t = trim(ss, &p).map_err(|e| match e {
            TrimError::Infeasible {
                state, residual, ..
            } => EpError::Infeasible {
                ep: k + 1,
                state: ss.states[state].clone(),
                residual,
            },
            TrimError::NotFinite { state } => EpError::NotFinite {
                ep: k + 1,
                state: ss.states[state].clone(),
            },
        })?;
        rests.push(t);
    }
    Ok(Commands {
        muscles: muscles.to_vec(),
        times: eps.iter().map(|e| e.t).collect(),
        rests,
    })
}

impl Commands {
    /// The inputs as signals: `M.u` and `M.lambda` piecewise constant (λ = lCE at rest),
    /// every other input 0.
    pub fn signals(&self, ss: &StateSpace) -> Vec<Option<Signal>> {
        let mut s: Vec<Option<Signal>> = vec![None; ss.inputs.len()];
        for m in &self.muscles {
            let u = ss.inputs.iter().position(|n| *n == format!("{m}.u"));
            let l = ss.inputs.iter().position(|n| *n == format!("{m}.lambda"));
            let lce = ss.states.iter().position(|n| *n == format!("{m}.lCE"));
            if let Some(u) = u {
                s[u] = Some(Signal::Steps {
                    t: self.times.clone(),
                    v: self.rests.iter().map(|r| r.u[u]).collect(),
                });
            }
            if let (Some(l), Some(lce)) = (l, lce) {
                s[l] = Some(Signal::Steps {
                    t: self.times.clone(),
                    v: self.rests.iter().map(|r| r.x[lce]).collect(),
                });
            }
        }
        s
    }
}

/// A movement: `t_end` s of RK4 at `dt` from rest at the first EP under the commands, the
/// reflex gain `kp` (other params `params`); `(t, x)` every `every` steps.
pub fn movement(
    ss: &StateSpace,
    cmds: &Commands,
    params: &[(String, f64)],
    t_end: f64,
    dt: f64,
    every: usize,
) -> Result<Vec<(f64, Vec<f64>)>, EpError> {
    let mut model = SparseModel::new(ss);
    model.set_initial_state(&cmds.rests[0].x);
    for (n, v) in params {
        model.set_param(n, *v).map_err(EpError::Param)?;
    }
    let mut drive = Drive {
        signals: cmds.signals(ss),
    };
    let mut out = Vec::new();
    simulate(
        &mut model,
        &mut drive,
        Method::Rk4 { dt },
        t_end,
        every,
        &mut |t, x, _| out.push((t, x.to_vec())),
        &mut |_| {},
    )
    .map_err(EpError::Simulation)?;
    Ok(out)
}
