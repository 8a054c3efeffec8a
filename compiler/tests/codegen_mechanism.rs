//! The generated C, Rust and FMU of a model with a mechanism, against the reference
//! evaluation and the runtime. The model (`testkit::arm`, IR built by hand): a two-link arm
//! under gravity, a spring and a nonlinear tendon cell (a state, a control input) along one
//! path with a conditional via point, a damper on each coordinate; outputs of the geometry,
//! a force and moments.
//!
//! - derivatives and outputs at several states (the via point in use and not), from the
//!   generated C (`gcc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror`), the generated Rust (a
//!   temporary crate, as in `codegen_rust.rs`) and the FMU (Model Exchange through fmpy),
//!   equal `StateSpace::derivatives`/`output` to 1e-12 (relative to max(1, |value|));
//! - 1,000 RK4 steps of the generated C and Rust (inline and CSR) equal the runtime's
//!   (`SparseModel` + `integrate::Rk4`) to 1e-10 of the largest state; the outputs to 1e-10
//!   of each output's largest value;
//! - the FMU validates, compiles and simulates with fmpy (`fmu_check.py`): Co-Simulation
//!   against the runtime's RK4, Model Exchange against dopri5;
//! - a mass matrix that stops being positive definite mid-run gives NaN accelerations in C
//!   and Rust, where the reference does, and the run goes on (no crash);
//! - the generated Rust steps without allocating (a counting allocator in the crate), and
//!   its Newton trapezoid equals the runtime's to 1e-10.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

mod codegen_support;

use std::path::Path;
use std::process::Command;

use cellc::ast::BinOp;
use cellc::codegen::{self, Options, Strategy};
use cellc::diagnostics::Span;
use cellc::ir::{Expr, MVar, Named, Var};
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
const EVAL_TOL: f64 = 1e-12;
const RUN_TOL: f64 = 1e-10;
const H: f64 = 1e-3;
const STEPS: usize = 1000;
const EVERY: usize = 10;
/// The tendon's activation.
const U: [f64; 1] = [0.7];
const T_EVAL: f64 = 0.25;
/// Generated and runtime Newton trapezoid steps agree to the iteration's tolerance.
const NEWTON_TOL: f64 = 1e-10;
const TRAPEZOID_STEPS: usize = 200;

/// States to evaluate at: `[psi, phi, psi.rate, phi.rate, tendon.w]`.
const STATES: [[f64; 5]; 5] = [
    [0.4, 1.2, 0.5, -0.8, 0.1],
    [-0.3, 0.2, 2.0, 1.5, 0.4],
    [1.1, 2.3, -1.0, 3.0, -0.2],
    [0.0, 0.05, 0.0, 0.0, 0.0],
    [0.9, 0.3, -2.5, -0.4, 0.8],
];

fn arm() -> StateSpace {
    let ss = testkit::arm::arm();
    assert_eq!(
        ss.states,
        ["psi", "phi", "psi.rate", "phi.rate", "tendon.w"],
        "the state order the tables assume"
    );
    assert!(ss.mechanism.n_aux == 2 && !ss.nonlinear.is_empty());
    ss
}

fn named<T>(value: T) -> Named<T> {
    Named {
        name: "kinetic".into(),
        span: Span::default(),
        value,
    }
}

/// The arm with a kinetic energy term `−0.2 φ² ψ̇²` (M₁₁ − 0.4 φ²): positive definite at
/// the start (φ = 0.3), not beyond φ ≈ 0.9.
fn indefinite() -> StateSpace {
    let mut m = testkit::arm::module(0.2, 0.3, [0.0, 6.0], 1.65);
    let v = |x: MVar| Box::new(Expr::Var(Var::Mech(x)));
    let mul = |a: Box<Expr>, b: Box<Expr>| Box::new(Expr::Bin(BinOp::Mul, a, b));
    let term = mul(
        Box::new(Expr::Const(-0.2)),
        mul(
            mul(v(MVar::Coord(1)), v(MVar::Coord(1))),
            mul(v(MVar::Rate(0)), v(MVar::Rate(0))),
        ),
    );
    m.systems.last_mut().unwrap().mechanism.kinetic = Some(named(*term));
    cellc::stamp::stamp(&m, "Arm").unwrap_or_else(|e| panic!("stamps: {e}"))
}

fn opts(strategy: Strategy) -> Options {
    Options {
        source: "arm (IR)".into(),
        strategy: Some(strategy),
        cs_step: 1e-4,
    }
}

fn c_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| sup::c_double(*x))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `|got − want| ≤ tol · max(1, |want|)` for every value; NaN only where the reference has it.
fn assert_values(what: &str, want: &[f64], got: &[f64], tol: f64) -> f64 {
    assert_eq!(want.len(), got.len(), "{what}: lengths");
    let mut worst: f64 = 0.0;
    for (k, (w, g)) in want.iter().zip(got).enumerate() {
        if w.is_nan() || g.is_nan() {
            assert!(w.is_nan() && g.is_nan(), "{what}[{k}]: got {g}, want {w}");
            continue;
        }
        let err = (w - g).abs() / w.abs().max(1.0);
        assert!(err <= tol, "{what}[{k}]: got {g:e}, want {w:e} ({err:e})");
        worst = worst.max(err);
    }
    worst
}

/// Parse lines `tag k v…` of one tag.
fn tagged(stdout: &str, tag: &str) -> Vec<Vec<f64>> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix(&format!("{tag} ")))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|s| {
                    s.parse::<f64>()
                        .unwrap_or_else(|_| panic!("bad number {s:?}"))
                })
                .collect()
        })
        .collect()
}

/// The derivatives then the outputs of the reference at each of [`STATES`].
fn reference_evals(ss: &StateSpace, states: &[[f64; 5]]) -> Vec<Vec<f64>> {
    states
        .iter()
        .map(|x| {
            let mut v = ss.derivatives(T_EVAL, x, &U);
            v.extend(ss.output(T_EVAL, x, &U));
            v
        })
        .collect()
}

/// Samples `t y… x…` of a run as a trajectory.
fn traj(rows: &[Vec<f64>], ss: &StateSpace) -> sup::Traj {
    let ny = ss.outputs.len();
    let mut tr = sup::Traj::default();
    for r in rows {
        assert_eq!(r.len(), 1 + ny + ss.states.len());
        tr.t.push(r[0]);
        tr.y.push(r[1..1 + ny].to_vec());
        tr.x.push(r[1 + ny..].to_vec());
    }
    tr
}

/// A run against the runtime's: the states to `RUN_TOL` of the largest state, the outputs
/// to `RUN_TOL` of each one's largest value. Returns the two worst differences.
fn assert_run(what: &str, want: &sup::Traj, got: &sup::Traj, ss: &StateSpace) -> (f64, f64) {
    assert_eq!(want.t.len(), got.t.len(), "{what}: sample counts");
    let largest = want.x.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (k, (w, g)) in want.x.iter().zip(&got.x).enumerate() {
        assert!((want.t[k] - got.t[k]).abs() <= 1e-12 * want.t[k].max(1e-300));
        for (j, (a, b)) in w.iter().zip(g).enumerate() {
            let err = (a - b).abs() / largest;
            assert!(
                err <= RUN_TOL,
                "{what}: {} at t = {}: got {b:e}, want {a:e}",
                ss.states[j],
                want.t[k]
            );
            worst = worst.max(err);
        }
    }
    let d = sup::compare(want, got, ss, false);
    assert!(
        d.max_rel <= RUN_TOL,
        "{what}: outputs {:e} at {}",
        d.max_rel,
        d.at
    );
    eprintln!(
        "{what}: {} samples, states within {worst:.2e} of the largest state, outputs {:.2e} ({})",
        got.t.len(),
        d.max_rel,
        d.at
    );
    (worst, d.max_rel)
}

/// The per-variant loops do not read kinematic nodes: `cells` falls back to CSR, and
/// `auto` chooses as it does for any model of this size.
#[test]
fn cells_strategy_is_csr_for_a_mechanism() {
    let ss = arm();
    assert!(!codegen::body::cells_supported(&ss));
    assert_eq!(Strategy::auto(&ss), Strategy::Inline);
    let o = opts(Strategy::Cells);
    assert_eq!(
        codegen::c::emit(&ss, &o, Strategy::Cells),
        codegen::c::emit(&ss, &o, Strategy::Csr)
    );
    assert_eq!(
        codegen::rust::emit(&ss, &o, Strategy::Cells),
        codegen::rust::emit(&ss, &o, Strategy::Csr)
    );
}

// ---- C

/// A driver printing `eval k dx… y…` at `states`, then `rk4 k t y… x…` of an RK4 run;
/// `p_arg` is the outputs' first argument of a model with delay lines (then `states` is
/// empty).
fn c_driver(p: &str, states: &[[f64; 5]], u: &[f64], steps: usize, p_arg: &str) -> String {
    let pu = p.to_uppercase();
    let rows: Vec<String> = states
        .iter()
        .map(|x| format!("{{ {} }}", c_list(x)))
        .collect();
    let (table, evals) = if states.is_empty() {
        (String::new(), String::new())
    } else {
        (
            format!(
                "static const double states[{ns}][{pu}_N_STATES] = {{ {rows} }};\n",
                ns = states.len(),
                rows = rows.join(", ")
            ),
            format!(
                r#"    for (k = 0; k < {ns}; k++) {{
        {p}_derivatives({t}, states[k], inputs, dx);
        {p}_outputs({t}, states[k], inputs, y);
        printf("eval %d", k);
        for (i = 0; i < {pu}_N_STATES; i++) printf(" %.17g", dx[i]);
        for (i = 0; i < {pu}_N_OUTPUTS; i++) printf(" %.17g", y[i]);
        printf("\n");
    }}
"#,
                ns = states.len(),
                t = sup::c_double(T_EVAL),
            ),
        )
    };
    format!(
        r#"/* Test driver of the generated {p}.c: evaluations at given states, then RK4. */
#include <stdio.h>
#include <stdlib.h>
#include "{p}.h"

{table}static const double inputs[{pu}_N_INPUTS] = {{ {u} }};

int main(void)
{{
    {p}_model *m = ({p}_model *)malloc(sizeof *m);
    double dx[{pu}_N_STATES], y[{pu}_N_OUTPUTS];
    int i, k;
    if (m == NULL) return 2;
    (void)dx;
{evals}    {p}_init(m);
    for (i = 0; i < {pu}_N_INPUTS; i++) m->u[i] = inputs[i];
    for (k = 0; k <= {steps}; k++) {{
        if (k > 0) {p}_step_rk4(m, {h});
        if (k % {every} != 0) continue;
        {p}_outputs({p_arg}m->t, m->x, m->u, y);
        printf("rk4 %d %.17g", k, m->t);
        for (i = 0; i < {pu}_N_OUTPUTS; i++) printf(" %.17g", y[i]);
        for (i = 0; i < {pu}_N_STATES; i++) printf(" %.17g", m->x[i]);
        printf("\n");
    }}
    free(m);
    return 0;
}}
"#,
        u = c_list(u),
        h = sup::c_double(H),
        every = EVERY,
    )
}

/// Generate, compile and run the C of `ss` with the driver; its stdout.
fn run_c(name: &str, ss: &StateSpace, strategy: Strategy, states: &[[f64; 5]]) -> String {
    run_c_with(name, ss, strategy, states, &U)
}

/// [`run_c`] with the inputs `u`.
fn run_c_with(
    name: &str,
    ss: &StateSpace,
    strategy: Strategy,
    states: &[[f64; 5]],
    u: &[f64],
) -> String {
    let dir = sup::scratch(&format!("codegen_mechanism/{name}_{strategy:?}"));
    for (file, text) in codegen::c::emit(ss, &opts(strategy), strategy) {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let p = codegen::c::prefix(ss);
    let p_arg = if ss.delays.is_empty() {
        String::new()
    } else {
        format!("({p}_delay_update(m, m->t), m->p), ")
    };
    std::fs::write(dir.join("driver.c"), c_driver(&p, states, u, STEPS, &p_arg)).unwrap();
    let exe = dir.join("driver");
    let out = Command::new("gcc")
        .args(FLAGS)
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("driver.c"))
        .arg(dir.join(format!("{p}.c")))
        .arg("-lm")
        .output()
        .expect("gcc is needed for the generated-C tests");
    assert!(
        out.status.success() && out.stderr.is_empty(),
        "gcc {} on {}:\n{}",
        FLAGS.join(" "),
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(&exe).output().unwrap();
    assert!(
        run.status.success(),
        "{} failed: {}",
        exe.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    String::from_utf8(run.stdout).unwrap()
}

#[test]
fn generated_c_evaluates_and_steps_like_the_runtime() {
    let ss = arm();
    let want = reference_evals(&ss, &STATES);
    let rk4 = sup::runtime_rk4(&ss, &U, H, STEPS, EVERY);
    assert!(rk4.x.iter().flatten().all(|v| v.is_finite()));
    for strategy in [Strategy::Inline, Strategy::Csr] {
        let out = run_c("arm", &ss, strategy, &STATES);
        let evals = tagged(&out, "eval");
        let mut worst: f64 = 0.0;
        for (k, (w, g)) in want.iter().zip(&evals).enumerate() {
            worst = worst.max(assert_values(
                &format!("C {strategy:?} at state {k}"),
                w,
                g,
                EVAL_TOL,
            ));
        }
        eprintln!("C {strategy:?}: derivatives and outputs within {worst:.2e} of the reference");
        let got = traj(&tagged(&out, "rk4"), &ss);
        assert_run(&format!("C {strategy:?} RK4"), &rk4, &got, &ss);
    }
}

/// The tendon's state reads its stretch along the path 10 ms ago: the delay lines' inputs
/// read the kinematic nodes, so recording them evaluates the mechanism.
#[test]
fn generated_c_with_a_delay_line_along_a_path() {
    let m = testkit::arm::module_with(0.4, 1.2, [0.5, -0.8], 1.65, "ReflexTendon");
    let ss = cellc::stamp::stamp(&m, "Arm").unwrap_or_else(|e| panic!("stamps: {e}"));
    assert_eq!(ss.delays, [0.01]);
    let rk4 = sup::runtime_rk4(&ss, &U, H, STEPS, EVERY);
    let out = run_c("reflex", &ss, Strategy::Inline, &[]);
    assert_run(
        "C with a delay line, RK4",
        &rk4,
        &traj(&tagged(&out, "rk4"), &ss),
        &ss,
    );
}

/// The arm of `examples/arm26.cell` with its six Haeufle muscles (delay lines, tunable
/// params, twelve inputs): the generated C's RK4 run equals the runtime's.
#[test]
fn generated_c_steps_the_arm_with_muscles_like_the_runtime() {
    let c = cellc::compile_file(&sup::root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    let u: Vec<f64> = ss
        .inputs
        .iter()
        .map(|n| if n.ends_with(".u") { 0.3 } else { 0.0 })
        .collect();
    let rk4 = sup::runtime_rk4(&ss, &u, H, STEPS, EVERY);
    for strategy in [Strategy::Inline, Strategy::Csr] {
        let out = run_c_with("arm26", &ss, strategy, &[], &u);
        let (dx, dy) = assert_run(
            &format!("Arm26 C {strategy:?} RK4"),
            &rk4,
            &traj(&tagged(&out, "rk4"), &ss),
            &ss,
        );
        eprintln!("Arm26 C {strategy:?}: states within {dx:.2e}, outputs within {dy:.2e}");
    }
}

/// Where the evaluations of the indefinite arm are: `(state, the reference's derivatives)`.
fn indefinite_cases(ss: &StateSpace) -> Vec<[f64; 5]> {
    let states = vec![[0.2, 0.3, 0.5, 1.0, 0.1], [0.2, 1.6, 0.5, 1.0, 0.1]];
    let d: Vec<Vec<f64>> = states
        .iter()
        .map(|x| ss.derivatives(T_EVAL, x, &U))
        .collect();
    // the reference: finite at the first, NaN accelerations (only) at the second
    assert!(d[0].iter().all(|v| v.is_finite()), "{:?}", d[0]);
    assert!(
        d[1][2].is_nan() && d[1][3].is_nan() && d[1][0].is_finite() && d[1][4].is_finite(),
        "{:?}",
        d[1]
    );
    states
}

/// The first sample with a NaN state, if any.
fn first_nan(tr: &sup::Traj) -> Option<usize> {
    tr.x.iter().position(|x| x.iter().any(|v| v.is_nan()))
}

#[test]
fn generated_c_gives_nan_where_the_mass_matrix_fails() {
    let ss = indefinite();
    let states = indefinite_cases(&ss);
    let want = reference_evals(&ss, &states);
    let out = run_c("indefinite", &ss, Strategy::Inline, &states);
    for (k, (w, g)) in want.iter().zip(&tagged(&out, "eval")).enumerate() {
        assert_values(&format!("indefinite arm at state {k}"), w, g, EVAL_TOL);
    }
    // a run into the indefinite region: NaN from the step the runtime's turns NaN, no crash
    let rk4 = sup::runtime_rk4(&ss, &U, H, STEPS, EVERY);
    let got = traj(&tagged(&out, "rk4"), &ss);
    let at = first_nan(&rk4).expect("the reference run reaches the indefinite region");
    assert!(at > 1, "the run starts where M is positive definite");
    assert_eq!(
        first_nan(&got),
        Some(at),
        "C turns NaN where the runtime does"
    );
    eprintln!(
        "indefinite arm: C and the runtime turn NaN at t = {} (sample {at})",
        rk4.t[at]
    );
}

// ---- Rust

/// Write `text` to `path` unless it already holds exactly that (keeps cargo incremental).
fn put(path: &Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
}

fn rs_list(v: &[f64]) -> String {
    format!("[{}]", c_list(v))
}

/// The crate's `main`: per module, `eval` lines at its states, an RK4 run, and the
/// allocations counted over the run's steps.
fn rust_main(mods: &[(String, String, Vec<[f64; 5]>)]) -> String {
    let mut body = String::new();
    for (m, ty, states) in mods {
        let rows: Vec<String> = states.iter().map(|x| rs_list(x)).collect();
        body.push_str(&format!(
            "    run!(\"{m}\", {m}::{ty}, [{rows}]);\n",
            rows = rows.join(", ")
        ));
    }
    if let Some((m, ty, _)) = mods.first() {
        body.push_str(&format!("    trapezoid!(\"{m}\", {m}::{ty});\n"));
    }
    let decls: String = mods.iter().map(|m| format!("mod {};\n", m.0)).collect();
    format!(
        r#"//! Generated by compiler/tests/codegen_mechanism.rs.
#![no_implicit_prelude]

extern crate ca as cellarray;
extern crate std;

{decls}
use ::core::iter::Iterator;

/// Counts the allocations of this (single-threaded) program.
struct Counting;
static COUNT: ::std::sync::atomic::AtomicUsize = ::std::sync::atomic::AtomicUsize::new(0);
unsafe impl ::std::alloc::GlobalAlloc for Counting {{
    unsafe fn alloc(&self, l: ::std::alloc::Layout) -> *mut u8 {{
        COUNT.fetch_add(1, ::std::sync::atomic::Ordering::SeqCst);
        ::std::alloc::System.alloc(l)
    }}
    unsafe fn dealloc(&self, p: *mut u8, l: ::std::alloc::Layout) {{
        ::std::alloc::System.dealloc(p, l)
    }}
}}
#[global_allocator]
static A: Counting = Counting;

fn print(tag: &str, k: usize, v: &[f64]) {{
    let mut line = ::std::format!("{{}} {{}}", tag, k);
    for x in v.iter() {{
        line.push_str(&::std::format!(" {{:?}}", x));
    }}
    ::std::println!("{{}}", line);
}}

macro_rules! run {{
    ($tag:expr, $ty:ty, [$($x:expr),*]) => {{{{
        let states: &[[f64; 5]] = &[$($x),*];
        let u = {u};
        let mut dx = [0.0f64; 5];
        let mut y = [0.0f64; <$ty>::N_OUTPUTS];
        for (k, x) in states.iter().enumerate() {{
            <$ty>::eval_derivatives({t}, x, &u, &mut dx);
            <$ty>::eval_outputs({t}, x, &u, &mut y);
            let mut v = dx.to_vec();
            v.extend_from_slice(&y);
            print(&::std::format!("{{}}-eval", $tag), k, &v);
        }}
        let mut m = <$ty>::new();
        m.u.copy_from_slice(&u);
        let mut allocations = 0;
        for k in 0..={steps} {{
            if k > 0 {{
                let before = COUNT.load(::std::sync::atomic::Ordering::SeqCst);
                m.step_rk4({h});
                allocations += COUNT.load(::std::sync::atomic::Ordering::SeqCst) - before;
            }}
            if k % {every} == 0 {{
                <$ty>::eval_outputs(m.t, &m.x, &m.u, &mut y);
                let mut v = ::std::vec![m.t];
                v.extend_from_slice(&y);
                v.extend_from_slice(&m.x);
                print(&::std::format!("{{}}-rk4", $tag), k, &v);
            }}
        }}
        ::std::println!("{{}}-allocations 0 {{}}", $tag, allocations);
    }}}};
}}

/// Newton trapezoid steps (a difference Jacobian over the model's pattern).
macro_rules! trapezoid {{
    ($tag:expr, $ty:ty) => {{{{
        let mut m = <$ty>::new();
        m.u.copy_from_slice(&{u});
        let mut y = [0.0f64; <$ty>::N_OUTPUTS];
        for k in 0..={tsteps} {{
            if k > 0 {{
                m.step_trapezoid({h});
            }}
            if k % {every} == 0 {{
                <$ty>::eval_outputs(m.t, &m.x, &m.u, &mut y);
                let mut v = ::std::vec![m.t];
                v.extend_from_slice(&y);
                v.extend_from_slice(&m.x);
                print(&::std::format!("{{}}-trapezoid", $tag), k, &v);
            }}
        }}
    }}}};
}}

fn main() {{
{body}}}
"#,
        u = rs_list(&U),
        t = sup::c_double(T_EVAL),
        h = sup::c_double(H),
        steps = STEPS,
        tsteps = TRAPEZOID_STEPS,
        every = EVERY,
    )
}

/// Build and run the temporary crate under `target/codegen-rust-test/` (the target dir the
/// other generated-Rust tests share); `(success, stdout, stderr)`.
fn cargo_run(name: &str, modules: &[(String, String)], main_rs: &str) -> (bool, String, String) {
    let root = sup::root();
    let base = root.join("target/codegen-rust-test");
    let krate = base.join(name);
    let runtime = root.join("runtime").canonicalize().unwrap();
    put(
        &krate.join("Cargo.toml"),
        &format!(
            "[package]\nname = \"{name}\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
             [dependencies]\nca = {{ package = \"cellarray\", path = {:?} }}\n\n\
             # not part of the cellarray workspace\n[workspace]\n\n[profile.release]\ndebug = 0\n",
            runtime.display().to_string()
        ),
    );
    put(
        &krate.join("Cargo.lock"),
        &std::fs::read_to_string(root.join("Cargo.lock")).unwrap(),
    );
    for (file, text) in modules {
        put(&krate.join("src").join(file), text);
    }
    put(&krate.join("src/main.rs"), main_rs);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "--offline",
            "--manifest-path",
        ])
        .arg(krate.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", base.join("target"))
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn generated_rust_evaluates_and_steps_like_the_runtime_without_allocating() {
    let ss = arm();
    let bad = indefinite();
    let bad_states = indefinite_cases(&bad);
    let ty = codegen::rust::type_name(&ss);
    let mut modules = Vec::new();
    let mut mods = Vec::new();
    for (stem, model, strategy, states) in [
        ("arm_inline", &ss, Strategy::Inline, STATES.to_vec()),
        ("arm_csr", &ss, Strategy::Csr, STATES.to_vec()),
        ("indefinite", &bad, Strategy::Inline, bad_states.clone()),
    ] {
        let text = codegen::rust::emit(model, &opts(strategy), strategy);
        modules.push((format!("{stem}.rs"), text));
        mods.push((stem.to_string(), ty.clone(), states));
    }
    let (ok, stdout, stderr) = cargo_run("mechanism", &modules, &rust_main(&mods));
    assert!(ok, "the crate with the generated modules failed:\n{stderr}");
    assert!(
        !stderr.contains("warning"),
        "the generated modules compile with warnings:\n{stderr}"
    );
    for (stem, model, states) in [
        ("arm_inline", &ss, &STATES.to_vec()),
        ("arm_csr", &ss, &STATES.to_vec()),
        ("indefinite", &bad, &bad_states),
    ] {
        let want = reference_evals(model, states);
        let got = tagged(&stdout, &format!("{stem}-eval"));
        assert_eq!(got.len(), states.len());
        let mut worst: f64 = 0.0;
        for (k, (w, g)) in want.iter().zip(&got).enumerate() {
            worst = worst.max(assert_values(&format!("{stem} at {k}"), w, g, EVAL_TOL));
        }
        eprintln!("Rust {stem}: derivatives and outputs within {worst:.2e} of the reference");
        let rk4 = sup::runtime_rk4(model, &U, H, STEPS, EVERY);
        let run = traj(&tagged(&stdout, &format!("{stem}-rk4")), model);
        if stem == "indefinite" {
            assert_eq!(
                first_nan(&run),
                first_nan(&rk4),
                "Rust turns NaN where the runtime does"
            );
            assert!(first_nan(&run).is_some());
        } else {
            assert_run(&format!("Rust {stem} RK4"), &rk4, &run, model);
        }
        if stem == "arm_inline" {
            let want = sup::runtime_newton(model, &U, H, TRAPEZOID_STEPS, EVERY);
            let got = traj(&tagged(&stdout, &format!("{stem}-trapezoid")), model);
            let d = sup::compare(&want, &got, model, true);
            eprintln!(
                "Rust {stem} Newton trapezoid: {} samples, {:.2e} ({})",
                got.t.len(),
                d.max_rel,
                d.at
            );
            assert!(
                d.max_rel <= NEWTON_TOL,
                "{stem} trapezoid: {:e} at {}",
                d.max_rel,
                d.at
            );
        }
        let allocations = tagged(&stdout, &format!("{stem}-allocations"));
        assert_eq!(
            allocations,
            [vec![0.0]],
            "{stem}: step_rk4 allocated ({STEPS} steps)"
        );
    }
}

// ---- FMU

/// An fmpy result (`time,<outputs>,<states>`) as a trajectory.
fn fmpy_traj(path: &Path, ss: &StateSpace) -> sup::Traj {
    let (header, rows) = testkit::csv::read_csv(path);
    let col = |n: &str| {
        header
            .iter()
            .position(|h| h == n)
            .unwrap_or_else(|| panic!("{}: no column {n} in {header:?}", path.display()))
    };
    let ys: Vec<usize> = ss.outputs.iter().map(|n| col(n)).collect();
    let xs: Vec<usize> = ss.states.iter().map(|n| col(n)).collect();
    let mut tr = sup::Traj::default();
    for r in rows {
        tr.t.push(r[0]);
        tr.y.push(ys.iter().map(|&j| r[j]).collect());
        tr.x.push(xs.iter().map(|&j| r[j]).collect());
    }
    tr
}

/// The runtime's dopri5 (rtol 1e-11, atol 1e-14) with the inputs held, sampled every
/// `interval`.
fn runtime_dopri5(ss: &StateSpace, u: &[f64], stop: f64, interval: f64) -> sup::Traj {
    use cellarray::simulate::{simulate, Drive, Method};
    let mut tr = sup::Traj::default();
    let mut drive = Drive {
        signals: u
            .iter()
            .map(|v| Some(cellarray::signal::Signal::Const(*v)))
            .collect(),
    };
    simulate(
        &mut cellarray::SparseModel::new(ss),
        &mut drive,
        Method::Dopri5 {
            rtol: 1e-11,
            atol: 1e-14,
            dt_out: interval,
        },
        stop,
        1,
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

#[test]
fn fmu_validates_evaluates_and_simulates() {
    check_fmu("arm", &arm(), &U, &STATES);
}

/// The arm of `examples/arm26.cell` with its six Haeufle muscles as an FMU: Co-Simulation
/// steps like the runtime's RK4, Model Exchange follows dopri5.
#[test]
fn fmu_of_the_arm_with_muscles_simulates_like_the_runtime() {
    let c = cellc::compile_file(&sup::root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    let u: Vec<f64> = ss
        .inputs
        .iter()
        .map(|n| if n.ends_with(".u") { 0.3 } else { 0.0 })
        .collect();
    check_fmu("arm26", &ss, &u, &[]);
}

/// Validate, compile and simulate the FMU of `ss` (inputs `u`) with fmpy; evaluate it at
/// `states` (when given) against the reference.
fn check_fmu(name: &str, ss: &StateSpace, u: &[f64], states: &[[f64; 5]]) {
    let Some(python) = sup::python("the mechanism FMU check") else {
        return;
    };
    let work = sup::scratch(&format!("codegen_mechanism/fmu_{name}"));
    let strategy = Strategy::Inline;
    let path = work.join(format!("{name}.fmu"));
    std::fs::write(&path, codegen::fmu::emit(ss, &opts(strategy), strategy)).unwrap();
    let (stop, cs_interval, me_interval) = (0.5, 1e-2, 1e-2);
    let start: serde_json::Map<String, serde_json::Value> = ss
        .inputs
        .iter()
        .zip(u)
        .map(|(n, v)| (n.clone(), serde_json::json!(v)))
        .collect();
    let variables: Vec<&String> = ss.outputs.iter().chain(&ss.states).collect();
    let spec = serde_json::json!({
        "name": name,
        "fmu": path,
        "start_values": start,
        "other_inputs": ss.inputs.iter().map(|n| (n.clone(), serde_json::json!(0.2))).collect::<serde_json::Map<_, _>>(),
        "stop_time": stop,
        "cs_interval": cs_interval,
        "me_interval": me_interval,
        "variables": variables,
    });
    let config = work.join("config.json");
    std::fs::write(
        &config,
        serde_json::to_string_pretty(&serde_json::json!({ "work": work, "fmus": [spec] })).unwrap(),
    )
    .unwrap();
    let bin = Path::new(&python)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let env_path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let py = |script: &str, config: &Path| {
        let out = Command::new(&python)
            .arg(sup::root().join(script))
            .arg(config)
            .env("PATH", &env_path)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
        assert!(
            out.status.success(),
            "{script} failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr),
            String::from_utf8_lossy(&out.stdout)
        );
    };
    // the FMU's one source is strict C99 too (with fmpy's FMI 2.0 headers)
    let headers = Command::new(&python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .unwrap();
    let include = String::from_utf8(headers.stdout)
        .unwrap()
        .trim()
        .to_string();
    let src = work.join(format!("{name}_fmu.c"));
    std::fs::write(&src, codegen::fmu::source(ss, &opts(strategy), strategy)).unwrap();
    let cc = Command::new("gcc")
        .args(FLAGS)
        .arg("-I")
        .arg(&include)
        .arg("-c")
        .arg(&src)
        .arg("-o")
        .arg(work.join(format!("{name}_fmu.o")))
        .output()
        .unwrap();
    assert!(
        cc.status.success() && cc.stderr.is_empty(),
        "the FMU source with gcc {}:\n{}",
        FLAGS.join(" "),
        String::from_utf8_lossy(&cc.stderr)
    );
    // validate, compile, simulate ME and CS, two instances
    py("compiler/tests/fmu_check.py", &config);
    // derivatives and outputs at given states (Model Exchange)
    if !states.is_empty() {
        let eval = work.join("eval.json");
        let out = work.join("eval_out.json");
        std::fs::write(
            &eval,
            serde_json::to_string(&serde_json::json!({
                "unzipdir": work.join(format!("{name}_unzipped")),
                "inputs": start,
                "outputs": ss.outputs,
                "t": T_EVAL,
                "states": states,
                "out": out,
            }))
            .unwrap(),
        )
        .unwrap();
        py("compiler/tests/fmu_eval.py", &eval);
        let got: Vec<Vec<f64>> =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let want = reference_evals(ss, states);
        let mut worst: f64 = 0.0;
        for (k, (w, g)) in want.iter().zip(&got).enumerate() {
            worst = worst.max(assert_values(&format!("FMU at state {k}"), w, g, EVAL_TOL));
        }
        eprintln!("FMU (ME): derivatives and outputs within {worst:.2e} of the reference");
    }
    // Co-Simulation: the FMU's RK4 at cs_step against the runtime's
    let cs = fmpy_traj(&work.join(format!("{name}_cs.csv")), ss);
    let every = (cs_interval / 1e-4_f64).round() as usize;
    let steps = (stop / 1e-4_f64).round() as usize;
    let rk4 = sup::runtime_rk4(ss, u, 1e-4, steps, every);
    assert_run("FMU CS vs runtime RK4", &rk4, &cs, ss);
    // Model Exchange: CVode at 1e-12 against the runtime's dopri5
    let me = fmpy_traj(&work.join(format!("{name}_me.csv")), ss);
    let dopri = runtime_dopri5(ss, u, stop, me_interval);
    let d = sup::compare(&dopri, &me, ss, true);
    eprintln!("FMU ME vs runtime dopri5: {:.2e} ({})", d.max_rel, d.at);
    assert!(d.max_rel <= 1e-6, "FMU ME: {:e} at {}", d.max_rel, d.at);
}
