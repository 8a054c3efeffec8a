// A fingerprint whose second layer takes a cell that the first does not send.
cellarray::cellarray!(
    source = r#"
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array A { cell = Spring; mass = 1; fingerprint = [# | 7 | 1 ; 2 | 1 | #]; }
"#,
    model = "A"
);

fn main() {
    let _ = A::new();
}
