//! The nonlinear and SMA examples of thesis §5.4.2 and §6.2 (examples/stiffening.cell, sma_shaping.cell,
//! sma_dynamic.cell), each checked against something independent of the compiler:
//!
//! 1. the §5.4.2 strain-stiffening array against a right-hand side written by hand in
//!    runtime/tests/nonlinear_check.py and integrated by SciPy (DOP853, rtol 1e-12) — states agree
//!    to 1e-7 relative; plus its rest force against the closed form of the cell's balance;
//! 2. SMA input shaping: plateau forces with 1..4 cells on are k·0.41 N in parallel and
//!    follow the hand formula of layers in series (and `cellarray::analysis`) otherwise;
//! 3. the dynamic SMA array: the "all on" plateau equals the static isometric force of
//!    `cellarray::analysis` (and a hand formula) to 1e-6, "half on" is half of it, and the
//!    force decays back to 0 after the cells are switched off.
//!
//! The SciPy check needs `CELLARRAY_PYTHON` (a Python with numpy and scipy); without it that
//! one test is skipped with a notice, except under CI (`CI` set), where it fails.

#[path = "support/force_reference.rs"]
mod force_reference;
use testkit::csv::read_csv;

use std::path::PathBuf;
use std::process::Command;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stamp(file: &str, model: &str) -> StateSpace {
    let c = cellc::compile_file(&root().join(file));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap()
}

fn python() -> Option<String> {
    match std::env::var("CELLARRAY_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ if std::env::var_os("CI").is_some() => panic!(
            "CELLARRAY_PYTHON is not set, so the SciPy cross-check cannot run; \
             the test command sets up the venv; run ./scripts/test"
        ),
        _ => {
            eprintln!(
                "notice: nonlinear_examples' SciPy check skipped: set CELLARRAY_PYTHON to a \
                 Python with numpy and scipy (the test command sets up the venv; run ./scripts/test)"
            );
            None
        }
    }
}

/// Control inputs by name (others 0: the ends stay fixed, isometric).
fn drive(ss: &StateSpace, on: &[(&str, Signal)]) -> Drive {
    for (name, _) in on {
        assert!(ss.inputs.iter().any(|i| i == name), "no input {name}");
    }
    Drive {
        signals: ss
            .inputs
            .iter()
            .map(|name| on.iter().find(|(n, _)| n == name).map(|(_, s)| s.clone()))
            .collect(),
    }
}

/// Samples `(t, x, y)` every `dt_out` of a tight dopri5 run.
type Samples = Vec<(f64, Vec<f64>, Vec<f64>)>;

fn run(ss: &StateSpace, drive: &mut Drive, t_end: f64, dt_out: f64) -> Samples {
    let method = Method::Dopri5 {
        rtol: 1e-11,
        atol: 1e-16,
        dt_out,
    };
    run_with(ss, drive, method, 1, t_end)
}

fn run_with(
    ss: &StateSpace,
    drive: &mut Drive,
    method: Method,
    every: usize,
    t_end: f64,
) -> Samples {
    let mut model = SparseModel::new(ss);
    let mut out = Vec::new();
    let stats = simulate(
        &mut model,
        drive,
        method,
        t_end,
        every,
        &mut |t, x, y| out.push((t, x.to_vec(), y.to_vec())),
        &mut |_| {},
    )
    .unwrap();
    // the adaptive stepper can give up early without an error (see the dynamic test)
    assert!(
        stats.t_end >= t_end * (1.0 - 1e-12),
        "the run stopped at t = {} of {t_end}",
        stats.t_end
    );
    out
}

/// Linear trapezoid with a fixed step: exact at a steady state (its fixed point is
/// `A x + B u = 0`), second order in between; samples every 10 steps.
fn trapezoid(ss: &StateSpace, drive: &mut Drive, t_end: f64, dt: f64) -> Samples {
    run_with(ss, drive, Method::Trapezoid { dt }, 10, t_end)
}

/// The sample nearest to `t`.
fn at(s: &Samples, t: f64) -> &(f64, Vec<f64>, Vec<f64>) {
    s.iter()
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .unwrap()
}

// ---------------------------------------------------------------- 1. stiffening array

const SMA_F: f64 = 1.0;
const SMA_ON: f64 = 0.0;
const SMA_OFF: f64 = 2.0;
const STIFF_T_END: f64 = 4.0;
const STIFF_SAMPLES: usize = 400;

#[test]
fn stiffening_array_agrees_with_an_independent_scipy_rhs() {
    let Some(python) = python() else { return };
    let ss = stamp("examples/stiffening.cell", "Stiffening4");
    assert!(
        !ss.nonlinear.is_empty(),
        "the cells' stiffening spring is nonlinear"
    );
    let dir = std::env::temp_dir().join(format!("cellarray-nonlinear-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_path = dir.join("stiffening.csv");
    let script = root().join("runtime/tests/nonlinear_check.py");
    let out = Command::new(&python)
        .arg(&script)
        .args([SMA_F, SMA_ON, SMA_OFF, STIFF_T_END].map(|v| v.to_string()))
        .arg(STIFF_SAMPLES.to_string())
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
    let (header, rows) = read_csv(&out_path);
    assert_eq!(rows.len(), STIFF_SAMPLES + 1);
    // the script's columns, by name, in the stamped state order
    let cols: Vec<usize> = ss
        .states
        .iter()
        .map(|s| {
            header
                .iter()
                .position(|h| h == s)
                .unwrap_or_else(|| panic!("state {s} not in the script's output {header:?}"))
        })
        .collect();
    assert_eq!(cols.len(), header.len() - 1);

    let mut d = drive(&ss, &[("all", Signal::parse("sma(1, 0, 2)").unwrap())]);
    let ours = run(&ss, &mut d, STIFF_T_END, STIFF_T_END / STIFF_SAMPLES as f64);
    assert_eq!(ours.len(), rows.len());
    // each state relative to its own largest magnitude over the run
    let scale: Vec<f64> = cols
        .iter()
        .map(|&c| rows.iter().fold(0.0f64, |m, r| m.max(r[c].abs())))
        .collect();
    assert!(
        scale.iter().all(|&s| s > 0.0),
        "every state moves: {scale:?}"
    );
    let mut worst = 0.0f64;
    for ((t, x, _), row) in ours.iter().zip(&rows) {
        assert!((t - row[0]).abs() < 1e-9, "sample times {t} vs {}", row[0]);
        for (i, &c) in cols.iter().enumerate() {
            let e = (x[i] - row[c]).abs() / scale[i];
            assert!(
                e < 1e-7,
                "t = {t}: {} = {} (ours) vs {} (scipy): {e:e} relative",
                ss.states[i],
                x[i],
                row[c]
            );
            worst = worst.max(e);
        }
    }
    println!(
        "stiffening: dopri5 vs SciPy's hand-written rhs: max relative state difference \
         {worst:.2e} over {} samples",
        rows.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// With the input held, the array settles where every cell carries the tension of its own
/// balance `f = θ − K_nl (f/k1 + f/k2)²` with zero extension — a quadratic in f, solved here.
#[test]
fn stiffening_array_settles_at_the_closed_form_force() {
    let ss = stamp("examples/stiffening.cell", "Stiffening4");
    let theta = 1.0;
    let mut d = drive(&ss, &[("all", Signal::Step { t0: 0.0, v: theta })]);
    let s = run(&ss, &mut d, 5.0, 0.5);
    let f = s.last().unwrap().2[0];
    // cells 1 and 3 (defaults) and 2 and 4 (overrides) differ, but in series at rest each
    // carries the same tension with its own extension; the ends fixed: Σ ext = 0.
    // Solve the four cells' balance for (f, ext_i) by bisection on f.
    let cells = [
        (400.0, 400.0, 1.0e5),
        (400.0, 400.0, 2.0e5),
        (400.0, 400.0, 1.0e5),
        (400.0, 300.0, 1.0e5),
    ];
    // for a tension f, cell i's spring extension X = -sqrt((θ - f)/K) (compressed), so its
    // total extension is X + f/k1 + f/k2
    let total = |f: f64| -> f64 {
        cells
            .iter()
            .map(|&(k1, k2, knl)| -((theta - f) / knl).sqrt() + f / k1 + f / k2)
            .sum()
    };
    let (mut lo, mut hi) = (0.0, theta);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if total(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let expect = 0.5 * (lo + hi);
    let e = (f - expect).abs() / expect;
    println!("stiffening rest force: simulated {f:.10}, closed form {expect:.10} ({e:.1e})");
    assert!(e < 1e-6, "rest force {f} vs {expect}");
    // strongly nonlinear: a linear spring model of the same cells would carry the full θ
    assert!(expect < 0.6 * theta);
}

// ---------------------------------------------------------------- 2. SMA input shaping

const CELL_FORCE: f64 = 0.41;

/// Plateau tension (at t = 4.5 s, θ within 1e-7 of its level) and the tension 5 s after
/// release, with the first `k` cells' groups driven by `sma(1, 0, 5)`.
fn sma_plateau(ss: &StateSpace, k: usize) -> (f64, f64) {
    let sig = Signal::parse("sma(1, 0, 5)").unwrap();
    let names = ["g1", "g2", "g3", "g4"];
    let on: Vec<(&str, Signal)> = names[..k].iter().map(|n| (*n, sig.clone())).collect();
    let s = run(ss, &mut drive(ss, &on), 10.0, 0.01);
    (at(&s, 4.5).2[0], at(&s, 10.0).2[0])
}

#[test]
fn sma_shaping_parallel_plateaus_stand_in_ratio_1_2_3_4() {
    let ss = stamp("examples/sma_shaping.cell", "SmaParallel");
    let (one, _) = sma_plateau(&ss, 1);
    assert!(
        (one - CELL_FORCE).abs() < 1e-6 * CELL_FORCE,
        "one cell: {one}"
    );
    for k in 1..=4 {
        let (plateau, after) = sma_plateau(&ss, k);
        let ratio = plateau / one;
        println!(
            "parallel, {k} on: plateau {plateau:.9} N, ratio {ratio:.9}, after release {after:.1e}"
        );
        assert!((ratio - k as f64).abs() < 1e-6, "{k} on: ratio {ratio}");
        assert!(
            after.abs() < 1e-5 * CELL_FORCE,
            "{k} on: {after} N after release"
        );
    }
}

/// Layers of `n_l` pure-force cells (silicone k each) in series: tension
/// `T = Σ_l Θ_l/(n_l k) / Σ_l 1/(n_l k)`, Θ_l the forces switched on in layer l.
fn layered_tension(layers: &[usize], on: usize) -> f64 {
    let mut cell = 0;
    let (mut num, mut den) = (0.0, 0.0);
    for &n in layers {
        let theta: f64 = (cell..cell + n).filter(|&c| c < on).count() as f64 * CELL_FORCE;
        num += theta / n as f64;
        den += 1.0 / n as f64;
        cell += n;
    }
    num / den
}

#[test]
fn sma_shaping_other_topologies_follow_their_static_force() {
    for (model, layers) in [
        ("Sma2x2", &[2usize, 2][..]),
        ("SmaSeries", &[1, 1, 1, 1][..]),
    ] {
        let ss = stamp("examples/sma_shaping.cell", model);
        let ff = force_reference::force_function(&ss).unwrap();
        for k in 1..=4 {
            let (plateau, after) = sma_plateau(&ss, k);
            let hand = layered_tension(layers, k);
            let u: Vec<f64> = (0..4).map(|c| if c < k { 1.0 } else { 0.0 }).collect();
            let stat = ff.tension_at(0.0, 0.0, &u);
            println!("{model}, {k} on: plateau {plateau:.9} N, hand {hand:.9}, analysis {stat:.9}");
            assert!(
                (stat - hand).abs() < 1e-12,
                "{model} {k}: analysis {stat} vs {hand}"
            );
            assert!(
                (plateau - hand).abs() < 1e-6 * hand,
                "{model}, {k} on: plateau {plateau} vs {hand}"
            );
            assert!(
                after.abs() < 1e-5 * CELL_FORCE,
                "{model} {k}: {after} after"
            );
        }
    }
    // the series array: k·0.41/4 — four times weaker than the parallel one
    assert!((layered_tension(&[1, 1, 1, 1], 4) - CELL_FORCE).abs() < 1e-15);
    assert!((layered_tension(&[2, 2], 1) - CELL_FORCE / 2.0).abs() < 1e-15);
}

// ---------------------------------------------------------------- 3. dynamic SMA array

/// The cells' slowest mode decays as e^(-0.81 t), so 3 s on (the thesis's run, the plot)
/// is not a plateau; the test holds the step for 30 s, then releases it for 30 s.
#[test]
fn sma_dynamic_plateaus_equal_the_static_force_and_decay_after_off() {
    let ss = stamp("examples/sma_dynamic.cell", "SmaDynamic");
    let ff = force_reference::force_function(&ss).unwrap();
    let full = ff.tension_at(0.0, 0.0, &[1.0, 1.0]);
    // hand formula: at rest (der(w) = 0) a cell is a spring k_c = kpe + kae·kse/(kse + kae)
    // with a free force f_c = θ·kse/(kse + kae); layers of n_l cells in series with the ends
    // fixed carry T = Σ_l (n_l f_c)/(n_l k_c) / Σ_l 1/(n_l k_c) = 4 f_c / (1/2 + 1 + 1/2 + 1)
    let f_c = 386.52 / (386.52 + 1000.0);
    let hand_full = 4.0 * f_c / 3.0;
    assert!(
        (full - hand_full).abs() < 1e-12,
        "analysis {full} vs hand {hand_full}"
    );

    let pulse = Signal::parse("pulse(100, 30, 1)").unwrap();
    for (label, on, expect) in [
        ("all", &["a", "b"][..], full),
        ("half", &["a"][..], ff.tension_at(0.0, 0.0, &[1.0, 0.0])),
        (
            "other half",
            &["b"][..],
            ff.tension_at(0.0, 0.0, &[0.0, 1.0]),
        ),
    ] {
        let sigs: Vec<(&str, Signal)> = on.iter().map(|n| (*n, pulse.clone())).collect();
        // (dopri5 at rtol 1e-11, atol 1e-16 stalls at the step's discontinuity at 30 s and
        // stops early; the fixed-step trapezoid is exact at the plateau and steps over it)
        let s = trapezoid(&ss, &mut drive(&ss, &sigs), 60.0, 1e-3);
        let plateau = at(&s, 29.99).2[0];
        let end = at(&s, 60.0).2[0];
        let peak = s.iter().fold(0.0f64, |m, r| m.max(r.2[0].abs()));
        let e = (plateau - expect).abs() / expect;
        println!(
            "sma_dynamic {label}: plateau {plateau:.10} N, static {expect:.10} N ({e:.1e}), \
             {:.4} of all, after off {end:.1e} N, peak {peak:.4} N",
            plateau / full
        );
        assert!(e < 1e-6, "{label}: plateau {plateau} vs static {expect}");
        assert!(end.abs() < 1e-6 * full, "{label}: {end} N 30 s after off");
    }
    // half the cells, one per parallel pair and one single cell: half the force
    let half = ff.tension_at(0.0, 0.0, &[1.0, 0.0]);
    assert!((half / full - 0.5).abs() < 1e-9, "half on: {}", half / full);

    // the thesis's run (3 s on): the force jumps (θ feeds through), rings with the cell inertia, settles towards the plateau, falls back to 0 after off
    let s = trapezoid(
        &ss,
        &mut drive(
            &ss,
            &[
                ("a", Signal::parse("pulse(100, 3, 1)").unwrap()),
                ("b", Signal::parse("pulse(100, 3, 1)").unwrap()),
            ],
        ),
        15.0,
        1e-4,
    );
    let at3 = at(&s, 2.999).2[0];
    let peak = s.iter().fold(0.0f64, |m, r| m.max(r.2[0]));
    println!("sma_dynamic, 3 s on: {at3:.4} N at 3 s ({:.3} of the plateau), peak {peak:.4} N, {:.1e} N at 15 s", at3 / full, at(&s, 15.0).2[0]);
    // D feeds θ straight through (2 N at t = 0+), then the slow mode (e^(-0.81 t)) is
    // still 5 % above the plateau at 3 s: a 3 s run is not a plateau
    assert!((at3 / full - 1.0).abs() < 0.1, "at 3 s: {at3} of {full}");
    assert!(at(&s, 15.0).2[0].abs() < 1e-3 * full);
}
