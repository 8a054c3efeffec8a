//! Embeds the thesis's 6-cell array (linear) and an array of cubic springs
//! (nonlinear) through `cellarray!`, with the runtime built without its default features,
//! and runs RK4 steps. Without the `implicit` feature a model's `step_trapezoid` is still
//! there and panics with a message naming the feature.

cellarray::cellarray!(file = "../thesis6.cell", model = "Thesis6");

cellarray::cellarray!(
    source = r#"
cell Cubic { param k = 1.0; param b = 0.5; input theta; force = k*(xR - xL) + (xR - xL)^3 + b*(vR - vL) + theta; }
array Stiff { cell = Cubic; mass = 1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }
"#,
    model = "Stiff"
);

use cellarray::Model;

fn main() {
    let mut m = Thesis6::new();
    for n in 1..=6 {
        m.set_input(&format!("theta[{n}]"), 1.0);
    }
    for _ in 0..2_000 {
        m.step_rk4(1e-4);
    }
    let (left, right) = (m.output("F_L"), m.output_F_R());
    println!("Thesis6 at t = {:.1} s: F_L = {left:.6} N, F_R = {right:.6} N", m.t);
    assert!(left > 0.0 && right < 0.0, "the array pulls its ends together");

    let mut s = Stiff::new();
    s.set_input("zR", 0.1);
    for _ in 0..1_000 {
        s.step_rk4(1e-3);
    }
    let force = s.output("F_L");
    println!(
        "Stiff at t = {:.1} s: {} states, F_L = {force:.6} N",
        s.t,
        s.n_states()
    );

    // the implicit step needs the runtime's `implicit` feature
    std::panic::set_hook(Box::new(|_| {}));
    let linear = std::panic::catch_unwind(move || m.step_trapezoid(1e-3));
    let nonlinear = std::panic::catch_unwind(move || s.step_trapezoid(1e-3));
    let _ = std::panic::take_hook();
    for (name, result) in [("Thesis6", linear), ("Stiff", nonlinear)] {
        let message = result
            .expect_err("step_trapezoid without `implicit` panics")
            .downcast::<String>()
            .map(|s| *s)
            .unwrap_or_default();
        assert!(message.contains("`implicit` feature"), "{message}");
        println!("{name}.step_trapezoid: {message}");
    }
}
