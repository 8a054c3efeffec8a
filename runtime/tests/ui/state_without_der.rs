// A cell with a state but no `der` equation for it.
cellarray::cellarray!(
    source = r#"
cell Leaky { param k = 1.0; input theta; state w; force = k*(xR - xL) + w + theta; }
array A { cell = Leaky; mass = 1; fingerprint = [# | 3 ; 2 | #]; }
"#,
    model = "A"
);

fn main() {
    let _ = A::new();
}
