//! A bounded, deterministic fuzzing run in the test suite: a fixed seed and a fixed number of
//! inputs (mutated seed models and grammar-generated ones) through parse → check → stamp →
//! a few RK4 steps → emit, and the emitted C of a sample compiled with gcc and the emitted
//! Rust type-checked against the runtime. Any panic, non-finite stamped matrix, or emitted
//! code that does not compile is a failure, printed with its input. The long run is
//! `cargo run --release -p cellarray-fuzz -- ITERATIONS SEED` (README).

use std::path::PathBuf;

#[test]
fn a_bounded_campaign_finds_nothing() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let have_gcc = std::process::Command::new("gcc")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(have_gcc, "gcc is needed to compile the emitted C");
    let r = cellarray_fuzz::campaign(cellarray_fuzz::Config {
        seed: 19,
        iterations: 600,
        compile_c: 6,
        compile_rust: 3,
        work: root.join("target/fuzz-test"),
        root: root.clone(),
        progress: None,
    });
    for f in &r.findings {
        eprintln!("finding: {}\n--- input ---\n{}\n---", f.what, f.input);
    }
    assert!(
        r.findings.is_empty(),
        "{} finding(s), see above",
        r.findings.len()
    );
    // the run reached every stage (not a run of inputs that all fail to parse)
    assert!(r.compiled >= 60, "{r:?}");
    assert!(r.stamped >= 60, "{r:?}");
    assert_eq!(r.c_compiled, 6, "{r:?}");
    assert_eq!(r.rust_checked, 3, "{r:?}");
}

#[test]
fn the_generator_is_deterministic_and_mutations_change_the_text() {
    let mut a = cellarray_fuzz::Rng::new(5);
    let mut b = cellarray_fuzz::Rng::new(5);
    assert_eq!(
        cellarray_fuzz::generate(&mut a),
        cellarray_fuzz::generate(&mut b)
    );
    let seed = "cell S { param k = 1; force = k*(xR - xL); }\n";
    let changed = (0..20)
        .filter(|_| cellarray_fuzz::mutate(&mut a, seed) != seed)
        .count();
    assert!(changed >= 15, "{changed} of 20 mutations changed the text");
}

#[test]
fn a_generated_model_usually_compiles() {
    // the grammar-aware generator must mostly produce models that pass the checks, or the
    // later stages would be starved
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut rng = cellarray_fuzz::Rng::new(7);
    let ok = (0..100)
        .filter(|_| {
            let text = cellarray_fuzz::generate(&mut rng);
            cellarray_fuzz::run_one(&text, &dir).is_ok_and(|o| o.compiled)
        })
        .count();
    assert!(ok >= 30, "{ok} of 100 generated models compiled");
}
