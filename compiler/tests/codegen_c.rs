//! The generated C against the runtime. For the thesis's 6-cell array (linear), a nonlinear
//! 6-cell array (compiler/tests/models/codegen_nonlinear.cell) and a 1,000-cell array (100 layers of
//! ten parallel damped Hill cells, not inline by itself), in every strategy (inline, CSR,
//! per-cell-variant loops): write the header and source and a small driver that runs
//! `<p>_step_rk4` with constant inputs and prints every output and state with `%.17g`; compile with `gcc -std=c99 -O2 -Wall -Wextra -Wpedantic
//! -Werror` (and clang with the same flags when it exists); run; every sample must equal
//! the runtime's (`SparseModel` + `integrate::Rk4`, same inputs and step) to 1e-12 relative
//! (to max(|value|, the variable's largest |value| over the run)). One model also runs
//! under valgrind (when installed) with `--error-exitcode=1 --leak-check=full`, and the
//! linear, nonlinear and delayed models built with gcc's AddressSanitizer and
//! UndefinedBehaviorSanitizer (leak checks on), which need no extra tool.
//!
//! Measured figures are printed (`cargo test -- --nocapture` shows them).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

mod codegen_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cellc::codegen::{self, Options, Strategy};
use cellc::stamp::StateSpace;
use codegen_support as sup;

const FLAGS: [&str; 6] = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
];
const TOL: f64 = 1e-12;

/// A C driver: `steps` RK4 steps of `h` with the inputs held at `u`, printing
/// `k t y… x…` at step 0 and after every `every`-th step. The model lives on the heap so
/// valgrind sees its allocation freed.
fn driver(p: &str, u: &[f64], h: f64, steps: usize, every: usize) -> String {
    driver_with(p, u, h, steps, every, "", "")
}

/// [`driver`] with `setup` statements after `init` and `p_arg` (`m->p, ` for a model with
/// tunable params) before the arguments of `outputs`.
fn driver_with(
    p: &str,
    u: &[f64],
    h: f64,
    steps: usize,
    every: usize,
    setup: &str,
    p_arg: &str,
) -> String {
    let u_list = if u.is_empty() {
        "0.0".to_string()
    } else {
        u.iter()
            .map(|v| sup::c_double(*v))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let pu = p.to_uppercase();
    format!(
        r#"/* Test driver of the generated {p}.c: constant inputs, fixed-step RK4. */
#include <stdio.h>
#include <stdlib.h>
#include "{p}.h"

static const double inputs[{nu1}] = {{ {u_list} }};

int main(void)
{{
    {p}_model *m = ({p}_model *)malloc(sizeof *m);
    double y[{pu}_N_OUTPUTS + 1];
    long k;
    int i;
    if (m == NULL) return 2;
    {p}_init(m);
    for (i = 0; i < {pu}_N_INPUTS; i++) m->u[i] = inputs[i];
{setup}    for (k = 0; k <= {steps}; k++) {{
        if (k > 0) {p}_step_rk4(m, {h});
        if (k % {every} != 0) continue;
        {p}_outputs({p_arg}m->t, m->x, m->u, y);
        printf("%ld %.17g", k, m->t);
        for (i = 0; i < {pu}_N_OUTPUTS; i++) printf(" %.17g", y[i]);
        for (i = 0; i < {pu}_N_STATES; i++) printf(" %.17g", m->x[i]);
        printf("\n");
    }}
    free(m);
    return 0;
}}
"#,
        nu1 = u.len().max(1),
        h = sup::c_double(h),
    )
}

struct Case {
    name: &'static str,
    ss: StateSpace,
    h: f64,
    steps: usize,
    every: usize,
}

/// Write the generated C and the driver into `dir`; returns the C prefix.
fn write_sources(
    dir: &Path,
    c: &Case,
    strategy: Strategy,
    u: &[f64],
    steps: usize,
    every: usize,
) -> String {
    let o = Options {
        source: format!("{}.cell", c.name),
        strategy: Some(strategy),
        cs_step: 1e-4,
    };
    for (file, text) in codegen::c::emit(&c.ss, &o, strategy) {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let p = codegen::c::prefix(&c.ss);
    let text = if c.ss.delays.is_empty() {
        driver(&p, u, c.h, steps, every)
    } else {
        // a model with delay lines reads their values from m->p: set them for the time
        // of the outputs first (a comma expression in the argument)
        let p_arg = format!("({p}_delay_update(m, m->t), m->p), ");
        driver_with(&p, u, c.h, steps, every, "", &p_arg)
    };
    std::fs::write(dir.join("driver.c"), text).unwrap();
    p
}

/// Compile `driver.c` and `<p>.c` in `dir` with `cc`; returns the executable.
fn build(cc: &str, dir: &Path, p: &str) -> PathBuf {
    let exe = dir.join(format!("driver-{cc}"));
    let t0 = std::time::Instant::now();
    let out = Command::new(cc)
        .args(FLAGS)
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("driver.c"))
        .arg(dir.join(format!("{p}.c")))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    assert!(
        out.status.success(),
        "{cc} {} failed on {}:\n{}",
        FLAGS.join(" "),
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    // -Werror already fails on warnings; make sure none slipped through as notes
    assert!(
        out.stderr.is_empty(),
        "{cc} printed diagnostics:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!(
        "  {cc}: compiled {} in {:.2} s",
        dir.display(),
        t0.elapsed().as_secs_f64()
    );
    exe
}

fn run(exe: &Path) -> String {
    let out = Command::new(exe).output().unwrap();
    assert!(
        out.status.success(),
        "{} failed: {}",
        exe.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn compilers() -> Vec<&'static str> {
    static NOTICE: std::sync::Once = std::sync::Once::new();
    assert!(sup::have("gcc"), "gcc is needed for the generated-C tests");
    let mut v = vec!["gcc"];
    if sup::have("clang") {
        v.push("clang");
    } else {
        NOTICE.call_once(|| {
            eprintln!("notice: clang not found; the generated C is compiled with gcc only")
        });
    }
    v
}

fn thesis6() -> Case {
    Case {
        name: "thesis6",
        ss: sup::thesis6(),
        h: 1e-4,
        steps: 3000,
        every: 10,
    }
}

fn soft6() -> Case {
    Case {
        name: "soft6",
        ss: sup::soft6(),
        h: 1e-4,
        steps: 3000,
        every: 10,
    }
}

fn big1000() -> Case {
    let ss = sup::big1000();
    assert_eq!(ss.states.len(), 2 * 99 + 1000);
    assert_ne!(
        Options::default().strategy_for(&ss),
        Strategy::Inline,
        "1,000 cells do not choose straight-line code by themselves"
    );
    Case {
        name: "big1000",
        ss,
        h: 1e-4,
        steps: 500,
        every: 50,
    }
}

/// The Haeufle muscle (MEF, isometric array), activated (u = 0.8) with the right end held
/// 0.2 mm out: 0.3 s of RK4 at 1e-4 covers the force rise, the SEE kink and the PEE
/// switch-off.
fn haeufle_mef() -> Case {
    Case {
        name: "haeufle_mef",
        ss: sup::haeufle_mef(),
        h: 1e-4,
        steps: 3000,
        every: 10,
    }
}

/// The reflex-controlled antagonistic muscle pair on the vibrating rod
/// (examples/reflex_rod.cell): two delay lines (δ = 10 ms) and a CPG; 0.3 s of RK4 at 1e-4
/// reads each delay line about 30 steps back.
fn reflex_rod() -> Case {
    let ss = sup::stamp_file("examples/reflex_rod.cell", "ReflexRod");
    assert_eq!(ss.delays.len(), 2);
    Case {
        name: "reflex_rod",
        ss,
        h: 1e-4,
        steps: 3000,
        every: 10,
    }
}

#[test]
fn delays_inline() {
    check(reflex_rod(), Strategy::Inline);
}

#[test]
fn delays_csr() {
    check(reflex_rod(), Strategy::Csr);
}

/// Generate, compile with every compiler, run, compare with the runtime.
fn check(c: Case, strategy: Strategy) {
    let u = sup::constant_inputs(&c.ss);
    let want = sup::runtime_rk4(&c.ss, &u, c.h, c.steps, c.every);
    let (nx, ny) = (c.ss.states.len(), c.ss.outputs.len());
    // the run must go somewhere (not all zeros) and stay finite
    let last = want.x.last().unwrap();
    assert!(
        last.iter().any(|v| *v != 0.0),
        "{}: the reference run does not move",
        c.name
    );
    assert!(
        want.x
            .iter()
            .chain(&want.y)
            .flatten()
            .all(|v| v.is_finite()),
        "{}: the reference run diverges",
        c.name
    );
    let dir = sup::scratch(&format!("codegen_c/{}_{strategy:?}", c.name));
    let p = write_sources(&dir, &c, strategy, &u, c.steps, c.every);
    for cc in compilers() {
        let exe = build(cc, &dir, &p);
        let got = sup::Traj::parse(&run(&exe), ny, nx);
        let d = sup::compare(&want, &got, &c.ss, true);
        eprintln!(
            "{} ({nx} states, {strategy:?}, {cc}): {} samples of {} RK4 steps, max relative difference {:.3e} ({})",
            c.name,
            got.t.len(),
            c.steps,
            d.max_rel,
            d.at
        );
        assert!(
            d.max_rel <= TOL,
            "{} {strategy:?} {cc}: generated C differs from the runtime by {:e} at {}",
            c.name,
            d.max_rel,
            d.at
        );
    }
}

#[test]
fn thesis6_inline() {
    check(thesis6(), Strategy::Inline);
}

#[test]
fn thesis6_csr() {
    check(thesis6(), Strategy::Csr);
}

#[test]
fn thesis6_cells() {
    check(thesis6(), Strategy::Cells);
}

#[test]
fn nonlinear_inline() {
    check(soft6(), Strategy::Inline);
}

#[test]
fn nonlinear_csr() {
    check(soft6(), Strategy::Csr);
}

#[test]
fn nonlinear_cells() {
    check(soft6(), Strategy::Cells);
}

#[test]
fn thousand_cells_inline() {
    check(big1000(), Strategy::Inline);
}

#[test]
fn thousand_cells_csr() {
    check(big1000(), Strategy::Csr);
}

#[test]
fn thousand_cells_cells() {
    check(big1000(), Strategy::Cells);
}

/// The driver under valgrind: no error, no leak, and still the runtime's numbers. The
/// nonlinear model exercises the remainders' instance tables as well.
fn valgrind(strategy: Strategy) {
    if !sup::have("valgrind") {
        eprintln!("notice: valgrind not found; skipped");
        return;
    }
    let c = Case {
        steps: 200,
        every: 20,
        ..soft6()
    };
    let u = sup::constant_inputs(&c.ss);
    let dir = sup::scratch(&format!("codegen_c/valgrind_{strategy:?}"));
    let p = write_sources(&dir, &c, strategy, &u, c.steps, c.every);
    let exe = build("gcc", &dir, &p);
    let out = Command::new("valgrind")
        .args([
            "--error-exitcode=1",
            "--leak-check=full",
            "--errors-for-leak-kinds=all",
            "--track-origins=yes",
            "-q",
        ])
        .arg(&exe)
        .output()
        .unwrap();
    clean_and_equal("valgrind", strategy, &c, &u, &out);
}

/// A run under a checking tool (`tool`): exit 0, nothing on stderr, and the runtime's
/// numbers to [`TOL`].
fn clean_and_equal(tool: &str, strategy: Strategy, c: &Case, u: &[f64], out: &Output) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.trim().is_empty(),
        "{tool} reports errors on the generated C ({strategy:?}):\n{stderr}"
    );
    let want = sup::runtime_rk4(&c.ss, u, c.h, c.steps, c.every);
    let got = sup::Traj::parse(
        &String::from_utf8_lossy(&out.stdout),
        c.ss.outputs.len(),
        c.ss.states.len(),
    );
    let d = sup::compare(&want, &got, &c.ss, true);
    eprintln!(
        "{tool} ({strategy:?}): clean; max relative difference {:.3e}",
        d.max_rel
    );
    assert!(d.max_rel <= TOL, "{}: {}", d.max_rel, d.at);
}

#[test]
fn valgrind_inline() {
    valgrind(Strategy::Inline);
}

#[test]
fn valgrind_csr() {
    valgrind(Strategy::Csr);
}

#[test]
fn valgrind_cells() {
    valgrind(Strategy::Cells);
}

/// The driver built with AddressSanitizer and UndefinedBehaviorSanitizer (leaks included):
/// no report, and still the runtime's numbers. Runs wherever gcc's sanitizer runtimes
/// link, so memory errors are caught on machines without valgrind too; the delayed model
/// exercises the delay lines' ring buffers.
fn sanitized(strategy: Strategy, c: Case) {
    let u = sup::constant_inputs(&c.ss);
    let dir = sup::scratch(&format!("codegen_c/sanitized_{strategy:?}"));
    let p = write_sources(&dir, &c, strategy, &u, c.steps, c.every);
    let exe = dir.join("driver-sanitized");
    let out = Command::new("gcc")
        .args(FLAGS)
        .args([
            "-g",
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer",
        ])
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("driver.c"))
        .arg(dir.join(format!("{p}.c")))
        .arg("-lm")
        .output()
        .expect("gcc is needed for the generated-C tests");
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        // only a missing sanitizer runtime may skip (valgrind, where installed, still runs);
        // any other failure fails
        let missing = ["-lasan", "-lubsan", "libasan", "libubsan"]
            .iter()
            .any(|lib| {
                err.contains(&format!("cannot find {lib}")) || err.contains(&format!("{lib}.so"))
            });
        assert!(missing, "gcc -fsanitize failed:\n{err}");
        eprintln!("notice: gcc's sanitizer runtimes are not installed; skipped:\n{err}");
        return;
    }
    let run = Command::new(&exe)
        .env("ASAN_OPTIONS", "detect_leaks=1:halt_on_error=1")
        .env("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
        .output()
        .unwrap();
    clean_and_equal("asan+ubsan", strategy, &c, &u, &run);
}

#[test]
fn sanitizers_find_nothing() {
    for strategy in [Strategy::Inline, Strategy::Csr, Strategy::Cells] {
        let c = Case {
            steps: 200,
            every: 20,
            ..soft6()
        };
        sanitized(strategy, c);
    }
    // nonlinear remainders with their instance tables, and delay lines
    sanitized(Strategy::Cells, haeufle_mef());
    sanitized(Strategy::Inline, reflex_rod());
}

/// Emit an edge-case model (no states, no outputs) in every strategy and compile it with
/// the strict flags: an `Err` carries the compiler's messages.
fn compile_only(model: &str) -> Result<(), String> {
    let ss = sup::edge(model);
    for strategy in sup::STRATEGIES {
        let dir = sup::scratch(&format!(
            "codegen_c/edge_{}_{strategy:?}",
            model.to_lowercase()
        ));
        let o = Options {
            source: "edge.cell".into(),
            strategy: Some(strategy),
            cs_step: 1e-4,
        };
        for (file, text) in codegen::c::emit(&ss, &o, strategy) {
            std::fs::write(dir.join(file), text).unwrap();
        }
        let p = codegen::c::prefix(&ss);
        let out = Command::new("gcc")
            .args(FLAGS)
            .arg("-c")
            .arg("-o")
            .arg(dir.join(format!("{p}.o")))
            .arg(dir.join(format!("{p}.c")))
            .output()
            .map_err(|e| format!("cannot run gcc: {e}"))?;
        if !out.status.success() || !out.stderr.is_empty() {
            return Err(format!(
                "{model} ({strategy:?}):\n{}",
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    Ok(())
}

#[test]
fn model_without_states_compiles() {
    compile_only("Stateless").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn model_without_outputs_compiles() {
    compile_only("NoOutputs").unwrap_or_else(|e| panic!("{e}"));
}

/// Generated C with tunable params: `set_param` by name and `m->p[i]` by index give the run
/// of the model compiled with the values folded in, to 1e-12; an unknown name returns -1.
#[test]
fn tunable_params_equal_folding() {
    let ss = sup::stamp_file(sup::TUNABLE, "Tuned");
    let folded = sup::tunable_folded("Tuned", &sup::TUNED);
    let u = sup::constant_inputs(&ss);
    let (h, steps, every) = (1e-4, 2000, 50);
    let want = sup::runtime_rk4(&folded, &u, h, steps, every);
    let setup = format!(
        "    if (tuned_set_param(m, \"k\", {}) != 0 || tuned_set_param(m, \"kk\", 1.0) != -1) return 3;\n    m->p[tuned_param_index(\"m\")] = {};\n",
        sup::c_double(sup::TUNED[0].1),
        sup::c_double(sup::TUNED[1].1)
    );
    for strategy in [Strategy::Inline, Strategy::Csr, Strategy::Cells] {
        let dir = sup::scratch(&format!("codegen_c/tunable_{strategy:?}"));
        let o = Options {
            source: "tunable.cell".into(),
            strategy: Some(strategy),
            cs_step: 1e-4,
        };
        for (file, text) in codegen::c::emit(&ss, &o, strategy) {
            std::fs::write(dir.join(file), text).unwrap();
        }
        let p = codegen::c::prefix(&ss);
        assert_eq!(p, "tuned");
        let d = driver_with(&p, &u, h, steps, every, &setup, "m->p, ");
        std::fs::write(dir.join("driver.c"), d).unwrap();
        for cc in compilers() {
            let exe = build(cc, &dir, &p);
            let got = sup::Traj::parse(&run(&exe), ss.outputs.len(), ss.states.len());
            let diff = sup::compare(&want, &got, &ss, true);
            eprintln!(
                "Tuned ({strategy:?}, {cc}), params set: max relative difference from the folded model {:.3e} ({})",
                diff.max_rel, diff.at
            );
            assert!(
                diff.max_rel <= TOL,
                "{strategy:?} {cc}: {:e} at {}",
                diff.max_rel,
                diff.at
            );
        }
    }
}

#[test]
fn haeufle_muscle_inline() {
    check(haeufle_mef(), Strategy::Inline);
}

#[test]
fn haeufle_muscle_csr() {
    check(haeufle_mef(), Strategy::Csr);
}

#[test]
fn haeufle_muscle_cells() {
    check(haeufle_mef(), Strategy::Cells);
}

/// A delay time set from a tunable param (compiler/tests/models/delay.cell,
/// `DelayedTunable`): setting `d` in generated C gives the runtime's run with `d` set, to
/// 1e-12, for every strategy; and that run is not the default's (the setting reaches the line).
#[test]
fn tunable_delay_time_equals_the_runtime() {
    let ss = sup::stamp_file("compiler/tests/models/delay.cell", "DelayedTunable");
    let u = sup::constant_inputs(&ss);
    let (h, steps, every) = (1e-4, 2000, 50);
    let want = sup::runtime_rk4_with(&ss, &[("d", 0.035)], &u, h, steps, every);
    let defaults = sup::runtime_rk4(&ss, &u, h, steps, every);
    assert!(
        sup::compare(&want, &defaults, &ss, true).max_rel > 1e-3,
        "setting the delay time changed nothing"
    );
    let p = codegen::c::prefix(&ss);
    let setup = format!("    if ({p}_set_param(m, \"d\", 0.035) != 0) return 3;\n");
    for strategy in [Strategy::Inline, Strategy::Csr, Strategy::Cells] {
        let dir = sup::scratch(&format!("codegen_c/tunable_delay_{strategy:?}"));
        let o = Options {
            source: "delay.cell".into(),
            strategy: Some(strategy),
            cs_step: 1e-4,
        };
        for (file, text) in codegen::c::emit(&ss, &o, strategy) {
            std::fs::write(dir.join(file), text).unwrap();
        }
        let d = driver_with(&p, &u, h, steps, every, &setup, "m->p, ");
        std::fs::write(dir.join("driver.c"), d).unwrap();
        for cc in compilers() {
            let exe = build(cc, &dir, &p);
            let got = sup::Traj::parse(&run(&exe), ss.outputs.len(), ss.states.len());
            let diff = sup::compare(&want, &got, &ss, true);
            assert!(
                diff.max_rel <= TOL,
                "{strategy:?} {cc}: {:e} at {}",
                diff.max_rel,
                diff.at
            );
        }
    }
}
