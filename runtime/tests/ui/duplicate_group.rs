// Two control groups of the same name.
cellarray::cellarray!(
    source = r#"
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array A {
    cell = Spring; mass = 1;
    fingerprint = [# | 3 | 1 ; 2 | 1 | #];
    group g = [1, 2];
    group g = [3];
}
"#,
    model = "A"
);

fn main() {
    let mut a = A::new();
    a.set_input("g", 1.0);
}
