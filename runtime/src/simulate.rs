//! Running a model over time: signals on its inputs, an integrator, samples every K steps,
//! and a clear stop when the solution blows up.

use crate::integrate::{Dopri5, Inputs, Rk4, Trapezoid, TrapezoidError};
use crate::signal::Signal;
use crate::Model;

/// Receives `(t, x, y)` at each sample.
pub type Recorder<'a> = dyn FnMut(f64, &[f64], &[f64]) + 'a;

/// The integration method and its step or tolerances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    Rk4 {
        dt: f64,
    },
    Trapezoid {
        dt: f64,
    },
    /// Adaptive; samples come every `dt_out` (dense output).
    Dopri5 {
        rtol: f64,
        atol: f64,
        dt_out: f64,
    },
}

/// One signal (or nothing: 0) per model input.
pub struct Drive {
    pub signals: Vec<Option<Signal>>,
}

impl Inputs for Drive {
    fn eval(&mut self, t: f64, u: &mut [f64]) {
        for (ui, s) in u.iter_mut().zip(&self.signals) {
            *ui = s.as_ref().map_or(0.0, |s| s.value(t));
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A state became NaN or infinite.
    Diverged {
        t: f64,
        state: usize,
        value: f64,
    },
    Trapezoid(TrapezoidError),
}

/// What a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    pub steps: usize,
    pub rejected: usize,
    pub samples: usize,
    pub t_end: f64,
}

fn first_bad(x: &[f64]) -> Option<(usize, f64)> {
    x.iter().position(|v| !v.is_finite()).map(|i| (i, x[i]))
}

/// Simulate from the model's initial state over `[0, t_end]`. `sample(t, x, y)` is called
/// at t = 0, after every `every`-th step (or output interval) and at `t_end`; `progress(t)`
/// after each step.
pub fn simulate(
    model: &mut dyn Model,
    drive: &mut Drive,
    method: Method,
    t_end: f64,
    every: usize,
    sample: &mut Recorder,
    progress: &mut dyn FnMut(f64),
) -> Result<RunStats, SimError> {
    let n = model.n_states();
    let every = every.max(1);
    let mut x = vec![0.0; n];
    model.initial_state(&mut x);
    let mut u = vec![0.0; model.n_inputs()];
    let mut y = vec![0.0; model.n_outputs()];
    let mut stats = RunStats::default();
    let mut emit =
        |model: &mut dyn Model, drive: &mut Drive, t: f64, x: &[f64], stats: &mut RunStats| {
            drive.eval(t, &mut u);
            model.outputs(t, x, &u, &mut y);
            sample(t, x, &y);
            stats.samples += 1;
        };
    match method {
        Method::Rk4 { dt } | Method::Trapezoid { dt } => {
            let steps = ((t_end / dt) - 1e-9).ceil().max(1.0) as usize;
            let mut rk4 = Rk4::new(n, model.n_inputs());
            let mut trap = match method {
                Method::Trapezoid { .. } => {
                    Some(Trapezoid::new(model, dt).map_err(SimError::Trapezoid)?)
                }
                _ => None,
            };
            emit(model, drive, 0.0, &x, &mut stats);
            for k in 0..steps {
                let t = k as f64 * dt;
                let h = if k + 1 == steps { t_end - t } else { dt };
                match &mut trap {
                    Some(tr) if (h - dt).abs() <= 1e-12 * dt => tr.step(drive, t, &mut x),
                    Some(_) => {
                        // a short last step: one trapezoid step of its own length
                        let mut last = Trapezoid::new(model, h).map_err(SimError::Trapezoid)?;
                        last.step(drive, t, &mut x);
                    }
                    None => rk4.step(model, drive, t, &mut x, h),
                }
                stats.steps += 1;
                let t1 = t + h;
                if let Some((state, value)) = first_bad(&x) {
                    return Err(SimError::Diverged {
                        t: t1,
                        state,
                        value,
                    });
                }
                if (k + 1).is_multiple_of(every) || k + 1 == steps {
                    emit(model, drive, t1, &x, &mut stats);
                }
                progress(t1);
            }
            stats.t_end = t_end;
        }
        Method::Dopri5 { rtol, atol, dt_out } => {
            let mut d = Dopri5::new(n, model.n_inputs(), rtol, atol);
            let mut count = 0usize;
            let mut bad: Option<(f64, usize, f64)> = None;
            let mut on_out =
                |model: &mut dyn Model, inputs: &mut dyn Inputs, t: f64, xs: &[f64]| -> bool {
                    if let Some((i, v)) = first_bad(xs) {
                        bad = Some((t, i, v));
                        return false;
                    }
                    if count.is_multiple_of(every) || t >= t_end {
                        inputs.eval(t, &mut u);
                        model.outputs(t, xs, &u, &mut y);
                        sample(t, xs, &y);
                        stats.samples += 1;
                    }
                    count += 1;
                    progress(t);
                    true
                };
            let reached = d.solve(model, drive, 0.0, t_end, dt_out, &mut x, &mut on_out);
            if let Some((t, state, value)) =
                bad.or_else(|| first_bad(&x).map(|(i, v)| (reached, i, v)))
            {
                return Err(SimError::Diverged { t, state, value });
            }
            stats.steps = d.stats.accepted;
            stats.rejected = d.stats.rejected;
            stats.t_end = reached;
        }
    }
    Ok(stats)
}
