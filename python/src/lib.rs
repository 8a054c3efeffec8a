//! The native half of the Python package `cellarray` (`cellarray._native`): a thin shell
//! over the library entry points the CLI uses — `cellc` (compile, stamp, topologies), the
//! runtime (`SparseModel`, `simulate_with`, signals, morphological computation) and
//! `cellarray-studio` (analysis, the topology sweep). The Python half
//! (`cellarray/__init__.py`) checks and converts arguments, builds NumPy and SciPy objects
//! from what this returns, and documents the API.
//!
//! Numbers cross as `bytes` of native-endian `f64` (NumPy views them without a copy) or as
//! lists. Long calls run with the GIL released and look for Ctrl-C every tenth of a second
//! or so (simulations and sweeps between steps; the analysis and MC, which have no place to
//! stop, on a thread of their own that an interrupt abandons); an input given as a Python
//! callable takes the GIL for each of its calls.

mod fit;

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use pyo3::create_exception;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use cellarray::integrate::Inputs;
use cellarray::mc::{Estimator, Run};
use cellarray::method::{MethodError, MethodName, MethodRequest};
use cellarray::signal::Signal;
use cellarray::simulate::{simulate_with, Method, RunStats, SimError};
use cellarray::start::{start_state, Crossing, LimitWatch, Posture, StateValue};
use cellarray::{Model as _, SparseModel, StateSpace};
use cellc::diagnostics::SourceMap;
use cellc::topology::enumerate::{self, Enumerator};
use cellc::topology::{canon, Fingerprint, Topology};

create_exception!(
    cellarray._native,
    CompileError,
    PyValueError,
    "A model that does not compile or cannot be stamped; the message is the located \
     diagnostic text (file:line:col, the source line, a caret)."
);
create_exception!(
    cellarray._native,
    TrimInfeasible,
    PyValueError,
    "No inputs within the bounds hold the posture at rest: the message names the coordinate \
     whose generalized force (or the state whose derivative) stays unbalanced and the nearest \
     point found."
);

create_exception!(
    cellarray._native,
    LimitWarning,
    pyo3::exceptions::PyUserWarning,
    "A coordinate left its joint limits during a run (the first time for each coordinate: \
     its name, its limits, the time and the value, checked at the recorded samples)."
);
create_exception!(
    cellarray._native,
    SimulationError,
    PyRuntimeError,
    "A simulation that could not go on (it diverged, an equation could not be evaluated, \
     the implicit step failed)."
);

/// How often a long call looks for Ctrl-C.
const SIGNAL_CHECK: Duration = Duration::from_millis(100);

/// `bytes` holding `v` as native-endian `f64`s: one copy of the whole buffer.
fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyBytes>> {
    PyBytes::new_with(py, v.len() * 8, |buf: &mut [u8]| {
        for (chunk, x) in buf.chunks_exact_mut(8).zip(v) {
            chunk.copy_from_slice(&x.to_ne_bytes());
        }
        Ok(())
    })
}

/// Whether Ctrl-C was pressed: checks at most every [`SIGNAL_CHECK`], taking the GIL.
struct Interrupts {
    last: Instant,
}

impl Interrupts {
    fn new() -> Interrupts {
        Interrupts {
            last: Instant::now(),
        }
    }
    fn check(&mut self) -> PyResult<()> {
        if self.last.elapsed() < SIGNAL_CHECK {
            return Ok(());
        }
        self.last = Instant::now();
        Python::attach(|py| py.check_signals())
    }
}

/// Run `f` on a thread of its own while this one, without the GIL, waits for it and looks
/// for Ctrl-C: on an interrupt the call returns `KeyboardInterrupt` at once and the thread is
/// left to finish on its own (its result dropped). For work that has no place to stop.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    f: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    py.detach(move || loop {
        match rx.recv_timeout(SIGNAL_CHECK) {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Python::attach(|py| py.check_signals())?,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "internal error: the computation stopped without a result (a panic); please report it",
                ))
            }
        }
    })
}

/// A compiled and stamped model, with the module it came from (for the analysis) and the
/// files it was read from (for shipping it to other machines).
#[pyclass(frozen, module = "cellarray._native")]
struct NativeModel {
    ss: StateSpace,
    module: cellc::ir::Module,
    files: Vec<(String, String)>,
    warnings: String,
}

/// A diagnostic as Python gets it: `(severity, code, message, file, line, column, notes)`.
type PyDiagnostic = (
    &'static str,
    Option<&'static str>,
    String,
    Option<String>,
    Option<usize>,
    Option<usize>,
    Vec<String>,
);

fn py_diagnostic(d: cellc::diagnostics::Located) -> PyDiagnostic {
    let severity = match d.severity {
        cellc::diagnostics::Severity::Error => "error",
        cellc::diagnostics::Severity::Warning => "warning",
    };
    (
        severity, d.code, d.message, d.file, d.line, d.column, d.notes,
    )
}

/// A `CompileError` whose message is `text` and whose `diagnostics` attribute holds
/// `diagnostics` (the Python half turns them into `cellarray.Diagnostic`s).
fn compile_error(text: String, diagnostics: Vec<PyDiagnostic>) -> PyErr {
    let err = CompileError::new_err(text);
    Python::attach(|py| {
        let _ = err.value(py).setattr("diagnostics", diagnostics);
    });
    err
}

/// Model `model` of `input` (or, when `None`, the file's one model: see
/// `Module::sole_model`), compiled and stamped by the library's `compile` and
/// `stamp_compiled`; a failure is a `CompileError` with the text `cellc` prints (the located
/// diagnostics and the summary line) and the diagnostics as data.
fn build(
    input: cellc::driver::Input<'_>,
    shown: &str,
    model: Option<&str>,
    max_cells: Option<u64>,
) -> PyResult<NativeModel> {
    let mut options = cellc::CompileOptions::default();
    if let Some(n) = max_cells {
        options.max_cells = n;
    }
    let c = cellc::driver::compile_with(input, &options);
    let model = match (model, c.module.as_ref().filter(|_| !c.has_errors())) {
        (Some(m), _) => m.to_string(),
        (None, Some(module)) => match module.sole_model() {
            Ok(m) => m.to_string(),
            Err(names) => {
                let text = match names.is_empty() {
                    true => format!("{shown} defines no array or system to load"),
                    false => format!(
                        "{shown} defines {} models ({}): name the one to load, e.g. load(path, \"{}\")",
                        names.len(),
                        names.join(", "),
                        names[0]
                    ),
                };
                return Err(PyValueError::new_err(text));
            }
        },
        (None, None) => String::new(),
    };
    let ss = cellc::driver::stamp_compiled(&c, &model).map_err(|e| {
        let text = c.failure_text(&e, shown, &model, false);
        let diagnostics = c
            .failure_diagnostics(&e)
            .into_iter()
            .map(py_diagnostic)
            .collect();
        compile_error(text.trim_end().to_string(), diagnostics)
    })?;
    let warnings = c.warnings_for(&model, false);
    let Some(module) = c.module else {
        return Err(compile_error(cellc::driver::summary(shown, 0), Vec::new()));
    };
    Ok(NativeModel {
        ss,
        module,
        files: files_read(&c.sources),
        warnings,
    })
}

/// A method request's error in Python's words (its argument names).
fn method_error(e: MethodError, req: &MethodRequest) -> PyErr {
    let t_end = req.t_end;
    let name = |m: MethodName| m.name();
    PyValueError::new_err(match e {
        MethodError::BadTEnd => format!("t_end must be a positive time, not {t_end}"),
        MethodError::BadDt { dt } => format!("dt must be a positive step, not {dt}"),
        MethodError::StepLongerThanRun { dt } => {
            format!("dt = {dt:e} is longer than the whole run (t_end = {t_end:e})")
        }
        MethodError::TolerancesIgnored { method } => format!(
            "rtol and atol set dopri5's tolerances; method='{}' takes a fixed step dt and \
             would ignore them",
            name(method)
        ),
        MethodError::NeedsStep { method } => {
            format!("method='{}' needs a step: give dt", name(method))
        }
        MethodError::TooManySteps { dt, steps } => {
            format!("t_end {t_end:e} with dt {dt:e} is {steps:.1e} steps: this run would not end")
        }
        MethodError::BadTolerances => "rtol and atol must be positive".to_string(),
        MethodError::TooManySamples { dt, samples } => {
            format!("dt {dt:e} is dopri5's output interval: {samples:.1e} samples would not end")
        }
        MethodError::DelayTooShort { tau, .. } => format!(
            "the shortest delay time is {tau:e} s, and dopri5 keeps its steps below a \
             hundredth of it; use a fixed step (method='rk4', dt=…)"
        ),
    })
}

/// A trim request's error in Python's words: the argument (`hold`, `free`, `bounds`,
/// `u_des`, `inputs`, `params`) and what is wrong with it; an unknown name is a `KeyError`.
fn request_error(
    e: &cellarray_studio::control::trim_request::RequestError,
    req: &cellarray_studio::control::trim_request::TrimRequest,
    ss: &StateSpace,
) -> PyErr {
    use cellarray_studio::control::trim_request::RequestError as E;
    let model = &ss.model;
    let mech = &ss.mechanism;
    match e {
        E::HeldTwice { name } => PyValueError::new_err(format!("hold: `{name}` is held twice")),
        E::OutsideLimits { k, lo, hi } => {
            let h = &req.hold[*k];
            let show = |x: f64| match h.degrees {
                true => format!("{:.1}°", x.to_degrees()),
                false => format!("{x}"),
            };
            PyValueError::new_err(format!(
                "hold: `{}` is outside the limits of `{}`, [{}, {}]",
                h.name,
                h.name,
                show(*lo),
                show(*hi)
            ))
        }
        E::UnknownHold { k } => PyKeyError::new_err(format!(
            "hold: {model} has no coordinate or state `{}` (coordinates: {}; states: {})",
            req.hold[*k].name,
            mech.names.join(", "),
            ss.states.join(", ")
        )),
        E::NothingHeld => PyValueError::new_err(
            "hold: nothing to hold; give the posture, e.g. hold={\"psi\": \"76.4deg\"}",
        ),
        E::BadBounds => PyValueError::new_err(format!(
            "bounds must be two finite numbers (low, high) with low <= high, not {:?}",
            req.bounds
        )),
        E::NoMatch { k } => PyKeyError::new_err(format!(
            "free: `{}` matches no input of {model} (its inputs: {})",
            req.free[*k],
            ss.inputs.join(", ")
        )),
        E::NoFree => PyValueError::new_err(
            "free: no free inputs; name the inputs the solve may choose, e.g. free=\"*.u\"",
        ),
        E::BadUDes => PyValueError::new_err("u_des must be a finite number"),
        E::UnknownInput { k } => PyKeyError::new_err(format!(
            "inputs: {model} has no input `{}` (its inputs: {})",
            req.inputs[*k].0,
            ss.inputs.join(", ")
        )),
        E::AlsoFree { k } => PyValueError::new_err(format!(
            "inputs: `{}` is also free; give it one role",
            req.inputs[*k].0
        )),
        E::UnknownParam { k } => {
            let names: Vec<&str> = ss.params.iter().map(|p| p.0.as_str()).collect();
            PyKeyError::new_err(format!(
                "params: {model} has no tunable param `{}` (its params: {})",
                req.params[*k].0,
                names.join(", ")
            ))
        }
    }
}

/// Every file a compilation read, `(absolute path, text)`, the first being the model's own
/// (by its shown name when it was a string).
fn files_read(sources: &SourceMap) -> Vec<(String, String)> {
    sources
        .files()
        .filter(|(name, _)| *name != "<prelude>")
        .map(|(name, text)| {
            let path = Path::new(name);
            let shown = match path.exists() {
                true => {
                    std::path::absolute(path).map_or(name.to_string(), |p| p.display().to_string())
                }
                false => name.to_string(),
            };
            (shown, text.to_string())
        })
        .collect()
}

/// Compile the file at `path` (its imports relative to its folder) and stamp `model`; an
/// array or system expanding to more than `max_cells` cells and masses is refused (E0130;
/// `None`: the compiler's default).
#[pyfunction]
#[pyo3(signature = (path, model=None, max_cells=None))]
fn load(
    py: Python<'_>,
    path: PathBuf,
    model: Option<&str>,
    max_cells: Option<u64>,
) -> PyResult<NativeModel> {
    let shown = path.display().to_string();
    py.detach(|| build(cellc::driver::Input::File(&path), &shown, model, max_cells))
}

/// Compile model text (`name` shown in diagnostics, imports relative to `dir`) and stamp
/// `model`, as [`load`].
#[pyfunction]
#[pyo3(signature = (text, model, name, dir, max_cells=None))]
fn loads(
    py: Python<'_>,
    text: &str,
    model: Option<&str>,
    name: &str,
    dir: PathBuf,
    max_cells: Option<u64>,
) -> PyResult<NativeModel> {
    let input = cellc::driver::Input::Text {
        name,
        text,
        dir: &dir,
        path: None,
    };
    py.detach(|| build(input, name, model, max_cells))
}

/// One input's source: a runtime signal, or a Python callable of time.
enum Source {
    Signal(Signal),
    Call(Py<PyAny>),
}

/// The inputs of a run from Python: signals evaluated without the GIL; callables with it,
/// their first failure kept (the run then stops at the next step).
struct PyDrive<'a> {
    sources: Vec<Option<Source>>,
    names: &'a [String],
    failure: &'a RefCell<Option<PyErr>>,
}

impl Inputs for PyDrive<'_> {
    fn eval(&mut self, t: f64, u: &mut [f64]) {
        for (k, (ui, s)) in u.iter_mut().zip(&self.sources).enumerate() {
            *ui = match s {
                None => 0.0,
                Some(Source::Signal(s)) => s.value(t),
                Some(Source::Call(f)) => {
                    if self.failure.borrow().is_some() {
                        0.0
                    } else {
                        let v = Python::attach(|py| -> PyResult<f64> {
                            let v: f64 = f.call1(py, (t,))?.extract(py).map_err(|_| {
                                PyTypeError::new_err(format!(
                                    "input `{}`: the callable must return a number (float) at t = {t}",
                                    self.names[k]
                                ))
                            })?;
                            if !v.is_finite() {
                                return Err(PyValueError::new_err(format!(
                                    "input `{}`: the callable returned {v} at t = {t}; an input must be a finite number",
                                    self.names[k]
                                )));
                            }
                            Ok(v)
                        });
                        v.unwrap_or_else(|e| {
                            *self.failure.borrow_mut() = Some(e);
                            0.0
                        })
                    }
                }
            }
        }
    }
}

/// The source of input `k` from its tagged Python form: `("const", v)`, `("text", s)`,
/// `("table", t, v)` or `("call", f)`.
fn source(k: usize, name: &str, spec: &Bound<'_, PyTuple>) -> PyResult<Source> {
    let tag: String = spec.get_item(0)?.extract()?;
    let signal = match tag.as_str() {
        "const" => Signal::Const(spec.get_item(1)?.extract()?),
        "text" => {
            let text: String = spec.get_item(1)?.extract()?;
            Signal::parse(&text)
                .map_err(|e| PyValueError::new_err(e.explain(&format!("input `{name}`"), &text)))?
        }
        "table" => {
            let t: Vec<f64> = spec.get_item(1)?.extract()?;
            let v: Vec<f64> = spec.get_item(2)?.extract()?;
            Signal::Table { t, v }
        }
        "call" => return Ok(Source::Call(spec.get_item(1)?.unbind())),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown input form `{other}`"
            )))
        }
    };
    Ok(Source::Signal(signal.with_stream(k as u64)))
}

/// Why a run failed, worded for the Python API (its keyword arguments).
fn sim_error(e: &SimError, states: &[String]) -> PyErr {
    use cellarray::integrate::{NewtonError, TrapezoidError};
    let name = |i: usize| states.get(i).map_or("?", |s| s.as_str()).to_string();
    let msg = match e {
        SimError::Diverged { t, state, value } => format!(
            "the simulation diverged at t = {t:.6e} s: state `{}` became {value}\n  = help: try a \
             smaller dt (or a tighter rtol with dopri5), or method=\"trapezoid\" (stiff springs \
             between light masses need it)",
            name(*state)
        ),
        SimError::Domain { t, cell, equation } if cell == cellarray::MECHANISM => format!(
            "at t = {t:.6e} s, the mechanism cannot be evaluated: {equation}\n  = help: a mass \
             matrix stops being positive definite where the inertia is wrong; a path whose \
             points meet has no direction"
        ),
        SimError::Domain { t, cell, equation } => format!(
            "at t = {t:.6e} s, {cell}: equation `{equation}` cannot be evaluated (a square root \
             or logarithm of a negative number, a division by zero, …)\n  = help: guard the \
             expression (e.g. `sqrt(max(x, 0))`), or check the params and initial state"
        ),
        SimError::StepTooSmall { t, blow_up } => match blow_up {
            Some((state, value, rate)) => format!(
                "dopri5 stopped at t = {t:.6e} s: its step fell to rounding level; state `{}` \
                 is {value:e} and grows at {rate:e} per second (a blow-up in finite time)",
                name(*state)
            ),
            None => format!(
                "dopri5 stopped at t = {t:.6e} s: its step fell to rounding level, most likely \
                 at a discontinuity against tolerances too tight for it\n  = help: loosen \
                 atol/rtol, or use a fixed step (method=\"rk4\" or \"trapezoid\" with dt)"
            ),
        },
        SimError::Trapezoid(e) => match e {
            TrapezoidError::Nonlinear => format!("{e}; use method=\"rk4\" or \"dopri5\""),
            TrapezoidError::Singular => format!("{e}; change dt"),
        },
        SimError::Newton(e) => match e {
            NewtonError::Pattern => e.to_string(),
            NewtonError::Singular { .. } => format!("{e}; change dt"),
            NewtonError::NoConvergence { .. } => {
                format!("{e}; try a smaller dt, or method=\"dopri5\"")
            }
        },
        SimError::Stopped { t } => format!("the run was stopped at t = {t:.6e} s"),
    };
    SimulationError::new_err(msg)
}

/// A sparse matrix as `(rows, cols, i, j, v)`.
type Triplets = (usize, usize, Vec<usize>, Vec<usize>, Vec<f64>);

fn triplets(m: &cellc::stamp::Sparse) -> Triplets {
    (
        m.rows,
        m.cols,
        m.entries.iter().map(|e| e.0).collect(),
        m.entries.iter().map(|e| e.1).collect(),
        m.entries.iter().map(|e| e.2).collect(),
    )
}

/// A posture file (what `cellc trim --format json` and `cellc simulate --final-state`
/// write): `(model or None, t or None, [(state, value)], [(input, value)])`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn read_posture(
    path: PathBuf,
) -> PyResult<(
    Option<String>,
    Option<f64>,
    Vec<(String, f64)>,
    Vec<(String, f64)>,
)> {
    let shown = path.display().to_string();
    let text =
        cellarray::files::read_text(&path, cellarray::files::MAX_TEXT_BYTES, "a posture file")
            .map_err(|e| PyValueError::new_err(format!("cannot read {shown}: {e}")))?;
    let p = Posture::parse(&text).map_err(|e| PyValueError::new_err(format!("{shown}: {e}")))?;
    let states = p.states.into_iter().map(|v| (v.name, v.value)).collect();
    Ok((p.model, p.t, states, p.inputs))
}

/// The integration method a `simulate` call asks for, and the request it was resolved from
/// (for the messages of the later checks).
fn simulate_method(
    method: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    t_end: f64,
) -> PyResult<(Method, MethodRequest)> {
    let name = match method {
        None => None,
        Some(m) => Some(MethodName::from_name(m).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown method {m:?}; the methods are 'rk4', 'dopri5', 'trapezoid'"
            ))
        })?),
    };
    let req = MethodRequest {
        name,
        dt,
        rtol,
        atol,
        t_end,
    };
    let method = req.resolve().map_err(|e| method_error(e, &req))?;
    Ok((method, req))
}

/// Every input's source: the ones `signals` gives (`(input, spec)`), none for the others.
fn input_sources(
    ss: &StateSpace,
    signals: &[(usize, Bound<'_, PyTuple>)],
) -> PyResult<Vec<Option<Source>>> {
    let mut sources: Vec<Option<Source>> = (0..ss.inputs.len()).map(|_| None).collect();
    for (k, spec) in signals {
        let slot = sources
            .get_mut(*k)
            .ok_or_else(|| PyValueError::new_err(format!("no input {k}")))?;
        *slot = Some(source(*k, &ss.inputs[*k], spec)?);
    }
    Ok(sources)
}

/// The runtime model of `ss` for a run: `params` set and checked, the delays checked
/// against the method, started from `x0` (`(name, value, in degrees)`) when given.
fn run_model(
    ss: &StateSpace,
    params: &[(String, f64)],
    method: Method,
    t_end: f64,
    req: &MethodRequest,
    x0: Option<Vec<(String, f64, bool)>>,
) -> PyResult<SparseModel> {
    let mut rt = SparseModel::new(ss);
    for (name, value) in params {
        rt.set_param(name, *value)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    rt.check_params()
        .map_err(|e| PyValueError::new_err(format!("params {params:?}: {e}")))?;
    cellarray::method::check_delays(method, rt.delay_times(), t_end)
        .map_err(|e| method_error(e, req))?;
    if let Some(values) = x0 {
        rt.set_initial_state(&start_values(ss, values)?);
    }
    Ok(rt)
}

/// Every state's start from `x0`'s `(name, value, in degrees)` over the model's initial
/// values, checked by the runtime's `start_state` (an unknown name: `KeyError`).
fn start_values(ss: &StateSpace, x0: Vec<(String, f64, bool)>) -> PyResult<Vec<f64>> {
    let values: Vec<StateValue> = x0
        .into_iter()
        .map(|(name, value, degrees)| StateValue {
            name,
            value,
            degrees,
        })
        .collect();
    start_state(
        &ss.model,
        &ss.states,
        &ss.x0,
        &ss.mechanism,
        &[("x0", &values)],
    )
    .map_err(|e| match e.is_unknown() {
        true => PyKeyError::new_err(e.to_string()),
        false => PyValueError::new_err(e.to_string()),
    })
}

/// How many samples a run is expected to record (for the buffers' capacity), at most 1e7.
fn sample_capacity(method: Method, t_end: f64, every: usize) -> usize {
    let estimate = match method {
        Method::Rk4 { dt } | Method::Trapezoid { dt } => t_end / dt,
        Method::Dopri5 { dt_out, .. } => t_end / dt_out,
    } / every.max(1) as f64
        + 2.0;
    (estimate.min(1e7)) as usize
}

/// A run's settings besides its model and its inputs.
#[derive(Clone, Copy)]
struct RunSpec {
    method: Method,
    t_end: f64,
    every: usize,
    record_states: bool,
    record_inputs: bool,
    /// The samples expected (see [`sample_capacity`]).
    capacity: usize,
    n_out: usize,
    n_x: usize,
}

/// What a run recorded, flat and sample-major: times, outputs, states and inputs (empty
/// when not recorded), the final state and the coordinates' limit crossings.
struct Recorded {
    t: Vec<f64>,
    y: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    last: Vec<f64>,
    crossings: Vec<Crossing>,
}

/// The run itself (called with the GIL released): integrate, recording the samples and
/// watching the limits and Ctrl-C, then evaluate the inputs at the samples if asked; how
/// it ended, and what it recorded.
fn run_recorded(
    mut rt: SparseModel,
    sources: Vec<Option<Source>>,
    names: &[String],
    mut limits: LimitWatch,
    spec: RunSpec,
) -> (Result<RunStats, PyErr>, Recorded) {
    let RunSpec {
        method,
        t_end,
        every,
        record_states,
        record_inputs,
        capacity,
        n_out,
        n_x,
    } = spec;
    let n_in = names.len();
    let failure = RefCell::new(None);
    let mut drive = PyDrive {
        sources,
        names,
        failure: &failure,
    };
    let mut t: Vec<f64> = Vec::with_capacity(capacity);
    let mut y: Vec<f64> = Vec::with_capacity(capacity * n_out);
    let mut x: Vec<f64> = Vec::new();
    let mut last = vec![0.0; n_x];
    let mut record = |ti: f64, xi: &[f64], yi: &[f64]| {
        t.push(ti);
        y.extend_from_slice(yi);
        if record_states {
            x.extend_from_slice(xi);
        }
        last.copy_from_slice(xi);
        limits.observe(ti, xi);
    };
    let mut interrupts = Interrupts::new();
    let mut steps = 0u32;
    let mut progress = |_t: f64| {
        if failure.borrow().is_some() {
            return false;
        }
        steps = steps.wrapping_add(1);
        if steps.is_multiple_of(64) {
            if let Err(e) = interrupts.check() {
                *failure.borrow_mut() = Some(e);
                return false;
            }
        }
        true
    };
    let r = simulate_with(
        &mut rt,
        &mut drive,
        method,
        t_end,
        every,
        &mut record,
        &mut progress,
    );
    // the inputs at the samples: the same sources evaluated again
    let mut u = Vec::new();
    if record_inputs && r.is_ok() {
        let mut ui = vec![0.0; n_in];
        u.reserve(t.len() * n_in);
        for &ti in &t {
            drive.eval(ti, &mut ui);
            u.extend_from_slice(&ui);
        }
    }
    let r: Result<RunStats, PyErr> = match (failure.into_inner(), r) {
        (Some(e), _) => Err(e),
        (None, Err(e)) => Err(sim_error(&e, &rt.state_names())),
        (None, Ok(s)) => Ok(s),
    };
    let crossings = limits.crossings();
    (
        r,
        Recorded {
            t,
            y,
            x,
            u,
            last,
            crossings,
        },
    )
}

/// What `simulate` returns: `(t, y, x or None, u or None, stats, the final state)`.
fn simulate_answer<'py>(
    py: Python<'py>,
    stats: RunStats,
    rec: Recorded,
    record_states: bool,
    record_inputs: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let d = PyDict::new(py);
    d.set_item("steps", stats.steps)?;
    d.set_item("rejected", stats.rejected)?;
    d.set_item("samples", stats.samples)?;
    d.set_item("t_end", stats.t_end)?;
    let optional = |on: bool, v: &[f64]| -> PyResult<Bound<'py, PyAny>> {
        Ok(match on {
            true => f64_bytes(py, v)?.into_any(),
            false => py.None().into_bound(py),
        })
    };
    let (x, u) = (
        optional(record_states, &rec.x)?,
        optional(record_inputs, &rec.u)?,
    );
    PyTuple::new(
        py,
        [
            f64_bytes(py, &rec.t)?.into_any(),
            f64_bytes(py, &rec.y)?.into_any(),
            x,
            u,
            d.into_any(),
            rec.last.into_pyobject(py)?.into_any(),
        ],
    )
}

#[pymethods]
impl NativeModel {
    #[getter]
    fn name(&self) -> &str {
        &self.ss.model
    }
    #[getter]
    fn states(&self) -> Vec<String> {
        self.ss.states.clone()
    }
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.ss.inputs.clone()
    }
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.ss.outputs.clone()
    }
    /// `(name, default)` of every tunable param.
    #[getter]
    fn params(&self) -> Vec<(String, f64)> {
        self.ss
            .params
            .iter()
            .map(|p| p.0.clone())
            .zip(self.ss.param_defaults())
            .collect()
    }
    /// How many of the inputs (the last ones) are control inputs (groups).
    #[getter]
    fn n_controls(&self) -> usize {
        self.ss.n_controls
    }
    #[getter]
    fn x0(&self) -> Vec<f64> {
        self.ss.x0.clone()
    }
    #[getter]
    fn is_linear(&self) -> bool {
        self.ss.nonlinear.is_empty() && self.ss.delays.is_empty() && self.ss.mechanism.is_empty()
    }
    /// The delay lines' default times, s.
    #[getter]
    fn delays(&self) -> Vec<f64> {
        self.ss.delays.clone()
    }
    #[getter]
    fn files(&self) -> Vec<(String, String)> {
        self.files.clone()
    }
    #[getter]
    fn warnings(&self) -> &str {
        &self.warnings
    }

    /// A, B, C, D as triplets.
    fn matrices(&self) -> (Triplets, Triplets, Triplets, Triplets) {
        let s = &self.ss;
        (
            triplets(&s.a),
            triplets(&s.b),
            triplets(&s.c),
            triplets(&s.d),
        )
    }

    /// Integrate over `[0, t_end]`: `(t, y, x or None, u or None, stats)` with `t`, `y`,
    /// `x`, `u` as bytes of f64 (samples × outputs, × states, × inputs).
    /// `x0`: `(name, value, in degrees)` of the states to start from (the rest keep their
    /// initial values), checked by the runtime's `start_state`. Also returns the final state
    /// (a list); a coordinate that left its limits is reported by a `LimitWarning`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t_end, method, dt, rtol, atol, every, signals, params, record_states, record_inputs, x0))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        method: Option<&str>,
        dt: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
        every: usize,
        signals: Vec<(usize, Bound<'py, PyTuple>)>,
        params: Vec<(String, f64)>,
        record_states: bool,
        record_inputs: bool,
        x0: Option<Vec<(String, f64, bool)>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let ss = &self.ss;
        let (method, req) = simulate_method(method, dt, rtol, atol, t_end)?;
        let sources = input_sources(ss, &signals)?;
        let rt = run_model(ss, &params, method, t_end, &req, x0)?;
        let limits = LimitWatch::new(rt.mechanism());
        let names = &ss.inputs;
        let spec = RunSpec {
            method,
            t_end,
            every,
            record_states,
            record_inputs,
            capacity: sample_capacity(method, t_end, every),
            n_out: ss.outputs.len(),
            n_x: ss.states.len(),
        };
        let (result, rec) = py.detach(move || run_recorded(rt, sources, names, limits, spec));
        // the crossings before the run ended, whether it ended well or not
        for c in &rec.crossings {
            let category = py.get_type::<LimitWarning>();
            PyErr::warn(py, &category, &std::ffi::CString::new(c.to_string())?, 2)?;
        }
        let stats = result?;
        simulate_answer(py, stats, rec, record_states, record_inputs)
    }

    /// The linearisation at `(t, x, u)` (`x` default: the initial state): A, B, C, D as
    /// triplets, and `dx`, `y` at the point.
    #[pyo3(signature = (t, x, u))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        x: Option<Vec<f64>>,
        u: Vec<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ss = &self.ss;
        let x = x.unwrap_or_else(|| ss.x0.clone());
        if x.len() != ss.states.len() || u.len() != ss.inputs.len() {
            return Err(PyValueError::new_err(format!(
                "the operating point needs {} states and {} inputs, not {} and {}",
                ss.states.len(),
                ss.inputs.len(),
                x.len(),
                u.len()
            )));
        }
        let cellc::stamp::Linearized { dx, y, model: lin } = py
            .detach(|| ss.linearize_at(t, &x, &u))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let d = PyDict::new(py);
        d.set_item("A", triplets(&lin.a))?;
        d.set_item("B", triplets(&lin.b))?;
        d.set_item("C", triplets(&lin.c))?;
        d.set_item("D", triplets(&lin.d))?;
        d.set_item("t", t)?;
        d.set_item("x", x)?;
        d.set_item("u", u)?;
        d.set_item("dx", dx)?;
        d.set_item("y", y)?;
        Ok(d)
    }

    /// An equilibrium posture (`cellc trim`): `hold` as `(name, value, given in degrees)`,
    /// `free` input names or `*suffix` patterns, the bounds, the desired level, fixed inputs
    /// and params by name; the posture JSON text that `cellc trim --format json` prints.
    #[pyo3(signature = (hold, free, bounds, u_des, inputs, params))]
    #[allow(clippy::too_many_arguments)]
    fn trim(
        &self,
        py: Python<'_>,
        hold: Vec<(String, f64, bool)>,
        free: Vec<String>,
        bounds: (f64, f64),
        u_des: f64,
        inputs: Vec<(String, f64)>,
        params: Vec<(String, f64)>,
    ) -> PyResult<String> {
        use cellarray_studio::control::trim::TrimError as Solve;
        use cellarray_studio::control::trim_request::{
            trim_request, Hold, TrimRequest, TrimRequestError,
        };
        let ss = &self.ss;
        let req = TrimRequest {
            hold: hold
                .into_iter()
                .map(|(name, value, degrees)| Hold {
                    name,
                    value,
                    degrees,
                })
                .collect(),
            free,
            bounds,
            u_des,
            inputs,
            params,
        };
        match py.detach(|| trim_request(ss, &req)) {
            Ok(t) => Ok(t.to_json(ss).to_string()),
            Err(TrimRequestError::Request(e)) => Err(request_error(&e, &req, ss)),
            Err(TrimRequestError::Solve(Solve::Infeasible { state, residual, u })) => {
                let best: Vec<String> = req
                    .problem(ss)
                    .map(|p| p.free)
                    .unwrap_or_default()
                    .iter()
                    .map(|&(i, _, _)| format!("{} = {:.4}", ss.inputs[i], u[i]))
                    .collect();
                Err(TrimInfeasible::new_err(format!(
                    "no inputs in [{}, {}] hold {} at rest: {} (it stays {residual:.3e}); the \
                     nearest point found: {}",
                    bounds.0,
                    bounds.1,
                    ss.model,
                    cellarray_studio::control::trim_request::unbalanced(ss, state),
                    best.join(", ")
                )))
            }
            Err(TrimRequestError::Solve(Solve::NotFinite { state })) => {
                Err(PyValueError::new_err(format!(
                    "the derivative of `{}` is not finite at the posture or along the solve",
                    ss.states[state]
                )))
            }
        }
    }

    /// A fit to measurements (`cellc fit`): the CSV text `data` (shown as `file`), its time
    /// column, the measured columns `(column, target, sigma, weight)` (none: every column
    /// named like an output or state), a time window, the variables `(name, start, lo, hi)`,
    /// the driven inputs' signal texts (placeholders `$name` allowed), held params, the
    /// method, the solver, the start `(name, value, in degrees)` of states not at their
    /// initial values; the JSON text of `cellc fit --format json`.
    #[pyo3(signature = (data, file, time, columns, window, variables, signals, params, method, dt, rtol, atol, solver, differences, max_iterations, x0=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        &self,
        py: Python<'_>,
        data: String,
        file: String,
        time: String,
        columns: Vec<fit::Column>,
        window: Option<(f64, f64)>,
        variables: Vec<(String, f64, f64, f64)>,
        signals: Vec<(String, String)>,
        params: Vec<(String, f64)>,
        method: Option<&str>,
        dt: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
        solver: String,
        differences: bool,
        max_iterations: usize,
        x0: Option<Vec<(String, f64, bool)>>,
    ) -> PyResult<String> {
        let x0 = x0.map(|v| start_values(&self.ss, v)).transpose()?;
        let ask = fit::Ask {
            x0,
            data,
            file,
            time,
            columns,
            window,
            variables,
            signals,
            params,
            solver,
            differences,
            max_iterations,
        };
        fit::run(py, &self.ss, ask, |t_end| {
            simulate_method(method, dt, rtol, atol, t_end).map(|(m, _)| m)
        })
    }

    /// The static, stochastic and robustness analysis as the JSON text of `cellc analyze`.
    #[pyo3(signature = (pmf))]
    fn analyze(&self, py: Python<'_>, pmf: Option<f64>) -> PyResult<String> {
        let name = self.ss.model.clone();
        let module = self.module.clone();
        interruptible(py, move || {
            cellarray_studio::studies::analysis::analyze(module, &name, pmf)
                .map(|a| a.to_json(&name).to_string())
                .map_err(|e| format!("{name}: {e}"))
        })?
        .map_err(PyValueError::new_err)
    }

    /// The model drawn as `cellc draw` draws it (an array's cells and masses; a system's
    /// network and, with a mechanism, its linkage at the initial posture), as SVG text.
    fn draw_svg(&self) -> PyResult<String> {
        let opts = cellarray_studio::pictures::draw::SystemOptions::default();
        cellarray_studio::pictures::draw::draw_model(&self.module, &self.ss.model, &opts)
            .map(|p| p.to_svg())
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", self.ss.model)))
    }

    /// The topology of this model, when it is an array.
    fn topology(&self) -> PyResult<String> {
        let t = self.array_topology()?;
        Ok(match Fingerprint::from_topology(&t) {
            Some(l) => l.fingerprint.to_string(),
            None => String::new(),
        })
    }
}

impl NativeModel {
    fn array_topology(&self) -> PyResult<Topology> {
        match self.module.array(&self.ss.model) {
            Some(a) => Ok(a.topology.clone()),
            None => Err(PyValueError::new_err(format!(
                "`{}` is a system, not an array: it has no topology of its own",
                self.ss.model
            ))),
        }
    }
}

/// A topology from a fingerprint text or an array model.
fn topology_of(v: &Bound<'_, PyAny>) -> PyResult<Topology> {
    if let Ok(m) = v.cast::<NativeModel>() {
        return m.get().array_topology();
    }
    let text: String = v.extract().map_err(|_| {
        PyTypeError::new_err(
            "a topology is a fingerprint (str, e.g. '[# | 3 | 1 ; 2 | 1 | #]') or an array Model",
        )
    })?;
    let (sources, r) = cellc::fingerprint_str("<fingerprint>", &text);
    r.map(|fp| fp.to_topology())
        .map_err(|d| PyValueError::new_err(sources.render(&d, false)))
}

/// `"identical"`, `"mirror"` or `"neither"`.
#[pyfunction]
fn same(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<&'static str> {
    Ok(match canon::same(&topology_of(a)?, &topology_of(b)?) {
        canon::Same::Identical(_) => "identical",
        canon::Same::Mirror(_) => "mirror",
        canon::Same::Neither => "neither",
    })
}

/// The mirror image's fingerprint (`None` when it is not layered).
#[pyfunction]
fn mirror(a: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
    let m = canon::mirror(&topology_of(a)?);
    Ok(Fingerprint::from_topology(&m).map(|l| canon::tidy(&l.fingerprint).to_string()))
}

/// The similarity distance of two arrays, the best common root and the steps to each, as
/// the JSON text of `cellc similarity --format json`; two array models must be of one cell
/// type.
#[pyfunction]
fn similarity(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<String> {
    use cellc::topology::similarity as sim;
    if let (Ok(ma), Ok(mb)) = (a.cast::<NativeModel>(), b.cast::<NativeModel>()) {
        let types = |m: &NativeModel| -> Vec<String> {
            m.module
                .array(&m.ss.model)
                .map(|arr| {
                    m.module
                        .array_cell_types(arr)
                        .iter()
                        .map(|t| t.to_string())
                        .collect()
                })
                .unwrap_or_default()
        };
        let (ta, tb) = (types(ma.get()), types(mb.get()));
        let (ta, tb): (Vec<&str>, Vec<&str>) = (
            ta.iter().map(String::as_str).collect(),
            tb.iter().map(String::as_str).collect(),
        );
        sim::same_cell_type(&ta, &tb).map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    let s = sim::similarity(&topology_of(a)?, &topology_of(b)?).map_err(|(is_a, e)| {
        PyValueError::new_err(format!(
            "array {} cannot be compared: {e}",
            if is_a { "a" } else { "b" }
        ))
    })?;
    Ok(s.to_json().to_string())
}

/// The number of topologies with `n` cells, as decimal text (it may pass 2^64).
#[pyfunction]
fn count_topologies(n: usize) -> PyResult<String> {
    check_cells(n)?;
    Ok(enumerate::count(n).to_string())
}

fn check_cells(n: usize) -> PyResult<()> {
    if n == 0 || n > enumerate::MAX_N {
        return Err(PyValueError::new_err(format!(
            "the number of cells must be 1 to {}, not {n}",
            enumerate::MAX_N
        )));
    }
    Ok(())
}

fn range_of(n: usize, start: &str, end: Option<&str>) -> PyResult<(u128, u128)> {
    check_cells(n)?;
    let total = enumerate::count(n);
    let parse = |s: &str| {
        s.parse::<u128>()
            .map_err(|_| PyValueError::new_err(format!("`{s}` is not a fingerprint index")))
    };
    let start = parse(start)?;
    let end = end.map(parse).transpose()?.unwrap_or(total);
    if end > total {
        return Err(PyValueError::new_err(format!(
            "end must be at most {total} (the number of topologies with {n} cells), not {end}"
        )));
    }
    if start >= end {
        return Err(PyValueError::new_err(format!(
            "start must be below end ({end}), not {start}: the range start..end is empty"
        )));
    }
    Ok((start, end))
}

/// The fingerprints of `n` cells with indices `start..end` of the list, one at a time.
#[pyclass(module = "cellarray._native")]
struct Topologies {
    e: Enumerator,
    text: String,
}

#[pymethods]
impl Topologies {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }
    fn __next__(&mut self) -> Option<String> {
        let fp = self.e.advance()?;
        self.text.clear();
        cellarray_studio::studies::sweep::write_fingerprint(&mut self.text, fp);
        Some(self.text.clone())
    }
}

#[pyfunction]
#[pyo3(signature = (n, start, end))]
fn topologies(n: usize, start: &str, end: Option<&str>) -> PyResult<Topologies> {
    let (a, b) = range_of(n, start, end)?;
    Ok(Topologies {
        e: Enumerator::range(n, a, b),
        text: String::new(),
    })
}

/// The analysed table of fingerprints `start..end` of `n` cells, in list order, in
/// parallel: `(fingerprints, rows as bytes of f64 (8 columns, and with `near` a ninth: the
/// similarity distance to that array), failed)`.
#[pyfunction]
#[pyo3(signature = (n, start, end, cell, cells, mass, near=None))]
#[allow(clippy::too_many_arguments)]
fn topology_table<'py>(
    py: Python<'py>,
    n: usize,
    start: &str,
    end: Option<&str>,
    cell: &str,
    cells: Option<(String, String)>,
    mass: f64,
    near: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    use cellarray_studio::studies::sweep::{analyse_range, par_chunks, Analyser, SweepCell};
    use cellc::topology::similarity as sim;
    let (a, b) = range_of(n, start, end)?;
    if near.is_some() && n > sim::MAX_CELLS {
        let most = sim::MAX_CELLS;
        return Err(PyValueError::new_err(format!(
            "near: the similarity distance is exact for topologies of at most {most} cells, \
             not {n}"
        )));
    }
    let near = match near {
        None => None,
        Some(v) => Some(sim::Roots::new(&topology_of(v)?).map_err(|e| {
            PyValueError::new_err(format!("near: the array cannot be compared: {e}"))
        })?),
    };
    // the distance of a listed fingerprint to `near` (NaN where it cannot be measured)
    let distance = |fp: &str| -> f64 {
        let (Some(r), (_, Ok(f))) = (&near, cellc::fingerprint_str("<fingerprint>", fp)) else {
            return f64::NAN;
        };
        sim::distance_to(r, &f.to_topology()).map_or(f64::NAN, |d| d as f64)
    };
    let analyser = Analyser::new(&SweepCell {
        cells: cells.as_ref().map(|(n, t)| (n.as_str(), t.as_str())),
        cell,
        mass,
    })
    .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let (fps, values, failed) = py.detach(|| -> PyResult<_> {
        let mut interrupts = Interrupts::new();
        let (mut fps, mut values, mut failed) = (Vec::new(), Vec::new(), 0usize);
        let mut stop = Ok(());
        par_chunks(
            &analyser,
            a,
            b,
            |an, x, y| {
                let (rows, f) = analyse_range(an, n, x, y);
                let d: Vec<f64> = match near {
                    Some(_) => rows.iter().map(|(fp, _)| distance(fp)).collect(),
                    None => Vec::new(),
                };
                (rows, f, d)
            },
            |parts| {
                for (rows, f, d) in parts {
                    failed += f;
                    for (k, (fp, row)) in rows.into_iter().enumerate() {
                        fps.push(fp);
                        values.extend_from_slice(&row);
                        values.extend(d.get(k));
                    }
                }
                stop = interrupts.check();
                stop.is_ok()
            },
        );
        stop?;
        Ok((fps, values, failed))
    })?;
    PyTuple::new(
        py,
        [
            fps.into_pyobject(py)?.into_any(),
            f64_bytes(py, &values)?.into_any(),
            failed.into_pyobject(py)?.into_any(),
        ],
    )
}

/// The property columns of [`topology_table`].
#[pyfunction]
fn topology_columns() -> Vec<&'static str> {
    cellarray_studio::studies::sweep::COLUMNS.to_vec()
}

/// Columns of one run, each a time series.
type Columns = Vec<Vec<f64>>;

/// Morphological computation of runs `[(world columns, action columns)]`.
#[pyfunction]
#[pyo3(signature = (runs, lag, estimator, bins, k))]
fn mc<'py>(
    py: Python<'py>,
    runs: Vec<(Columns, Columns)>,
    lag: usize,
    estimator: &str,
    bins: usize,
    k: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let est = match estimator {
        "binning" => Estimator::Binning { bins },
        "knn" => Estimator::Knn { k, bins },
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown estimator `{other}`; the estimators are binning, knn"
            )))
        }
    };
    let runs: Vec<Run> = runs
        .into_iter()
        .map(|(world, action)| Run { world, action })
        .collect();
    let r = interruptible(py, move || cellarray::mc::estimate(&runs, lag, est))?
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("samples", r.samples)?;
    d.set_item("mc_w_bits", r.mc_w_bits)?;
    d.set_item("mc_w_normalised", r.mc_w_normalised)?;
    d.set_item("mc_a_bits", r.mc_a_bits)?;
    d.set_item("mc_a_normalised", r.mc_a_normalised)?;
    d.set_item("world_states", r.world_states)?;
    if let Some(o) = r.occupancy {
        let occ = PyDict::new(py);
        occ.set_item("world", o.world)?;
        occ.set_item("action", o.action)?;
        occ.set_item("joint", o.joint)?;
        d.set_item("occupancy", occ)?;
    }
    Ok(d)
}

#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CompileError", py.get_type::<CompileError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("LimitWarning", py.get_type::<LimitWarning>())?;
    m.add("TrimInfeasible", py.get_type::<TrimInfeasible>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_CELLS", enumerate::MAX_N)?;
    let methods: Vec<&str> = MethodName::ALL.iter().map(|m| m.name()).collect();
    m.add("METHODS", methods)?;
    m.add_class::<NativeModel>()?;
    m.add_class::<Topologies>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(loads, m)?)?;
    m.add_function(wrap_pyfunction!(same, m)?)?;
    m.add_function(wrap_pyfunction!(mirror, m)?)?;
    m.add_function(wrap_pyfunction!(similarity, m)?)?;
    m.add_function(wrap_pyfunction!(count_topologies, m)?)?;
    m.add_function(wrap_pyfunction!(topologies, m)?)?;
    m.add_function(wrap_pyfunction!(topology_table, m)?)?;
    m.add_function(wrap_pyfunction!(topology_columns, m)?)?;
    m.add_function(wrap_pyfunction!(mc, m)?)?;
    m.add_function(wrap_pyfunction!(read_posture, m)?)?;
    Ok(())
}
