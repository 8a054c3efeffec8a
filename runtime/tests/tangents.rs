//! The symbolic tangent of a `SparseModel` (`prepare_tangents`, `tangent_derivatives`,
//! `tangent_outputs`: ∂f/∂x·s + ∂f/∂p_j and ∂g/∂x·s + ∂g/∂p_j from the tapes' symbolic
//! Jacobians, and `prepared_derivatives`/`outputs`, f and g from the same evaluation) against central differences of the model's own `derivatives` and `outputs`, at
//! seeded random points, directions and params, on models where tunable params enter
//! everywhere they can: a linear array's stiffness and damping, a tunable inner mass and a
//! cubic spring (examples/tunable.cell), the Haeufle muscle's Fmax and lCEopt
//! (studio/tests/models/fit_muscle.cell: powers, exponentials, `if`s), a model whose
//! tunable params are masses, and two mechanisms: a pendulum on a tunable spring and damper,
//! and a two-link arm with a nonlinear muscle along a path over a wrapping via point (the
//! kinematic nodes, their forces' generalized forces and the mass-matrix solve). (Models with
//! delay lines: their sensitivities against whole runs in studio/tests/fit.rs.)
#![allow(clippy::disallowed_methods)] // a test reads its fixtures directly

use std::path::{Path, PathBuf};

use cellarray::sparse_model::Direction;
use cellarray::{Model, SparseModel, StateSpace};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stamp_file(path: &Path, name: &str) -> StateSpace {
    let c = cellc::compile_file(path);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), name).unwrap()
}

fn stamp_str(text: &str, name: &str) -> StateSpace {
    let c = cellc::compile_str("<test>", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), name).unwrap()
}

/// splitmix64 in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 1.0
    }
}

/// The largest difference between `a` and `b` relative to the largest `|b|` (or 1e-12).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-12_f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Check the tangents of `ss` at `trials` random points; returns the worst relative error.
/// Along states `s` and param `param`, no delay lines.
fn dir(s: &[f64], param: Option<usize>) -> Direction<'_> {
    Direction {
        states: s,
        param,
        delayed: &[],
    }
}

fn check(ss: &StateSpace, seed: u64, trials: usize) -> f64 {
    let mut m = SparseModel::new(ss);
    let (n, nu, ny, np) = (m.n_states(), m.n_inputs(), m.n_outputs(), m.params().len());
    assert!(np > 0, "{}: no tunable params to check", ss.model);
    let mut rng = Rng(seed);
    let mut x0 = vec![0.0; n];
    m.initial_state(&mut x0);
    let defaults = m.params().to_vec();
    let mut worst = 0.0_f64;
    for _ in 0..trials {
        let p: Vec<f64> = defaults
            .iter()
            .map(|d| d * (1.0 + 0.1 * rng.next()))
            .collect();
        for (i, v) in p.iter().enumerate() {
            m.set_param_index(i, *v);
        }
        let x: Vec<f64> = x0
            .iter()
            .map(|v| v + 0.01 * v.abs().max(1e-3) * rng.next())
            .collect();
        let u: Vec<f64> = (0..nu).map(|_| 0.5 + 0.5 * rng.next()).collect();
        let s: Vec<f64> = x.iter().map(|v| v.abs().max(1e-3) * rng.next()).collect();
        let t = 0.1 + 0.05 * rng.next();
        m.prepare_tangents(t, &x, &u);
        // f and g at the prepared point are the model's own
        let (mut f, mut g, mut f0, mut g0) =
            (vec![0.0; n], vec![0.0; ny], vec![0.0; n], vec![0.0; ny]);
        m.prepared_derivatives(&mut f);
        m.prepared_outputs(&x, &u, &mut g);
        m.derivatives(t, &x, &u, &mut f0);
        m.outputs(t, &x, &u, &mut g0);
        assert!(
            rel(&f, &f0) < 1e-13 && rel(&g, &g0) < 1e-13,
            "{}: f {f:?} / {f0:?}",
            ss.model
        );
        let (mut dx_s, mut dy_s) = (vec![0.0; n], vec![0.0; ny]);
        m.tangent_derivatives(dir(&s, None), &mut dx_s);
        m.tangent_outputs(dir(&s, None), &mut dy_s);
        let zero = vec![0.0; n];
        for (j, &pj) in p.iter().enumerate() {
            let (mut dx_p, mut dy_p) = (vec![0.0; n], vec![0.0; ny]);
            m.tangent_derivatives(dir(&zero, Some(j)), &mut dx_p);
            m.tangent_outputs(dir(&zero, Some(j)), &mut dy_p);
            // the combined direction is the sum (the tangent is linear in it)
            let (mut dx_b, mut dy_b) = (vec![0.0; n], vec![0.0; ny]);
            m.tangent_derivatives(dir(&s, Some(j)), &mut dx_b);
            m.tangent_outputs(dir(&s, Some(j)), &mut dy_b);
            let sum = |a: &[f64], b: &[f64]| -> Vec<f64> {
                a.iter().zip(b).map(|(a, b)| a + b).collect()
            };
            assert!(rel(&dx_b, &sum(&dx_s, &dx_p)) < 1e-12);
            assert!(rel(&dy_b, &sum(&dy_s, &dy_p)) < 1e-12);
            // central differences along (s, p_j e_j), Richardson-extrapolated (O(h⁴))
            let mut central = |h: f64| -> (Vec<f64>, Vec<f64>) {
                let (mut fp, mut fm, mut gp, mut gm) =
                    (vec![0.0; n], vec![0.0; n], vec![0.0; ny], vec![0.0; ny]);
                for (sign, f, g) in [(1.0, &mut fp, &mut gp), (-1.0, &mut fm, &mut gm)] {
                    let xh: Vec<f64> = x.iter().zip(&s).map(|(x, s)| x + sign * h * s).collect();
                    m.set_param_index(j, pj * (1.0 + sign * h));
                    m.derivatives(t, &xh, &u, f);
                    m.outputs(t, &xh, &u, g);
                }
                m.set_param_index(j, pj);
                let d = |a: &[f64], b: &[f64]| -> Vec<f64> {
                    a.iter().zip(b).map(|(a, b)| (a - b) / (2.0 * h)).collect()
                };
                (d(&fp, &fm), d(&gp, &gm))
            };
            let (h, half) = (central(1e-4), central(5e-5));
            let richardson = |a: &[f64], b: &[f64]| -> Vec<f64> {
                a.iter().zip(b).map(|(a, b)| (4.0 * b - a) / 3.0).collect()
            };
            let (fd_x, fd_y) = (richardson(&h.0, &half.0), richardson(&h.1, &half.1));
            let expect_x: Vec<f64> = dx_s.iter().zip(&dx_p).map(|(a, b)| a + pj * b).collect();
            let expect_y: Vec<f64> = dy_s.iter().zip(&dy_p).map(|(a, b)| a + pj * b).collect();
            worst = worst.max(rel(&expect_x, &fd_x)).max(rel(&expect_y, &fd_y));
            // the param's own column is not zero everywhere (the check would be empty)
            assert!(
                dx_p.iter().chain(&dy_p).any(|v| *v != 0.0),
                "{}: ∂/∂{} is identically zero",
                ss.model,
                m.param_names()[j]
            );
        }
    }
    worst
}

/// Two links, a muscle with a state along a path over a wrapping via point, a damper on the
/// elbow; outputs: the hand's x, the elbow angle and the muscle's force.
const TWO_LINK: &str =
    "cell Muscle { param k = 300.0; param c = 2.0; param f = 20.0; input a; state w = 0.1;
    force = k*(xR - xL) + c*(vR - vL)*(1 + w^2) + f*a*w;
    der(w) = 20*(a - w) + 0.5*tanh(vR - vL); }
cell Rot { param k = 1.0; param c = 0.1; input u; force = k*(xR - xL) + c*(vR - vL) + u; }
system TwoLink {
    tunable param k = 300.0;
    tunable param f = 20.0;
    tunable param d = 0.3;
    gravity = 9.80665;
    coord psi = 0.6;
    coord phi = 0.9 limits [0, 2.5];
    link upper revolute psi { length = 0.3; com = 0.15; mass = 2.0; inertia = 0.02; }
    link fore revolute phi on upper { length = 0.25; com = 0.12; mass = 1.2; inertia = 0.012; }
    point hand on fore at (0, -0.25);
    point o on ground at (0.02, 0.05);
    point v on upper at (0.03, -0.25);
    point i on fore at (0.02, -0.05);
    path mus = o, v wraps fore, i;
    element muscle = Muscle(k = k, f = f) along mus ref 0.3;
    element damp = Rot(k = 0.5, c = d) along phi;
    output hand_x = x(hand);
    output phi = phi;
    output F = muscle.force;
}
";

#[test]
fn the_symbolic_tangent_equals_central_differences_of_the_model() {
    let tunable = root().join("examples/tunable.cell");
    let muscle = root().join("studio/tests/models/fit_muscle.cell");
    let cases = [
        ("Tuned", stamp_file(&tunable, "Tuned")),
        ("TunedBench", stamp_file(&tunable, "TunedBench")),
        ("MEF_fit", stamp_file(&muscle, "MEF_fit")),
        (
            "Masses",
            stamp_str(
                "cell S { param k = 1.0; param c = 0.2; input u;
                    force = k*(xR - xL) + c*(vR - vL) + u; }
                 array Masses { tunable param m = 0.02; tunable param k = 40.0;
                    cell = S(k = k); mass = m; mass 2 = 3*m^2 + 0.01;
                    connect 1: 1 -> 2; connect 2: 2 -> 3; connect 3: 3 -> 4;
                    connect 4: 1 -> 3; connect 5: 2 -> 4; group all = [1..5]; }",
                "Masses",
            ),
        ),
        (
            "Pendulum",
            stamp_file(
                &root().join("studio/tests/models/pendulum.cell"),
                "Pendulum",
            ),
        ),
        ("TwoLink", stamp_str(TWO_LINK, "TwoLink")),
    ];
    for (seed, (name, ss)) in cases.iter().enumerate() {
        let worst = check(ss, 17 + seed as u64, 8);
        println!("{name}: worst relative difference {worst:.1e}");
        assert!(worst < 1e-6, "{name}: {worst:e}");
    }
}
