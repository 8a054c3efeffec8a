// A syntax error in an inline model: a missing `;`.
cellarray::cellarray!(
    source = r#"
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta }
array A { cell = Spring; mass = 1; fingerprint = [# | 3 ; 2 | #]; }
"#,
    model = "A"
);

fn main() {
    let mut a = A::new();
    a.step_rk4(1e-3);
}
