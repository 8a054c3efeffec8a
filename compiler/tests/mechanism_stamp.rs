//! The stamping of mechanisms, from IR built by hand (independent of the front end): the
//! two-link arm's Lagrange equations against the textbook closed form of a double pendulum
//! of rigid bodies, path lengths against a direct polyline computation, and the located
//! errors of a mass matrix that is not positive definite.

use cellc::diagnostics::Span;
use cellc::ir::{
    Coord, Joint, Link, Mechanism, Module, Named, NodeKind, OutputKind, Path, PathPoint, Point,
    System,
};

fn named<T>(name: &str, value: T) -> Named<T> {
    Named {
        name: name.into(),
        span: Span::default(),
        value,
    }
}

const G: f64 = 9.80665;
// upper arm and forearm: length, joint → CoM, mass, inertia about the CoM
const L1: f64 = 0.335;
const D1: f64 = 0.146;
const M1: f64 = 2.10;
const I1: f64 = 0.024;
const D2: f64 = 0.179;
const M2: f64 = 1.65;
const I2: f64 = 0.025;

fn link(parent: Option<usize>, coord: usize, at: [f64; 2], l: f64, d: f64, m: f64, i: f64) -> Link {
    Link {
        parent,
        joint: Joint::Revolute { coord, at },
        length: l,
        com: d,
        mass: m,
        inertia: i,
        gravity: 1.0,
    }
}

/// The arm as a system: coordinates psi (shoulder), phi (elbow), outputs of the hand.
fn arm(psi: f64, phi: f64, rates: [f64; 2], mass2: f64) -> Module {
    let mechanism = Mechanism {
        coords: vec![
            named(
                "psi",
                Coord {
                    init: psi,
                    rate: rates[0],
                    limits: None,
                },
            ),
            named(
                "phi",
                Coord {
                    init: phi,
                    rate: rates[1],
                    limits: None,
                },
            ),
        ],
        gravity: G,
        links: vec![
            named("upper", link(None, 0, [0.0, 0.0], L1, D1, M1, I1)),
            named(
                "fore",
                link(
                    Some(0),
                    1,
                    [0.0, -L1],
                    0.263,
                    D2,
                    mass2,
                    if mass2 == 0.0 { 0.0 } else { I2 },
                ),
            ),
        ],
        points: vec![
            named(
                "o",
                Point {
                    link: None,
                    at: [0.02, 0.03],
                },
            ),
            named(
                "v",
                Point {
                    link: Some(0),
                    at: [0.018, -0.1425],
                },
            ),
            named(
                "i",
                Point {
                    link: Some(1),
                    at: [0.012, 0.120 - D2],
                },
            ),
        ],
        paths: vec![named(
            "p",
            Path {
                points: vec![
                    PathPoint {
                        point: 0,
                        wraps: None,
                    },
                    PathPoint {
                        point: 1,
                        wraps: Some(1),
                    },
                    PathPoint {
                        point: 2,
                        wraps: None,
                    },
                ],
            },
        )],
        kinetic: None,
        potential: None,
    };
    let x = |e: &str| {
        cellc::ir::Expr::Var(cellc::ir::Var::Mech(match e {
            "len" => cellc::ir::MVar::Length(0),
            "arm" => cellc::ir::MVar::MomentArm(0, 1),
            _ => cellc::ir::MVar::PointX(2),
        }))
    };
    let sys = System {
        name: "Arm".into(),
        span: Span::default(),
        nodes: vec![
            named("psi", NodeKind::Coord(0)),
            named("phi", NodeKind::Coord(1)),
        ],
        elements: vec![],
        outputs: vec![
            named("len", OutputKind::Mech(0)),
            named("arm", OutputKind::Mech(1)),
            named("ix", OutputKind::Mech(2)),
        ],
        controls: vec![],
        states: vec![
            "psi".into(),
            "phi".into(),
            "psi.rate".into(),
            "phi.rate".into(),
        ],
        params: vec![],
        mass_tunable: vec![],
        mechanism,
        mech_outputs: vec![x("len"), x("arm"), x("ix")],
    };
    Module {
        systems: vec![sys],
        ..Module::default()
    }
}

/// `M q̈ + c + G = 0` of a double pendulum of rigid bodies, solved for q̈ (textbook form:
/// ψ from hanging down, φ relative).
fn closed_form(psi: f64, phi: f64, dpsi: f64, dphi: f64) -> [f64; 2] {
    let m11 = I1 + M1 * D1 * D1 + I2 + M2 * (L1 * L1 + D2 * D2 + 2.0 * L1 * D2 * phi.cos());
    let m12 = I2 + M2 * (D2 * D2 + L1 * D2 * phi.cos());
    let m22 = I2 + M2 * D2 * D2;
    let h = M2 * L1 * D2 * phi.sin();
    let c1 = -h * (2.0 * dpsi * dphi + dphi * dphi);
    let c2 = h * dpsi * dpsi;
    let g1 = M1 * G * D1 * psi.sin() + M2 * G * (L1 * psi.sin() + D2 * (psi + phi).sin());
    let g2 = M2 * G * D2 * (psi + phi).sin();
    let (r1, r2) = (-c1 - g1, -c2 - g2);
    let det = m11 * m22 - m12 * m12;
    [(m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det]
}

#[test]
fn two_link_arm_follows_the_double_pendulum_equations() {
    for (k, &(psi, phi, dpsi, dphi)) in [
        (1.3334, 1.0664, 0.0, 0.0),
        (0.3, 2.1, 1.7, -2.4),
        (-0.8, 0.2, -3.0, 5.0),
    ]
    .iter()
    .enumerate()
    {
        let m = arm(psi, phi, [dpsi, dphi], M2);
        let ss = cellc::stamp::stamp(&m, "Arm").expect("stamps");
        assert_eq!(ss.mechanism.n(), 2);
        let dx = ss.derivatives(0.0, &ss.x0, &[]);
        let want = closed_form(psi, phi, dpsi, dphi);
        assert!(
            (dx[0] - dpsi).abs() < 1e-15 && (dx[1] - dphi).abs() < 1e-15,
            "{dx:?}"
        );
        for c in 0..2 {
            let err = (dx[2 + c] - want[c]).abs();
            assert!(
                err < 1e-11 * want[c].abs().max(1.0),
                "case {k}: q̈{c} = {} want {}",
                dx[2 + c],
                want[c]
            );
        }
    }
}

/// The path's length by hand: origin on the ground, the via point on the upper arm used
/// only while it and the elbow are on opposite sides of the line origin → insertion.
fn path_by_hand(psi: f64, phi: f64) -> (f64, f64, bool) {
    let rot = |t: f64, p: [f64; 2]| {
        [
            p[0] * t.cos() - p[1] * t.sin(),
            p[0] * t.sin() + p[1] * t.cos(),
        ]
    };
    let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
    let o = [0.02, 0.03];
    let v = rot(psi, [0.018, -0.1425]);
    let elbow = rot(psi, [0.0, -L1]);
    let i = add(elbow, rot(psi + phi, [0.012, 0.120 - D2]));
    let side = |p: [f64; 2]| (i[0] - o[0]) * (p[1] - o[1]) - (i[1] - o[1]) * (p[0] - o[0]);
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let wraps = side(v) * side(elbow) < 0.0;
    let len = if wraps { d(o, v) + d(v, i) } else { d(o, i) };
    (len, i[0], wraps)
}

#[test]
fn path_length_moment_arm_and_points_match_a_direct_computation() {
    let mut used = [0, 0];
    for k in 0..200 {
        let psi = -0.5 + 2.6 * ((k as f64 * 0.618_033_988_75).fract());
        let phi = 2.6 * ((k as f64 * 0.414_213_562_37).fract());
        let ss = cellc::stamp::stamp(&arm(psi, phi, [0.0, 0.0], M2), "Arm").unwrap();
        let y = ss.output(0.0, &ss.x0, &[]);
        let (len, ix, wraps) = path_by_hand(psi, phi);
        assert!(
            (y[0] - len).abs() < 1e-12,
            "length at ({psi}, {phi}): {} vs {len}",
            y[0]
        );
        assert!((y[2] - ix).abs() < 1e-12);
        // moment arm = −∂l/∂φ, by central differences of the hand computation
        let h = 1e-6;
        let fd = -(path_by_hand(psi, phi + h).0 - path_by_hand(psi, phi - h).0) / (2.0 * h);
        assert!(
            (y[1] - fd).abs() < 1e-7,
            "moment arm at ({psi}, {phi}): {} vs {fd}",
            y[1]
        );
        used[wraps as usize] += 1;
    }
    // both branches of the conditional via point were exercised
    assert!(used[0] > 3 && used[1] > 3, "{used:?}");
}

#[test]
fn a_link_without_inertia_is_a_located_error() {
    let m = arm(0.3, 0.4, [0.0, 0.0], 0.0);
    let e = cellc::stamp::stamp(&m, "Arm").unwrap_err();
    assert!(e.message.contains("not positive definite"), "{}", e.message);
    assert!(e.message.contains("`phi`"), "{}", e.message);
    let d = e.diagnostic.expect("located");
    assert_eq!(d.code, "E0402");
}

/// A prismatic joint: a mass on a rail along the world's x (its weight carried: gravity 0)
/// on a spring oscillates as `s̈ = −k/m s`; on a vertical rail with gravity it also falls at
/// g; on a rail fixed in a turning link it feels the centrifugal term `s ψ̇²`.
#[test]
fn prismatic_joints_follow_newton() {
    let k = 300.523;
    let m = 0.3;
    let g = 9.80665;
    let eval = |src: &str| {
        let c = cellc::compile_str("rail.cell", src);
        assert!(!c.has_errors(), "{}", c.render(false));
        let ss = cellc::stamp::stamp(&c.module.unwrap(), "Rail").unwrap_or_else(|e| panic!("{e}"));
        (
            ss.derivatives(0.0, &ss.x0, &vec![0.0; ss.inputs.len()]),
            ss.states.clone(),
        )
    };
    let (dx, states) = eval(&format!(
        "system Rail {{ gravity = {g}; coord s = 0.1;
            link rod prismatic s axis world (1, 0) {{ mass = {m}; gravity = 0; }}
            element spring = Spring(k = {k}) along s; }}"
    ));
    assert_eq!(states, ["s.q", "s.rate"]);
    assert!((dx[1] + k / m * 0.1).abs() < 1e-12, "{dx:?}");
    let (dx, _) = eval(&format!(
        "system Rail {{ gravity = {g}; coord s = 0.1;
            link rod prismatic s axis world (0, 1) {{ mass = {m}; }}
            element spring = Spring(k = {k}) along s; }}"
    ));
    assert!((dx[1] - (-k / m * 0.1 - g)).abs() < 1e-12, "{dx:?}");
    // a bead on a rod turning in the plane (no gravity): r̈ = r ψ̇² for the bead, whose
    // rail turns with the rod (axis in the rod's frame)
    let (w, r) = (2.0, 0.3);
    let (dx, states) = eval(&format!(
        "system Rail {{ coord psi = 0 rate {w}; coord s = {r};
            link rod revolute psi {{ inertia = 1; }}
            link bead prismatic s on rod at (0, 0) axis (0, -1) {{ mass = {m}; }} }}"
    ));
    let sdd = dx[states.iter().position(|n| n == "s.rate").unwrap()];
    assert!(
        (sdd - r * w * w).abs() < 1e-12,
        "s̈ = {sdd}, want {}",
        r * w * w
    );
}

/// A conditional via point whose joint lies on the tested line in the zero configuration has
/// no side to compare with: a located error (E0404) at the path, not a guess.
#[test]
fn a_joint_on_the_line_in_the_zero_configuration_is_a_located_error() {
    let src = "system Arm { coord psi = 0.3;
        link upper revolute psi { length = 0.3; mass = 1; inertia = 0.01; }
        point o on ground at (0, 0.1);
        point v on ground at (0.02, 0.0);
        point i on upper at (0, -0.2);
        path p = o, v wraps upper, i;
    }";
    let c = cellc::compile_str("line.cell", src);
    assert!(!c.has_errors(), "{}", c.render(false));
    let e = cellc::stamp::stamp(c.module.as_ref().unwrap(), "Arm").unwrap_err();
    assert!(e.message.contains("zero configuration"), "{}", e.message);
    assert!(e.message.contains("via point `v`"), "{}", e.message);
    assert!(e.message.contains("from `o` to `i`"), "{}", e.message);
    let d = e.diagnostic.expect("located");
    assert_eq!(d.code, "E0404");
    let at = &src[d.labels[0].span.lo..d.labels[0].span.hi];
    assert_eq!(at, "p", "the label is on the path's name");
    // moved off the line (the origin a little forward), the same model stamps
    let moved = src.replace(
        "point o on ground at (0, 0.1)",
        "point o on ground at (0.01, 0.1)",
    );
    let c = cellc::compile_str("line.cell", &moved);
    cellc::stamp::stamp(c.module.as_ref().unwrap(), "Arm").unwrap_or_else(|e| panic!("{e}"));
}
