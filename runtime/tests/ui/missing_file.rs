// A model file that does not exist (paths are relative to the crate's Cargo.toml).
cellarray::cellarray!(file = "models/nowhere.cell", model = "Bench");

fn main() {
    let mut b = Bench::new();
    b.step_rk4(1e-3);
}
