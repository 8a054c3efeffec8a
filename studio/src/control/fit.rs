//! Fitting a model to measurements: the variables (tunable params, and placeholders `$name`
//! inside the input signals) with their bounds, the weighted sum of squared residuals at the
//! measurement times ([`crate::control::fit_data`]), minimised by Levenberg–Marquardt or
//! Nelder–Mead ([`crate::control::fit_solve`]); the Jacobian from forward sensitivities
//! ([`crate::control::fit_sensitivity`]) where the model allows, else from central
//! differences of whole runs; the statistics at the optimum
//! ([`crate::control::fit_report`]). `cellc fit` and Python's `Model.fit` call [`fit`].

use cellarray::integrate::Inputs;
use cellarray::signal::{placeholders, Signal, SignalError};
use cellarray::simulate::{simulate_with, Method, SimError};
use cellarray::{Model, SparseModel, StateSpace};
use nalgebra::DMatrix;

use crate::control::fit_data::{Measurements, Target};
pub use crate::control::fit_report::FitResult;
use crate::control::fit_sensitivity::Sensitivities;
use crate::control::fit_solve::{levenberg_marquardt, nelder_mead, LeastSquares, Limits};

/// A fit variable: a tunable param's name or a signal placeholder's (without `$`), its
/// start and its bounds (infinite for none).
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub start: f64,
    pub lo: f64,
    pub hi: f64,
}

/// The minimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// Levenberg–Marquardt with bounds, for smooth problems.
    LevenbergMarquardt,
    /// Nelder–Mead within the bounds, derivative-free (switching times, non-smooth models).
    NelderMead,
}

/// Where a variable's column of the Jacobian comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gradient {
    /// Forward sensitivities integrated beside the state (their right-hand side the model's
    /// symbolic tangent).
    Sensitivity,
    /// Central differences of whole runs, and why.
    Differences(Why),
}

/// Why a variable's derivatives are differences of whole runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Why {
    /// A signal placeholder (a switching time or level): signals are not differentiated.
    Placeholder,
    /// Asked for (`--differences`).
    Asked,
}

/// What to fit: the variables, the signal of each driven input (its text may hold
/// placeholders), other params held at values, the run's method and the search.
#[derive(Clone, Debug, PartialEq)]
pub struct FitRequest {
    pub variables: Vec<Variable>,
    /// `(input index, signal text)`.
    pub signals: Vec<(usize, String)>,
    /// Tunable params held at these values (not fitted).
    pub params: Vec<(String, f64)>,
    /// The initial state (`None`: the model's).
    pub x0: Option<Vec<f64>>,
    pub method: Method,
    pub solver: Solver,
    pub limits: Limits,
    /// Difference every variable, even where sensitivities are available.
    pub differences: bool,
}

/// What a fit tells its caller while it runs.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    pub iteration: usize,
    pub runs: usize,
    pub cost: f64,
    pub best: &'a [f64],
}

/// Why a fit could not start or go on. `Display` gives the message.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// `name` is neither a tunable param nor a placeholder of the signals.
    NotAVariable {
        name: String,
        params: Vec<String>,
        placeholders: Vec<String>,
    },
    /// A variable is given twice.
    Twice(String),
    /// The start is not within the bounds (or the bounds are not ordered).
    Bounds(Variable),
    /// No variables to fit.
    NoVariables,
    /// A held param is not tunable.
    Param(String),
    /// A signal does not parse: `(input, text, error)`.
    Signal(String, String, SignalError),
    /// Fewer measurements than variables.
    TooFew {
        measurements: usize,
        variables: usize,
    },
    /// The model's run failed at this point of the variables (`state`: the state that
    /// diverged, by name, when one did).
    Run {
        at: Vec<(String, f64)>,
        error: SimError,
        state: String,
    },
    /// The params at this point give an unphysical model (a mass or delay time ≤ 0).
    Unphysical { at: Vec<(String, f64)>, why: String },
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitError::NotAVariable {
                name,
                params,
                placeholders,
            } => write!(
                f,
                "`{name}` is neither a tunable param nor a signal placeholder; the tunable \
                 params are: {}; the placeholders: {}",
                list(params),
                list(
                    &placeholders
                        .iter()
                        .map(|p| format!("${p}"))
                        .collect::<Vec<_>>()
                )
            ),
            FitError::Twice(name) => write!(f, "variable `{name}` is given twice"),
            FitError::Bounds(v) => write!(
                f,
                "variable `{}`: the start {} is not within the bounds [{}, {}]",
                v.name, v.start, v.lo, v.hi
            ),
            FitError::NoVariables => write!(f, "nothing to fit: give at least one variable"),
            FitError::Param(e) => f.write_str(e),
            FitError::Signal(input, text, e) => {
                f.write_str(&e.explain(&format!("input `{input}`"), text))
            }
            FitError::TooFew {
                measurements,
                variables,
            } => write!(
                f,
                "{measurements} measured values cannot determine {variables} variables"
            ),
            FitError::Run { at, error, state } => write!(
                f,
                "the model's run failed at {}: {}",
                point(at),
                sim_error(error, state)
            ),
            FitError::Unphysical { at, why } => write!(f, "at {}: {why}", point(at)),
        }
    }
}

impl std::error::Error for FitError {}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".into()
    } else {
        names.join(", ")
    }
}

/// `a = 1, b = 2`.
pub fn point(at: &[(String, f64)]) -> String {
    let parts: Vec<String> = at.iter().map(|(n, v)| format!("{n} = {v}")).collect();
    parts.join(", ")
}

/// A run's failure in a sentence (`state`: the name of the state that diverged).
fn sim_error(e: &SimError, state: &str) -> String {
    match e {
        SimError::Diverged { t, value, .. } => format!(
            "the simulation diverged at t = {t:e} s (state `{state}` became {value}); try a \
             smaller step, or narrower bounds"
        ),
        SimError::Domain { t, cell, equation } => {
            format!("at t = {t:e} s, {cell}: `{equation}` cannot be evaluated")
        }
        SimError::StepTooSmall { t, .. } => {
            format!("dopri5's step fell to rounding level at t = {t:e} s")
        }
        SimError::Stopped { t } => format!("stopped at t = {t:e} s"),
        SimError::Trapezoid(e) => e.to_string(),
        SimError::Newton(e) => e.to_string(),
    }
}

/// What a variable is in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Param(usize),
    Placeholder,
}

/// Fit `request` to `data` on model `ss`. `watch` sees every iteration and stops the search
/// (keeping the best point so far) by returning `false`.
pub fn fit(
    ss: &StateSpace,
    data: &Measurements,
    request: &FitRequest,
    watch: &mut dyn FnMut(&Progress) -> bool,
) -> Result<FitResult, FitError> {
    let mut eval = Evaluator::new(ss, data, request, watch)?;
    let v = &request.variables;
    let p0: Vec<f64> = v.iter().map(|v| v.start).collect();
    let lo: Vec<f64> = v.iter().map(|v| v.lo).collect();
    let hi: Vec<f64> = v.iter().map(|v| v.hi).collect();
    let found = match request.solver {
        Solver::LevenbergMarquardt => {
            levenberg_marquardt(&mut eval, &p0, &lo, &hi, request.limits)?
        }
        Solver::NelderMead => nelder_mead(&mut eval, &p0, &lo, &hi, request.limits)?,
    };
    // the statistics at the optimum: its residuals and Jacobian
    let mut r = vec![0.0; eval.n_residuals()];
    let mut j = DMatrix::zeros(r.len(), p0.len());
    eval.jacobian(&found.p, &mut r, &mut j)?;
    let fitted = eval.observe(&found.p)?;
    Ok(FitResult::new(
        request,
        data,
        &found,
        &eval.gradients,
        &r,
        &j,
        fitted,
        eval.runs,
    ))
}

/// The weighted residuals `r` (column by column, each over the times) and their Jacobian
/// `∂r/∂p` at `p` as [`fit`] takes them (sensitivities where it can): for tests and
/// benchmarks that compare them with other derivatives.
pub fn residuals_and_jacobian(
    ss: &StateSpace,
    data: &Measurements,
    request: &FitRequest,
    p: &[f64],
) -> Result<(Vec<f64>, DMatrix<f64>), FitError> {
    let mut watch = |_: &Progress| true;
    let mut eval = Evaluator::new(ss, data, request, &mut watch)?;
    let mut r = vec![0.0; eval.n_residuals()];
    let mut j = DMatrix::zeros(r.len(), p.len());
    eval.jacobian(p, &mut r, &mut j)?;
    Ok((r, j))
}

/// The residuals and Jacobian of a fit, by running the model.
struct Evaluator<'a> {
    model: SparseModel,
    data: &'a Measurements,
    request: &'a FitRequest,
    names: Vec<String>,
    inputs: Vec<String>,
    kinds: Vec<Kind>,
    gradients: Vec<Gradient>,
    runs: usize,
    watch: &'a mut dyn FnMut(&Progress) -> bool,
}

impl<'a> Evaluator<'a> {
    fn new(
        ss: &StateSpace,
        data: &'a Measurements,
        request: &'a FitRequest,
        watch: &'a mut dyn FnMut(&Progress) -> bool,
    ) -> Result<Evaluator<'a>, FitError> {
        let mut model = SparseModel::new(ss);
        for (name, value) in &request.params {
            model
                .set_param(name, *value)
                .map_err(|e| FitError::Param(e.to_string()))?;
        }
        if let Some(x0) = &request.x0 {
            model.set_initial_state(x0);
        }
        let kinds = kinds(&model, request)?;
        let why = request.differences.then_some(Why::Asked);
        let gradients = kinds
            .iter()
            .map(|k| match (k, why) {
                (Kind::Placeholder, _) => Gradient::Differences(Why::Placeholder),
                (Kind::Param(_), Some(w)) => Gradient::Differences(w),
                (Kind::Param(_), None) => Gradient::Sensitivity,
            })
            .collect();
        let n = request.variables.len();
        if data.len() < n {
            return Err(FitError::TooFew {
                measurements: data.len(),
                variables: n,
            });
        }
        let mut e = Evaluator {
            model,
            data,
            request,
            names: request.variables.iter().map(|v| v.name.clone()).collect(),
            inputs: ss.inputs.clone(),
            kinds,
            gradients,
            runs: 0,
            watch,
        };
        // every signal parses at the start (a placeholder without a variable is named here)
        let p0: Vec<f64> = request.variables.iter().map(|v| v.start).collect();
        e.set(&p0)?;
        Ok(e)
    }

    fn at(&self, p: &[f64]) -> Vec<(String, f64)> {
        self.names.iter().cloned().zip(p.iter().copied()).collect()
    }

    /// A failed run at `p` (with the sensitivities by the variables `params`, if any), its
    /// state named.
    fn failed(&self, p: &[f64], error: SimError, params: &[usize]) -> FitError {
        let names = self.model.state_names();
        let n = names.len();
        let state = match &error {
            SimError::Diverged { state, .. } if *state < n => names[*state].clone(),
            SimError::Diverged { state, .. } => {
                let by = params
                    .get(state / n - 1)
                    .map_or("?", |&k| self.names[k].as_str());
                format!("d({})/d({by})", names[state % n])
            }
            _ => String::new(),
        };
        FitError::Run {
            at: self.at(p),
            error,
            state,
        }
    }

    /// Set the params of `p` on the model and build the signals: the inputs of a run.
    fn set(&mut self, p: &[f64]) -> Result<Drive, FitError> {
        for (k, kind) in self.kinds.iter().enumerate() {
            if let Kind::Param(i) = kind {
                self.model.set_param_index(*i, p[k]);
            }
        }
        self.model
            .check_params()
            .map_err(|e| FitError::Unphysical {
                at: self.at(p),
                why: e.to_string(),
            })?;
        let value = |name: &str| self.names.iter().position(|n| n == name).map(|k| p[k]);
        let mut signals = vec![None; self.inputs.len()];
        for (input, text) in &self.request.signals {
            let s = Signal::parse_with(text, &value)
                .map_err(|e| FitError::Signal(self.inputs[*input].clone(), text.clone(), e))?;
            signals[*input] = Some(s.with_stream(*input as u64));
        }
        Ok(Drive(signals))
    }

    /// The model at the measurement times for `p`: `[column][time]`.
    fn observe(&mut self, p: &[f64]) -> Result<Vec<Vec<f64>>, FitError> {
        let mut drive = self.set(p)?;
        let (nt, nc) = (self.data.t.len(), self.data.columns.len());
        let targets: Vec<Target> = self.data.columns.iter().map(|c| c.target).collect();
        let mut obs = Observer::new(&self.data.t, nc);
        let pick = |x: &[f64], y: &[f64], out: &mut [f64]| {
            for (o, t) in out.iter_mut().zip(&targets) {
                *o = match *t {
                    Target::Output(i) => y[i],
                    Target::State(i) => x[i],
                };
            }
        };
        self.runs += 1;
        let method = self.request.method;
        run(
            &mut self.model,
            &mut drive,
            method,
            &self.data.t,
            &mut obs,
            &pick,
        )
        .map_err(|error| self.failed(p, error, &[]))?;
        Ok((0..nc)
            .map(|c| (0..nt).map(|k| obs.values[k][c]).collect())
            .collect())
    }

    /// The observed columns and their derivatives by the params `params` (variable indices)
    /// from one run with sensitivities: `[block][column][time]`, block 0 the values.
    fn observe_sensitive(
        &mut self,
        p: &[f64],
        params: &[usize],
    ) -> Result<Vec<Vec<Vec<f64>>>, FitError> {
        let mut drive = self.set(p)?;
        let (nt, nc) = (self.data.t.len(), self.data.columns.len());
        let (n, m) = (self.model.n_states(), self.model.n_outputs());
        let targets: Vec<Target> = self.data.columns.iter().map(|c| c.target).collect();
        let blocks = params.len() + 1;
        let pick = |x: &[f64], y: &[f64], out: &mut [f64]| {
            for b in 0..blocks {
                for (c, t) in targets.iter().enumerate() {
                    out[b * nc + c] = match *t {
                        Target::Output(i) => y[b * m + i],
                        Target::State(i) => x[b * n + i],
                    };
                }
            }
        };
        let index: Vec<usize> = params
            .iter()
            .map(|&k| match self.kinds[k] {
                Kind::Param(i) => i,
                Kind::Placeholder => unreachable!("placeholders are differenced"),
            })
            .collect();
        let mut obs = Observer::new(&self.data.t, nc * blocks);
        self.runs += 1;
        let method = self.request.method;
        let mut aug = Sensitivities::new(&mut self.model, index);
        let ran = run(&mut aug, &mut drive, method, &self.data.t, &mut obs, &pick);
        ran.map_err(|error| self.failed(p, error, params))?;
        Ok((0..blocks)
            .map(|b| {
                (0..nc)
                    .map(|c| (0..nt).map(|k| obs.values[k][b * nc + c]).collect())
                    .collect()
            })
            .collect())
    }

    /// The weighted residuals of observed columns `y` (`[column][time]`), or of their
    /// derivatives (`derivative`: no measured values subtracted), into `r`.
    fn weigh(&self, y: &[Vec<f64>], derivative: bool, mut r: impl FnMut(usize, f64)) {
        let nt = self.data.t.len();
        for (c, col) in self.data.columns.iter().enumerate() {
            let w = col.weight.sqrt();
            for (k, (model, value)) in y[c].iter().zip(&col.values).enumerate() {
                let measured = if derivative { 0.0 } else { *value };
                r(c * nt + k, w * (model - measured));
            }
        }
    }
}

/// The step of a fixed-step method, or dopri5's output interval.
fn sample_interval(m: Method) -> f64 {
    match m {
        Method::Rk4 { dt } | Method::Trapezoid { dt } => dt,
        Method::Dopri5 { dt_out, .. } => dt_out,
    }
}

/// The difference step for a param at `v`.
fn step(v: f64) -> f64 {
    1e-6 * v.abs().max(1e-6)
}

/// The kind of each variable, checked: known, given once, its start within its bounds.
fn kinds(model: &SparseModel, request: &FitRequest) -> Result<Vec<Kind>, FitError> {
    if request.variables.is_empty() {
        return Err(FitError::NoVariables);
    }
    let mut found: Vec<String> = Vec::new();
    for (_, text) in &request.signals {
        for (name, _) in placeholders(text) {
            if !found.contains(&name) {
                found.push(name);
            }
        }
    }
    let mut kinds = Vec::new();
    for (k, v) in request.variables.iter().enumerate() {
        if request.variables[..k].iter().any(|w| w.name == v.name) {
            return Err(FitError::Twice(v.name.clone()));
        }
        let ordered = v.lo <= v.hi && !v.lo.is_nan() && !v.hi.is_nan();
        if !(ordered && v.start.is_finite() && v.lo <= v.start && v.start <= v.hi) {
            return Err(FitError::Bounds(v.clone()));
        }
        let param = model.param_names().iter().position(|n| *n == v.name);
        kinds.push(match param {
            Some(i) => Kind::Param(i),
            None if found.contains(&v.name) => Kind::Placeholder,
            None => {
                return Err(FitError::NotAVariable {
                    name: v.name.clone(),
                    params: model.param_names().to_vec(),
                    placeholders: found,
                })
            }
        });
    }
    Ok(kinds)
}

impl LeastSquares for Evaluator<'_> {
    type Error = FitError;

    fn n_residuals(&self) -> usize {
        self.data.len()
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), FitError> {
        let y = self.observe(p)?;
        self.weigh(&y, false, |i, v| r[i] = v);
        Ok(())
    }

    fn jacobian(&mut self, p: &[f64], r: &mut [f64], j: &mut DMatrix<f64>) -> Result<(), FitError> {
        let sensitive: Vec<usize> = (0..p.len())
            .filter(|&k| self.gradients[k] == Gradient::Sensitivity)
            .collect();
        if sensitive.is_empty() {
            self.residuals(p, r)?;
        } else {
            let blocks = self.observe_sensitive(p, &sensitive)?;
            self.weigh(&blocks[0], false, |i, v| r[i] = v);
            for (b, &k) in sensitive.iter().enumerate() {
                self.weigh(&blocks[b + 1], true, |i, v| j[(i, k)] = v);
            }
        }
        let v = &self.request.variables;
        let mut q = p.to_vec();
        let (mut plus, mut minus) = (vec![0.0; r.len()], vec![0.0; r.len()]);
        for k in (0..p.len()).filter(|k| !sensitive.contains(k)) {
            // a signal's time enters a run at the step's resolution: difference over one
            // step (or output interval) at least
            let h = match self.kinds[k] {
                Kind::Placeholder => {
                    (1e-4 * p[k].abs().max(1e-3)).max(sample_interval(self.request.method))
                }
                Kind::Param(_) => step(p[k]),
            };
            // central where the bounds allow, else one-sided
            let (up, down) = ((p[k] + h).min(v[k].hi), (p[k] - h).max(v[k].lo));
            q[k] = up;
            self.residuals(&q, &mut plus)?;
            q[k] = down;
            self.residuals(&q, &mut minus)?;
            q[k] = p[k];
            for i in 0..r.len() {
                j[(i, k)] = (plus[i] - minus[i]) / (up - down);
            }
        }
        Ok(())
    }

    fn keep_going(&mut self, iteration: usize, best: &[f64], cost: f64) -> bool {
        (self.watch)(&Progress {
            iteration,
            runs: self.runs,
            cost,
            best,
        })
    }
}

/// The signals of a run.
struct Drive(Vec<Option<Signal>>);

impl Inputs for Drive {
    fn eval(&mut self, t: f64, u: &mut [f64]) {
        for (ui, s) in u.iter_mut().zip(&self.0) {
            *ui = s.as_ref().map_or(0.0, |s| s.value(t));
        }
    }
}

/// The observed values at the measurement times, linearly interpolated between the run's
/// samples (exact where a time is a sample's).
struct Observer<'t> {
    times: &'t [f64],
    prev: (f64, Vec<f64>),
    now: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl<'t> Observer<'t> {
    fn new(times: &'t [f64], width: usize) -> Observer<'t> {
        Observer {
            times,
            prev: (f64::NEG_INFINITY, vec![0.0; width]),
            now: vec![0.0; width],
            values: Vec::with_capacity(times.len()),
        }
    }

    fn sample(&mut self, t: f64) {
        while let Some(&tk) = self.times.get(self.values.len()) {
            if tk > t + 1e-9 * t.abs().max(1e-9) {
                break;
            }
            let (t0, y0) = &self.prev;
            // the first sample (t0 = −∞) and a time that is a sample's take the sample
            let w = if t > *t0 && t0.is_finite() {
                ((tk - t0) / (t - t0)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let v = y0
                .iter()
                .zip(&self.now)
                .map(|(a, b)| a + w * (b - a))
                .collect();
            self.values.push(v);
        }
        self.prev.0 = t;
        self.prev.1.copy_from_slice(&self.now);
    }
}

/// How many steps (or output intervals `h`) apart the run's samples may be: the greatest
/// common divisor of the measurement times in steps when every time is a whole number of
/// steps (to 1e-9 of one), so that the samples fall on the times; else 1.
fn sampling(times: &[f64], h: f64) -> usize {
    let mut g: u64 = 0;
    for &t in times {
        let k = (t / h).round();
        if (t / h - k).abs() > 1e-9 * k.max(1.0) {
            return 1;
        }
        let (mut a, mut b) = (g, k as u64);
        while b != 0 {
            (a, b) = (b, a % b);
        }
        g = a;
    }
    g.max(1) as usize
}

/// Writes the observed values of a sample `(x, y)` into `out`.
type Pick<'a> = dyn Fn(&[f64], &[f64], &mut [f64]) + 'a;

/// One run of `model` to the last measurement time, `obs` fed by `pick(x, y, out)`.
fn run(
    model: &mut dyn Model,
    drive: &mut Drive,
    method: Method,
    times: &[f64],
    obs: &mut Observer,
    pick: &Pick<'_>,
) -> Result<(), SimError> {
    // to the first step (or output interval) at or after the last time, so that every time
    // lies between two samples of the regular grid
    let h = sample_interval(method);
    let last = times.last().copied().unwrap_or(0.0);
    let t_end = ((last / h - 1e-9).ceil().max(1.0) * h).max(last);
    let mut sample = |t: f64, x: &[f64], y: &[f64]| {
        pick(x, y, &mut obs.now);
        obs.sample(t);
    };
    let every = sampling(times, h);
    simulate_with(model, drive, method, t_end, every, &mut sample, &mut |_| {
        true
    })?;
    // a last time past the last sample by rounding takes the last sample
    while obs.values.len() < times.len() {
        obs.values.push(obs.now.clone());
    }
    Ok(())
}
