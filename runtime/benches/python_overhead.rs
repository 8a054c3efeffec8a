//! The Python package's overhead: a 1,000-cell damped Hill array (testkit's benchmark model,
//! kept as runtime/benches/models/big1000.cell, which testkit's tests check is the same model;
//! one group driving every cell with `sine(0.5, 2, 0)`) simulated with RK4 through
//! `cellarray.Model.simulate` (signal inputs, NumPy arrays out) against the same integration
//! run by the Rust runtime in this process (`simulate` with a recorder that keeps the
//! samples in memory, as the package does; no CSV), in interleaved rounds of one run each.
//! Both runs' last samples must be equal to the bit before anything is timed.
//!
//! `cargo bench -p cellarray --bench python_overhead`, with CELLARRAY_PYTHON naming a Python
//! that has `cellarray` installed (`./scripts/test` installs it into `.venv`). The Python half
//! alone, from the file: `python runtime/benches/python_overhead.py`.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};

const CELLS: usize = 1000;
const T_END: f64 = 4.0;
const DT: f64 = 1e-4;
const SIGNAL: &str = "sine(0.5, 2, 0)";
const ROUNDS: usize = 7;

/// One run by the runtime: seconds, and the last sample's outputs.
fn rust_run(ss: &StateSpace, t_end: f64) -> (f64, Vec<f64>) {
    let mut rt = SparseModel::new(ss);
    let first = ss.inputs.len() - ss.n_controls;
    let signals = (0..ss.inputs.len())
        .map(|k| (k >= first).then(|| Signal::parse(SIGNAL).expect("signal").with_stream(k as u64)))
        .collect();
    let mut drive = Drive { signals };
    let (mut t, mut y) = (Vec::new(), Vec::new());
    let start = Instant::now();
    simulate(
        &mut rt,
        &mut drive,
        Method::Rk4 { dt: DT },
        t_end,
        1,
        &mut |ti, _x, yi| {
            t.push(ti);
            y.extend_from_slice(yi);
        },
        &mut |_| {},
    )
    .expect("runs");
    let secs = start.elapsed().as_secs_f64();
    black_box((&t, &y));
    let n = ss.outputs.len();
    (secs, y[y.len() - n..].to_vec())
}

const SCRIPT: &str = r#"
import sys, time, cellarray as ca
text, t_end, dt, signal = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
m = ca.loads(text, "Big")
m.simulate(t_end / 10, dt=dt, all_inputs=signal)  # warm-up, as the Rust rounds run warm
t0 = time.perf_counter()
r = m.simulate(t_end, dt=dt, all_inputs=signal)
secs = time.perf_counter() - t0
print(secs, *[float(v).hex() for v in r.y[-1]])
"#;

/// One run through Python: seconds, and the last sample's outputs.
fn python_run(python: &str, text: &str, t_end: f64) -> Result<(f64, Vec<f64>), String> {
    let out = Command::new(python)
        .args([
            "-c",
            SCRIPT,
            text,
            &t_end.to_string(),
            &DT.to_string(),
            SIGNAL,
        ])
        .output()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let line = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut parts = line.split_whitespace();
    let secs: f64 = parts
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or("no time printed")?;
    let y = parts
        .map(|h| hex_f64(h).ok_or_else(|| format!("bad number `{h}`")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((secs, y))
}

/// Python's `float.hex()` text read back exactly.
fn hex_f64(s: &str) -> Option<f64> {
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let s = s.strip_prefix("0x")?;
    let (mant, exp) = s.split_once('p')?;
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let mut v = u64::from_str_radix(int, 16).ok()? as f64;
    let mut scale = 1.0 / 16.0;
    for c in frac.chars() {
        v += c.to_digit(16)? as f64 * scale;
        scale /= 16.0;
    }
    let v = v * 2f64.powi(exp.parse().ok()?);
    Some(if neg { -v } else { v })
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let Ok(python) = std::env::var("CELLARRAY_PYTHON") else {
        eprintln!("python_overhead: skipped: set CELLARRAY_PYTHON to a Python with `cellarray` installed (./scripts/test makes .venv)");
        return;
    };
    let text = include_str!("models/big1000.cell");
    let ss = testkit::bench_model::stamped(CELLS);
    rust_run(&ss, T_END / 10.0); // warm-up
    let (mut rust, mut py) = (Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        let (r, yr) = rust_run(&ss, T_END);
        let (p, yp) = match python_run(&python, text, T_END) {
            Ok(v) => v,
            Err(e) => {
                eprintln!("python_overhead: the Python run failed:\n{e}");
                std::process::exit(1);
            }
        };
        if yr != yp {
            eprintln!("python_overhead: the runs differ: Rust {yr:?}, Python {yp:?}");
            std::process::exit(1);
        }
        eprintln!(
            "round {}: runtime {r:.3} s, Python {p:.3} s ({:.3}×)",
            round + 1,
            p / r
        );
        rust.push(r);
        py.push(p);
    }
    let steps = (T_END / DT).round();
    let (mr, mp) = (median(&mut rust), median(&mut py));
    println!("| {CELLS} cells, RK4 dt = {DT}, {steps} steps, {} outputs kept per step | runtime (Rust) | through Python | Python / Rust |", ss.outputs.len());
    println!("|---|---:|---:|---:|");
    println!(
        "| median of {ROUNDS} interleaved rounds | {mr:.3} s | {mp:.3} s | {:.3}× |",
        mp / mr
    );
    println!(
        "| best | {:.3} s | {:.3} s | {:.3}× |",
        rust[0],
        py[0],
        py[0] / rust[0]
    );
}
