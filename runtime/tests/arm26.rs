//! The arm of `examples/arm26.cell` in the runtime, against references that do not come
//! from the project's code:
//! - the two segments under gravity with prescribed joint torques against a
//!   `sympy.physics.mechanics` derivation integrated by SciPy
//!   (`cli/tests/reference/arm_sympy.py`): joint angles within 1e-8 rad over 2 s;
//! - the frictionless double pendulum conserves its energy (the textbook T and V of two rigid
//!   bodies, written here) to 1e-9 of its largest kinetic energy over 10 s;
//! - the six muscle paths' lengths and moment arms against an independent numpy computation
//!   of the geometry (`cli/tests/reference/arm_paths.py`) at 200 postures;
//! - a step of the arm with its muscles allocates nothing.
//!
//! The Python checks need `CELLARRAY_PYTHON` (a Python with numpy, scipy and sympy: the test
//! command's venv).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;
use std::process::Command;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{Model, SparseModel, StateSpace};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stamp(model: &str) -> StateSpace {
    let c = cellc::compile_file(&root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap_or_else(|e| panic!("{e}"))
}

fn python() -> Option<String> {
    match std::env::var("CELLARRAY_PYTHON") {
        Ok(p) if !p.trim().is_empty() => Some(p),
        _ if std::env::var_os("CI").is_some() => panic!(
            "CELLARRAY_PYTHON is not set, so the arm's sympy and numpy checks cannot run; \
             the test command sets up the venv; run ./scripts/test"
        ),
        _ => {
            eprintln!(
                "notice: arm26's sympy/numpy checks skipped: set CELLARRAY_PYTHON (run ./scripts/test)"
            );
            None
        }
    }
}

fn drive(ss: &StateSpace, on: &[(&str, Signal)]) -> Drive {
    for (name, _) in on {
        assert!(
            ss.inputs.iter().any(|i| i == name),
            "no input {name}: {:?}",
            ss.inputs
        );
    }
    Drive {
        signals: ss
            .inputs
            .iter()
            .map(|name| on.iter().find(|(n, _)| n == name).map(|(_, s)| s.clone()))
            .collect(),
    }
}

/// `(t, x)` every `dt_out` of a tight dopri5 run.
fn run(
    ss: &StateSpace,
    drive: &mut Drive,
    t_end: f64,
    dt_out: f64,
    tol: f64,
) -> Vec<(f64, Vec<f64>)> {
    let mut model = SparseModel::new(ss);
    let mut out = Vec::new();
    let method = Method::Dopri5 {
        rtol: tol,
        atol: tol * 1e-2,
        dt_out,
    };
    let stats = simulate(
        &mut model,
        drive,
        method,
        t_end,
        1,
        &mut |t, x, _| out.push((t, x.to_vec())),
        &mut |_| {},
    )
    .unwrap_or_else(|e| panic!("{e:?}"));
    assert!(
        stats.t_end >= t_end * (1.0 - 1e-12),
        "stopped at {}",
        stats.t_end
    );
    out
}

fn state(ss: &StateSpace, name: &str) -> usize {
    ss.states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name}: {:?}", ss.states))
}

// the arm's bodies (Table 3 of the supplement), for the textbook energy
const G: f64 = 9.80665;
const L1: f64 = 0.335;
const D1: f64 = 0.146;
const M1: f64 = 2.10;
const I1: f64 = 0.024;
const D2: f64 = 0.179;
const M2: f64 = 1.65;
const I2: f64 = 0.025;

/// Kinetic and potential energy of the two rigid bodies (psi from hanging down, phi relative).
fn energy(psi: f64, phi: f64, dpsi: f64, dphi: f64) -> (f64, f64) {
    let w2 = dpsi + dphi;
    let t1 = 0.5 * (M1 * D1 * D1 + I1) * dpsi * dpsi;
    // the forearm's centre of mass: elbow + D2 e_f
    let vx = L1 * psi.cos() * dpsi + D2 * (psi + phi).cos() * w2;
    let vz = L1 * psi.sin() * dpsi + D2 * (psi + phi).sin() * w2;
    let t2 = 0.5 * M2 * (vx * vx + vz * vz) + 0.5 * I2 * w2 * w2;
    let v = -M1 * G * D1 * psi.cos() - M2 * G * (L1 * psi.cos() + D2 * (psi + phi).cos());
    (t1 + t2, v)
}

#[test]
fn the_double_pendulum_conserves_energy() {
    let ss = stamp("ArmMechanics");
    let (q1, q2) = (state(&ss, "psi.q"), state(&ss, "phi.q"));
    let (r1, r2) = (state(&ss, "psi.rate"), state(&ss, "phi.rate"));
    let mut d = drive(&ss, &[]);
    let samples = run(&ss, &mut d, 10.0, 0.01, 1e-12);
    let e = |x: &[f64]| {
        let (t, v) = energy(x[q1], x[q2], x[r1], x[r2]);
        (t, t + v)
    };
    let e0 = e(&samples[0].1).1;
    let t_max = samples.iter().map(|s| e(&s.1).0).fold(0.0, f64::max);
    let drift = samples
        .iter()
        .map(|s| (e(&s.1).1 - e0).abs())
        .fold(0.0, f64::max);
    assert!(t_max > 1.0, "the arm barely moved: T_max = {t_max}");
    assert!(
        drift < 1e-9 * t_max,
        "energy drift {drift:e} J against T_max = {t_max} J"
    );
    // it really swings: psi passes below hanging down
    assert!(samples.iter().any(|s| s.1[q1] < 0.0));
}

#[test]
fn a_step_of_the_arm_with_muscles_allocates_nothing() {
    let ss = stamp("Arm26");
    let mut m = SparseModel::new(&ss);
    let mut x = vec![0.0; m.n_states()];
    m.initial_state(&mut x);
    let u = vec![0.1; m.n_inputs()];
    let mut dx = vec![0.0; m.n_states()];
    let mut y = vec![0.0; m.n_outputs()];
    m.derivatives(0.0, &x, &u, &mut dx);
    testkit::alloc::assert_counting();
    let n = testkit::alloc::allocations(|| {
        for _ in 0..10 {
            m.derivatives(0.0, &x, &u, &mut dx);
            m.outputs(0.0, &x, &u, &mut y);
        }
    });
    assert_eq!(
        n, 0,
        "a derivative and output evaluation allocated {n} times"
    );
    assert!(dx.iter().all(|v| v.is_finite()), "{dx:?}");
}

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;

#[test]
fn joint_angles_match_a_sympy_derivation() {
    let Some(python) = python() else { return };
    let ss = stamp("ArmMechanics");
    let (q1, q2) = (state(&ss, "psi.q"), state(&ss, "phi.q"));
    // torques: shoulder 2 sin(3 t) N m, elbow -1 N m
    let mut d = drive(
        &ss,
        &[
            (
                "shoulder.tau",
                Signal::Sine {
                    amp: 2.0,
                    freq: 3.0 / (2.0 * std::f64::consts::PI),
                    phase: 0.0,
                    offset: 0.0,
                },
            ),
            ("elbow.tau", Signal::Const(-1.0)),
        ],
    );
    let ours = run(&ss, &mut d, 2.0, 0.01, 1e-12);
    let script = root().join("cli/tests/reference/arm_sympy.py");
    let out = Command::new(&python)
        .arg(&script)
        .args([
            "--psi0",
            &format!("{}", ss.x0[q1]),
            "--phi0",
            &format!("{}", ss.x0[q2]),
        ])
        .args(["--tau-shoulder", "2*sin(3*t)", "--tau-elbow", "-1"])
        .args(["--t-end", "2", "--dt", "0.01"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    assert!(
        out.status.success(),
        "{} failed:\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 200, "{} rows", rows.len());
    let mut worst = 0.0f64;
    for r in &rows {
        let s = ours
            .iter()
            .min_by(|a, b| (a.0 - r[0]).abs().total_cmp(&(b.0 - r[0]).abs()))
            .unwrap();
        assert!((s.0 - r[0]).abs() < 1e-9, "no sample at t = {}", r[0]);
        worst = worst
            .max((s.1[q1] - r[1]).abs())
            .max((s.1[q2] - r[2]).abs());
    }
    assert!(worst < 1e-8, "joint angles differ by up to {worst:e} rad");
}

#[test]
fn muscle_paths_match_an_independent_numpy_geometry() {
    let Some(python) = python() else { return };
    let ss = stamp("Arm26");
    let script = root().join("cli/tests/reference/arm_paths.py");
    let out = Command::new(&python)
        .arg(&script)
        .args(["--random", "200", "--seed", "7"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    assert!(
        out.status.success(),
        "{} failed:\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (cpsi, cphi, cm, cl, crp, crf) = (
        col("psi"),
        col("phi"),
        col("muscle"),
        col("length"),
        col("r_psi"),
        col("r_phi"),
    );
    let mut m = SparseModel::new(&ss);
    let mut x = vec![0.0; m.n_states()];
    m.initial_state(&mut x);
    let u = vec![0.0; m.n_inputs()];
    let mut y = vec![0.0; m.n_outputs()];
    let out_index = |name: &str| ss.outputs.iter().position(|o| o == name);
    let (q1, q2) = (state(&ss, "psi.q"), state(&ss, "phi.q"));
    let (mut rows, mut worst) = (0, 0.0f64);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| -> f64 { f[k].trim().parse().unwrap() };
        x[q1] = num(cpsi);
        x[q2] = num(cphi);
        m.outputs(0.0, &x, &u, &mut y);
        let muscle = f[cm].trim();
        let l = y[out_index(&format!("l_{muscle}")).unwrap()];
        worst = worst.max((l - num(cl)).abs());
        for (coord, c) in [("psi", crp), ("phi", crf)] {
            // the example declares only the moment arms that are not identically zero
            match out_index(&format!("r_{muscle}_{coord}")) {
                Some(o) => worst = worst.max((y[o] - num(c)).abs()),
                None => assert!(num(c).abs() < 1e-15, "{muscle} has an arm about {coord}"),
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 200 * 6);
    assert!(
        worst < 1e-12,
        "lengths and moment arms differ by up to {worst:e} m"
    );
}

/// Every path of the arm is continuous and keeps its moment arms' anatomical signs over
/// ψ ∈ [−20°, 120°], φ ∈ [5°, 140°] (the wrapping rule takes the joint's side of the line in
/// the zero configuration). Continuity: on a 0.25° grid along each coordinate, no step of a
/// length is larger than the largest |moment arm| at its two ends times the step (plus 1 µm
/// for the curvature of a 0.25° step); a jump of the first rule's size (7–21 mm) would be 40
/// times that.
#[test]
fn every_arm_path_is_continuous_and_keeps_its_moment_arm_signs() {
    let ss = stamp("Arm26");
    let mut m = SparseModel::new(&ss);
    let mut x = vec![0.0; m.n_states()];
    m.initial_state(&mut x);
    let u = vec![0.0; m.n_inputs()];
    let mut y = vec![0.0; m.n_outputs()];
    let out = |name: &str| {
        ss.outputs
            .iter()
            .position(|o| o == name)
            .unwrap_or_else(|| panic!("no output {name}"))
    };
    let (q1, q2) = (state(&ss, "psi.q"), state(&ss, "phi.q"));
    // (muscle, coordinates it spans, the sign of its moment arm about each)
    let muscles: [(&str, &[(&str, f64)]); 6] = [
        ("MEF", &[("phi", 1.0)]),
        ("MEE", &[("phi", -1.0)]),
        ("MSA", &[("psi", 1.0)]),
        ("MSR", &[("psi", -1.0)]),
        ("BEFSA", &[("psi", 1.0), ("phi", 1.0)]),
        ("BEESR", &[("psi", -1.0), ("phi", -1.0)]),
    ];
    let step = 0.25f64.to_radians();
    let (psi_lo, psi_hi) = ((-20f64).to_radians(), 120f64.to_radians());
    let (phi_lo, phi_hi) = (5f64.to_radians(), 140f64.to_radians());
    let n_psi = ((psi_hi - psi_lo) / step).round() as usize;
    let n_phi = ((phi_hi - phi_lo) / step).round() as usize;
    let mut eval = |psi: f64, phi: f64, y: &mut Vec<f64>| {
        x[q1] = psi;
        x[q2] = phi;
        m.outputs(0.0, &x, &u, y);
    };
    let mut checked = 0usize;
    for (muscle, arms) in muscles {
        let l_out = out(&format!("l_{muscle}"));
        let arm_outs: Vec<(usize, usize, f64)> = arms
            .iter()
            .map(|&(c, sign)| {
                let k = if c == "psi" { 0 } else { 1 };
                (k, out(&format!("r_{muscle}_{c}")), sign)
            })
            .collect();
        // lines along psi (phi held) and along phi (psi held), 10 of each
        for along in 0..2 {
            for held in 0..=9 {
                let (n, fixed) = if along == 0 {
                    (n_psi, phi_lo + (phi_hi - phi_lo) * held as f64 / 9.0)
                } else {
                    (n_phi, psi_lo + (psi_hi - psi_lo) * held as f64 / 9.0)
                };
                let at = |i: usize| {
                    if along == 0 {
                        (psi_lo + step * i as f64, fixed)
                    } else {
                        (fixed, phi_lo + step * i as f64)
                    }
                };
                let mut prev: Option<(f64, f64)> = None;
                for i in 0..=n {
                    let (psi, phi) = at(i);
                    eval(psi, phi, &mut y);
                    let l = y[l_out];
                    let mut arm_along = 0.0f64;
                    for &(k, o, sign) in &arm_outs {
                        let r = y[o];
                        assert!(
                            r * sign > 0.0,
                            "{muscle}'s moment arm about {} is {r:+.4} m at ψ = {:.2}°, \
                             φ = {:.2}°; its sign should be {sign:+}",
                            ["psi", "phi"][k],
                            psi.to_degrees(),
                            phi.to_degrees()
                        );
                        if k == along {
                            arm_along = r.abs();
                        }
                    }
                    if let Some((l0, r0)) = prev {
                        let allowed = r0.max(arm_along) * step + 1e-6;
                        assert!(
                            (l - l0).abs() <= allowed,
                            "{muscle}'s length steps by {:.3} mm into ψ = {:.2}°, φ = {:.2}° \
                             (its moment arm allows {:.3} mm)",
                            1e3 * (l - l0),
                            psi.to_degrees(),
                            phi.to_degrees(),
                            1e3 * allowed
                        );
                    }
                    prev = Some((l, arm_along));
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 6 * 20 * 500, "{checked} postures");
}

/// The first version of the wrapping rule (the joint's side at the current posture) made
/// MSR's length jump by 21.2 mm at ψ = 36.618° (φ = 70°), where its moment arm flipped from
/// −3.5 cm to +0.2 cm. Under the project's rule the length is continuous there and the
/// muscle stays a retroversion muscle on both sides.
#[test]
fn msr_does_not_jump_where_the_first_rule_switched() {
    let ss = stamp("Arm26");
    let mut m = SparseModel::new(&ss);
    let mut x = vec![0.0; m.n_states()];
    m.initial_state(&mut x);
    let u = vec![0.0; m.n_inputs()];
    let mut y = vec![0.0; m.n_outputs()];
    let l = ss.outputs.iter().position(|o| o == "l_MSR").unwrap();
    let r = ss.outputs.iter().position(|o| o == "r_MSR_psi").unwrap();
    let (q1, q2) = (state(&ss, "psi.q"), state(&ss, "phi.q"));
    x[q2] = 70f64.to_radians();
    let switch = 0.6391077609189908; // rad, from arm_paths.py --rule current --switches psi
    let mut at = |psi: f64| {
        x[q1] = psi;
        m.outputs(0.0, &x, &u, &mut y);
        (y[l], y[r])
    };
    let (below, above) = (at(switch - 1e-7), at(switch + 1e-7));
    assert!(
        (above.0 - below.0).abs() < 1e-8,
        "MSR's length changes by {:e} m across ψ = 36.618°",
        above.0 - below.0
    );
    for (l, r) in [below, above] {
        assert!(r < -0.02, "MSR's moment arm is {r} m (length {l} m)");
    }
}

/// The reflex delay is a tunable param of Arm26: all six muscles' delay lines follow `delta`,
/// and a run with `delta` (and `kp`) set equals, sample for sample, the run of the model with
/// `param delta = 0.02;` written in (RK4, the reflex on and unsaturated, two muscles stimulated); the setting is not
/// lost (a different delay gives a different run).
#[test]
fn the_reflex_delay_is_a_tunable_param() {
    let ss = stamp("Arm26");
    let delta = ss
        .params
        .iter()
        .position(|p| p.0 == "delta")
        .expect("a param delta");
    assert_eq!(ss.params[delta].1, 0.01);
    assert_eq!(ss.delay_times.rows.len(), ss.delays.len());
    assert_eq!(ss.delays.len(), 6);
    let text = std::fs::read_to_string(root().join("examples/arm26.cell")).unwrap();
    let folded_text = text.replace("tunable param delta = 0.01;", "param delta = 0.02;");
    assert_ne!(folded_text, text);
    let c = cellc::compile_str_in(
        "arm26-folded.cell",
        &folded_text,
        &root().join("examples"),
        None,
    );
    assert!(!c.has_errors(), "{}", c.render(false));
    let folded = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    assert_eq!(folded.delays, vec![0.02; 6]);
    let on = [
        ("MEF.u", Signal::Const(0.3)),
        ("BEFSA.u", Signal::Const(0.2)),
    ];
    let rk4 = |ss: &StateSpace, params: &[(&str, f64)]| {
        let mut model = SparseModel::new(ss);
        for (n, v) in params {
            model.set_param(n, *v).unwrap();
        }
        let mut out = Vec::new();
        simulate(
            &mut model,
            &mut drive(ss, &on),
            Method::Rk4 { dt: 1e-4 },
            0.15,
            50,
            &mut |_, x, _| out.push(x.to_vec()),
            &mut |_| {},
        )
        .unwrap_or_else(|e| panic!("{e:?}"));
        out
    };
    let got = rk4(&ss, &[("kp", 0.5), ("delta", 0.02)]);
    let want = rk4(&folded, &[("kp", 0.5)]);
    assert_eq!(got, want);
    let other = rk4(&ss, &[("kp", 0.5)]);
    assert_ne!(other, want, "delta changed nothing");
}
