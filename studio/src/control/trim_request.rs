//! A trim as a user asks for it — by names: coordinates or states to hold, input patterns to
//! free, fixed inputs and params — resolved against a stamped model into a
//! [`TrimProblem`], solved, and written as the posture JSON that `cellc trim --format json`
//! prints and `cellc simulate --init` reads. The one place the CLI, Python and the
//! equilibrium-point controller turn names into a trim; each words the typed errors its own
//! way.

use cellarray::StateSpace;

use crate::control::trim::{trim, Trim, TrimError, TrimProblem};

/// One value to hold: a coordinate of the mechanism (its rate is held at 0 with it) or any
/// state, by name; `degrees` records that the user gave it in degrees (limits are then
/// reported in degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct Hold {
    pub name: String,
    pub value: f64,
    pub degrees: bool,
}

/// What to hold, what to free and what to aim at, by name.
#[derive(Clone, Debug, PartialEq)]
pub struct TrimRequest {
    pub hold: Vec<Hold>,
    /// Input names or `*suffix` patterns (`*.u`), each matching at least one input.
    pub free: Vec<String>,
    /// The bounds of every free input.
    pub bounds: (f64, f64),
    pub u_des: f64,
    /// Fixed inputs (the others are 0).
    pub inputs: Vec<(String, f64)>,
    /// Tunable params (the others at their defaults).
    pub params: Vec<(String, f64)>,
}

/// Why a request does not make a problem. Indices point into the request's lists.
#[derive(Clone, Debug, PartialEq)]
pub enum RequestError {
    /// A state (or a coordinate's rate, named `q.rate`) is held twice.
    HeldTwice { name: String },
    /// `hold[k]` puts coordinate `name` outside its limits `[lo, hi]`.
    OutsideLimits { k: usize, lo: f64, hi: f64 },
    /// `hold[k]` names neither a coordinate nor a state.
    UnknownHold { k: usize },
    /// Nothing to hold.
    NothingHeld,
    /// The bounds are not finite with `lo <= hi`.
    BadBounds,
    /// `free[k]` matches no input.
    NoMatch { k: usize },
    /// No free inputs.
    NoFree,
    /// `u_des` is not finite, or so far from the bounds that the objective overflows.
    BadUDes,
    /// `inputs[k]` is not an input of the model.
    UnknownInput { k: usize },
    /// `inputs[k]` is also free.
    AlsoFree { k: usize },
    /// `params[k]` is not a tunable param of the model.
    UnknownParam { k: usize },
}

/// Whether input `name` matches `pattern`: the name itself, or `*suffix`.
pub fn matches(pattern: &str, name: &str) -> bool {
    match pattern.strip_prefix('*') {
        Some(suffix) => name.ends_with(suffix),
        None => pattern == name,
    }
}

impl TrimRequest {
    /// The problem this request poses for `ss`.
    pub fn problem(&self, ss: &StateSpace) -> Result<TrimProblem, RequestError> {
        let held = self.held(ss)?;
        let (lo, hi) = self.bounds;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(RequestError::BadBounds);
        }
        let mut free: Vec<(usize, f64, f64)> = Vec::new();
        for (k, pat) in self.free.iter().enumerate() {
            let hits: Vec<usize> = (0..ss.inputs.len())
                .filter(|&i| matches(pat, &ss.inputs[i]))
                .collect();
            if hits.is_empty() {
                return Err(RequestError::NoMatch { k });
            }
            for i in hits {
                if !free.iter().any(|f| f.0 == i) {
                    free.push((i, lo, hi));
                }
            }
        }
        if free.is_empty() {
            return Err(RequestError::NoFree);
        }
        // the objective sums (u - u_des)^2 over the inputs: it must not overflow
        let far = (self.u_des - lo).abs().max((self.u_des - hi).abs());
        if !(far * far * free.len() as f64).is_finite() {
            return Err(RequestError::BadUDes);
        }
        let mut u = vec![0.0; ss.inputs.len()];
        for (k, (name, v)) in self.inputs.iter().enumerate() {
            let Some(i) = ss.inputs.iter().position(|n| n == name) else {
                return Err(RequestError::UnknownInput { k });
            };
            if free.iter().any(|f| f.0 == i) {
                return Err(RequestError::AlsoFree { k });
            }
            u[i] = *v;
        }
        let mut params = ss.param_defaults();
        for (k, (name, v)) in self.params.iter().enumerate() {
            let Some(i) = ss.params.iter().position(|p| &p.0 == name) else {
                return Err(RequestError::UnknownParam { k });
            };
            params[i] = *v;
        }
        Ok(TrimProblem {
            held,
            free,
            u,
            u_des: self.u_des,
            params,
        })
    }

    /// The held states: a coordinate's position and rate (at 0), or a state by name.
    fn held(&self, ss: &StateSpace) -> Result<Vec<(usize, f64)>, RequestError> {
        let mech = &ss.mechanism;
        let mut held: Vec<(usize, f64)> = Vec::new();
        let mut hold = |s: usize, v: f64, name: String| {
            if held.iter().any(|h| h.0 == s) {
                return Err(RequestError::HeldTwice { name });
            }
            held.push((s, v));
            Ok(())
        };
        for (k, h) in self.hold.iter().enumerate() {
            if let Some(c) = mech.names.iter().position(|n| *n == h.name) {
                if let Some(&(_, lo, hi)) = mech.limits.iter().find(|l| l.0 == c) {
                    if h.value < lo || h.value > hi {
                        return Err(RequestError::OutsideLimits { k, lo, hi });
                    }
                }
                let (q, rate) = mech.coords[c];
                hold(q, h.value, h.name.clone())?;
                hold(rate, 0.0, format!("{}.rate", h.name))?;
            } else if let Some(s) = ss.states.iter().position(|n| *n == h.name) {
                hold(s, h.value, h.name.clone())?;
            } else {
                return Err(RequestError::UnknownHold { k });
            }
        }
        if held.is_empty() {
            return Err(RequestError::NothingHeld);
        }
        Ok(held)
    }
}

/// What cannot be balanced when a trim is infeasible at `state`: the generalized force about
/// a coordinate (when `state` is its rate), else the derivative of the state.
pub fn unbalanced(ss: &StateSpace, state: usize) -> String {
    let mech = &ss.mechanism;
    match mech.coords.iter().position(|c| c.1 == state) {
        Some(k) => format!(
            "the generalized force about `{}` cannot be balanced",
            mech.names[k]
        ),
        None => format!(
            "the derivative of `{}` cannot be made zero",
            ss.states[state]
        ),
    }
}

/// A request solved: the problem it posed and the rest point found.
#[derive(Clone, Debug)]
pub struct Trimmed {
    pub problem: TrimProblem,
    pub trim: Trim,
}

/// Why a request has no rest point: it poses no problem, or the problem has no solution.
#[derive(Clone, Debug, PartialEq)]
pub enum TrimRequestError {
    Request(RequestError),
    Solve(TrimError),
}

/// Resolve `req` against `ss` and solve it.
pub fn trim_request(ss: &StateSpace, req: &TrimRequest) -> Result<Trimmed, TrimRequestError> {
    let problem = req.problem(ss).map_err(TrimRequestError::Request)?;
    let trim = trim(ss, &problem).map_err(TrimRequestError::Solve)?;
    Ok(Trimmed { problem, trim })
}

impl Trimmed {
    /// The free inputs' names, in the problem's order.
    pub fn free<'a>(&self, ss: &'a StateSpace) -> Vec<&'a String> {
        self.problem.free.iter().map(|f| &ss.inputs[f.0]).collect()
    }

    /// The posture JSON: `model`, every input and state by name, the free inputs and those
    /// at a bound, `u_des`, the objective, the largest derivative left and its state, the
    /// iterations (what `cellc trim --format json` prints; `cellc simulate --init` and
    /// Python's `simulate(x0=…)` read its states).
    pub fn to_json(&self, ss: &StateSpace) -> serde_json::Value {
        let obj = cellarray::start::by_name;
        let t = &self.trim;
        let free = self.free(ss);
        let at: Vec<&String> = t.at_bounds.iter().map(|&k| free[k]).collect();
        serde_json::json!({
            "model": ss.model,
            "inputs": obj(&ss.inputs, &t.u),
            "states": obj(&ss.states, &t.x),
            "free": free,
            "at_bounds": at,
            "u_des": self.problem.u_des,
            "objective": t.objective,
            "residual": t.residual,
            "residual_state": ss.states[t.residual_state],
            "iterations": t.iterations,
        })
    }
}
