//! RK4 step time of 1,000 Haeufle 2014 muscle-tendon cells (examples/lib/haeufle2014.cell,
//! the MEF parameters): 10 layers of 100 cells in parallel, joined in series by 0.1 kg
//! masses, one control group driving every cell (u = 1), step 1e-5 s. The generated Rust
//! (the strategy `emit` picks, and the per-cell-variant loops) against the runtime's interpreted tapes (`SparseModel` +
//! `integrate::Rk4`), in the same run: each is timed as the best of 7 repetitions of
//! `STEPS` steps from the same initial state; both states are compared after the timed
//! steps. Criterion then times one interpreted step on its own.
//!
//! `cargo bench -p cellarray --bench haeufle`
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use cellarray::integrate::Rk4;
use cellarray::{Model, SparseModel, StateSpace};
use cellc::codegen::{self, Options, Strategy};
use criterion::Criterion;

const STEPS: usize = 200;
const REPS: usize = 7;
const H: f64 = 1e-5;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// examples/lib/haeufle2014.cell plus the 1,000-cell array `Haeufle1000`.
fn stamped() -> StateSpace {
    let lib = std::fs::read_to_string(root().join("examples/lib/haeufle2014.cell")).unwrap();
    let mask = "F".repeat(25); // 100 bits: every cell of the previous layer
    let front = std::iter::once("#".to_string())
        .chain((0..10).map(|_| mask.clone()))
        .collect::<Vec<_>>()
        .join(" | ");
    let back = (0..10)
        .map(|_| "100".to_string())
        .chain(std::iter::once("#".to_string()))
        .collect::<Vec<_>>()
        .join(" | ");
    let text = format!(
        "{lib}\narray Haeufle1000 {{\n    cell = Haeufle2014;\n    mass = 0.1;\n    \
         fingerprint = [{front} ; {back}];\n    group all = [1..1000];\n}}\n"
    );
    let c = cellc::compile_str("haeufle1000.cell", &text);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(c.module.as_ref().unwrap(), "Haeufle1000").expect("stamps");
    assert_eq!(ss.states.len(), 2 * 9 + 2 * 1000);
    ss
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

/// Empty CSR value tables as `[0.0]`: the generator before commit 0b8a60a wrote `[0]`, which
/// does not compile as `[f64; 1]`; a no-op on current output (the table is never read).
fn fix_empty_tables(rust: &str) -> String {
    let mut out = String::with_capacity(rust.len());
    let mut prev_opens_f64 = false;
    for line in rust.lines() {
        if prev_opens_f64 && line.trim() == "0" {
            out.push_str(&line.replace('0', "0.0"));
        } else {
            out.push_str(line);
        }
        out.push('\n');
        prev_opens_f64 = line.trim_end().ends_with("[f64; 1] = [");
    }
    out
}

fn rust_main(ty: &str, control: usize) -> String {
    format!(
        "mod haeufle;\nfn main() {{\n    let mut best = f64::MAX;\n    let mut x = std::vec::Vec::new();\n\
    for _ in 0..{REPS} {{\n        let mut m = haeufle::{ty}::new();\n        m.u[{control}] = 1.0;\n\
        let t = std::time::Instant::now();\n        for _ in 0..{STEPS} {{\n            m.step_rk4({H:e});\n        }}\n\
        best = best.min(t.elapsed().as_secs_f64());\n        x = std::hint::black_box(&m.x).to_vec();\n    }}\n\
    print!(\"{{:.9e}}\", best / {STEPS}.0);\n    for v in &x {{\n        print!(\" {{:?}}\", v);\n    }}\n    println!();\n}}\n"
    )
}

/// Build the crate `gen-<name>` around the generated module and run it: `(step time, x)`.
fn run_generated(ss: &StateSpace, name: &str, rust: &str, control: usize) -> (f64, Vec<f64>) {
    let work = root().join("target/bench-haeufle");
    let rdir = work.join(format!("gen-{name}"));
    std::fs::create_dir_all(rdir.join("src")).unwrap();
    let runtime_path = root().join("runtime").canonicalize().unwrap();
    std::fs::write(
        rdir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"haeufle1000-{name}\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\
             [dependencies]\ncellarray = {{ path = {:?} }}\n[profile.release]\ndebug = 0\n[workspace]\n",
            runtime_path
        ),
    )
    .unwrap();
    std::fs::write(
        rdir.join("Cargo.lock"),
        std::fs::read_to_string(root().join("Cargo.lock")).unwrap(),
    )
    .unwrap();
    std::fs::write(
        rdir.join("src/main.rs"),
        rust_main(&codegen::rust::type_name(ss), control),
    )
    .unwrap();
    std::fs::write(rdir.join("src/haeufle.rs"), rust).unwrap();
    let target = work.join("target");
    run_ok(
        Command::new(env!("CARGO"))
            .current_dir(&rdir)
            .env("CARGO_TARGET_DIR", &target)
            .env_remove("RUSTFLAGS")
            .args(["build", "--release", "--quiet", "--offline"]),
    );
    let out = run_ok(&mut Command::new(
        target.join(format!("release/haeufle1000-{name}")),
    ));
    let mut fields = out.split_whitespace().map(|v| v.parse::<f64>().unwrap());
    let step = fields.next().unwrap();
    let x: Vec<f64> = fields.collect();
    assert_eq!(x.len(), ss.states.len());
    (step, x)
}

fn main() {
    let ss = stamped();
    let nx = ss.states.len();
    let control = ss.inputs.len() - 1;
    assert_eq!(ss.inputs[control], "all");
    let u_on = |_t: f64, u: &mut [f64]| {
        u.fill(0.0);
        u[control] = 1.0;
    };

    // the runtime: interpreted tapes
    let mut model = SparseModel::new(&ss);
    let mut rk4 = Rk4::new(nx, ss.inputs.len());
    let mut x0 = vec![0.0; nx];
    model.initial_state(&mut x0);
    let mut best = f64::MAX;
    let mut x = x0.clone();
    for _ in 0..REPS {
        x.copy_from_slice(&x0);
        let mut inputs = u_on;
        let t = Instant::now();
        let mut time = 0.0;
        for _ in 0..STEPS {
            rk4.step(&mut model, &mut inputs, time, &mut x, H);
            time += H;
        }
        best = best.min(t.elapsed().as_secs_f64());
        black_box(&x);
    }
    let interpreted = best / STEPS as f64;

    println!(
        "1,000 Haeufle cells (10 layers of 100, {nx} states), RK4 h = {H:e}, best of {REPS} × {STEPS} steps:"
    );
    println!("| | RK4 step | interpreted / generated |");
    println!("|---|---:|---:|");
    println!(
        "| runtime, interpreted tapes (`SparseModel`) | {:.1} µs | |",
        interpreted * 1e6
    );
    // the generated Rust, each strategy in a crate of its own (dependencies built once,
    // not timed): the one `emit` picks, and the per-cell-variant loops
    let auto = Options::default().strategy_for(&ss);
    let mut strategies = vec![auto];
    if auto != Strategy::Cells {
        strategies.push(Strategy::Cells);
    }
    for strategy in strategies {
        let name = format!("{strategy:?}").to_lowercase();
        let opts = Options {
            source: "haeufle1000.cell".into(),
            strategy: Some(strategy),
            ..Options::default()
        };
        let rust = fix_empty_tables(&codegen::rust::emit(&ss, &opts, strategy));
        let (generated, xg) = run_generated(&ss, &name, &rust, control);
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x
            .iter()
            .zip(&xg)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale));
        println!(
            "| generated Rust, strategy `{name}`{} | {:.1} µs | **{:.2}** |",
            if strategy == auto {
                " (emit's choice)"
            } else {
                ""
            },
            generated * 1e6,
            interpreted / generated
        );
        eprintln!(
            "{name}: states after {STEPS} steps differ from the runtime's by {diff:.1e} of max|x|"
        );
        assert!(diff <= 1e-12, "{name}: generated Rust differs by {diff:e}");
    }

    // criterion: one interpreted step on its own
    let mut c = Criterion::default().configure_from_args().sample_size(10);
    let mut x = x0.clone();
    c.bench_function("haeufle1000/interpreted_rk4_step", |b| {
        b.iter(|| {
            x.copy_from_slice(&x0);
            let mut inputs = u_on;
            rk4.step(&mut model, &mut inputs, 0.0, &mut x, H);
            black_box(&x);
        })
    });
    c.final_summary();
}
