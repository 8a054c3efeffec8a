//! A run's integrator as a user asks for it — a name or none, a step, tolerances — checked
//! and turned into a [`Method`]: the one place the CLI and Python choose the default method,
//! refuse a step or tolerances the method would ignore, and refuse runs that would not end.
//! Each front end words the typed errors with its own argument names.

use crate::simulate::Method;

/// More fixed steps (or dopri5 output samples) than any run could take.
pub const MAX_STEPS: f64 = 1e11;
/// The most dopri5 steps a delay's step limit may force on a run before it is refused.
pub const MAX_DELAY_STEPS: f64 = 1e9;

/// The integrators, by the names the CLI and Python take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodName {
    Rk4,
    Dopri5,
    Trapezoid,
}

impl MethodName {
    /// Every method, in the order they are listed to users.
    pub const ALL: [MethodName; 3] = [MethodName::Rk4, MethodName::Dopri5, MethodName::Trapezoid];

    pub fn name(self) -> &'static str {
        match self {
            MethodName::Rk4 => "rk4",
            MethodName::Dopri5 => "dopri5",
            MethodName::Trapezoid => "trapezoid",
        }
    }

    /// The method called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<MethodName> {
        MethodName::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// What a user gave: the method (none: `rk4` with a step alone, else `dopri5`), the step
/// (a fixed step, or dopri5's output interval), dopri5's tolerances and the run's length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodRequest {
    pub name: Option<MethodName>,
    pub dt: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub t_end: f64,
}

/// Why a request makes no run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MethodError {
    /// The run's length is not a positive finite time.
    BadTEnd,
    /// The step is not a positive finite number.
    BadDt { dt: f64 },
    /// The step (or dopri5's output interval) is longer than the whole run.
    StepLongerThanRun { dt: f64 },
    /// Tolerances given to a fixed-step method, which would ignore them.
    TolerancesIgnored { method: MethodName },
    /// A fixed-step method without a step.
    NeedsStep { method: MethodName },
    /// So many fixed steps that the run would not end.
    TooManySteps { dt: f64, steps: f64 },
    /// Tolerances that are not positive finite numbers.
    BadTolerances,
    /// So many dopri5 output samples that the run would not end.
    TooManySamples { dt: f64, samples: f64 },
    /// dopri5 with a delay so short that its steps (below a hundredth of the delay) would
    /// not end the run.
    DelayTooShort { tau: f64, steps: f64 },
}

impl MethodRequest {
    /// The method this request asks for (dopri5's default tolerances 1e-6, 1e-9 and output
    /// interval `t_end / 1000`).
    pub fn resolve(&self) -> Result<Method, MethodError> {
        if !(self.t_end > 0.0 && self.t_end.is_finite()) {
            return Err(MethodError::BadTEnd);
        }
        if let Some(dt) = self.dt.filter(|dt| !(*dt > 0.0 && dt.is_finite())) {
            return Err(MethodError::BadDt { dt });
        }
        if let Some(dt) = self.dt.filter(|&dt| dt > self.t_end) {
            return Err(MethodError::StepLongerThanRun { dt });
        }
        let tolerances = self.rtol.is_some() || self.atol.is_some();
        let name = self.name.unwrap_or(if self.dt.is_some() && !tolerances {
            MethodName::Rk4
        } else {
            MethodName::Dopri5
        });
        match name {
            MethodName::Rk4 | MethodName::Trapezoid => {
                if tolerances {
                    return Err(MethodError::TolerancesIgnored { method: name });
                }
                let Some(dt) = self.dt else {
                    return Err(MethodError::NeedsStep { method: name });
                };
                let steps = self.t_end / dt;
                if steps > MAX_STEPS {
                    return Err(MethodError::TooManySteps { dt, steps });
                }
                Ok(match name {
                    MethodName::Rk4 => Method::Rk4 { dt },
                    _ => Method::Trapezoid { dt },
                })
            }
            MethodName::Dopri5 => {
                let (rtol, atol) = (self.rtol.unwrap_or(1e-6), self.atol.unwrap_or(1e-9));
                if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
                    return Err(MethodError::BadTolerances);
                }
                if let Some(dt) = self.dt.filter(|dt| self.t_end / dt > MAX_STEPS) {
                    return Err(MethodError::TooManySamples {
                        dt,
                        samples: self.t_end / dt,
                    });
                }
                Ok(Method::Dopri5 {
                    rtol,
                    atol,
                    dt_out: self.dt.unwrap_or(self.t_end / 1000.0),
                })
            }
        }
    }
}

/// Refuse a dopri5 run whose shortest delay `taus` would make it take too many steps:
/// dopri5 keeps its steps below a hundredth of the shortest delay, so a delay far shorter
/// than the run would take forever (or stall at rounding level), not give an answer.
pub fn check_delays(method: Method, taus: &[f64], t_end: f64) -> Result<(), MethodError> {
    if let (Method::Dopri5 { .. }, Some(tau)) = (method, taus.iter().copied().reduce(f64::min)) {
        let steps = t_end / (tau / 100.0);
        if steps > MAX_DELAY_STEPS || steps.is_nan() {
            return Err(MethodError::DelayTooShort { tau, steps });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(name: Option<MethodName>, dt: Option<f64>, rtol: Option<f64>) -> MethodRequest {
        MethodRequest {
            name,
            dt,
            rtol,
            atol: None,
            t_end: 1.0,
        }
    }

    #[test]
    fn the_default_method_and_the_refusals() {
        assert_eq!(
            req(None, Some(1e-3), None).resolve(),
            Ok(Method::Rk4 { dt: 1e-3 })
        );
        assert_eq!(
            req(None, Some(1e-2), Some(1e-8)).resolve(),
            Ok(Method::Dopri5 {
                rtol: 1e-8,
                atol: 1e-9,
                dt_out: 1e-2
            })
        );
        assert_eq!(
            req(None, None, None).resolve(),
            Ok(Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-9,
                dt_out: 1e-3
            })
        );
        let trap = Some(MethodName::Trapezoid);
        assert_eq!(
            req(trap, Some(1e-3), Some(1e-6)).resolve(),
            Err(MethodError::TolerancesIgnored {
                method: MethodName::Trapezoid
            })
        );
        assert_eq!(
            req(trap, None, None).resolve(),
            Err(MethodError::NeedsStep {
                method: MethodName::Trapezoid
            })
        );
        assert!(matches!(
            req(None, Some(1e-12), None).resolve(),
            Err(MethodError::TooManySteps { .. })
        ));
        assert!(matches!(
            req(None, Some(-1.0), None).resolve(),
            Err(MethodError::BadDt { .. })
        ));
        assert!(matches!(
            req(Some(MethodName::Dopri5), None, Some(-1.0)).resolve(),
            Err(MethodError::BadTolerances)
        ));
        let d = Method::Dopri5 {
            rtol: 1e-6,
            atol: 1e-9,
            dt_out: 1e-3,
        };
        assert!(check_delays(d, &[1e-3], 1.0).is_ok());
        assert!(matches!(
            check_delays(d, &[1e-9], 10.0),
            Err(MethodError::DelayTooShort { .. })
        ));
        assert!(check_delays(Method::Rk4 { dt: 1e-3 }, &[1e-9], 10.0).is_ok());
        assert_eq!(MethodName::from_name("dopri5"), Some(MethodName::Dopri5));
        assert_eq!(MethodName::from_name("euler"), None);
    }
}
