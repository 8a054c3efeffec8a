// The file compiles, but holds no model of the requested name.
cellarray::cellarray!(
    source = r#"
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array A { cell = Spring; mass = 1; fingerprint = [# | 3 ; 2 | #]; }
"#,
    model = "B"
);

fn main() {
    let _ = B::new();
}
