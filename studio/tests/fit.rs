//! Fitting a model to measurements: the forward sensitivities against central differences of
//! whole runs (made here with the runtime's own `simulate`), recovery of a linear array's
//! stiffness and damping and of a switching time from synthetic noisy data (made here, not
//! by the fit), the coverage of the nominal 95 % intervals over 50 seeded noise
//! realisations, and bad input: clear errors, never a panic.

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};
use cellarray_studio::control::fit::{
    fit, residuals_and_jacobian, FitError, FitRequest, Gradient, Progress, Solver, Variable,
};
use cellarray_studio::control::fit_data::{read_measurements, ColumnSpec, DataSpec, Measurements};
use cellarray_studio::control::fit_solve::Limits;
use rand::{rngs::StdRng, RngExt, SeedableRng};

/// A mass pulled by two linear cells in series (stiffness `k`, damping `c`, tunable) with
/// an input force `u` in each; the outputs are the tip's position and the end force.
const RIG: &str = "
cell Act { param k = 1.0; param c = 0.1; input u; force = k*(xR - xL) + c*(vR - vL) + u; }
array Line {
    tunable param k = 40.0;
    tunable param c = 0.5;
    cell = Act(k = k, c = c);
    mass = 0.01;
    fingerprint = [# | 1 | 1 ; 1 | 1 | #];
    group all = [1..2];
}
system Rig {
    node base fixed;
    node tip mass 0.05;
    element act = Line between base tip;
    output x = tip.x;
    output force = act.force_right;
}
";

fn stamp_text(text: &str, model: &str) -> StateSpace {
    let c = cellc::compile_str("t.cell", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap()
}

/// Model `name` of the file at `path` (relative to the studio crate).
fn stamp_file(path: &str, name: &str) -> StateSpace {
    let c = cellc::compile_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), name).unwrap()
}

const DT: f64 = 1e-3;

/// The outputs of a run of `ss` with `params` set and the control input driven by
/// `signal`, at every `every`-th step up to `t_end`: `(t, y)` rows.
fn run(
    ss: &StateSpace,
    params: &[(&str, f64)],
    signal: &str,
    t_end: f64,
    every: usize,
) -> Vec<(f64, Vec<f64>)> {
    let mut m = SparseModel::new(ss);
    for (n, v) in params {
        m.set_param(n, *v).unwrap();
    }
    let mut signals = vec![None; ss.inputs.len()];
    *signals.last_mut().unwrap() = Some(Signal::parse(signal).unwrap());
    let mut drive = Drive { signals };
    let mut rows = Vec::new();
    let mut rec = |t: f64, _: &[f64], y: &[f64]| rows.push((t, y.to_vec()));
    let method = Method::Rk4 { dt: DT };
    simulate(
        &mut m,
        &mut drive,
        method,
        t_end,
        every,
        &mut rec,
        &mut |_| {},
    )
    .unwrap();
    rows
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut StdRng) -> f64 {
    let (a, b): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

/// Measurements of output `x` (as a CSV text, `t,x`) with noise `sigma`, from `seed`.
fn csv(rows: &[(f64, Vec<f64>)], sigma: f64, seed: u64) -> String {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut s = String::from("t,x\n");
    for (t, y) in rows.iter().skip(1) {
        s += &format!("{t},{}\n", y[0] + sigma * normal(&mut rng));
    }
    s
}

/// The measurements of [`csv`]: column `x` measures the model's first output.
fn data(ss: &StateSpace, text: &str, sigma: Option<f64>) -> Measurements {
    let spec = DataSpec {
        columns: vec![ColumnSpec {
            column: "x".into(),
            target: Some(ss.outputs[0].clone()),
            sigma,
            ..ColumnSpec::default()
        }],
        ..DataSpec::default()
    };
    read_measurements(text, "m.csv", &spec, ss).unwrap()
}

fn var(name: &str, start: f64, lo: f64, hi: f64) -> Variable {
    Variable {
        name: name.into(),
        start,
        lo,
        hi,
    }
}

fn request(ss: &StateSpace, signal: &str, variables: Vec<Variable>, solver: Solver) -> FitRequest {
    FitRequest {
        variables,
        signals: vec![(ss.inputs.len() - 1, signal.into())],
        params: Vec::new(),
        x0: None,
        method: Method::Rk4 { dt: DT },
        solver,
        limits: Limits::default(),
        differences: false,
    }
}

const PUSH: &str = "steps(0: 0, 0.05: 2, 0.25: -1)";
const TRUTH: [f64; 2] = [40.0, 0.5];

/// The Jacobian a fit takes at `p` (of `names`, output 0 measured) equals central
/// differences of whole runs made by the runtime's own `simulate`, to 1e-5 of its largest
/// entry, and its columns come from `gradient`.
fn sensitivities_match_whole_runs(
    ss: &StateSpace,
    names: [&str; 2],
    p: [f64; 2],
    gradient: Gradient,
) {
    let rows = run(ss, &[], PUSH, 0.4, 10);
    let d = data(ss, &csv(&rows, 0.0, 1), None);
    let vars = vec![
        var(names[0], p[0], 0.0, 100.0),
        var(names[1], p[1], 0.0, 5.0),
    ];
    let req = request(ss, PUSH, vars, Solver::LevenbergMarquardt);
    let mut watch = |_: &Progress| true;
    let fitted = fit(
        ss,
        &d,
        &FitRequest {
            limits: Limits {
                max_iterations: 1,
                ..Limits::default()
            },
            ..req.clone()
        },
        &mut watch,
    )
    .unwrap();
    assert!(
        fitted.estimates.iter().all(|e| e.gradient == gradient),
        "{:?}",
        fitted.estimates
    );
    let (_, j) = residuals_and_jacobian(ss, &d, &req, &p).unwrap();
    // the same derivatives from whole runs, params moved by ±h
    for (k, name) in names.iter().enumerate() {
        let h = 1e-4 * p[k];
        let mut at = vec![(names[0], p[0]), (names[1], p[1])];
        at[k].1 = p[k] + h;
        let plus = run(ss, &at, PUSH, 0.4, 10);
        at[k].1 = p[k] - h;
        let minus = run(ss, &at, PUSH, 0.4, 10);
        let scale = (1..plus.len())
            .map(|i| ((plus[i].1[0] - minus[i].1[0]) / (2.0 * h)).abs())
            .fold(0.0, f64::max);
        assert!(scale > 1e-6, "{name}: the output does not depend on it");
        for i in 1..plus.len() {
            let fd = (plus[i].1[0] - minus[i].1[0]) / (2.0 * h);
            let s = j[(i - 1, k)];
            assert!(
                (s - fd).abs() <= 1e-5 * scale,
                "{name} at t = {}: sensitivity {s}, differences {fd}",
                plus[i].0
            );
        }
    }
}

#[test]
fn sensitivities_equal_central_differences_of_whole_runs() {
    let rig = stamp_text(RIG, "Rig");
    sensitivities_match_whole_runs(&rig, ["act.k", "act.c"], [31.0, 0.9], Gradient::Sensitivity);
    // a mechanism: the sensitivities go through its mass-matrix solve
    let pendulum = stamp_file("tests/models/pendulum.cell", "Pendulum");
    sensitivities_match_whole_runs(&pendulum, ["k", "c"], [2.0, 0.3], Gradient::Sensitivity);
}

/// Fit k and c to noisy data from the truth; `(estimates, standard errors)`.
fn fit_seed(
    ss: &StateSpace,
    rows: &[(f64, Vec<f64>)],
    sigma: f64,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let d = data(ss, &csv(rows, sigma, seed), Some(sigma));
    let vars = vec![var("act.k", 25.0, 1.0, 100.0), var("act.c", 1.2, 0.0, 5.0)];
    let req = request(ss, PUSH, vars, Solver::LevenbergMarquardt);
    let r = fit(ss, &d, &req, &mut |_| true).unwrap();
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    (
        r.estimates.iter().map(|e| e.value).collect(),
        r.estimates.iter().map(|e| e.std_error).collect(),
    )
}

#[test]
fn a_linear_arrays_stiffness_and_damping_come_back_within_their_errors() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.4, 5);
    let sigma = 2e-3;
    let d = data(&ss, &csv(&rows, sigma, 7), Some(sigma));
    let vars = vec![var("act.k", 25.0, 1.0, 100.0), var("act.c", 1.2, 0.0, 5.0)];
    let req = request(&ss, PUSH, vars, Solver::LevenbergMarquardt);
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    for (e, truth) in r.estimates.iter().zip(TRUTH) {
        assert_eq!(e.gradient, Gradient::Sensitivity);
        assert!(e.std_error > 0.0 && e.std_error < 0.1 * truth, "{e:?}");
        assert!(
            (e.value - truth).abs() < 3.0 * e.std_error,
            "{e:?} vs {truth}"
        );
    }
    // the residual RMS is the noise level
    let rms = r.columns[0].rms;
    assert!((rms / sigma - 1.0).abs() < 0.2, "rms {rms} vs σ {sigma}");
    assert!(r.to_text().contains("act.k"));
    assert_eq!(r.to_json()["variables"][1]["name"], "act.c");
}

#[test]
fn nominal_95_percent_intervals_hold_the_truth_85_to_100_percent_of_the_time() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.4, 8);
    let sigma = 5e-3;
    let mut inside = [0usize; 2];
    let n = 50;
    for seed in 0..n {
        let (p, se) = fit_seed(&ss, &rows, sigma, 1000 + seed);
        for k in 0..2 {
            if (p[k] - TRUTH[k]).abs() <= 1.96 * se[k] {
                inside[k] += 1;
            }
        }
    }
    for (k, &i) in inside.iter().enumerate() {
        let share = i as f64 / n as f64;
        assert!(
            (0.85..=1.0).contains(&share),
            "variable {k}: {share} of the intervals"
        );
    }
}

#[test]
fn a_switching_time_comes_back_by_nelder_mead() {
    let ss = stamp_text(RIG, "Rig");
    let truth = 0.1234;
    let rows = run(&ss, &[], &format!("steps(0: 0, {truth}: 2)"), 0.4, 5);
    let sigma = 2e-3;
    let d = data(&ss, &csv(&rows, sigma, 3), Some(sigma));
    let signal = "steps(0: 0, $t_sw: 2)";
    let vars = vec![var("t_sw", 0.2, 0.01, 0.3), var("act.k", 30.0, 1.0, 100.0)];
    let req = request(&ss, signal, vars, Solver::NelderMead);
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    let t = r.estimate("t_sw").unwrap();
    assert!(matches!(t.gradient, Gradient::Differences(_)));
    // within its error (and the step's resolution: the input switches on the time grid)
    assert!(t.std_error > 0.0 && t.std_error < 0.01, "{t:?}");
    assert!((t.value - truth).abs() < 3.0 * t.std_error + DT, "{t:?}");
    let k = r.estimate("act.k").unwrap();
    assert!((k.value - 40.0).abs() < 3.0 * k.std_error, "{k:?}");
}

#[test]
fn an_interrupt_keeps_the_best_point_so_far() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.4, 10);
    let d = data(&ss, &csv(&rows, 1e-3, 5), None);
    let vars = vec![var("act.k", 25.0, 1.0, 100.0), var("act.c", 1.2, 0.0, 5.0)];
    let req = request(&ss, PUSH, vars, Solver::LevenbergMarquardt);
    let mut first = None;
    let mut stop = |p: &Progress| {
        first.get_or_insert(p.cost);
        p.iteration < 2
    };
    let r = fit(&ss, &d, &req, &mut stop).unwrap();
    assert_eq!(r.iterations, 2);
    assert!(r.warnings[0].contains("interrupted"), "{:?}", r.warnings);
    assert!(r.estimates[0].value != 25.0);
}

fn fails(ss: &StateSpace, csv_text: &str, req: &FitRequest) -> String {
    let spec = DataSpec::default();
    match read_measurements(csv_text, "m.csv", &spec, ss) {
        Err(e) => e,
        Ok(d) => fit(ss, &d, req, &mut |_| true).unwrap_err().to_string(),
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let ss = stamp_text(RIG, "Rig");
    let good = "t,x\n0.1,0.01\n0.2,0.02\n0.3,0.01\n";
    let vars = || vec![var("act.k", 25.0, 1.0, 100.0)];
    let req = request(&ss, PUSH, vars(), Solver::LevenbergMarquardt);
    let e = fails(&ss, "time,y\n0.1,1\n", &req);
    assert!(
        e.contains("no time column `t`") && e.contains("time, y"),
        "{e}"
    );
    let e = fails(&ss, "t,y\n0.1,1\n", &req);
    assert!(e.contains("no column is named like an output"), "{e}");
    let e = fails(&ss, "t,x\n0.1,1\n0.1,2\n", &req);
    assert!(e.contains("m.csv:3: times must increase"), "{e}");
    let e = fails(&ss, "t,x\n0.1,1\n0.2,NaN\n", &req);
    assert!(
        e.contains("m.csv:3: column `x`: `NaN` is not a finite number"),
        "{e}"
    );
    let spec = DataSpec {
        columns: vec![ColumnSpec {
            column: "F".into(),
            ..ColumnSpec::default()
        }],
        ..DataSpec::default()
    };
    let e = read_measurements(good, "m.csv", &spec, &ss).unwrap_err();
    assert!(e.contains("no column `F`"), "{e}");
    let mut r = request(
        &ss,
        PUSH,
        vec![var("mass", 1.0, 0.0, 2.0)],
        Solver::LevenbergMarquardt,
    );
    let e = fails(&ss, good, &r);
    assert!(
        e.contains("`mass` is neither a tunable param") && e.contains("act.k, act.c"),
        "{e}"
    );
    r.variables = vec![var("act.k", 250.0, 1.0, 100.0)];
    let e = fails(&ss, good, &r);
    assert!(
        e.contains("the start 250 is not within the bounds [1, 100]"),
        "{e}"
    );
    r.variables = vec![var("t_on", 0.1, 0.0, 1.0)];
    r.signals[0].1 = "step($t_off, 1)".into();
    let e = fails(&ss, good, &r);
    assert!(
        e.contains("`t_on` is neither") && e.contains("placeholders: $t_off"),
        "{e}"
    );
    // a placeholder that no variable gives a value
    r.signals[0].1 = "steps(0: 0, $t_on: $level)".into();
    let e = fails(&ss, good, &r);
    assert!(e.contains("placeholder `$level` has no value"), "{e}");
    assert!(
        e.contains("  steps(0: 0, $t_on: $level)\n                     ^\n"),
        "{e}"
    );
}

/// A cell whose force is `sqrt(k − 30)`: a run with k below 30 cannot be evaluated.
const FRAGILE: &str = "
cell Soft { param k = 1.0; input u; force = sqrt(k - 30)*(xR - xL) + u; }
array One { tunable param k = 40.0; cell = Soft(k = k); fingerprint = [# | 1 ; 1 | #]; group all = [1]; }
system Bench {
    node base fixed;
    node tip mass 0.05;
    element act = One between base tip;
    element d = Damper(b = 0.5) between tip base;
    output x = tip.x;
}
";

#[test]
fn a_model_that_fails_mid_fit_names_the_point() {
    let ss = stamp_text(FRAGILE, "Bench");
    // data of a much softer array: the search heads for k below 30
    let text = "t,x\n0.1,-0.5\n0.2,-0.9\n0.3,-1.2\n0.4,-1.4\n";
    let req = request(
        &ss,
        "1",
        vec![var("act.k", 40.0, 0.0, 100.0)],
        Solver::NelderMead,
    );
    let d = read_measurements(text, "m.csv", &DataSpec::default(), &ss).unwrap();
    let e = fit(&ss, &d, &req, &mut |_| true).unwrap_err();
    assert!(matches!(e, FitError::Run { .. }), "{e:?}");
    let shown = e.to_string();
    assert!(
        shown.contains("the model's run failed at act.k = "),
        "{shown}"
    );
    assert!(
        shown.contains("cannot be evaluated") || shown.contains("diverged"),
        "{shown}"
    );
}

/// The drive of the muscle: full stimulation, the right end moving ±1 cm at 2 Hz.
const MUSCLE_DRIVE: [(&str, &str); 3] = [
    ("u[1]", "1"),
    ("zR", "sine(0.01, 2, 0)"),
    ("vR", "sine(0.12566370614359174, 2, 1.5707963267948966)"),
];

#[test]
fn a_haeufle_muscles_fmax_and_lceopt_come_back_from_a_force_trace() {
    let ss = stamp_file("tests/models/fit_muscle.cell", "MEF_fit");
    let input = |n: &str| ss.inputs.iter().position(|i| i == n).unwrap();
    // the trace, made here with the runtime at the truth
    let (truth, sigma, dt) = ([1420.0, 0.092], 5.0, 1e-3);
    let mut m = SparseModel::new(&ss);
    let mut signals = vec![None; ss.inputs.len()];
    for (n, s) in MUSCLE_DRIVE {
        signals[input(n)] = Some(Signal::parse(s).unwrap());
    }
    let mut rows = Vec::new();
    let mut rec = |t: f64, _: &[f64], y: &[f64]| rows.push((t, y[0]));
    let method = Method::Rk4 { dt };
    let mut drive = Drive { signals };
    simulate(&mut m, &mut drive, method, 0.5, 10, &mut rec, &mut |_| {}).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    let mut text = String::from("time,force\n");
    for (t, f) in rows.iter().skip(1) {
        text += &format!("{t},{}\n", f + sigma * normal(&mut rng));
    }
    let spec = DataSpec {
        time: "time".into(),
        columns: vec![ColumnSpec {
            column: "force".into(),
            target: Some("F_L".into()),
            sigma: Some(sigma),
            ..ColumnSpec::default()
        }],
        window: Some((0.02, 0.5)),
    };
    let d = read_measurements(&text, "force.csv", &spec, &ss).unwrap();
    assert_eq!(d.t[0], 0.02);
    let req = FitRequest {
        variables: vec![
            var("Fmax", 1200.0, 500.0, 3000.0),
            var("lCEopt", 0.1, 0.06, 0.15),
        ],
        signals: MUSCLE_DRIVE
            .iter()
            .map(|(n, s)| (input(n), s.to_string()))
            .collect(),
        params: Vec::new(),
        x0: None,
        method,
        solver: Solver::LevenbergMarquardt,
        limits: Limits::default(),
        differences: false,
    };
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    assert!(r.warnings.is_empty(), "{}", r.to_text());
    for (e, t) in r.estimates.iter().zip(truth) {
        assert_eq!(e.gradient, Gradient::Sensitivity);
        assert!((e.value - t).abs() < 3.0 * e.std_error, "{}", r.to_text());
        assert!(e.std_error < 0.01 * t, "{}", r.to_text());
    }
    assert!(
        (r.columns[0].rms / sigma - 1.0).abs() < 0.25,
        "{}",
        r.to_text()
    );
}

#[test]
fn a_measurement_at_the_start_is_the_initial_sample() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.2, 10);
    let mut text = String::from("t,x\n");
    for (t, y) in &rows {
        text += &format!("{t},{}\n", y[0]);
    }
    let d = data(&ss, &text, None);
    assert_eq!(d.t[0], 0.0);
    let req = request(
        &ss,
        PUSH,
        vec![var("act.k", 30.0, 1.0, 100.0)],
        Solver::LevenbergMarquardt,
    );
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    assert!(
        r.chi2.is_finite() && r.columns[0].fitted[0] == 0.0,
        "{}",
        r.to_text()
    );
    assert!(
        (r.estimates[0].value / 40.0 - 1.0).abs() < 1e-6,
        "{}",
        r.to_text()
    );
}

#[test]
fn measurements_between_steps_are_interpolated() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.2, 1);
    // half a step after every 10th step: between the run's samples
    let mut text = String::from("t,x\n");
    for w in rows.windows(2).skip(1).step_by(10) {
        let (t, x) = (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1[0] + w[1].1[0]));
        text += &format!("{t},{x}\n");
    }
    let d = data(&ss, &text, None);
    let req = request(
        &ss,
        PUSH,
        vec![var("act.k", 30.0, 1.0, 100.0)],
        Solver::LevenbergMarquardt,
    );
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    assert!(
        (r.estimates[0].value / 40.0 - 1.0).abs() < 1e-9,
        "{}",
        r.to_text()
    );
}

#[test]
fn a_short_row_and_an_empty_file_are_named() {
    let ss = stamp_text(RIG, "Rig");
    let spec = DataSpec::default();
    let e = read_measurements("t,x\n0.1,1\n\n0.2\n", "m.csv", &spec, &ss).unwrap_err();
    assert!(
        e.contains("m.csv:4: 1 values where the header names 2 columns"),
        "{e}"
    );
    let e = read_measurements("\n", "m.csv", &spec, &ss).unwrap_err();
    assert!(e.contains("m.csv: empty"), "{e}");
    // a quoted header and CRLF line ends read as plain ones
    let d = read_measurements("\"t\",\"x\"\r\n0.1,1\r\n", "m.csv", &spec, &ss).unwrap();
    assert_eq!(
        (d.t.clone(), d.columns[0].values.clone()),
        (vec![0.1], vec![1.0])
    );
}

/// A spring whose stiffness is the product of two tunable params: only the product is
/// determined.
const PRODUCT: &str = "
cell Twice { param a = 1.0; param b = 1.0; input u; force = a*b*(xR - xL) + u; }
array Pair { tunable param a = 4.0; tunable param b = 10.0; cell = Twice(a = a, b = b); fingerprint = [# | 1 ; 1 | #]; group all = [1]; }
system Bench {
    node base fixed;
    node tip mass 0.05;
    element act = Pair between base tip;
    element d = Damper(b = 0.5) between tip base;
    output x = tip.x;
}
";

#[test]
fn a_bound_and_an_undetermined_pair_are_warned_about() {
    let ss = stamp_text(RIG, "Rig");
    let rows = run(&ss, &[], PUSH, 0.3, 10);
    let d = data(&ss, &csv(&rows, 1e-4, 9), Some(1e-4));
    // the truth (k = 40) lies beyond the upper bound
    let req = request(
        &ss,
        PUSH,
        vec![var("act.k", 20.0, 1.0, 30.0)],
        Solver::LevenbergMarquardt,
    );
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    assert_eq!(r.estimates[0].bound, Some("upper"), "{}", r.to_text());
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("ended at its upper bound 30")),
        "{:?}",
        r.warnings
    );
    let ss = stamp_text(PRODUCT, "Bench");
    let m = SparseModel::new(&ss);
    assert_eq!(m.param_names(), ["act.a", "act.b"]);
    let rows = run(&ss, &[], "step(0.01, 1)", 0.3, 10);
    let d = data(&ss, &csv(&rows, 1e-4, 10), Some(1e-4));
    let vars = vec![
        var("act.a", 3.0, 0.1, 100.0),
        var("act.b", 12.0, 0.1, 100.0),
    ];
    let req = request(&ss, "step(0.01, 1)", vars, Solver::LevenbergMarquardt);
    let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
    let product = r.estimates[0].value * r.estimates[1].value;
    assert!((product / 40.0 - 1.0).abs() < 1e-3, "{}", r.to_text());
    let warned = |s: &str| r.warnings.iter().any(|w| w.contains(s));
    assert!(
        warned("ill-conditioned") || warned("not determined") || warned("correlated"),
        "{}",
        r.to_text()
    );
}

/// A reflex: the cell's activation follows its own stretch `tau` ago, with a tunable gain.
const REFLEX: &str = "
cell Reflex {
    param kp = 2.0; param tau = 0.02; input u; state w = 0.0;
    let ext = xR - xL;
    force = 50*ext + w + u;
    der(w) = -10*w - kp*100*delay(ext, tau);
}
array R {
    tunable param kp = 2.0;
    tunable param tau = 0.02;
    cell = Reflex(kp = kp, tau = tau);
    fingerprint = [# | 1 ; 1 | #];
    group all = [1];
}
system Reflexive {
    node base fixed;
    node tip mass 0.05;
    element act = R between base tip;
    element load = Spring(k = 30) between tip base;
    output x = tip.x;
}
";

/// Arm26 itself: the mechanism, six Haeufle muscles along their wrapping paths, and the
/// reflex's six delay lines, whose gain `kp` and delay `delta` are tunable: the shoulder
/// angle's sensitivities by both equal differences of whole runs, with a delay of a whole
/// number of steps (where the history's interpolant has a kink at every step and the
/// sensitivity takes the mean of its two sides) and with one between steps.
#[test]
fn the_arms_sensitivities_by_its_reflex_gain_and_delay_equal_whole_runs() {
    let ss = stamp_file("../examples/arm26.cell", "Arm26");
    assert_eq!((ss.delays.len(), ss.outputs[0].as_str()), (6, "psi"));
    assert!(!ss.mechanism.is_empty());
    for delta in [0.0123, 0.012] {
        sensitivities_match_whole_runs(&ss, ["kp", "delta"], [1.0, delta], Gradient::Sensitivity);
    }
}

/// A model with delay lines: its sensitivities carry the delayed values' derivatives (the
/// lines' inputs' tangents, recorded and read back, and the delay time's own derivative)
/// and equal differences of whole runs by the gain and by the delay time; a fit gives the
/// gain back, each of its runs from a fresh history (a run that read the previous run's past
/// gave kp = 3.14 for a truth of 3).
#[test]
fn a_reflex_gain_comes_back_through_its_delay_line() {
    let ss = stamp_text(REFLEX, "Reflexive");
    assert_eq!(ss.delays.len(), 1);
    sensitivities_match_whole_runs(
        &ss,
        ["act.kp", "act.tau"],
        [2.5, 0.015],
        Gradient::Sensitivity,
    );
    let rows = run(&ss, &[("act.kp", 3.0)], PUSH, 0.4, 10);
    let d = data(&ss, &csv(&rows, 0.0, 1), None);
    for differences in [false, true] {
        let req = FitRequest {
            differences,
            ..request(
                &ss,
                PUSH,
                vec![var("act.kp", 2.0, 0.0, 10.0)],
                Solver::LevenbergMarquardt,
            )
        };
        let r = fit(&ss, &d, &req, &mut |_| true).unwrap();
        let e = &r.estimates[0];
        assert!((e.value / 3.0 - 1.0).abs() < 1e-6, "{e:?}");
    }
}

/// Under the trapezoid rule the sensitivities are integrated by its Newton iteration too
/// (the model's Jacobian in every block): the Jacobian of a fit equals the one by
/// differences of whole trapezoid runs, on the linear rig, the reflex (a delay line) and the
/// pendulum (a mechanism, its Jacobian by differences over its pattern).
#[test]
fn trapezoid_sensitivities_equal_differences_of_whole_trapezoid_runs() {
    let pendulum = stamp_file("tests/models/pendulum.cell", "Pendulum");
    let cases = [
        (stamp_text(RIG, "Rig"), ["act.k", "act.c"], [31.0, 0.9]),
        (
            stamp_text(REFLEX, "Reflexive"),
            ["act.kp", "act.tau"],
            [2.5, 0.0153],
        ),
        (pendulum, ["k", "c"], [2.0, 0.3]),
    ];
    for (ss, names, p) in cases {
        let rows = run(&ss, &[], PUSH, 0.4, 10);
        let d = data(&ss, &csv(&rows, 0.0, 1), None);
        let vars = vec![
            var(names[0], p[0], 0.0, 100.0),
            var(names[1], p[1], 0.0, 5.0),
        ];
        let mut req = request(&ss, PUSH, vars, Solver::LevenbergMarquardt);
        req.method = Method::Trapezoid { dt: DT };
        let (_, sens) = residuals_and_jacobian(&ss, &d, &req, &p).unwrap();
        req.differences = true;
        let (_, diff) = residuals_and_jacobian(&ss, &d, &req, &p).unwrap();
        let scale = diff.amax();
        assert!(scale > 1e-6, "{}: no dependence", ss.model);
        let worst = (&sens - &diff).amax() / scale;
        println!(
            "{}: trapezoid sensitivities against differences: {worst:.1e}",
            ss.model
        );
        assert!(worst < 1e-5, "{}: {worst:e}", ss.model);
    }
}
