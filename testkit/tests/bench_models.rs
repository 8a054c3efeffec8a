//! The benchmark model kept as a file (runtime/benches/models/big1000.cell: what the Python
//! overhead script and the macro bench load) is the model the benchmarks generate
//! (`bench_model::stamped(1000)`): the same stamped equations.

#[test]
fn the_1000_cell_file_is_the_generated_benchmark_model() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../runtime/benches/models/big1000.cell"
    );
    let c = cellc::compile_file(std::path::Path::new(path));
    assert!(!c.has_errors(), "{}", c.render(false));
    let from_file =
        cellc::stamp::stamp(c.module.as_ref().expect("compiles"), "Big").expect("stamps");
    let generated = testkit::bench_model::stamped(1000);
    assert_eq!(from_file.states.len(), 1198);
    assert_eq!(format!("{from_file:?}"), format!("{generated:?}"));
}
