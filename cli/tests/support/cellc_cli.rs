//! Running the `cellc` binary from the CLI tests: in the repository root, with its output
//! captured. A test file of the `cellc-cli` package includes it with
//! `#[path = "support/cellc_cli.rs"] mod cellc_cli;`.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly
#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (relative paths in the tests start here).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Run `cellc` with `args` in the repository root.
pub fn cellc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run cellc")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fresh scratch directory for one test (`prefix` keeps test files apart).
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cellc_{prefix}_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// Write `body` to `dir/name` and give its path as text.
pub fn write(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).expect("write");
    p.display().to_string()
}
