// A `steady` state whose equation has no root (w² + 1 = 0): found only when stamped,
// reported at the state's declaration like any other model error.
cellarray::cellarray!(
    source = r#"
cell Never { state w = 1.0 steady; force = xR - xL + w; der(w) = w*w + 1; }
array A { cell = Never; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
"#,
    model = "A"
);

fn main() {
    let _ = A::new();
}
