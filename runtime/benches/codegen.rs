//! Generated code against the runtime, for 1,000- and 10,000-cell damped Hill arrays: RK4
//! step time of generated C and generated Rust against the runtime's sparse model measured
//! in the same run; the size of the generated sources, the time gcc -O2 and rustc (release)
//! take to compile them, and the time `emit` itself takes.
//!
//! `cargo bench -p cellarray --bench codegen`
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use testkit::bench_model as common;

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use cellarray::integrate::Rk4;
use cellarray::{SparseModel, StateSpace};
use cellc::codegen::{self, Options};

fn stamped(n: usize) -> StateSpace {
    common::stamped(n)
}

fn secs(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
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

const STEPS: usize = 2000;

fn c_driver(p: &str) -> String {
    format!(
        "#define _POSIX_C_SOURCE 199309L\n#include <stdio.h>\n#include <stdlib.h>\n#include <time.h>\n#include \"{p}.h\"\n\
int main(void) {{\n  {p}_model *m = malloc(sizeof *m);\n  struct timespec a, b;\n  int k, r;\n  double best = 1e30;\n\
  {p}_init(m);\n  m->u[4] = 1.0;\n  for (r = 0; r < 7; r++) {{\n    clock_gettime(CLOCK_MONOTONIC, &a);\n\
    for (k = 0; k < {STEPS}; k++) {p}_step_rk4(m, 1e-5);\n    clock_gettime(CLOCK_MONOTONIC, &b);\n\
    double t = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);\n    if (t < best) best = t;\n  }}\n\
  printf(\"%.9g %.17g\\n\", best / {STEPS}, m->x[0]);\n  free(m);\n  return 0;\n}}\n"
    )
}

fn rust_main(ty: &str) -> String {
    format!(
        "mod big;\nfn main() {{\n    let mut m = big::{ty}::new();\n    m.u[4] = 1.0;\n    let mut best = f64::MAX;\n\
    for _ in 0..7 {{\n        let t = std::time::Instant::now();\n        for _ in 0..{STEPS} {{\n            m.step_rk4(1e-5);\n        }}\n\
        best = best.min(t.elapsed().as_secs_f64());\n    }}\n    println!(\"{{:.9e}} {{:.17e}}\", best / {STEPS}.0, std::hint::black_box(&m.x)[0]);\n}}\n"
    )
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let work = root.join("target/bench-codegen");
    std::fs::create_dir_all(&work).expect("work dir");
    println!("| cells | states | runtime step | generated C step | generated Rust step | C source | gcc -O2 | Rust source | rustc (release, the model crate) | emit C / Rust |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for n in [1_000usize, 10_000] {
        let ss = stamped(n);
        let nx = ss.states.len();
        // runtime
        let mut model = SparseModel::new(&ss);
        let mut rk4 = Rk4::new(nx, ss.inputs.len());
        let mut x = vec![0.0; nx];
        let mut inputs = |_t: f64, u: &mut [f64]| {
            u.fill(0.0);
            u[4] = 1.0;
        };
        let mut best = f64::MAX;
        for _ in 0..7 {
            let t = secs(|| {
                for _ in 0..STEPS {
                    rk4.step(&mut model, &mut inputs, 0.0, &mut x, 1e-5);
                }
            });
            best = best.min(t);
        }
        black_box(&x);
        let runtime = best / STEPS as f64;
        // emit
        let opts = Options {
            source: "big.cell".into(),
            ..Options::default()
        };
        let strategy = opts.strategy_for(&ss);
        let mut c_files = Vec::new();
        let t_emit_c = secs(|| c_files = codegen::c::emit(&ss, &opts, strategy));
        let mut rust = String::new();
        let t_emit_rs = secs(|| rust = codegen::rust::emit(&ss, &opts, strategy));
        // C
        let cdir = work.join(format!("c{n}"));
        std::fs::create_dir_all(&cdir).unwrap();
        let mut c_bytes = 0;
        for (name, text) in &c_files {
            c_bytes += text.len();
            std::fs::write(cdir.join(name), text).unwrap();
        }
        std::fs::write(cdir.join("driver.c"), c_driver("big")).unwrap();
        let t_gcc = secs(|| {
            run_ok(Command::new("gcc").current_dir(&cdir).args([
                "-std=c99",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Wpedantic",
                "-Werror",
                "-o",
                "driver",
                "driver.c",
                "big.c",
                "-lm",
            ]));
        });
        let c_step: f64 = run_ok(&mut Command::new(cdir.join("driver")))
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        // Rust: a crate with the generated module; dependencies built first, then the
        // model crate alone is timed
        let rdir = work.join(format!("rust{n}"));
        std::fs::create_dir_all(rdir.join("src")).unwrap();
        let runtime_path = root.join("runtime").canonicalize().unwrap();
        std::fs::write(
            rdir.join("Cargo.toml"),
            format!("[package]\nname = \"gen{n}\"\nversion = \"0.1.0\"\nedition = \"2021\"\n[dependencies]\ncellarray = {{ path = {:?} }}\n[profile.release]\ndebug = 0\n[workspace]\n", runtime_path),
        )
        .unwrap();
        std::fs::write(
            rdir.join("src/main.rs"),
            rust_main(&codegen::rust::type_name(&ss)),
        )
        .unwrap();
        std::fs::write(rdir.join("src/big.rs"), &rust).unwrap();
        let target = work.join("rust-target");
        let cargo = |dir: &Path| {
            let mut c = Command::new(env!("CARGO"));
            c.current_dir(dir).env("CARGO_TARGET_DIR", &target).args([
                "build",
                "--release",
                "--quiet",
            ]);
            c
        };
        run_ok(&mut cargo(&rdir));
        // touch the model and rebuild: the model crate's own compile time
        std::fs::write(rdir.join("src/big.rs"), format!("{rust}\n")).unwrap();
        let t_rustc = secs(|| {
            run_ok(&mut cargo(&rdir));
        });
        let rs_step: f64 = run_ok(&mut Command::new(target.join(format!("release/gen{n}"))))
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        println!(
            "| {n} | {nx} | {:.1} µs | {:.1} µs ({:.2}×) | {:.1} µs ({:.2}×) | {} KB | {:.2} s | {} KB | {:.2} s | {:.1} ms / {:.1} ms |",
            runtime * 1e6,
            c_step * 1e6,
            c_step / runtime,
            rs_step * 1e6,
            rs_step / runtime,
            c_bytes / 1024,
            t_gcc,
            rust.len() / 1024,
            t_rustc,
            t_emit_c * 1e3,
            t_emit_rs * 1e3
        );
    }
    println!("(ratios: generated time / runtime time, below 1 = generated code is faster)");
}
