//! Running a model over time: signals on its inputs, an integrator, samples every K steps,
//! and a clear stop when the solution blows up.

use crate::integrate::{
    Dopri5, Inputs, NewtonError, NewtonTrapezoid, Rk4, Trapezoid, TrapezoidError,
};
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
    /// A cell equation could not be evaluated (a square root of a negative number, a
    /// division by zero…) at time `t`.
    Domain {
        t: f64,
        cell: String,
        equation: String,
    },
    Trapezoid(TrapezoidError),
    /// dopri5's step size fell to rounding level at time `t` (a discontinuity against a
    /// tolerance the arithmetic cannot meet, or a solution that grows without bound): the
    /// run stopped before `t_end`. `blow_up` is the state growing fastest away from zero
    /// there, `(state, value, rate)`, when one grows on a time scale `value / rate` far
    /// below `t` (a blow-up in finite time); `None` when every state stays tame.
    StepTooSmall {
        t: f64,
        blow_up: Option<(usize, f64, f64)>,
    },
    /// The implicit step of a nonlinear model failed.
    Newton(NewtonError),
    /// The caller's `progress` asked to stop (an interrupt) after the step that reached `t`.
    Stopped {
        t: f64,
    },
}

/// The state growing away from zero fastest at `t`, as `(state, value, rate)`, if it has
/// grown a millionfold beyond its start (and beyond 1) and its time scale `value / rate`
/// is far below the rounding of `t`: a blow-up in finite time. A state near a switching
/// point (a discontinuity) is small, or moves towards zero, and is not taken for one.
fn blow_up(t: f64, x0: &[f64], x: &[f64], dx: &[f64]) -> Option<(usize, f64, f64)> {
    let horizon = 1e-9 * t.abs().max(1.0);
    let grown = |i: usize, v: f64| v.abs() > 1e6 * x0[i].abs().max(1.0);
    x.iter()
        .zip(dx)
        .enumerate()
        .filter(|(i, (v, r))| **v * **r > 0.0 && (**v / **r).abs() < horizon && grown(*i, **v))
        .min_by(|a, b| (a.1 .0 / a.1 .1).abs().total_cmp(&(b.1 .0 / b.1 .1).abs()))
        .map(|(i, (v, r))| (i, *v, *r))
}

/// What a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    pub steps: usize,
    pub rejected: usize,
    pub samples: usize,
    pub t_end: f64,
}

/// Passes every call through to a model, and remembers the first evaluation whose state
/// is finite (and not already blown up: every |x| < 1e100) but whose result is not, with
/// the cell and equation to blame.
struct Watch<'a> {
    inner: &'a mut dyn Model,
    found: Option<SimError>,
}

impl Watch<'_> {
    fn check(&mut self, t: f64, x: &[f64], u: &[f64], result: &[f64]) {
        let moderate = x.iter().all(|v| v.abs() < 1e100) && u.iter().all(|v| v.is_finite());
        if self.found.is_none() && moderate && first_bad(result).is_some() {
            if let Some((cell, equation)) = self.inner.explain_non_finite(t, x, u) {
                self.found = Some(SimError::Domain { t, cell, equation });
            }
        }
    }
}

impl Model for Watch<'_> {
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.inner.n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn input_names(&self) -> Vec<String> {
        self.inner.input_names()
    }
    fn output_names(&self) -> Vec<String> {
        self.inner.output_names()
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.inner.initial_state(x0)
    }
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.inner.derivatives(t, x, u, dx);
        self.check(t, x, u, dx);
    }
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.inner.outputs(t, x, u, y);
        self.check(t, x, u, y);
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_pattern()
    }
    fn jacobian(&mut self, t: f64, x: &[f64], u: &[f64], values: &mut [f64]) -> bool {
        self.inner.jacobian(t, x, u, values)
    }
    fn accept(&mut self, t: f64, x: &[f64], u: &[f64]) {
        self.inner.accept(t, x, u)
    }
    fn min_delay(&self) -> Option<f64> {
        self.inner.min_delay()
    }
}

/// After a run diverged: replay from the last finite state `(t, x)` over `h` in small RK4
/// steps, watching for the first cell equation that is not finite. `None` when no equation
/// is to blame (the solution itself grew without bound).
fn blame(
    model: &mut dyn Model,
    drive: &mut dyn Inputs,
    t: f64,
    x: &[f64],
    h: f64,
) -> Option<SimError> {
    let n = model.n_states();
    let mut watch = Watch {
        inner: model,
        found: None,
    };
    let mut x = x.to_vec();
    let mut u = vec![0.0; watch.n_inputs()];
    let mut y = vec![0.0; watch.n_outputs()];
    drive.eval(t, &mut u);
    watch.outputs(t, &x, &u, &mut y);
    let mut rk4 = Rk4::new(n, u.len());
    let sub = 100;
    for k in 0..sub {
        if watch.found.is_some() || first_bad(&x).is_some() {
            break;
        }
        rk4.step(
            &mut watch,
            drive,
            t + k as f64 * h / sub as f64,
            &mut x,
            h / sub as f64,
        );
    }
    watch.found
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
    simulate_with(model, drive, method, t_end, every, sample, &mut |t| {
        progress(t);
        true
    })
}

/// [`simulate`] with any source of inputs (a [`Drive`], a closure, a caller's own type), and
/// a `progress(t)` that may stop the run: when it returns `false`, the run ends with
/// [`SimError::Stopped`] (the samples so far have been recorded).
pub fn simulate_with(
    model: &mut dyn Model,
    drive: &mut dyn Inputs,
    method: Method,
    t_end: f64,
    every: usize,
    sample: &mut Recorder,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<RunStats, SimError> {
    let n = model.n_states();
    let mut run = Run {
        t_end,
        every: every.max(1),
        x: vec![0.0; n],
        u: vec![0.0; model.n_inputs()],
        y: vec![0.0; model.n_outputs()],
        stats: RunStats::default(),
    };
    model.initial_state(&mut run.x);
    drive.eval(0.0, &mut run.u);
    model.accept(0.0, &run.x, &run.u);
    match method {
        Method::Rk4 { dt } | Method::Trapezoid { dt } => {
            let implicit = matches!(method, Method::Trapezoid { .. });
            run.fixed_step(model, drive, dt, implicit, sample, progress)?;
        }
        Method::Dopri5 { rtol, atol, dt_out } => {
            let mut d = Dopri5::new(n, model.n_inputs(), rtol, atol);
            if let Some(tau) = model.min_delay() {
                // the delay history is interpolated (cubic) between accepted steps: keep them short
                d.h_max = tau / 100.0;
            }
            run.adaptive(model, drive, &mut d, dt_out, sample, progress)?;
        }
    }
    Ok(run.stats)
}

/// The state of a run of [`simulate_with`]: its end and sampling, the state, input and
/// output buffers, and the counts so far.
struct Run {
    t_end: f64,
    every: usize,
    x: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    stats: RunStats,
}

impl Run {
    /// Fixed steps of `dt` (the last one shorter to end at `t_end`): RK4, or the trapezoid
    /// rule when `implicit` (linear, or by Newton's method for a nonlinear model).
    fn fixed_step(
        &mut self,
        model: &mut dyn Model,
        drive: &mut dyn Inputs,
        dt: f64,
        implicit: bool,
        sample: &mut Recorder,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<(), SimError> {
        let Run {
            t_end,
            every,
            x,
            u,
            y,
            stats,
        } = self;
        let (t_end, every, n) = (*t_end, *every, x.len());
        let mut emit = |model: &mut dyn Model,
                        drive: &mut dyn Inputs,
                        t: f64,
                        x: &[f64],
                        stats: &mut RunStats| {
            drive.eval(t, u);
            model.outputs(t, x, u, y);
            sample(t, x, y);
            stats.samples += 1;
        };
        let steps = ((t_end / dt) - 1e-9).ceil().max(1.0) as usize;
        let mut rk4 = Rk4::new(n, model.n_inputs());
        let mut trap = match implicit && model.linear_parts().is_some() {
            true => Some(Trapezoid::new(model, dt).map_err(SimError::Trapezoid)?),
            false => None,
        };
        let mut newton = match implicit && trap.is_none() {
            true => Some(NewtonTrapezoid::new(model).map_err(SimError::Newton)?),
            false => None,
        };
        emit(model, drive, 0.0, x, stats);
        let mut x_prev = x.clone();
        for k in 0..steps {
            x_prev.copy_from_slice(x);
            let t = k as f64 * dt;
            let h = if k + 1 == steps { t_end - t } else { dt };
            match (&mut trap, &mut newton) {
                (Some(tr), _) if (h - dt).abs() <= 1e-12 * dt => tr.step(drive, t, x),
                (Some(_), _) => {
                    // a short last step: one trapezoid step of its own length
                    let mut last = Trapezoid::new(model, h).map_err(SimError::Trapezoid)?;
                    last.step(drive, t, x);
                }
                (None, Some(nt)) => {
                    if let Err(e) = nt.step(model, drive, t, h, x) {
                        return Err(
                            blame(model, drive, t, &x_prev, h).unwrap_or(SimError::Newton(e))
                        );
                    }
                }
                (None, None) => rk4.step(model, drive, t, x, h),
            }
            stats.steps += 1;
            let t1 = t + h;
            if let Some((state, value)) = first_bad(x) {
                if let Some(e) = blame(model, drive, t, &x_prev, h) {
                    return Err(e);
                }
                return Err(SimError::Diverged {
                    t: t1,
                    state,
                    value,
                });
            }
            if (k + 1).is_multiple_of(every) || k + 1 == steps {
                emit(model, drive, t1, x, stats);
            }
            if !progress(t1) {
                return Err(SimError::Stopped { t: t1 });
            }
        }
        stats.t_end = t_end;
        Ok(())
    }

    /// Adaptive Dormand–Prince steps with samples every `dt_out`; a blow-up or a step that
    /// shrinks to nothing is blamed on the equation that stopped being finite, if any.
    fn adaptive(
        &mut self,
        model: &mut dyn Model,
        drive: &mut dyn Inputs,
        d: &mut Dopri5,
        dt_out: f64,
        sample: &mut Recorder,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<(), SimError> {
        let Run {
            t_end,
            every,
            x,
            u,
            y,
            stats,
        } = self;
        let (t_end, every, n) = (*t_end, *every, x.len());
        let x_start = x.clone();
        let mut count = 0usize;
        let mut bad: Option<(f64, usize, f64)> = None;
        let mut stopped = None;
        let mut good = (0.0, x.clone());
        let mut on_out =
            |model: &mut dyn Model, inputs: &mut dyn Inputs, t: f64, xs: &[f64]| -> bool {
                if let Some((i, v)) = first_bad(xs) {
                    bad = Some((t, i, v));
                    return false;
                }
                good.0 = t;
                good.1.copy_from_slice(xs);
                if count.is_multiple_of(every) || t >= t_end {
                    inputs.eval(t, u);
                    model.outputs(t, xs, u, y);
                    sample(t, xs, y);
                    stats.samples += 1;
                }
                count += 1;
                if !progress(t) {
                    stopped = Some(t);
                    return false;
                }
                true
            };
        let reached = d.solve(model, drive, 0.0, t_end, dt_out, x, &mut on_out);
        if let Some(t) = stopped {
            return Err(SimError::Stopped { t });
        }
        if let Some((t, state, value)) = bad.or_else(|| first_bad(x).map(|(i, v)| (reached, i, v)))
        {
            let span = (t - good.0).max(f64::EPSILON);
            if let Some(e) = blame(model, drive, good.0, &good.1, span) {
                return Err(e);
            }
            return Err(SimError::Diverged { t, state, value });
        }
        stats.steps = d.stats.accepted;
        stats.rejected = d.stats.rejected;
        stats.t_end = reached;
        if reached < t_end - 1e-9 * t_end.abs().max(1.0) {
            // an equation that stops being finite just ahead (a mass matrix that stops
            // being positive definite) stalls the step rather than giving NaN states
            let probe = 1e-6 * reached.abs().max(1e-3);
            if let Some(e) = blame(model, drive, reached, x, probe) {
                return Err(e);
            }
            let mut dx = vec![0.0; n];
            drive.eval(reached, u);
            model.derivatives(reached, x, u, &mut dx);
            return Err(SimError::StepTooSmall {
                t: reached,
                blow_up: blow_up(reached, &x_start, x, &dx),
            });
        }
        Ok(())
    }
}
