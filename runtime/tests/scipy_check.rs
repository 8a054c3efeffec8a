//! A cross-check against SciPy: the thesis's 6-cell array under a step on every control
//! input, integrated by `scipy.integrate.solve_ivp(method="RK45", rtol=1e-10, atol=1e-12)`
//! (runtime/tests/scipy_check.py) and by the runtime's dopri5 at the same tolerances; the outputs
//! must agree to 1e-7 relative.
//!
//! The Python interpreter (with numpy and scipy) comes from `CELLARRAY_PYTHON`. Without it
//! the test is skipped with a notice, except under CI (`CI` set), where it fails.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use testkit::csv::read_csv;

use std::path::PathBuf;
use std::process::Command;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::SparseModel;
use nalgebra::{DMatrix, DVector};

const T_END: f64 = 1.0;
const SAMPLES: usize = 200;

fn python() -> Option<String> {
    match std::env::var("CELLARRAY_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ if std::env::var_os("CI").is_some() => panic!(
            "CELLARRAY_PYTHON is not set, so the SciPy cross-check cannot run; \
             the test command sets up the venv; run ./scripts/test"
        ),
        _ => {
            eprintln!(
                "notice: scipy_check skipped: set CELLARRAY_PYTHON to a Python with numpy \
                 and scipy (the test command sets up the venv; run ./scripts/test)"
            );
            None
        }
    }
}

fn dense(s: &cellc::stamp::Sparse) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(s.rows, s.cols);
    for &(i, j, v) in &s.entries {
        m[(i, j)] = v;
    }
    m
}

#[test]
fn thesis6_step_agrees_with_scipy_rk45() {
    let Some(python) = python() else { return };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let c = cellc::compile_file(&root.join("examples/thesis6.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Thesis6").unwrap();
    let first = ss.inputs.len() - ss.n_controls;
    let u: Vec<f64> = (0..ss.inputs.len())
        .map(|k| if k >= first { 1.0 } else { 0.0 })
        .collect();

    // the model and the step input, for the script
    let dir = std::env::temp_dir().join(format!("cellarray-scipy-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut json = ss.to_json();
    json["u"] = serde_json::json!(u);
    json["x0"] = serde_json::json!(ss.x0);
    json["samples"] = serde_json::json!(SAMPLES);
    let model_path = dir.join("thesis6.json");
    std::fs::write(&model_path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    let out_path = dir.join("scipy.csv");
    let script = root.join("runtime/tests/scipy_check.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(&model_path)
        .arg(T_END.to_string())
        .arg(&out_path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run CELLARRAY_PYTHON={python}: {e}"));
    assert!(
        out.status.success(),
        "{python} {} failed ({}):\n{}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    let (header, rows) = read_csv(&out_path);
    assert_eq!(header[0], "t");
    assert_eq!(header[1..], ss.outputs[..]);
    assert_eq!(rows.len(), SAMPLES + 1);

    // the runtime, sampling at the same times
    let mut model = SparseModel::new(&ss);
    let mut drive = Drive {
        signals: u
            .iter()
            .map(|&v| (v != 0.0).then_some(Signal::Step { t0: 0.0, v }))
            .collect(),
    };
    let mut ours: Vec<(f64, Vec<f64>)> = Vec::new();
    let stats = simulate(
        &mut model,
        &mut drive,
        Method::Dopri5 {
            rtol: 1e-10,
            atol: 1e-12,
            dt_out: T_END / SAMPLES as f64,
        },
        T_END,
        1,
        &mut |t, _, y| ours.push((t, y.to_vec())),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(ours.len(), rows.len());

    let mut worst = 0.0f64;
    for ((t, y), row) in ours.iter().zip(&rows) {
        assert!((t - row[0]).abs() < 1e-12, "sample times {t} vs {}", row[0]);
        let theirs = &row[1..];
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = y
            .iter()
            .zip(theirs)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
        assert!(
            d < 1e-7,
            "t = {t}: ours {y:?}, scipy {theirs:?}: {d:e} relative"
        );
        worst = worst.max(d);
    }

    // and SciPy's end value is the exact one (so the agreement is not a shared error)
    let a = dense(&ss.a);
    let bu = dense(&ss.b) * DVector::from_column_slice(&u);
    let n = a.nrows();
    let x = a
        .clone()
        .lu()
        .solve(&(((&a * T_END).exp() - DMatrix::identity(n, n)) * &bu))
        .unwrap();
    let exact = dense(&ss.c) * x + dense(&ss.d) * DVector::from_column_slice(&u);
    let last = &rows.last().unwrap()[1..];
    let e = exact
        .iter()
        .zip(last)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / exact.amax();
    assert!(e < 1e-7, "scipy at t_end: {last:?} vs exact {exact}: {e:e}");
    println!(
        "scipy vs dopri5: max relative difference {worst:.2e} over {} samples ({} steps); \
         scipy vs exact at t_end: {e:.2e}",
        rows.len(),
        stats.steps
    );
    let _ = std::fs::remove_dir_all(&dir);
}
