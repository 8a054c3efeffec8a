//! The augmented model of a fit's sensitivities allocates nothing once built: `derivatives`,
//! `outputs` and `accept` (which records the delay lines' tangents) of `Sensitivities` on
//! Arm26 (a mechanism, six Haeufle muscles, six delay lines) by its reflex gain and delay,
//! measured by the counting allocator (testkit/src/alloc.rs) over 1,000 steps' worth of calls.

use cellarray::{Model, SparseModel};
use cellarray_studio::control::fit_sensitivity::Sensitivities;

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;

#[test]
fn the_sensitivities_allocate_nothing_per_step() {
    testkit::alloc::assert_counting();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/arm26.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    let mut model = SparseModel::new(&ss);
    let params: Vec<usize> = ["kp", "delta"]
        .iter()
        .map(|p| model.param_names().iter().position(|n| n == p).unwrap())
        .collect();
    model.set_param_index(params[0], 1.0);
    let mut aug = Sensitivities::new(&mut model, params);
    let (n, m) = (aug.n_states(), aug.n_outputs());
    let mut x = vec![0.0; n];
    aug.initial_state(&mut x);
    let u = vec![0.05; aug.n_inputs()];
    let (mut dx, mut y) = (vec![0.0; n], vec![0.0; m]);
    let dt = 1e-4;
    let count = testkit::alloc::allocations(|| {
        for k in 0..1000 {
            let t = k as f64 * dt;
            aug.accept(t, &x, &u);
            aug.derivatives(t, &x, &u, &mut dx);
            aug.outputs(t, &x, &u, &mut y);
            for (xi, d) in x.iter_mut().zip(&dx) {
                *xi += dt * d;
            }
        }
    });
    assert_eq!(
        count, 0,
        "the sensitivities allocated {count} times in 1,000 steps"
    );
    assert!(x.iter().all(|v| v.is_finite()));
    // the sensitivities moved: every command below the muscles' lengths, so the stretch
    // reflex acts (through its delay lines) and the states depend on kp and delta
    let s = &x[ss.states.len()..];
    assert!(s.iter().any(|v| *v != 0.0), "no sensitivity moved");
}
