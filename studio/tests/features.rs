//! A crate that depends on the studio with `default-features = false` gets the studies
//! alone: none of plotters, csv, nalgebra, rand (the `pictures` and `control` features'
//! dependencies, and the example's) nor the runtime's faer and rayon are in its normal
//! dependency tree (`cargo tree -e normal`). That it also builds so is
//! `cargo check -p cellarray-studio --no-default-features`.

use std::process::Command;

/// The crate names `cargo tree` lists for the studio with `features`.
fn tree(features: &[&str]) -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(&root)
        .args(["tree", "--offline", "--prefix", "none", "--edges", "normal"])
        .args(["-p", "cellarray-studio"])
        .args(features)
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "cargo tree {features:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect()
}

#[test]
fn without_default_features_the_heavy_dependencies_are_not_built() {
    let heavy = ["plotters", "csv", "nalgebra", "rand", "faer", "rayon"];
    let bare = tree(&["--no-default-features"]);
    assert!(bare.iter().any(|c| c == "cellc"), "{bare:?}");
    assert!(bare.iter().any(|c| c == "cellarray"), "{bare:?}");
    for h in heavy {
        assert!(!bare.iter().any(|c| c == h), "{h} in {bare:?}");
    }
    // each feature brings its own and not the other's
    let has = |list: &[String], name: &str| list.iter().any(|c| c == name);
    let pictures = tree(&["--no-default-features", "--features", "pictures"]);
    assert!(
        has(&pictures, "plotters") && has(&pictures, "csv"),
        "{pictures:?}"
    );
    for h in ["nalgebra", "rayon", "rand"] {
        assert!(!has(&pictures, h), "{h} in {pictures:?}");
    }
    let control = tree(&["--no-default-features", "--features", "control"]);
    assert!(
        has(&control, "nalgebra") && has(&control, "rayon"),
        "{control:?}"
    );
    for h in ["plotters", "csv", "rand"] {
        assert!(!has(&control, h), "{h} in {control:?}");
    }
    // the parallel sweep brings rayon and nothing heavier
    let parallel = tree(&["--no-default-features", "--features", "parallel"]);
    assert!(has(&parallel, "rayon"), "{parallel:?}");
    for h in ["plotters", "csv", "nalgebra", "rand", "faer"] {
        assert!(!has(&parallel, h), "{h} in {parallel:?}");
    }
}
