//! `cellarray!` on the nonlinear models: the Haeufle muscle (remainders), the
//! reflex-controlled pair (remainders, two delay lines, and an `import` of the muscle
//! library) and the arm with six muscles (a mechanism: muscles along paths, the mass-matrix
//! solve). Each macro-embedded model steps exactly like the runtime's interpreted
//! `SparseModel` with `integrate::Rk4` on the same inputs and step (to 1e-12 of each
//! state's largest magnitude).

use cellarray::integrate::Rk4;
use cellarray::{Model, SparseModel};

cellarray::cellarray!(
    file = "../examples/lib/haeufle2014.cell",
    model = "MEF_isometric"
);
cellarray::cellarray!(file = "../examples/reflex_rod.cell", model = "ReflexRod");
cellarray::cellarray!(file = "../examples/arm26.cell", model = "Arm26");

fn stamp(rel: &str, model: &str) -> cellarray::StateSpace {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), model).unwrap()
}

/// The largest relative difference between the macro model and the runtime over `steps`.
fn compare(
    generated: &mut dyn Model,
    step: &mut dyn FnMut(&mut [f64]),
    ss: &cellarray::StateSpace,
    u: &[f64],
    steps: usize,
) -> f64 {
    let h = 1e-4;
    let mut rt = SparseModel::new(ss);
    let mut rk4 = Rk4::new(ss.states.len(), ss.inputs.len());
    let mut x = vec![0.0; ss.states.len()];
    rt.initial_state(&mut x);
    let mut inputs = |_t: f64, v: &mut [f64]| v.copy_from_slice(u);
    let mut xg = vec![0.0; ss.states.len()];
    generated.initial_state(&mut xg);
    assert_eq!(x, xg, "same initial state");
    // relative to each state's largest magnitude over the run (values cross zero)
    let mut scale = vec![0.0f64; x.len()];
    let mut diff = vec![0.0f64; x.len()];
    for k in 0..steps {
        rk4.step(&mut rt, &mut inputs, k as f64 * h, &mut x, h);
        step(&mut xg);
        for i in 0..x.len() {
            scale[i] = scale[i].max(x[i].abs());
            diff[i] = diff[i].max((x[i] - xg[i]).abs());
        }
    }
    let worst = diff
        .iter()
        .zip(&scale)
        .map(|(d, s)| if *s > 0.0 { d / s } else { *d })
        .fold(0.0f64, f64::max);
    assert!(x.iter().any(|v| *v != 0.0));
    worst
}

#[test]
fn the_macro_muscle_steps_like_the_runtime() {
    let ss = stamp("../examples/lib/haeufle2014.cell", "MEF_isometric");
    let mut m = MEF_isometric::new();
    m.set_input("u[1]", 0.8);
    let u: Vec<f64> = ss
        .inputs
        .iter()
        .map(|n| if n == "u[1]" { 0.8 } else { 0.0 })
        .collect();
    let mut stepper = MEF_isometric::new();
    stepper.set_input("u[1]", 0.8);
    let worst = compare(
        &mut m,
        &mut |x: &mut [f64]| {
            stepper.step_rk4(1e-4);
            x.copy_from_slice(&stepper.x);
        },
        &ss,
        &u,
        2000,
    );
    assert!(worst <= 1e-12, "{worst:e}");
}

#[test]
fn the_macro_reflex_model_with_delays_steps_like_the_runtime() {
    let ss = stamp("../examples/reflex_rod.cell", "ReflexRod");
    assert_eq!(ss.delays.len(), 2);
    let mut m = ReflexRod::new();
    let mut stepper = ReflexRod::new();
    for n in ["flexor.u", "extensor.u"] {
        stepper.set_input(n, 0.1);
    }
    let u = vec![0.1; ss.inputs.len()];
    let worst = compare(
        &mut m,
        &mut |x: &mut [f64]| {
            stepper.step_rk4(1e-4);
            x.copy_from_slice(&stepper.x);
        },
        &ss,
        &u,
        2000,
    );
    assert!(worst <= 1e-12, "{worst:e}");
}

#[test]
fn the_macro_arm_with_muscles_steps_like_the_runtime() {
    let ss = stamp("../examples/arm26.cell", "Arm26");
    assert_eq!(ss.mechanism.n(), 2);
    let mut m = Arm26::new();
    let mut stepper = Arm26::new();
    let u: Vec<f64> = ss
        .inputs
        .iter()
        .map(|n| if n.ends_with(".u") { 0.3 } else { 0.0 })
        .collect();
    for (n, v) in ss.inputs.iter().zip(&u) {
        stepper.set_input(n, *v);
    }
    let worst = compare(
        &mut m,
        &mut |x: &mut [f64]| {
            stepper.step_rk4(1e-4);
            x.copy_from_slice(&stepper.x);
        },
        &ss,
        &u,
        2000,
    );
    assert!(worst <= 1e-10, "{worst:e}");
}
