//! The bounded run of the fuzzer's CLI campaign (`cellarray_fuzz::cli_io`): random output
//! paths that are devices, pipes and symlinks, inputs that are devices and pipes, and
//! closed or full standard streams, against this package's `cellc`.
#![cfg(unix)]

use std::path::PathBuf;
use std::time::Duration;

#[test]
fn a_bounded_io_campaign_finds_nothing() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let findings = cellarray_fuzz::cli_io::io_campaign(&cellarray_fuzz::cli_io::IoConfig {
        cellc: PathBuf::from(env!("CARGO_BIN_EXE_cellc")),
        root: root.clone(),
        work: std::env::temp_dir().join(format!("cellc-fuzz-io-{}", std::process::id())),
        seed: 33,
        runs: 60,
        guard: Duration::from_secs(60),
    });
    for f in &findings {
        eprintln!("finding: {}\n  {}", f.what, f.input);
    }
    assert!(
        findings.is_empty(),
        "{} finding(s), see above",
        findings.len()
    );
}
