//! FMI 2.0 source FMUs checked with fmpy (compiler/tests/fmu_check.py): the thesis's 6-cell array
//! with one control group (`all`; inline and per-cell-variant strategies) and the loads
//! bench (examples/loads.cell `Bench`, CSR strategy) are emitted, validated (`validate_fmu` reports nothing), compiled (what
//! `fmpy compile` does, warnings as errors) and simulated with a constant control input set
//! by start values:
//!
//! - Co-Simulation (the FMU's fixed-step RK4, sub-steps of `cs_step`) against the runtime's
//!   RK4 at the same step, both the plain `integrate::Rk4` loop and what `cellc simulate`
//!   runs (`simulate::simulate` with constant signals): 1e-6 relative;
//! - Model Exchange (fmpy's CVode, relative tolerance 1e-12) against the runtime's dopri5
//!   (rtol 1e-11, atol 1e-14): 1e-6 relative;
//! - two instances of one FMU in one process, with different inputs and stepped
//!   interleaved, each equal their single-instance runs exactly (checked in Python);
//! - impossible calls (a NaN, infinite or 1e308 step, a NaN or backward communication point,
//!   a NaN start time or `fmi2SetTime`, NaN or infinite states) return fmi2Error with a
//!   message through the logger and leave the instance usable (checked in Python).
//!
//! The Python interpreter (with fmpy, and cmake in the same venv) comes from
//! `CELLARRAY_PYTHON`. Without it the test is skipped with a notice, except under CI (`CI`
//! set), where it fails.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use testkit::csv::read_csv;

mod codegen_support;

use std::path::Path;
use std::process::Command;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::SparseModel;
use cellc::codegen::{self, Options, Strategy};
use cellc::stamp::StateSpace;
use codegen_support as sup;

const THESIS6_GROUP: &str = "
cell DampedHill {
    param kpe = 20.0;
    param kse = 386.52;
    param kae = 1000.0;
    param bde = 500.0;
    input theta;
    state w = 0.0;
    let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
}
array Thesis6 {
    cell = DampedHill;
    mass = 0.01583;
    fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #];
    group all = [1..6];
}
";

const CS_STEP: f64 = 1e-4;
const CS_INTERVAL: f64 = 1e-3;
const ME_INTERVAL: f64 = 1e-3;
const STOP: f64 = 0.2;
const TOL: f64 = 1e-6;

struct Fmu {
    name: &'static str,
    ss: StateSpace,
    strategy: Strategy,
    /// Tunable params set through `start_values`, and the model compiled with them folded
    /// in, which the FMU's runs must then match.
    params: Vec<(&'static str, f64)>,
    folded: Option<StateSpace>,
}

/// An fmpy result as a trajectory (outputs, then states, in the model's order).
fn fmpy_traj(path: &Path, ss: &StateSpace) -> sup::Traj {
    let (header, rows) = read_csv(path);
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{}: no column {n} in {header:?}", path.display()))
    };
    let (ys, xs): (Vec<usize>, Vec<usize>) = (
        ss.outputs.iter().map(|n| col(n)).collect(),
        ss.states.iter().map(|n| col(n)).collect(),
    );
    let mut tr = sup::Traj::default();
    for r in rows {
        tr.t.push(r[0]);
        tr.y.push(ys.iter().map(|&j| r[j]).collect());
        tr.x.push(xs.iter().map(|&j| r[j]).collect());
    }
    tr
}

/// What `cellc simulate --all-inputs …` runs, in process: `simulate` with constant signals.
fn cellc_simulate(ss: &StateSpace, u: &[f64], method: Method, every: usize) -> sup::Traj {
    let mut tr = sup::Traj::default();
    let mut drive = Drive {
        signals: u.iter().map(|v| Some(Signal::Const(*v))).collect(),
    };
    simulate(
        &mut SparseModel::new(ss),
        &mut drive,
        method,
        STOP,
        every,
        &mut |t, x, y| {
            tr.t.push(t);
            tr.x.push(x.to_vec());
            tr.y.push(y.to_vec());
        },
        &mut |_| {},
    )
    .unwrap();
    tr
}

/// Keep the samples of `tr` at the times of `like` (both on the grid of `interval`).
fn at_times_of(tr: &sup::Traj, like: &sup::Traj, interval: f64) -> sup::Traj {
    let key = |t: f64| (t / interval).round() as i64;
    let mut out = sup::Traj::default();
    for &t in &like.t {
        let k =
            tr.t.iter()
                .position(|&s| key(s) == key(t))
                .unwrap_or_else(|| panic!("no sample at t = {t}"));
        out.t.push(t);
        out.x.push(tr.x[k].clone());
        out.y.push(tr.y[k].clone());
    }
    out
}

fn assert_close(what: &str, want: &sup::Traj, got: &sup::Traj, ss: &StateSpace) -> f64 {
    let d = sup::compare(want, got, ss, true);
    eprintln!(
        "{what}: {} samples, max relative difference {:.3e} ({})",
        got.t.len(),
        d.max_rel,
        d.at
    );
    assert!(d.max_rel <= TOL, "{what}: {:e} at {}", d.max_rel, d.at);
    d.max_rel
}

#[test]
fn fmus_validate_compile_and_match_the_runtime() {
    const DELAY_CELL: &str = "compiler/tests/models/delay.cell";
    let Some(python) = sup::python("the FMU check") else {
        return;
    };
    let fmus = [
        Fmu {
            name: "thesis6",
            ss: sup::stamp_text("thesis6_group.cell", THESIS6_GROUP, "Thesis6"),
            strategy: Strategy::Inline,
            params: vec![],
            folded: None,
        },
        Fmu {
            name: "thesis6_cells",
            ss: sup::stamp_text("thesis6_group.cell", THESIS6_GROUP, "Thesis6"),
            strategy: Strategy::Cells,
            params: vec![],
            folded: None,
        },
        Fmu {
            name: "bench",
            ss: sup::bench(),
            strategy: Strategy::Csr,
            params: vec![],
            folded: None,
        },
        // delay lines (the reflex-controlled muscle pair): histories recorded at
        // fmi2ExitInitializationMode and every fmi2CompletedIntegratorStep (ME) or RK4 step (CS)
        Fmu {
            name: "reflex_rod",
            ss: sup::stamp_file("examples/reflex_rod.cell", "ReflexRod"),
            strategy: Strategy::Inline,
            params: vec![],
            folded: None,
        },
        Fmu {
            name: "tuned",
            ss: sup::stamp_file(sup::TUNABLE, "Tuned"),
            strategy: Strategy::Inline,
            params: sup::TUNED.to_vec(),
            folded: Some(sup::tunable_folded("Tuned", &sup::TUNED)),
        },
        // a delay time that is a tunable FMU parameter
        Fmu {
            name: "delayed_tunable",
            ss: sup::stamp_file(DELAY_CELL, "DelayedTunable"),
            strategy: Strategy::Inline,
            params: vec![("d", 0.035)],
            folded: Some(sup::stamp_text(
                "delay-folded.cell",
                &std::fs::read_to_string(sup::root().join(DELAY_CELL))
                    .unwrap()
                    .replace("tunable param d = 0.02;", "param d = 0.035;"),
                "DelayedTunable",
            )),
        },
    ];
    let work = sup::scratch("fmu");
    let mut specs = Vec::new();
    for f in &fmus {
        let o = Options {
            source: format!("{}.cell", f.name),
            strategy: Some(f.strategy),
            cs_step: CS_STEP,
        };
        // variables keep the model's names
        let md = codegen::fmu::model_description(&f.ss, &o);
        for n in f.ss.inputs.iter().chain(&f.ss.outputs).chain(&f.ss.states) {
            assert!(
                md.contains(&format!("name=\"{n}\"")),
                "{}: no FMU variable {n}",
                f.name
            );
        }
        // tunable params are tunable FMU parameters after the outputs
        for (k, (n, v)) in f.ss.params.iter().enumerate() {
            let vr = 2 * f.ss.states.len() + f.ss.inputs.len() + f.ss.outputs.len() + k;
            let want = format!(
                "name=\"{n}\" valueReference=\"{vr}\" description=\"tunable param\" causality=\"parameter\" variability=\"tunable\" initial=\"exact\">\n      <Real start=\"{}\"/>",
                codegen::body::num(*v)
            );
            assert!(md.contains(&want), "{}: no parameter {n}:\n{md}", f.name);
        }
        let path = work.join(format!("{}.fmu", f.name));
        std::fs::write(&path, codegen::fmu::emit(&f.ss, &o, f.strategy)).unwrap();
        let u = sup::constant_inputs(&f.ss);
        let mut start: serde_json::Map<String, serde_json::Value> =
            f.ss.inputs
                .iter()
                .zip(&u)
                .filter(|(_, v)| **v != 0.0)
                .map(|(n, v)| (n.clone(), serde_json::json!(v)))
                .collect();
        for (n, v) in &f.params {
            start.insert(n.to_string(), serde_json::json!(v));
        }
        // the second instance: the controls reversed and halved, the ends at rest
        let first = f.ss.inputs.len() - f.ss.n_controls;
        let other: serde_json::Map<String, serde_json::Value> =
            f.ss.inputs
                .iter()
                .zip(&u)
                .enumerate()
                .map(|(k, (n, v))| {
                    let v = if k >= first { -0.5 * v } else { 0.0 };
                    (n.clone(), serde_json::json!(v))
                })
                .collect();
        let variables: Vec<&String> = f.ss.outputs.iter().chain(&f.ss.states).collect();
        specs.push(serde_json::json!({
            "name": f.name,
            "fmu": path,
            "start_values": start,
            "other_inputs": other,
            "stop_time": STOP,
            "cs_interval": CS_INTERVAL,
            "me_interval": ME_INTERVAL,
            "variables": variables,
        }));
    }
    let config = work.join("config.json");
    std::fs::write(
        &config,
        serde_json::to_string_pretty(&serde_json::json!({ "work": work, "fmus": specs })).unwrap(),
    )
    .unwrap();
    // cmake (and fmpy's CLI) live next to the interpreter in the venv
    let bin = Path::new(&python)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let t0 = std::time::Instant::now();
    let out = Command::new(&python)
        .arg(sup::root().join("compiler/tests/fmu_check.py"))
        .arg(&config)
        .env("PATH", path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "compiler/tests/fmu_check.py failed ({}):\n{stderr}\n{stdout}",
        out.status
    );
    for line in stdout.lines().filter(|l| l.contains("two interleaved")) {
        eprintln!("{line}");
    }
    eprintln!("fmpy checks took {:.1} s", t0.elapsed().as_secs_f64());

    let every = (CS_INTERVAL / CS_STEP).round() as usize;
    for f in &fmus {
        let u = sup::constant_inputs(&f.ss);
        // with tunable params set, the FMU must run the model compiled with them folded in
        let reference = f.folded.as_ref().unwrap_or(&f.ss);
        let cs = fmpy_traj(&work.join(format!("{}_cs.csv", f.name)), &f.ss);
        let me = fmpy_traj(&work.join(format!("{}_me.csv", f.name)), &f.ss);
        assert_eq!(cs.t.len(), (STOP / CS_INTERVAL).round() as usize + 1);
        let steps = (STOP / CS_STEP).round() as usize;
        let rk4 = sup::runtime_rk4(reference, &u, CS_STEP, steps, every);
        assert_close(
            &format!("{} CS vs runtime RK4 (h = {CS_STEP})", f.name),
            &at_times_of(&rk4, &cs, CS_INTERVAL),
            &cs,
            &f.ss,
        );
        let sim = cellc_simulate(reference, &u, Method::Rk4 { dt: CS_STEP }, every);
        assert_close(
            &format!("{} CS vs cellc simulate --method rk4", f.name),
            &at_times_of(&sim, &cs, CS_INTERVAL),
            &cs,
            &f.ss,
        );
        if f.ss.delays.is_empty() {
            let dopri = cellc_simulate(
                reference,
                &u,
                Method::Dopri5 {
                    rtol: 1e-11,
                    atol: 1e-14,
                    dt_out: ME_INTERVAL,
                },
                1,
            );
            assert_close(
                &format!("{} ME (CVode 1e-12) vs runtime dopri5", f.name),
                &at_times_of(&dopri, &me, ME_INTERVAL),
                &me,
                &f.ss,
            );
        } else {
            // with delay lines the reference needs a history finer than dopri5's steps
            // (tau/100): RK4 at a tenth of the CS step, a history every 1e-5 s
            let h = CS_STEP / 10.0;
            let every = (ME_INTERVAL / h).round() as usize;
            let fine = sup::runtime_rk4(reference, &u, h, (STOP / h).round() as usize, every);
            assert_close(
                &format!("{} ME (CVode 1e-12) vs runtime RK4 (h = {h})", f.name),
                &at_times_of(&fine, &me, ME_INTERVAL),
                &me,
                &f.ss,
            );
        }
    }
}

/// Compile the FMU source of `ss` in `strategies` with
/// `gcc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror`; `Err` with the messages.
fn strict_c99(
    python: &str,
    name: &str,
    ss: &StateSpace,
    strategies: &[Strategy],
) -> Result<(), String> {
    let include = sup::fmi2_headers(python);
    for &strategy in strategies {
        let dir = sup::scratch(&format!("fmu_c99/{name}_{strategy:?}"));
        let o = Options {
            source: format!("{name}.cell"),
            strategy: Some(strategy),
            cs_step: CS_STEP,
        };
        let src = dir.join(format!("{}.c", codegen::c::prefix(ss)));
        std::fs::write(&src, codegen::fmu::source(ss, &o, strategy)).unwrap();
        let out = Command::new("gcc")
            .args([
                "-std=c99",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Wpedantic",
                "-Werror",
            ])
            .arg("-I")
            .arg(&include)
            .arg("-c")
            .arg(&src)
            .arg("-o")
            .arg(dir.join("fmu.o"))
            .output()
            .unwrap();
        if !out.status.success() || !out.stderr.is_empty() {
            return Err(format!(
                "{name} ({strategy:?}):\n{}",
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    Ok(())
}

#[test]
fn fmu_sources_are_strict_c99() {
    let Some(python) = sup::python("the FMU C99 check") else {
        return;
    };
    let t6 = sup::stamp_text("thesis6_group.cell", THESIS6_GROUP, "Thesis6");
    for (name, ss, strategies) in [
        ("thesis6", t6, &sup::STRATEGIES[..]),
        ("bench", sup::bench(), &sup::STRATEGIES[..]),
        ("soft6", sup::soft6(), &sup::STRATEGIES[..]),
    ] {
        strict_c99(&python, name, &ss, strategies).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn fmu_without_states_is_strict_c99() {
    let Some(python) = sup::python("the FMU C99 check") else {
        return;
    };
    strict_c99(
        &python,
        "stateless",
        &sup::edge("Stateless"),
        &sup::STRATEGIES,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn fmu_without_outputs_is_strict_c99() {
    let Some(python) = sup::python("the FMU C99 check") else {
        return;
    };
    strict_c99(
        &python,
        "nooutputs",
        &sup::edge("NoOutputs"),
        &sup::STRATEGIES,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}
