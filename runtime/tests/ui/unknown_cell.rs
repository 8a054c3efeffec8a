// An array whose cell type does not exist.
cellarray::cellarray!(
    source = r#"
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array A { cell = Sprung; mass = 1; fingerprint = [# | 3 ; 2 | #]; }
"#,
    model = "A"
);

fn main() {
    let mut a = A::new();
    a.set_input("theta[1]", 1.0);
}
