//! Shared helpers of the code-generation tests (`codegen_golden`, `codegen_c`,
//! `codegen_rust`, `fmu`): the test models, the runtime's reference runs with constant
//! inputs, trajectory comparison, scratch directories and the Python of the test command.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use cellarray::integrate::{Rk4, Trapezoid};
use cellarray::{Model, SparseModel, StateSpace};
use cellc::codegen::Strategy;

/// Every strategy of the generators (a forced `Cells` falls back to CSR where the
/// per-variant loops cannot express the model).
pub const STRATEGIES: [Strategy; 3] = [Strategy::Inline, Strategy::Csr, Strategy::Cells];

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Compile a `.cell` file (relative to the workspace root) and stamp `model`.
pub fn stamp_file(rel: &str, model: &str) -> StateSpace {
    let c = cellc::compile_file(&root().join(rel));
    assert!(!c.has_errors(), "{rel}: {}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Compile `.cell` text and stamp `model`.
pub fn stamp_text(name: &str, text: &str, model: &str) -> StateSpace {
    let c = cellc::compile_str(name, text);
    assert!(!c.has_errors(), "{name}: {}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The thesis's 6-cell array (examples/thesis6.cell): linear, one input per cell.
pub fn thesis6() -> StateSpace {
    stamp_file("examples/thesis6.cell", "Thesis6")
}

/// The nonlinear 6-cell array of compiler/tests/models/codegen_nonlinear.cell.
pub fn soft6() -> StateSpace {
    stamp_file("compiler/tests/models/codegen_nonlinear.cell", "Soft6")
}

/// examples/loads.cell `Bench`: the array against a spring and a damper, with outputs.
pub fn bench() -> StateSpace {
    stamp_file("examples/loads.cell", "Bench")
}

/// examples/tour.cell `Bridge`: a non-layered array with one nonlinear cell.
pub fn bridge() -> StateSpace {
    stamp_file("examples/tour.cell", "Bridge")
}

/// `layers` layers of ten parallel damped Hill cells (`[# | 3FF | … ; 10 | … | #]`), one
/// control input per cell.
pub fn big_array_text(layers: usize) -> String {
    let masks = vec!["3FF"; layers].join(" | ");
    let counts = vec!["10"; layers].join(" | ");
    format!(
        "cell DampedHill {{
    param kpe = 20.0;
    param kse = 386.52;
    param kae = 1000.0;
    param bde = 500.0;
    input theta;
    state w = 0.0;
    let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
}}
array Big{n} {{
    cell = DampedHill;
    mass = 0.01583;
    fingerprint = [# | {masks} ; {counts} | #];
}}
",
        n = layers * 10
    )
}

/// The 1,000-cell array (100 layers of ten).
pub fn big1000() -> StateSpace {
    stamp_text("<big1000>", &big_array_text(100), "Big1000")
}

/// The constant inputs every test drives a model with: control inputs cycle through
/// 0.8, -0.5, 1.2, 0.3 (both signs, so `max`/`min` remainders take both branches); a right end
/// `zR` is held displaced by 0.2 mm; every other prescribed input stays 0.
pub fn constant_inputs(ss: &StateSpace) -> Vec<f64> {
    let first = ss.inputs.len() - ss.n_controls;
    let cycle = [0.8, -0.5, 1.2, 0.3];
    ss.inputs
        .iter()
        .enumerate()
        .map(|(k, name)| {
            if k >= first {
                cycle[(k - first) % cycle.len()]
            } else if name == "zR" {
                2e-4
            } else {
                0.0
            }
        })
        .collect()
}

/// Samples of a run: time, outputs and states.
#[derive(Clone, Debug, Default)]
pub struct Traj {
    pub t: Vec<f64>,
    pub y: Vec<Vec<f64>>,
    pub x: Vec<Vec<f64>>,
}

impl Traj {
    /// Parse lines `k t y… x…` (whitespace separated, as the C driver prints them).
    pub fn parse(text: &str, ny: usize, nx: usize) -> Traj {
        let mut tr = Traj::default();
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let v: Vec<f64> = line
                .split_whitespace()
                .skip(1)
                .map(|s| s.parse().unwrap_or_else(|_| panic!("bad number {s:?}")))
                .collect();
            assert_eq!(v.len(), 1 + ny + nx, "bad line {line:?}");
            tr.t.push(v[0]);
            tr.y.push(v[1..1 + ny].to_vec());
            tr.x.push(v[1 + ny..].to_vec());
        }
        tr
    }
}

/// The runtime's RK4 (`SparseModel` + `integrate::Rk4`) with constant inputs `u`: `steps`
/// steps of `h`, sampled at step 0 and after every `every`-th step. Time accumulates as
/// `t += h`, like the generated steppers.
pub fn runtime_rk4(ss: &StateSpace, u: &[f64], h: f64, steps: usize, every: usize) -> Traj {
    let mut model = SparseModel::new(ss);
    let mut rk4 = Rk4::new(ss.states.len(), ss.inputs.len());
    let mut x = vec![0.0; ss.states.len()];
    model.initial_state(&mut x);
    let mut inputs = |_t: f64, v: &mut [f64]| v.copy_from_slice(u);
    let mut tr = Traj::default();
    let mut t = 0.0;
    for k in 0..=steps {
        if k > 0 {
            rk4.step(&mut model, &mut inputs, t, &mut x, h);
            t += h;
        }
        if k % every == 0 {
            let mut y = vec![0.0; ss.outputs.len()];
            model.outputs(t, &x, u, &mut y);
            tr.t.push(t);
            tr.y.push(y);
            tr.x.push(x.clone());
        }
    }
    tr
}

/// The runtime's trapezoidal rule (`integrate::Trapezoid`) likewise.
pub fn runtime_trapezoid(ss: &StateSpace, u: &[f64], h: f64, steps: usize, every: usize) -> Traj {
    let mut model = SparseModel::new(ss);
    if !model.is_linear() {
        return runtime_newton(ss, u, h, steps, every);
    }
    let mut tz = Trapezoid::new(&model, h).expect("a linear model");
    let mut x = vec![0.0; ss.states.len()];
    model.initial_state(&mut x);
    let mut inputs = |_t: f64, v: &mut [f64]| v.copy_from_slice(u);
    let mut tr = Traj::default();
    let mut t = 0.0;
    for k in 0..=steps {
        if k > 0 {
            tz.step(&mut inputs, t, &mut x);
            t += h;
        }
        if k % every == 0 {
            let mut y = vec![0.0; ss.outputs.len()];
            model.outputs(t, &x, u, &mut y);
            tr.t.push(t);
            tr.y.push(y);
            tr.x.push(x.clone());
        }
    }
    tr
}

/// The runtime's Newton trapezoid (symbolic Jacobian) on a nonlinear model, sampled like
/// [`runtime_trapezoid`].
pub fn runtime_newton(ss: &StateSpace, u: &[f64], h: f64, steps: usize, every: usize) -> Traj {
    let mut model = SparseModel::new(ss);
    let mut nt = cellarray::integrate::NewtonTrapezoid::new(&model).expect("a Jacobian pattern");
    let mut x = vec![0.0; ss.states.len()];
    model.initial_state(&mut x);
    let mut inputs = |_t: f64, v: &mut [f64]| v.copy_from_slice(u);
    let mut tr = Traj::default();
    let mut t = 0.0;
    for k in 0..=steps {
        if k > 0 {
            nt.step(&mut model, &mut inputs, t, h, &mut x)
                .expect("Newton converges");
            t += h;
        }
        if k % every == 0 {
            let mut y = vec![0.0; ss.outputs.len()];
            model.outputs(t, &x, u, &mut y);
            tr.t.push(t);
            tr.y.push(y);
            tr.x.push(x.clone());
        }
    }
    tr
}

/// The worst relative difference of two runs and where it is.
#[derive(Clone, Debug)]
pub struct Diff {
    pub max_rel: f64,
    pub at: String,
}

/// Compare `got` with `want` sample by sample: each value's difference relative to
/// max(|want|, the largest |want| of that variable over the run). Sample times must agree
/// to 1e-12 relative. `states = false` compares outputs only.
pub fn compare(want: &Traj, got: &Traj, ss: &StateSpace, states: bool) -> Diff {
    assert_eq!(
        want.t.len(),
        got.t.len(),
        "sample counts differ: want {} got {}",
        want.t.len(),
        got.t.len()
    );
    let mut d = Diff {
        max_rel: 0.0,
        at: "nowhere".into(),
    };
    for (k, (tw, tg)) in want.t.iter().zip(&got.t).enumerate() {
        assert!(
            (tw - tg).abs() <= 1e-12 * tw.abs().max(1e-300),
            "sample {k}: t = {tg}, want {tw}"
        );
    }
    let mut check = |rows_w: &Vec<Vec<f64>>, rows_g: &Vec<Vec<f64>>, names: &[String]| {
        for (j, name) in names.iter().enumerate() {
            let scale = rows_w.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
            for (k, (rw, rg)) in rows_w.iter().zip(rows_g).enumerate() {
                let (w, g) = (rw[j], rg[j]);
                let err = if w == g {
                    0.0
                } else {
                    (w - g).abs() / w.abs().max(scale).max(f64::MIN_POSITIVE)
                };
                let err = if err.is_nan() { f64::INFINITY } else { err };
                if err > d.max_rel || (err.is_infinite() && d.max_rel.is_finite()) {
                    d.max_rel = err;
                    d.at = format!("{name} at t = {} (got {g:e}, want {w:e})", want.t[k]);
                }
            }
        }
    };
    check(&want.y, &got.y, &ss.outputs);
    if states {
        check(&want.x, &got.x, &ss.states);
    }
    d
}

/// A fresh scratch directory under Cargo's per-target temporary directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The Python of the test command (`CELLARRAY_PYTHON`, with numpy, scipy and fmpy). Without
/// it a test is skipped with a notice, except under CI (`CI` set), where it fails.
pub fn python(test: &str) -> Option<String> {
    match std::env::var("CELLARRAY_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ if std::env::var_os("CI").is_some() => panic!(
            "CELLARRAY_PYTHON is not set, so {test} cannot run; the test command sets up \
             the venv; run ./scripts/test"
        ),
        _ => {
            eprintln!(
                "notice: {test} skipped: set CELLARRAY_PYTHON to a Python with numpy and \
                 fmpy (the test command sets up the venv; run ./scripts/test)"
            );
            None
        }
    }
}

/// Whether a program runs (`prog --version`).
pub fn have(prog: &str) -> bool {
    std::process::Command::new(prog)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A C `double` literal that reads back as exactly `v`.
pub fn c_double(v: f64) -> String {
    cellc::codegen::body::num(v)
}

/// Edge cases of the generators: an array without states (springs only, no internal
/// mass), a system without outputs, a control group named `input`, a model named like a
/// Rust primitive type.
pub const EDGE: &str = "
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array Stateless {
    cell = Spring; mass = 1.0;
    connect 1: 1 -> 2;
}
system NoOutputs {
    node base fixed;
    node m mass 0.5;
    element spring = Spring(k = 50) between base m;
}
array GroupInput {
    cell = Spring; mass = 1.0;
    fingerprint = [# | 3 | 1 ; 2 | 1 | #];
    group input = [1..3];
}
array f64 {
    cell = Spring; mass = 1.0;
    fingerprint = [# | 1 | 1 ; 1 | 1 | #];
}
";

/// One model of [`EDGE`].
pub fn edge(model: &str) -> StateSpace {
    stamp_text("<edge>", EDGE, model)
}

/// The model with tunable params (examples/tunable.cell): `Tuned` (an array whose cell
/// stiffness and inner masses are tunable) and `TunedBench` (it against a tunable load).
pub const TUNABLE: &str = "examples/tunable.cell";

/// Values the tunable-param tests set, away from the defaults.
pub const TUNED: [(&str, f64); 2] = [("k", 70.0), ("m", 0.025)];

/// `tunable.cell` with `tunable param NAME = …;` replaced by `param NAME = VALUE;`: the
/// model compiled with those values folded in.
pub fn tunable_folded(model: &str, values: &[(&str, f64)]) -> StateSpace {
    let text = std::fs::read_to_string(root().join(TUNABLE)).unwrap();
    let folded: String = text
        .lines()
        .map(|line| {
            let hit = values.iter().find(|(n, _)| {
                line.trim_start()
                    .starts_with(&format!("tunable param {n} ="))
            });
            match hit {
                Some((n, v)) => format!("    param {n} = {v:?};\n"),
                None => format!("{line}\n"),
            }
        })
        .collect();
    assert_ne!(folded, text, "no tunable param replaced");
    let ss = stamp_text("tunable-folded.cell", &folded, model);
    assert!(
        values
            .iter()
            .all(|(n, _)| ss.params.iter().all(|p| p.0 != *n)),
        "folded params are no model params"
    );
    ss
}

/// [`runtime_rk4`] with tunable params set by name first.
pub fn runtime_rk4_with(
    ss: &StateSpace,
    params: &[(&str, f64)],
    u: &[f64],
    h: f64,
    steps: usize,
    every: usize,
) -> Traj {
    let mut model = SparseModel::new(ss);
    for (n, v) in params {
        model.set_param(n, *v).unwrap();
    }
    let mut rk4 = Rk4::new(ss.states.len(), ss.inputs.len());
    let mut x = vec![0.0; ss.states.len()];
    model.initial_state(&mut x);
    let mut inputs = |_t: f64, v: &mut [f64]| v.copy_from_slice(u);
    let mut tr = Traj::default();
    let mut t = 0.0;
    for k in 0..=steps {
        if k > 0 {
            rk4.step(&mut model, &mut inputs, t, &mut x, h);
            t += h;
        }
        if k % every == 0 {
            let mut y = vec![0.0; ss.outputs.len()];
            model.outputs(t, &x, u, &mut y);
            tr.t.push(t);
            tr.y.push(y);
            tr.x.push(x.clone());
        }
    }
    tr
}

/// The Haeufle 2014 muscle-tendon unit (examples/lib/haeufle2014.cell), the monoarticular
/// elbow flexor in its isometric array: one nonlinear cell (branches, non-integer powers,
/// square roots) between the two ends.
pub fn haeufle_mef() -> StateSpace {
    stamp_file("examples/lib/haeufle2014.cell", "MEF_isometric")
}

/// fmpy's copy of the FMI 2.0 headers (`fmi2Functions.h` …).
pub fn fmi2_headers(python: &str) -> PathBuf {
    let out = std::process::Command::new(python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = PathBuf::from(String::from_utf8(out.stdout).unwrap().trim());
    assert!(dir.join("fmi2Functions.h").is_file(), "{}", dir.display());
    dir
}
