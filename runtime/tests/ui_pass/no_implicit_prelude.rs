// The expansion names everything by absolute paths: it compiles without the prelude.
#![no_implicit_prelude]

::cellarray::cellarray!(
    source = r#"
cell DampedHill {
    param kpe = 20.0; param kse = 386.52; param kae = 1000.0; param bde = 500.0;
    input theta; state w = 0.0; let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
}
cell Stiff { param k = 2.0; input u; force = k*(xR - xL) + 3*(xR - xL)^3 + max(u, 0); }
array Thesis6 {
    cell = DampedHill; mass = 0.01583;
    fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #];
    group g1 = [1, 2];
    group g2 = [3..6];
}
"#,
    model = "Thesis6"
);

fn main() {
    let mut m = Thesis6::new();
    m.set_input("g1", 11.1);
    m.set_g2(11.1);
    m.step_rk4(1e-4);
    m.step_trapezoid(1e-4);
    let f = m.output("F_L") + m.output_F_R();
    ::std::assert!(f.is_finite());
}
