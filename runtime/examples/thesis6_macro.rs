//! The thesis's 6-cell damped Hill array embedded with `cellarray!` at compile time,
//! simulated isometrically (both ends fixed) under a step of every cell's force command.
//!
//! `cargo run -p cellarray --example thesis6_macro`

cellarray::cellarray!(file = "../examples/thesis6.cell", model = "Thesis6");

fn main() {
    let mut m = Thesis6::new();
    let h = 1e-4;
    for k in 0..50_000 {
        if k == 5_000 {
            // at t = 0.5 s every cell's command steps to 1 N
            for n in 1..=6 {
                m.set_input(&format!("theta[{n}]"), 1.0);
            }
        }
        m.step_rk4(h);
    }
    let (left, right) = (m.output("F_L"), m.output_F_R());
    println!("t = {:.1} s: F_L = {left:.6} N, F_R = {right:.6} N", m.t);
    assert!(
        left > 0.0 && right < 0.0,
        "the array pulls its ends together"
    );
}
