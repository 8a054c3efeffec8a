//! An embedding crate (`examples/embed`: the runtime with `default-features = false` and
//! the `macros` feature) builds without faer or rayon (`cargo tree -e normal,no-proc-macro`)
//! and without zip anywhere, the macro's compiler included (`cargo tree -e normal`), and
//! runs RK4 steps of an embedded model. The crate resolves with the workspace's
//! `Cargo.lock` (copied next to it) and builds in `target/embed-test`.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn cargo(args: &[&str]) -> String {
    let root = root();
    let manifest = root.join("examples/embed/Cargo.toml");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(args)
        .arg("--manifest-path")
        .arg(&manifest)
        .arg("--offline")
        .env("CARGO_TARGET_DIR", root.join("target/embed-test"))
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "cargo {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The crate names in a `cargo tree --prefix none` listing.
fn crates(tree: &str) -> Vec<&str> {
    tree.lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect()
}

#[test]
fn embedding_crate_needs_only_what_it_uses() {
    let root = root();
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap();
    let copy = root.join("examples/embed/Cargo.lock");
    if std::fs::read_to_string(&copy).ok().as_deref() != Some(lock.as_str()) {
        std::fs::write(&copy, lock).unwrap();
    }
    let tree = ["tree", "--prefix", "none", "--edges"];
    let runtime = cargo(&[&tree[..], &["normal,no-proc-macro"]].concat());
    let runtime = crates(&runtime);
    assert!(runtime.contains(&"cellarray"), "{runtime:?}");
    for heavy in ["faer", "rayon"] {
        assert!(!runtime.contains(&heavy), "{heavy} in {runtime:?}");
    }
    let build = cargo(&[&tree[..], &["normal"]].concat());
    let build = crates(&build);
    assert!(build.contains(&"cellc"), "the macro's compiler: {build:?}");
    assert!(!build.contains(&"zip"), "zip in {build:?}");

    let run = cargo(&["run", "--quiet"]);
    assert!(run.contains("Thesis6 at t = 0.2 s"), "{run}");
    assert!(run.contains("Thesis6.step_trapezoid: "), "{run}");
    assert!(run.contains("Stiff.step_trapezoid: "), "{run}");
}
