//! `Model.fit`'s native half: the measurements and variables from Python, the studio's fit
//! on a thread of its own, and Ctrl-C stopping the search at its best point so far.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use cellarray::simulate::Method;
use cellarray::StateSpace;
use cellarray_studio::control::fit::{fit, FitRequest, Solver, Variable};
use cellarray_studio::control::fit_data::{read_measurements, ColumnSpec, DataSpec};
use cellarray_studio::control::fit_solve::Limits;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// A measured column from Python: `(column, target, sigma, weight)`.
pub type Column = (String, Option<String>, Option<f64>, Option<f64>);

/// What Python asks of a fit, already checked for types.
pub struct Ask {
    pub data: String,
    pub file: String,
    pub time: String,
    pub columns: Vec<Column>,
    pub window: Option<(f64, f64)>,
    pub variables: Vec<(String, f64, f64, f64)>,
    pub signals: Vec<(String, String)>,
    pub params: Vec<(String, f64)>,
    pub solver: String,
    pub differences: bool,
    pub max_iterations: usize,
    /// Every state's start (`None`: the model's initial state).
    pub x0: Option<Vec<f64>>,
}

/// The fit's JSON report; `method(t_end)` resolves the run's method once the data's end is
/// known.
pub fn run(
    py: Python<'_>,
    ss: &StateSpace,
    ask: Ask,
    method: impl FnOnce(f64) -> PyResult<Method>,
) -> PyResult<String> {
    let spec = DataSpec {
        time: ask.time,
        columns: ask
            .columns
            .into_iter()
            .map(|(column, target, sigma, weight)| ColumnSpec {
                column,
                target,
                sigma,
                weight,
            })
            .collect(),
        window: ask.window,
    };
    let data = read_measurements(&ask.data, &ask.file, &spec, ss).map_err(PyValueError::new_err)?;
    let method = method(data.t.last().copied().unwrap_or(0.0))?;
    let mut signals = Vec::new();
    for (name, text) in ask.signals {
        let k = ss.inputs.iter().position(|i| *i == name).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "{} has no input `{name}`; its inputs are: {}",
                ss.model,
                ss.inputs.join(", ")
            ))
        })?;
        signals.push((k, text));
    }
    let solver = match ask.solver.as_str() {
        "lm" => Solver::LevenbergMarquardt,
        "nelder-mead" => Solver::NelderMead,
        s => {
            return Err(PyValueError::new_err(format!(
                "unknown solver {s:?}; the solvers are 'lm', 'nelder-mead'"
            )))
        }
    };
    let request = FitRequest {
        variables: ask
            .variables
            .into_iter()
            .map(|(name, start, lo, hi)| Variable {
                name,
                start,
                lo,
                hi,
            })
            .collect(),
        signals,
        params: ask.params,
        x0: ask.x0,
        method,
        solver,
        limits: Limits {
            max_iterations: ask.max_iterations.max(1),
            ..Limits::default()
        },
        differences: ask.differences,
    };
    let ss = ss.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut watch = |_: &cellarray_studio::control::fit::Progress| !flag.load(Ordering::SeqCst);
        let _ = tx.send(fit(&ss, &data, &request, &mut watch).map(|r| r.to_json().to_string()));
    });
    let result = py.detach(move || loop {
        match rx.recv_timeout(crate::SIGNAL_CHECK) {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                // Ctrl-C: the search stops at its best point, which is the answer
                if Python::attach(|py| py.check_signals()).is_err() {
                    stop.store(true, Ordering::SeqCst);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "internal error: the fit stopped without a result (a panic); please report it",
                ))
            }
        }
    })?;
    result.map_err(|e| PyValueError::new_err(e.to_string()))
}
