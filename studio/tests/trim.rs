//! Equilibrium postures: the trim solver against an analytic constrained least-squares
//! answer (with and without an active bound), a posture no input can hold, and the arm's
//! first equilibrium point of its main movement — its joint moments balanced by the muscle
//! forces and moment arms against gravity written out here, and a run from it that stays put.

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};
use cellarray_studio::control::trim::{trim, TrimError, TrimProblem};

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stamp_text(text: &str, model: &str) -> StateSpace {
    let c = cellc::compile_str("t.cell", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap()
}

fn state(ss: &StateSpace, name: &str) -> usize {
    ss.states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name}: {:?}", ss.states))
}

fn input(ss: &StateSpace, name: &str) -> usize {
    ss.inputs
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no input {name}: {:?}", ss.inputs))
}

/// A mass between two walls on three springs, each with an input force: `F_i = k_i x + a_i u_i`
/// on the mass (signs by side). At rest at x*: Σ a_i u_i = b (linear), and the nearest point
/// to u_des on that plane is u = u_des + a (b − a·u_des)/|a|².
const THREE: &str = "
cell Push { param k = 1; param a = 1; input u; force = k*(xR - xL) + a*u; }
system Three {
    node left fixed;
    node m mass 1;
    node right fixed;
    element s1 = Push(k = 10, a = 2) between left m;
    element s2 = Push(k = 20, a = 1) between left m;
    element s3 = Push(k = 30, a = 3) between m right;
    element d = Damper(b = 1) between left m;
    output x = m.x;
}
";

fn three(x_star: f64, lo: f64, hi: f64) -> (StateSpace, TrimProblem) {
    let ss = stamp_text(THREE, "Three");
    let held = vec![(state(&ss, "m.x"), x_star), (state(&ss, "m.v"), 0.0)];
    let free = ["s1.u", "s2.u", "s3.u"]
        .map(|n| (input(&ss, n), lo, hi))
        .to_vec();
    let p = TrimProblem {
        held,
        free,
        u: vec![0.0; ss.inputs.len()],
        u_des: 0.5,
        params: ss.param_defaults(),
    };
    (ss, p)
}

/// The force on the mass at rest, `g(u) = c + a·u`, found from the model's own derivative
/// at two input points per input (it is affine in u): the plane the answer must lie on.
fn plane(ss: &StateSpace, p: &TrimProblem) -> (f64, Vec<f64>) {
    let mut x = ss.x0.clone();
    for &(s, v) in &p.held {
        x[s] = v;
    }
    let vrow = state(ss, "m.v");
    let at = |u: &[f64]| ss.derivatives(0.0, &x, u)[vrow];
    let u0 = vec![0.0; ss.inputs.len()];
    let c = at(&u0);
    let a = p
        .free
        .iter()
        .map(|&(i, _, _)| {
            let mut u = u0.clone();
            u[i] = 1.0;
            at(&u) - c
        })
        .collect();
    (c, a)
}

#[test]
fn the_nearest_rest_point_is_the_analytic_projection() {
    let (ss, p) = three(0.01, -10.0, 10.0);
    let (c, a) = plane(&ss, &p);
    // the walls pull the mass back: 10·0.01 + 20·0.01 + 30·0.01 = 0.6 N, a = (−2, −1, 3)/m
    assert!((c + 0.6).abs() < 1e-12, "{c}");
    let t = trim(&ss, &p).unwrap();
    let norm2: f64 = a.iter().map(|v| v * v).sum();
    let dot: f64 = a.iter().map(|v| v * p.u_des).sum();
    for (k, &(i, _, _)) in p.free.iter().enumerate() {
        let want = p.u_des + a[k] * (-c - dot) / norm2;
        assert!((t.u[i] - want).abs() < 1e-9, "u{k}: {} vs {want}", t.u[i]);
    }
    assert!(t.residual < 1e-9, "{}", t.residual);
    assert!(t.at_bounds.is_empty());
}

#[test]
fn an_input_at_its_bound_leaves_the_others_to_balance() {
    // with u in [0, 1] the unconstrained answer needs u3 < 0: it sits at 0, and the other two
    // take the nearest point of the line a1 u1 + a2 u2 = −c
    let (ss, p) = three(-2.5 / 60.0, 0.0, 1.0);
    let (c, a) = plane(&ss, &p);
    let t = trim(&ss, &p).unwrap();
    let u3 = t.u[p.free[2].0];
    assert_eq!(u3, 0.0, "{:?}", t.u);
    assert_eq!(t.at_bounds, vec![2]);
    let norm2 = a[0] * a[0] + a[1] * a[1];
    let dot = (a[0] + a[1]) * p.u_des;
    for (k, ak) in a.iter().take(2).enumerate() {
        let want = p.u_des + ak * (-c - dot) / norm2;
        assert!(
            (t.u[p.free[k].0] - want).abs() < 1e-9,
            "u{k}: {:?} vs {want}",
            t.u
        );
    }
}

#[test]
fn a_posture_no_input_can_hold_is_reported_at_its_rate() {
    let (ss, p) = three(1.0, 0.0, 1.0);
    match trim(&ss, &p) {
        Err(TrimError::Infeasible {
            state, residual, ..
        }) => {
            assert_eq!(ss.states[state], "m.v");
            assert!(residual.abs() > 1.0, "{residual}");
        }
        other => panic!("{other:?}"),
    }
}

const G: f64 = 9.80665;
const L1: f64 = 0.335;
const D1: f64 = 0.146;
const M1: f64 = 2.10;
const D2: f64 = 0.179;
const M2: f64 = 1.65;

fn arm26() -> StateSpace {
    let c = cellc::compile_file(&root().join("examples/arm26.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap()
}

const MUSCLES: [&str; 6] = ["MEF", "MEE", "MSA", "MSR", "BEFSA", "BEESR"];

fn arm_problem(ss: &StateSpace, psi_deg: f64, phi_deg: f64, u_des: f64) -> TrimProblem {
    TrimProblem {
        held: vec![
            (state(ss, "psi.q"), psi_deg.to_radians()),
            (state(ss, "phi.q"), phi_deg.to_radians()),
            (state(ss, "psi.rate"), 0.0),
            (state(ss, "phi.rate"), 0.0),
        ],
        free: MUSCLES
            .map(|m| (input(ss, &format!("{m}.u")), 0.0, 1.0))
            .to_vec(),
        u: vec![0.0; ss.inputs.len()],
        u_des,
        params: ss.param_defaults(),
    }
}

/// The first equilibrium point of the main movement (ψ 76.4°, φ 61.1°, co-contraction 0.1):
/// the muscles' moments (force × moment arm, from the model's outputs) balance gravity's
/// moments written here from the segments' masses and centres of mass; the stimulations are
/// in [0, 1]; and 2 s from there (reflex off, then on with λ = lCE and kp = 0.27) the arm
/// moves less than 0.01°.
#[test]
fn the_arm_rests_at_its_first_equilibrium_point() {
    let ss = arm26();
    let p = arm_problem(&ss, 76.4, 61.1, 0.1);
    let t = trim(&ss, &p).unwrap_or_else(|e| panic!("{e:?}"));
    // 1e-6 rad/s² and below: MSR's tendon is just taut here (0.7 mm past slack) and the
    // differenced SQP stalls there; the drift below is the physical test
    assert!(t.residual < 1e-5, "{t:?}");
    for &(i, _, _) in &p.free {
        assert!(
            (0.0..=1.0).contains(&t.u[i]),
            "{}: {}",
            ss.inputs[i],
            t.u[i]
        );
    }
    let y = ss.output(0.0, &t.x, &t.u);
    let out = |n: &str| y[ss.outputs.iter().position(|o| o == n).unwrap()];
    let (psi, phi) = (76.4f64.to_radians(), 61.1f64.to_radians());
    // gravity's moments (ψ from hanging down, positive forward): it pulls the arm down
    let g_psi = -G * ((M1 * D1 + M2 * L1) * psi.sin() + M2 * D2 * (psi + phi).sin());
    let g_phi = -G * M2 * D2 * (psi + phi).sin();
    let mut m_psi = g_psi;
    let mut m_phi = g_phi;
    for m in MUSCLES {
        let f = out(&format!("F_{m}"));
        for (coord, sum) in [("psi", &mut m_psi), ("phi", &mut m_phi)] {
            if let Some(k) = ss
                .outputs
                .iter()
                .position(|o| *o == format!("r_{m}_{coord}"))
            {
                *sum += f * y[k];
            }
        }
    }
    assert!(
        m_psi.abs() < 1e-6 && m_phi.abs() < 1e-6,
        "net moments {m_psi} {m_phi} N m"
    );

    for kp in [0.0, 0.27] {
        let d = drift(&ss, &t, kp);
        assert!(d < 0.01, "kp {kp}: drift {d}°");
    }
}

/// The largest change of ψ or φ, in degrees, over 2 s of RK4 (1 ms) from the rest point `t`
/// with its inputs held and λ = lCE at rest, the reflex gain `kp`.
fn drift(ss: &StateSpace, t: &cellarray_studio::control::trim::Trim, kp: f64) -> f64 {
    let mut at_rest = ss.clone();
    at_rest.x0 = t.x.clone();
    let (sp, sf) = (state(ss, "psi.q"), state(ss, "phi.q"));
    let mut model = SparseModel::new(&at_rest);
    model.set_param("kp", kp).unwrap();
    let mut signals: Vec<Option<Signal>> = t.u.iter().map(|&v| Some(Signal::Const(v))).collect();
    for m in MUSCLES {
        let lce = t.x[state(ss, &format!("{m}.lCE"))];
        signals[input(ss, &format!("{m}.lambda"))] = Some(Signal::Const(lce));
    }
    let mut worst = 0.0f64;
    simulate(
        &mut model,
        &mut Drive { signals },
        Method::Rk4 { dt: 1e-3 },
        2.0,
        10,
        &mut |_, x, _| {
            worst = worst
                .max((x[sp] - t.x[sp]).abs())
                .max((x[sf] - t.x[sf]).abs())
        },
        &mut |_| {},
    )
    .unwrap_or_else(|e| panic!("{e:?}"));
    worst.to_degrees()
}

/// Every equilibrium point of the four point-to-point movements (the supplement's Table 6:
/// shoulder and elbow angles, co-contraction level, and each movement's kp) is found, with
/// the stimulations in [0, 1], and holds: 2 s from it the arm moves less than 0.01°, with the
/// reflex off and with the movement's kp.
#[test]
fn every_equilibrium_point_of_the_four_movements_holds() {
    let ss = arm26();
    // (movement, kp, [(ψ°, φ°, u_des); 3])
    let table6 = [
        (
            "1->4",
            0.27,
            [(76.4, 61.1, 0.10), (42.3, 74.3, 0.077), (37.3, 67.9, 0.28)],
        ),
        (
            "2->3",
            0.09,
            [(60.4, 70.5, 0.10), (37.5, 77.5, 0.094), (46.7, 74.3, 0.20)],
        ),
        (
            "4->1",
            0.92,
            [(36.4, 70.0, 0.10), (54.3, 76.0, 0.38), (75.9, 61.9, 0.5)],
        ),
        (
            "4->3",
            0.39,
            [(40.8, 69.2, 0.10), (47.1, 75.9, 0.33), (48.4, 73.4, 0.44)],
        ),
    ];
    for (movement, kp, eps) in table6 {
        for (k, (psi, phi, u_des)) in eps.into_iter().enumerate() {
            let p = arm_problem(&ss, psi, phi, u_des);
            let t = trim(&ss, &p).unwrap_or_else(|e| panic!("{movement} EP {}: {e:?}", k + 1));
            assert!(t.residual < 1e-5, "{movement} EP {}: {t:?}", k + 1);
            for kp in [0.0, kp] {
                let d = drift(&ss, &t, kp);
                assert!(d < 0.01, "{movement} EP {} kp {kp}: drift {d}°", k + 1);
            }
        }
    }
}
