//! Forward simulation of `examples/arm26.cell`'s `Arm26` (two segments, six Haeufle muscles,
//! muscles active: every stimulation 0.2, λ 0, reflex off) over 10 s of simulated time. The
//! reflex's delay line (10 ms) is part of the model even with kp = 0 (kp is tunable), so the
//! adaptive dopri5 keeps its steps below τ/100 = 0.1 ms, as for any delayed model. Wall
//! time and real-time factor of the runtime (RK4 at 1 ms, dopri5 at rtol 1e-6), generated C
//! and generated Rust (RK4 at 1 ms, and the runtime's dopri5 driving the generated Rust
//! model), best of 5 rounds each. In the same run, when `CELLARRAY_OPENSIM_ARM26` names
//! OpenSim's `arm26.osim` and `target/bench-venv` has `opensim` (runtime/benches/opensim_setup.sh),
//! OpenSim's own arm26 (2 DOF, 6 Thelen muscles: not the same muscles) at integrator accuracy
//! 1e-5 and 1e-3 over the same 10 s.
//!
//! `cargo bench -p cellarray --bench arm26`
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use cellarray::integrate::Rk4;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{Model, SparseModel, StateSpace};

use cellc::codegen::{self, Options};

const T_END: f64 = 10.0;
const DT: f64 = 1e-3;
const ROUNDS: usize = 5;
const U: f64 = 0.2;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stamp() -> StateSpace {
    let c = cellc::compile_file(&root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap()
}

fn best(mut f: impl FnMut()) -> f64 {
    (0..ROUNDS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::MAX, f64::min)
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("run");
    assert!(
        out.status.success(),
        "{:?}: {}{}",
        cmd,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Stimulations u = 0.2 (inputs named `*.u`), everything else 0.
fn stimulation(ss: &StateSpace) -> Vec<f64> {
    ss.inputs
        .iter()
        .map(|n| if n.ends_with(".u") { U } else { 0.0 })
        .collect()
}

fn rk4_runtime(ss: &StateSpace) -> (f64, f64) {
    let u0 = stimulation(ss);
    let mut model = SparseModel::new(ss);
    let mut rk4 = Rk4::new(ss.states.len(), ss.inputs.len());
    let mut x = vec![0.0; ss.states.len()];
    let mut inputs = |_t: f64, u: &mut [f64]| u.copy_from_slice(&u0);
    let steps = (T_END / DT).round() as usize;
    let t = best(|| {
        model.initial_state(&mut x);
        for k in 0..steps {
            rk4.step(&mut model, &mut inputs, k as f64 * DT, &mut x, DT);
        }
    });
    (t, black_box(x[0]))
}

/// The runtime's dopri5 on a fresh `SparseModel` each round (a model keeps its delay lines'
/// history).
fn dopri5_runtime(ss: &StateSpace) -> (f64, f64) {
    let u0 = stimulation(ss);
    let mut last = 0.0;
    let t = best(|| {
        let model = &mut SparseModel::new(ss);
        let mut drive = Drive {
            signals: u0
                .iter()
                .map(|&v| Some(cellarray::signal::Signal::Const(v)))
                .collect(),
        };
        simulate(
            model,
            &mut drive,
            Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-8,
                dt_out: 0.01,
            },
            T_END,
            1,
            &mut |_, x, _| last = x[0],
            &mut |_| {},
        )
        .expect("runs");
    });
    (t, last)
}

fn c_driver(p: &str, u: &[f64]) -> String {
    let set: String = u
        .iter()
        .enumerate()
        .map(|(i, v)| format!("  m->u[{i}] = {v:?};\n"))
        .collect();
    let steps = (T_END / DT).round() as usize;
    format!(
        "#define _POSIX_C_SOURCE 199309L\n#include <stdio.h>\n#include <stdlib.h>\n#include <time.h>\n#include \"{p}.h\"\n\
int main(void) {{\n  {p}_model *m = malloc(sizeof *m);\n  struct timespec a, b;\n  int k, r;\n  double best = 1e30;\n\
  for (r = 0; r < {ROUNDS}; r++) {{\n    {p}_init(m);\n{set}    clock_gettime(CLOCK_MONOTONIC, &a);\n\
    for (k = 0; k < {steps}; k++) {p}_step_rk4(m, {DT:?});\n    clock_gettime(CLOCK_MONOTONIC, &b);\n\
    double t = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);\n    if (t < best) best = t;\n  }}\n\
  printf(\"%.9g %.17g\\n\", best, m->x[0]);\n  free(m);\n  return 0;\n}}\n"
    )
}

fn rust_main(ty: &str, u: &[f64]) -> String {
    let steps = (T_END / DT).round() as usize;
    format!(
        "mod arm;\nfn main() {{\n    let u = {u:?};\n    let mut best = f64::MAX;\n    let mut m = arm::{ty}::new();\n\
    for _ in 0..{ROUNDS} {{\n        m = arm::{ty}::new();\n        m.u.copy_from_slice(&u);\n        let t = std::time::Instant::now();\n\
        for _ in 0..{steps} {{\n            m.step_rk4({DT:?});\n        }}\n        best = best.min(t.elapsed().as_secs_f64());\n    }}\n\
    let x0 = std::hint::black_box(&m.x)[0];\n\
    // the runtime's dopri5 driving the generated model\n\
    let mut best5 = f64::MAX;\n    for _ in 0..{ROUNDS} {{\n        let mut model = arm::{ty}::new();\n\
        let mut drive = cellarray::simulate::Drive {{ signals: u.iter().map(|&v| Some(cellarray::signal::Signal::Const(v))).collect() }};\n\
        let t = std::time::Instant::now();\n        cellarray::simulate::simulate(&mut model, &mut drive, cellarray::simulate::Method::Dopri5 {{ rtol: 1e-6, atol: 1e-8, dt_out: 0.01 }}, {T_END:?}, 1, &mut |_, _, _| {{}}, &mut |_| {{}}).unwrap();\n\
        best5 = best5.min(t.elapsed().as_secs_f64());\n    }}\n\
    println!(\"{{:.9e}} {{:.17e}} {{:.9e}}\", best, x0, best5);\n}}\n"
    )
}

/// `(accuracy, wall_s)` of OpenSim's arm26, if it can run here.
fn opensim() -> Result<Vec<(String, f64)>, String> {
    let model = std::env::var("CELLARRAY_OPENSIM_ARM26").map_err(|_| {
        "CELLARRAY_OPENSIM_ARM26 is not set (the path of OpenSim's arm26.osim)".to_string()
    })?;
    let python = root().join("target/bench-venv/bin/python");
    if !python.exists() {
        return Err(format!(
            "{} is missing: run runtime/benches/opensim_setup.sh",
            python.display()
        ));
    }
    let out = Command::new(&python)
        .arg(root().join("runtime/benches/opensim_arm26.py"))
        .args(["--model", &model])
        .output()
        .map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let mut rows = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| e.to_string())?;
        rows.push((
            v["accuracy"].to_string(),
            v["wall_s"].as_f64().unwrap_or(f64::NAN),
        ));
    }
    Ok(rows)
}

fn main() {
    let ss = stamp();
    let work = root().join("target/bench-arm26");
    std::fs::create_dir_all(&work).expect("work dir");
    let u = stimulation(&ss);
    let (rk4_rt, x_rt) = rk4_runtime(&ss);
    let (dp_rt, _) = dopri5_runtime(&ss);
    let opts = Options {
        source: "arm26.cell".into(),
        ..Options::default()
    };
    let strategy = opts.strategy_for(&ss);
    // generated C
    let cdir = work.join("c");
    std::fs::create_dir_all(&cdir).unwrap();
    let p = codegen::c::prefix(&ss);
    for (name, text) in codegen::c::emit(&ss, &opts, strategy) {
        std::fs::write(cdir.join(name), text).unwrap();
    }
    std::fs::write(cdir.join("driver.c"), c_driver(&p, &u)).unwrap();
    run_ok(Command::new("gcc").current_dir(&cdir).args([
        "-std=c99",
        "-O2",
        "-o",
        "driver",
        "driver.c",
        &format!("{p}.c"),
        "-lm",
    ]));
    let c_out = run_ok(&mut Command::new(cdir.join("driver")));
    let c: Vec<f64> = c_out
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    // generated Rust
    let rdir = work.join("rust");
    std::fs::create_dir_all(rdir.join("src")).unwrap();
    let runtime_path = root().join("runtime").canonicalize().unwrap();
    std::fs::write(
        rdir.join("Cargo.toml"),
        format!("[package]\nname = \"arm26bench\"\nversion = \"0.1.0\"\nedition = \"2021\"\n[dependencies]\ncellarray = {{ path = {runtime_path:?} }}\n[profile.release]\ndebug = 0\n[workspace]\n"),
    )
    .unwrap();
    std::fs::write(
        rdir.join("src/arm.rs"),
        codegen::rust::emit(&ss, &opts, strategy),
    )
    .unwrap();
    std::fs::write(
        rdir.join("src/main.rs"),
        rust_main(&codegen::rust::type_name(&ss), &u),
    )
    .unwrap();
    let target = work.join("rust-target");
    run_ok(
        Command::new(env!("CARGO"))
            .current_dir(&rdir)
            .env("CARGO_TARGET_DIR", &target)
            .args(["build", "--release", "--quiet"]),
    );
    let r_out = run_ok(&mut Command::new(target.join("release/arm26bench")));
    let r: Vec<f64> = r_out
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let rt = |t: f64| T_END / t;
    println!("Arm26, 10 s simulated, muscles at u = {U}; best of {ROUNDS}; real-time factor = 10 s / wall time");
    println!("| what | wall time | real-time factor | vs runtime RK4 |");
    println!("|---|---:|---:|---:|");
    let row = |what: &str, t: f64| {
        println!(
            "| {what} | {:.3} s | {:.0}× | {:.2} |",
            t,
            rt(t),
            t / rk4_rt
        );
    };
    row("runtime, RK4 1 ms", rk4_rt);
    row("runtime, dopri5 rtol 1e-6", dp_rt);
    row("generated C, RK4 1 ms", c[0]);
    row("generated Rust, RK4 1 ms", r[0]);
    row("generated Rust, runtime's dopri5", r[2]);
    let agree = (c[1] - x_rt).abs().max((r[1] - x_rt).abs());
    println!("(final psi: runtime {x_rt:.12}, generated C and Rust within {agree:.1e})");
    match opensim() {
        Ok(rows) => {
            for (acc, t) in rows {
                row(
                    &format!("OpenSim arm26 (Thelen muscles), accuracy {acc}"),
                    t,
                );
            }
        }
        Err(why) => println!("OpenSim: skipped: {why}"),
    }
}
