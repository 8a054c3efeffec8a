//! Fits at scale, on a 1,000-cell damped Hill array (layers of ten in parallel, in series;
//! both ends fixed; the end force and the positions of the nine masses between the groups
//! measured): the Jacobian by forward sensitivities against
//! central differences of whole runs, and whole fits of one tunable param shared by all
//! 1,000 cells and of ten group gains (one per 100 cells), each as a ratio to one plain run of
//! the same model measured in the same process, with the fits' iterations and model runs.
//! Then Arm26 (examples/arm26.cell: the mechanism, six Haeufle muscles on their paths, the
//! reflex's six delay lines): the Jacobian of the shoulder and elbow angles by the reflex
//! gain `kp` and delay `delta`, by sensitivities (through the mass-matrix solve and the delay
//! lines) and by differences of whole runs, against one plain run.
//!
//! `cargo bench -p cellarray-studio --bench fit`

use std::hint::black_box;
use std::time::Instant;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};
use cellarray_studio::control::fit::{fit, residuals_and_jacobian, FitRequest, Solver, Variable};
use cellarray_studio::control::fit_data::{read_measurements, ColumnSpec, DataSpec};
use cellarray_studio::control::fit_solve::Limits;

const N: usize = 1000;
const T_END: f64 = 0.05;
const DT: f64 = 1e-4;
const DRIVE: &str = "step(0.001, 1)";

/// The array with a tunable `kpe` in every cell and a tunable gain `a1`…`a10` of the
/// command in each hundred cells.
fn model() -> StateSpace {
    let cell = "cell Hill {
        param kpe = 20.0; param kse = 386.52; param kae = 1000.0; param bde = 500.0;
        param a = 1.0;
        input theta; state w = 0.0; let ext = xR - xL;
        force = kpe*ext + kae*w + a*theta;
        der(w) = kse/bde*ext - (kse + kae)/bde*w - a*theta/bde + (vR - vL);
    }\n";
    let mut array = String::from("array Big {\n    tunable param kpe = 20.0;\n");
    for g in 1..=10 {
        array += &format!("    tunable param a{g} = 1.0;\n");
    }
    array += "    cell = Hill(kpe = kpe);\n";
    for g in 1..=10 {
        let (lo, hi) = ((g - 1) * 100 + 1, g * 100);
        array += &format!("    cell {lo}..{hi} = Hill(kpe = kpe, a = a{g});\n");
    }
    array += &format!(
        "    mass = 0.01583;\n    fingerprint = {};\n    group all = [1..{N}];\n}}\n",
        testkit::bench_model::fingerprint(N)
    );
    let c = cellc::compile_str("fit1000.cell", &format!("{cell}{array}"));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(c.module.as_ref().unwrap(), "Big").unwrap()
}

/// The masses between the groups of 100 cells (after layers 10, 20, …, 90).
fn boundaries() -> Vec<String> {
    (1..10).map(|g| format!("p{}", 10 * g + 1)).collect()
}

/// The end force and the positions of the masses between the groups every 10 steps of a
/// plain run of `m`, as a CSV text.
fn measured(ss: &StateSpace, m: &mut SparseModel) -> String {
    let mut signals = vec![None; ss.inputs.len()];
    // the control input (group `all`) is the last
    signals[ss.inputs.len() - 1] = Some(Signal::parse(DRIVE).unwrap());
    let mut drive = Drive { signals };
    let at: Vec<usize> = boundaries()
        .iter()
        .map(|b| ss.states.iter().position(|s| s == b).unwrap())
        .collect();
    let mut text = format!("t,F_L,{}\n", boundaries().join(","));
    let mut rec = |t: f64, x: &[f64], y: &[f64]| {
        text += &format!("{t},{}", y[0]);
        for &i in &at {
            text += &format!(",{}", x[i]);
        }
        text += "\n";
    };
    let method = Method::Rk4 { dt: DT };
    simulate(m, &mut drive, method, T_END, 10, &mut rec, &mut |_| {}).unwrap();
    text
}

/// Every measured column, each weighted by its own scale (a noise level of 0.1 % of its
/// largest value).
fn spec(text: &str) -> DataSpec {
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let names = std::iter::once("F_L".to_string()).chain(boundaries());
    let columns = names
        .enumerate()
        .map(|(k, column)| {
            let top = rows.iter().map(|r| r[k + 1].abs()).fold(0.0, f64::max);
            ColumnSpec {
                column,
                sigma: Some(1e-3 * top.max(1e-12)),
                ..ColumnSpec::default()
            }
        })
        .collect();
    DataSpec {
        columns,
        ..DataSpec::default()
    }
}

/// The runtime model of `ss` with `params` set.
fn runtime(ss: &StateSpace, params: &[(&str, f64)]) -> SparseModel {
    let mut m = SparseModel::new(ss);
    for (n, v) in params {
        m.set_param(n, *v).unwrap();
    }
    m
}

/// Median seconds of `reps` calls of `f`.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[reps / 2]
}

fn request(ss: &StateSpace, variables: Vec<Variable>, differences: bool) -> FitRequest {
    FitRequest {
        variables,
        signals: vec![(ss.inputs.len() - 1, DRIVE.to_string())],
        params: Vec::new(),
        x0: None,
        method: Method::Rk4 { dt: DT },
        solver: Solver::LevenbergMarquardt,
        limits: Limits::default(),
        differences,
    }
}

fn var(name: &str, start: f64) -> Variable {
    Variable {
        name: name.into(),
        start,
        lo: 0.0,
        hi: 1e3,
    }
}

fn main() {
    let ss = model();
    let truth: Vec<(String, f64)> = std::iter::once(("kpe".to_string(), 25.0))
        .chain((1..=10).map(|g| (format!("a{g}"), 1.0 + 0.05 * g as f64)))
        .collect();
    let at: Vec<(&str, f64)> = truth.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let mut m = runtime(&ss, &at);
    let text = measured(&ss, &mut m);
    let data = read_measurements(&text, "fit1000.csv", &spec(&text), &ss).unwrap();
    println!(
        "{N} cells, {} states; runs of {T_END} s at rk4 dt {DT}; {} times × {} columns",
        ss.states.len(),
        data.t.len(),
        data.columns.len()
    );
    let run = time(5, || {
        black_box(measured(&ss, &mut m));
    });
    let build = time(5, || {
        black_box(runtime(&ss, &at));
    });
    println!(
        "one plain run (the baseline): {:.1} ms; building the runtime model (once per call \
         below, subtracted from the ratios): {:.1} ms",
        run * 1e3,
        build * 1e3
    );
    let one = vec![var("kpe", 20.0)];
    let gains: Vec<Variable> = (1..=10).map(|g| var(&format!("a{g}"), 1.0)).collect();
    let held: Vec<(String, f64)> = vec![("kpe".into(), 25.0)];
    for (what, vars, params) in [
        ("1 shared param", one, truth[1..].to_vec()),
        ("10 group gains", gains, held),
    ] {
        for differences in [false, true] {
            let mut req = request(&ss, vars.clone(), differences);
            req.params = params.clone();
            let p: Vec<f64> = vars.iter().map(|v| v.start).collect();
            let j = time(3, || {
                black_box(residuals_and_jacobian(&ss, &data, &req, &p).unwrap());
            });
            let how = if differences {
                "differences of whole runs"
            } else {
                "sensitivities"
            };
            println!(
                "{what}: Jacobian by {how}: {:.3} ms = {:.2} runs",
                j * 1e3,
                j / run
            );
            let mut result = None;
            let f = time(3, || {
                result = Some(fit(&ss, &data, &req, &mut |_| true).unwrap());
            });
            let r = result.unwrap();
            let worst = r
                .estimates
                .iter()
                .map(|e| {
                    let t = truth.iter().find(|(n, _)| *n == e.name).unwrap().1;
                    (e.value / t - 1.0).abs()
                })
                .fold(0.0, f64::max);
            println!(
                "{what}: fit by {how}: {:.2} s = {:.1} runs; {} iterations, {} model runs; worst relative error {worst:.1e}",
                f,
                (f - build) / run,
                r.iterations,
                r.runs
            );
        }
    }
    arm26();
}

/// The Arm26 Jacobian by `kp` and `delta`: sensitivities against differences of whole runs.
fn arm26() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/arm26.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(c.module.as_ref().unwrap(), "Arm26").unwrap();
    let drive = "steps(0: 0, 0.05: 0.5, 0.25: 0.1)";
    let (t_end, dt) = (0.3, 1e-4);
    let mut m = runtime(&ss, &[("kp", 1.5), ("delta", 0.01)]);
    let signals: Vec<Option<Signal>> = (0..ss.inputs.len())
        .map(|k| (k >= ss.inputs.len() - ss.n_controls).then(|| Signal::parse(drive).unwrap()))
        .collect();
    let mut text = String::from("t,psi,phi\n");
    let record = |m: &mut SparseModel, text: &mut String| {
        text.truncate("t,psi,phi\n".len());
        let mut rec = |t: f64, _: &[f64], y: &[f64]| *text += &format!("{t},{},{}\n", y[0], y[1]);
        let mut d = Drive {
            signals: signals.clone(),
        };
        simulate(
            m,
            &mut d,
            Method::Rk4 { dt },
            t_end,
            100,
            &mut rec,
            &mut |_| {},
        )
        .unwrap();
    };
    record(&mut m, &mut text);
    let run = time(5, || record(&mut m, &mut text.clone()));
    let columns = ["psi", "phi"]
        .iter()
        .map(|c| ColumnSpec {
            column: c.to_string(),
            sigma: Some(1e-3),
            ..ColumnSpec::default()
        })
        .collect();
    let spec = DataSpec {
        columns,
        ..DataSpec::default()
    };
    let data = read_measurements(&text, "arm26.csv", &spec, &ss).unwrap();
    println!(
        "Arm26: {} states, {} delay lines; runs of {t_end} s at rk4 dt {dt}; one plain run \
         (the baseline): {:.1} ms",
        ss.states.len(),
        ss.delays.len(),
        run * 1e3
    );
    let vars = vec![var("kp", 1.0), var("delta", 0.012)];
    let p: Vec<f64> = vars.iter().map(|v| v.start).collect();
    let mut jacobians = Vec::new();
    for differences in [false, true] {
        let mut req = request(&ss, vars.clone(), differences);
        req.signals = (ss.inputs.len() - ss.n_controls..ss.inputs.len())
            .map(|k| (k, drive.to_string()))
            .collect();
        req.method = Method::Rk4 { dt };
        let mut got = None;
        let j = time(3, || {
            got = Some(residuals_and_jacobian(&ss, &data, &req, &p).unwrap().1);
        });
        let how = if differences {
            "differences of whole runs"
        } else {
            "sensitivities"
        };
        println!(
            "Arm26 (kp, delta): Jacobian by {how}: {:.1} ms = {:.2} runs",
            j * 1e3,
            j / run
        );
        jacobians.push(got.unwrap());
    }
    let top = jacobians[1].amax();
    let worst = (&jacobians[0] - &jacobians[1]).amax() / top;
    println!(
        "Arm26 (kp, delta): sensitivities against differences: {worst:.1e} of the largest entry"
    );
}
