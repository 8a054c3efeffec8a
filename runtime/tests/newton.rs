//! The implicit trapezoidal rule with Newton's method on nonlinear models, the symbolic
//! Jacobian it uses, and linearisation at an operating point — each checked against
//! something independent: central differences of the right-hand side, a tight dopri5
//! solution, the linear trapezoid on a linear model, and the second-order error law.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method, SimError};
use cellarray::{Model, SparseModel, StateSpace};

fn stamp(text: &str, model: &str) -> StateSpace {
    let c = cellc::compile_str("<test>", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap()
}

/// Strain-stiffening cells with a soft internal element, light masses: stiff and nonlinear.
const STIFF: &str = "
cell Stiff {
    param k = 200.0; param knl = 4e6; param kse = 386.52; param bde = 5.0;
    input theta;
    state w = 0.0;
    let ext = xR - xL;
    force = k*ext + knl*ext^3 + 1000*w + theta + 0.5*(vR - vL);
    der(w) = kse/bde*ext - 2.77*w - theta/bde + 0.1*sin(w) + 0.01*tanh(t)
             + if(ext > 0, 20*ext^2, -abs(ext)*ext);
}
array Chain {
    cell = Stiff;
    mass = 1e-3;
    fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #];
    group g1 = [1..3] gain 2.0;
    group g2 = [4..6];
}
";

fn drive(ss: &StateSpace) -> Drive {
    let first = ss.inputs.len() - ss.n_controls;
    let signals = (0..ss.inputs.len())
        .map(|k| {
            (k >= first).then(|| {
                if k == first {
                    Signal::parse("ramp(0, 0.004, 3)").unwrap()
                } else {
                    Signal::parse("sine(1.5, 40, 0, 0.5)").unwrap()
                }
            })
        })
        .collect();
    Drive { signals }
}

fn end_state(ss: &StateSpace, method: Method, t_end: f64) -> Result<Vec<f64>, SimError> {
    let mut model = SparseModel::new(ss);
    let mut last = Vec::new();
    simulate(
        &mut model,
        &mut drive(ss),
        method,
        t_end,
        1,
        &mut |_, x, _| last = x.to_vec(),
        &mut |_| {},
    )?;
    Ok(last)
}

fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs() / scale))
}

#[test]
fn symbolic_jacobian_equals_central_differences() {
    let ss = stamp(STIFF, "Chain");
    assert!(!ss.nonlinear.is_empty());
    let mut model = SparseModel::new(&ss);
    let n = model.n_states();
    let pattern = model.jacobian_pattern();
    // a state away from the origin, where every branch is exercised somewhere
    let x: Vec<f64> = (0..n)
        .map(|i| 1e-3 * ((i as f64 * 1.7).sin() + 0.3 * (i % 3) as f64 - 0.2))
        .collect();
    let u: Vec<f64> = (0..model.n_inputs())
        .map(|i| 0.3 + 0.1 * i as f64)
        .collect();
    let t = 0.013;
    let mut values = vec![0.0; pattern.len()];
    assert!(model.jacobian(t, &x, &u, &mut values));
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut checked = 0;
    for j in 0..n {
        let h = 1e-6 * x[j].abs().max(1e-3);
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += h;
        xm[j] -= h;
        model.derivatives(t, &xp, &u, &mut fp);
        model.derivatives(t, &xm, &u, &mut fm);
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let sym = pattern.binary_search(&(i, j)).map_or(0.0, |k| values[k]);
            // central differences carry truncation (h²) and roundoff (ε·|f|/h) errors
            let roundoff = 1e-15 * fp[i].abs().max(fm[i].abs()) / h;
            assert!(
                (fd - sym).abs() <= 1e-5 * (1.0 + fd.abs()) + 10.0 * roundoff,
                "∂f{i}/∂x{j}: symbolic {sym}, differences {fd}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, n * n);
}

#[test]
fn newton_trapezoid_is_second_order_and_matches_dopri5() {
    let ss = stamp(STIFF, "Chain");
    let t_end = 0.02;
    let exact = end_state(
        &ss,
        Method::Dopri5 {
            rtol: 1e-12,
            atol: 1e-15,
            dt_out: t_end,
        },
        t_end,
    )
    .unwrap();
    let errs: Vec<f64> = [2e-5, 1e-5, 5e-6]
        .iter()
        .map(|&dt| {
            max_rel_err(
                &end_state(&ss, Method::Trapezoid { dt }, t_end).unwrap(),
                &exact,
            )
        })
        .collect();
    println!("trapezoid (Newton) errors at dt = 2e-5, 1e-5, 5e-6: {errs:?}");
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..2.2).contains(&order),
            "observed order {order} from errors {errs:?}"
        );
    }
    assert!(errs[2] < 1e-4, "{errs:?}");
}

#[test]
fn newton_is_stable_where_rk4_blows_up() {
    // light masses against the cells' dampers: a decay rate near 1e5 /s
    let ss = stamp(&STIFF.replace("mass = 1e-3", "mass = 1e-5"), "Chain");
    let t_end = 0.2;
    let fine = end_state(
        &ss,
        Method::Dopri5 {
            rtol: 1e-10,
            atol: 1e-14,
            dt_out: t_end,
        },
        t_end,
    )
    .unwrap();
    for dt in [1e-3, 2e-4, 5e-5] {
        let rk4 = end_state(&ss, Method::Rk4 { dt }, t_end);
        let trap = end_state(&ss, Method::Trapezoid { dt }, t_end).unwrap();
        println!(
            "dt = {dt}: rk4 {}, trapezoid error {:.3e}",
            match &rk4 {
                Ok(x) => format!("error {:.3e}", max_rel_err(x, &fine)),
                Err(_) => "diverged".to_string(),
            },
            max_rel_err(&trap, &fine)
        );
    }
    let dt = 1e-3;
    assert!(
        matches!(
            end_state(&ss, Method::Rk4 { dt }, t_end),
            Err(SimError::Diverged { .. })
        ),
        "RK4 at dt = {dt} diverges on this stiff array"
    );
    let x = end_state(&ss, Method::Trapezoid { dt }, t_end).unwrap();
    let err = max_rel_err(&x, &fine);
    assert!(
        err < 0.1,
        "the trapezoid at dt = {dt} stays bounded and near: {err}"
    );
}

#[test]
fn newton_on_a_linear_model_equals_the_linear_trapezoid() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/thesis6.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Thesis6").unwrap();
    let mut model = SparseModel::new(&ss);
    let dt = 1e-4;
    let mut lin = cellarray::integrate::Trapezoid::new(&model, dt).unwrap();
    let mut newton = cellarray::integrate::NewtonTrapezoid::new(&model).unwrap();
    let mut d1 = drive(&ss);
    let mut d2 = drive(&ss);
    let mut x1 = vec![0.0; model.n_states()];
    model.initial_state(&mut x1);
    let mut x2 = x1.clone();
    for k in 0..2000 {
        let t = k as f64 * dt;
        lin.step(&mut d1, t, &mut x1);
        newton.step(&mut model, &mut d2, t, dt, &mut x2).unwrap();
    }
    let err = max_rel_err(&x2, &x1);
    assert!(err < 1e-9, "Newton vs linear trapezoid: {err}");
    assert!(x1.iter().any(|v| v.abs() > 0.0));
    // a linear model converges in one iteration (plus the check): no refreshes
    assert!(
        newton.stats.jacobians <= newton.stats.steps + 1,
        "{:?}",
        newton.stats
    );
}

#[test]
fn linearization_equals_central_differences() {
    let ss = stamp(STIFF, "Chain");
    let n = ss.states.len();
    let m = ss.inputs.len();
    let x: Vec<f64> = (0..n).map(|i| 2e-3 * (i as f64 * 0.9).cos()).collect();
    let u: Vec<f64> = (0..m).map(|i| 0.2 * i as f64).collect();
    let t = 0.004;
    let lin = ss.linearize(t, &x, &u);
    assert!(lin.nonlinear.is_empty());
    let close = |fd: f64, v: f64, what: &str| {
        assert!(
            (fd - v).abs() <= 1e-5 * (1.0 + fd.abs()),
            "{what}: linearised {v}, differences {fd}"
        )
    };
    for j in 0..n {
        let h = 1e-7;
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += h;
        xm[j] -= h;
        let (dp, dm) = (ss.derivatives(t, &xp, &u), ss.derivatives(t, &xm, &u));
        let (yp, ym) = (ss.output(t, &xp, &u), ss.output(t, &xm, &u));
        for i in 0..n {
            close(
                (dp[i] - dm[i]) / (2.0 * h),
                lin.a.get(i, j),
                &format!("A[{i},{j}]"),
            );
        }
        for i in 0..yp.len() {
            close(
                (yp[i] - ym[i]) / (2.0 * h),
                lin.c.get(i, j),
                &format!("C[{i},{j}]"),
            );
        }
    }
    for j in 0..m {
        let h = 1e-6;
        let (mut up, mut um) = (u.clone(), u.clone());
        up[j] += h;
        um[j] -= h;
        let (dp, dm) = (ss.derivatives(t, &x, &up), ss.derivatives(t, &x, &um));
        let (yp, ym) = (ss.output(t, &x, &up), ss.output(t, &x, &um));
        for i in 0..n {
            close(
                (dp[i] - dm[i]) / (2.0 * h),
                lin.b.get(i, j),
                &format!("B[{i},{j}]"),
            );
        }
        for i in 0..yp.len() {
            close(
                (yp[i] - ym[i]) / (2.0 * h),
                lin.d.get(i, j),
                &format!("D[{i},{j}]"),
            );
        }
    }
    // a model with tunable masses (their rows are scaled by 1/mass(params))
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let tuned = stamp(
        &std::fs::read_to_string(root.join("examples/tunable.cell")).unwrap(),
        "Tuned",
    );
    assert!(!tuned.mass_scales.is_empty());
    let xt: Vec<f64> = (0..tuned.states.len())
        .map(|i| 1e-3 * (i as f64).sin())
        .collect();
    let ut = vec![0.3; tuned.inputs.len()];
    let lt = tuned.linearize(0.0, &xt, &ut);
    for j in 0..xt.len() {
        let h = 1e-7;
        let (mut xp, mut xm) = (xt.clone(), xt.clone());
        xp[j] += h;
        xm[j] -= h;
        let (dp, dm) = (
            tuned.derivatives(0.0, &xp, &ut),
            tuned.derivatives(0.0, &xm, &ut),
        );
        for i in 0..xt.len() {
            close(
                (dp[i] - dm[i]) / (2.0 * h),
                lt.a.get(i, j),
                &format!("tuned A[{i},{j}]"),
            );
        }
    }
    // at the relaxed state a linear model linearises to itself
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/thesis6.cell");
    let c = cellc::compile_file(&path);
    let t6 = cellc::stamp::stamp(&c.module.unwrap(), "Thesis6").unwrap();
    let l6 = t6.linearize(0.0, &t6.x0, &vec![0.0; t6.inputs.len()]);
    assert_eq!(l6.a, t6.a);
    assert_eq!(l6.d, t6.d);
}

#[test]
fn steady_states_start_where_their_derivative_vanishes() {
    let text = "
cell Relax {
    param a = 2.0;
    input u;
    state w = 0.5 steady;
    state z = 0.3;
    force = w + z + u;
    der(w) = a - w^3 - z + 0.1*(xR - xL);
    der(z) = -z;
}
array One { cell = Relax; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }
array Two { cell = Relax; mass = 1.0; fingerprint = [# | 3 ; 2 | #]; cell 2 = Relax(a = 9); }
";
    let ss = stamp(text, "One");
    let w = ss.states.iter().position(|s| s.starts_with('w')).unwrap();
    let z = ss.states.iter().position(|s| s.starts_with('z')).unwrap();
    assert!((ss.x0[w] - 1.7f64.cbrt()).abs() < 1e-14, "{}", ss.x0[w]);
    assert_eq!(ss.x0[z], 0.3, "states not marked steady keep their value");
    let two = stamp(text, "Two");
    let ws: Vec<f64> = two
        .states
        .iter()
        .zip(&two.x0)
        .filter(|(n, _)| n.starts_with('w'))
        .map(|(_, v)| *v)
        .collect();
    assert_eq!(ws.len(), 2);
    assert!((ws[0] - 1.7f64.cbrt()).abs() < 1e-14 && (ws[1] - 8.7f64.cbrt()).abs() < 1e-14);

    // a derivative that does not depend on the state: a clear error, not a guess
    let bad = text.replace("der(w) = a - w^3 - z", "der(w) = a - z");
    let c = cellc::compile_str("<test>", &bad);
    let e = cellc::stamp::stamp(&c.module.unwrap(), "One").unwrap_err();
    assert!(
        e.message.contains("steady initial value of `w"),
        "{}",
        e.message
    );
    // located at the state's declaration (E0227), in the file that declares it
    let d = *e.diagnostic.expect("a located diagnostic");
    assert_eq!(d.code, "E0227");
    let at = c.sources.location(d.primary_span().unwrap());
    assert_eq!(at, "<test>:5:11", "{}", c.sources.render(&[d], false));
}

#[test]
fn a_domain_error_names_the_cell_the_equation_and_the_time() {
    let text = "
cell Plain { param k = 1.0; force = k*(xR - xL); }
cell Root { state w = 1.0; force = sqrt(w) + (xR - xL); der(w) = -1; }
array Two { cell = Plain; mass = 1.0; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; cell 2 = Root; }
";
    let ss = stamp(text, "Two");
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::Trapezoid { dt: 1e-3 },
        Method::Dopri5 {
            rtol: 1e-8,
            atol: 1e-10,
            dt_out: 0.01,
        },
    ] {
        match end_state(&ss, method, 2.0) {
            Err(SimError::Domain { t, cell, equation }) => {
                assert!((0.99..1.02).contains(&t), "{method:?}: t = {t}");
                assert!(cell.contains("cell 2 (`Root`"), "{cell}");
                assert!(equation.starts_with("force"), "{equation}");
            }
            other => panic!("{method:?}: expected a domain error, got {other:?}"),
        }
    }
    // not evaluable at the initial state: a located error when checking (E0226)
    let c = cellc::compile_str("<test>", &text.replace("state w = 1.0", "state w = -1.0"));
    let r = c.render(false);
    assert!(
        c.has_errors() && r.contains("E0226") && r.contains("cell 2 (`Root`)"),
        "{r}"
    );
}

#[test]
fn delay_reads_the_value_tau_seconds_ago() {
    // w = sin t; der(z) = w(t − 0.25), with the initial history w(0) = 0, so
    // z(t) = 1 − cos(t − 0.25) for t ≥ 0.25
    let text = "
cell D { state w = 0.0; state z = 0.0; force = xR - xL; der(w) = cos(t); der(z) = delay(w, 0.25); }
array One { cell = D; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }
";
    let ss = stamp(text, "One");
    assert_eq!(ss.delays, vec![0.25]);
    let z = ss.states.iter().position(|s| s.starts_with('z')).unwrap();
    let exact = 1.0 - (2.0f64 - 0.25).cos();
    for (method, tol) in [
        (Method::Rk4 { dt: 1e-3 }, 1e-6),
        (Method::Trapezoid { dt: 1e-3 }, 1e-6),
        (
            Method::Dopri5 {
                rtol: 1e-9,
                atol: 1e-12,
                dt_out: 0.01,
            },
            1e-5,
        ),
    ] {
        let x = end_state(&ss, method, 2.0).unwrap();
        assert!(
            (x[z] - exact).abs() < tol,
            "{method:?}: z(2) = {}, exact {exact}",
            x[z]
        );
    }
    // the delay time must be a positive constant
    let c = cellc::compile_str("<test>", &text.replace("delay(w, 0.25)", "delay(w, z)"));
    assert!(c.render(false).contains("E0119"), "{}", c.render(false));
    let c = cellc::compile_str("<test>", &text.replace("delay(w, 0.25)", "delay(w, -1)"));
    assert!(c.render(false).contains("E0225"), "{}", c.render(false));
}

/// The Haeufle muscles' `state lCE = … steady`: from a guess 3 % below lCEopt, the solve
/// lands on the authors' `fzero` initial CE length (runtime/tests/golden/haeufle/initial.csv).
#[test]
fn steady_initial_ce_length_matches_the_reference() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("examples/lib/haeufle2014.cell")).unwrap();
    let table =
        std::fs::read_to_string(root.join("runtime/tests/golden/haeufle/initial.csv")).unwrap();
    let mut checked = 0;
    for line in table.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (muscle, lce_opt, lce0): (&str, f64, f64) =
            (f[0], f[2].parse().unwrap(), f[5].parse().unwrap());
        // replace this muscle's guess (the reference value) by a rough one
        let guess = format!("lCE_init = {}", 0.97 * lce_opt);
        let text = text.replace(&format!("lCE_init = {}", f[5]), &guess);
        assert!(text.contains(&guess), "{muscle}: guess not placed");
        let ss = stamp(&text, &format!("{muscle}_isometric"));
        let i = ss.states.iter().position(|s| s.starts_with("lCE")).unwrap();
        let rel = (ss.x0[i] - lce0).abs() / lce0;
        assert!(
            rel < 1e-12,
            "{muscle}: lCE(0) = {} vs reference {lce0} ({rel:e})",
            ss.x0[i]
        );
        checked += 1;
    }
    assert_eq!(checked, 6);
}

/// Run a system of examples/reflex_rod.cell (with `edit` applied to its text) for `t_end`
/// with both commands at 0.1; samples `(t, x_hand, x_rod)`.
fn reflex_run(model: &str, edit: &dyn Fn(&str) -> String, t_end: f64) -> Vec<(f64, f64, f64)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let text = edit(&std::fs::read_to_string(dir.join("reflex_rod.cell")).unwrap());
    let c = cellc::driver::compile_str_in("reflex_rod.cell", &text, &dir, None);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), model).unwrap();
    assert_eq!(
        ss.delays,
        vec![0.01, 0.01],
        "one reflex delay line per muscle"
    );
    let (hand, rod) = (
        ss.outputs.iter().position(|o| o == "x_hand").unwrap(),
        ss.outputs.iter().position(|o| o == "x_rod").unwrap(),
    );
    let mut m = SparseModel::new(&ss);
    let signals = ss
        .inputs
        .iter()
        .map(|_| Some(Signal::parse("const(0.1)").unwrap()))
        .collect();
    let mut samples = Vec::new();
    simulate(
        &mut m,
        &mut Drive { signals },
        Method::Dopri5 {
            rtol: 1e-8,
            atol: 1e-12,
            dt_out: 1e-3,
        },
        t_end,
        1,
        &mut |t, _, y| samples.push((t, y[hand], y[rod])),
        &mut |_| {},
    )
    .unwrap();
    samples
}

/// Half the peak-to-peak and the mean of column `c` (1 hand, 2 rod) over `[t0, t1)`.
fn swing(s: &[(f64, f64, f64)], c: usize, t0: f64, t1: f64) -> (f64, f64) {
    let v: Vec<f64> = s
        .iter()
        .filter(|x| x.0 >= t0 && x.0 < t1)
        .map(|x| if c == 1 { x.1 } else { x.2 })
        .collect();
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |m, &x| (m.0.min(x), m.1.max(x)));
    ((hi - lo) / 2.0, v.iter().sum::<f64>() / v.len() as f64)
}

/// The hand's rest position of the pair with u_open = 0.1 (system `Rest`, run to steady
/// state: README, "Muscles and the reflex controller").
const X_REST: f64 = 1.1302825618050528e-3;

/// The equilibrium-point controller (the supplement's eq 12) with a 10 ms spinal reflex on an
/// antagonistic MTU pair shaking a hand that holds the vibrating rod
/// (examples/reflex_rod.cell). During the CPG the rod rings at its resonance; after 4 s the
/// hand returns to its rest posture and the rod decays by its own damping: the envelope
/// falls by exp(−d/(2m)) per second.
#[test]
fn reflex_controller_excites_the_rod_which_then_rings_down_by_itself() {
    let s = reflex_run("ReflexRod", &|t| t.to_string(), 7.0);
    let driven = swing(&s, 2, 3.0, 4.0).0;
    let (after1, after2) = (swing(&s, 2, 5.0, 6.0).0, swing(&s, 2, 6.0, 7.0).0);
    println!("rod amplitude: driven {driven:.4e}, after 1 s {after1:.4e}, 2 s {after2:.4e}");
    assert!(driven > 0.01, "the CPG excites the rod: {driven}");
    let expected = (-0.405f64 / (2.0 * 0.3)).exp();
    let ratio = after2 / after1;
    assert!(
        (ratio / expected - 1.0).abs() < 0.05,
        "decay per second {ratio}, the rod's own {expected}"
    );
    // the reflex holds the posture: the hand is back at rest, nearly still
    let (hand_swing, hand_mean) = swing(&s, 1, 6.0, 7.0);
    assert!(hand_swing < 1e-4, "hand swing {hand_swing}");
    assert!(
        (hand_mean - X_REST).abs() < 1e-5,
        "hand at {hand_mean}, rest {X_REST}"
    );
}

/// Eq 12 as printed (kp > 0 on λ − lCE) is a positive feedback: the stretched muscle is
/// stimulated less, and the rest posture is unstable — the hand leaves it by centimetres.
/// This is why the example passes kp = −0.39 (a stretch reflex).
#[test]
fn eq_12_with_a_positive_gain_cannot_hold_the_rest_posture() {
    let s = reflex_run("ReflexRod", &|t| t.replace("kp = -0.39", "kp = 0.39"), 7.0);
    let (_, hand_mean) = swing(&s, 1, 6.0, 7.0);
    assert!(
        (hand_mean - X_REST).abs() > 0.01,
        "with the printed sign the hand should drift: {hand_mean}"
    );
}

/// `I − h/2·J` exactly singular (a growing state with rate 2/h): faer's sparse LU panics on
/// the exactly zero pivot (faer-rs #232); both implicit paths must report it as an error.
#[test]
fn an_exactly_singular_implicit_matrix_is_an_error_not_a_panic() {
    for (name, rate) in [
        ("linear", "2.0*w"),
        ("nonlinear", "if(w > 1e9, w*w, 2.0*w)"),
    ] {
        let text = format!(
            "cell Grow {{ state w = 1.0; force = xR - xL + w; der(w) = {rate}; }}
             array A {{ cell = Grow; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }}"
        );
        let ss = stamp(&text, "A");
        assert_eq!(
            ss.nonlinear.remainders.is_empty(),
            name == "linear",
            "{name}"
        );
        let mut model = SparseModel::new(&ss);
        let mut d = Drive {
            signals: vec![None; ss.inputs.len()],
        };
        let r = simulate(
            &mut model,
            &mut d,
            Method::Trapezoid { dt: 1.0 },
            3.0,
            1,
            &mut |_, _, _| {},
            &mut |_| {},
        );
        match (name, r) {
            ("linear", Err(SimError::Trapezoid(_))) | ("nonlinear", Err(SimError::Newton(_))) => {}
            (_, other) => panic!("{name}: expected a singular-matrix error, got {other:?}"),
        }
        // a step that keeps the matrix regular runs
        let r = simulate(
            &mut model,
            &mut d,
            Method::Trapezoid { dt: 0.5 },
            1.0,
            1,
            &mut |_, _, _| {},
            &mut |_| {},
        );
        assert!(r.is_ok(), "{name}: {r:?}");
    }
}
