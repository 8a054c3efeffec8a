//! Standard output and error that cannot be written: a closed standard output ends the
//! command quietly (exit 0), a full device as standard output is an error (exit 1), and a
//! closed or full standard error never panics (the command ends with its own code).
#![cfg(unix)]

use std::process::{Command, ExitStatus, Stdio};
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{root, text};

const ARMS: [&str; 9] = [
    "moment-arms",
    "examples/arm26.cell",
    "--model",
    "Arm26",
    "--coord",
    "phi",
    "--range",
    "0:150:0.01",
    "--degrees",
];

fn arms() -> Vec<&'static str> {
    ARMS.to_vec()
}

fn bad_model() -> String {
    let d = cellc_cli::scratch("stdio", "bad");
    // many errors, so that stderr is written more than a pipe holds
    let body: String = (0..2000)
        .map(|i| format!("cell C{i} {{ force = ; }}\n"))
        .collect();
    cellc_cli::write(&d, "bad.cell", &body)
}

fn cellc() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cellc"));
    c.current_dir(root());
    c
}

/// Ended with one of the codes `ok` (not a panic's 2 or an abort's signal).
fn quiet(s: ExitStatus, ok: &[i32]) -> bool {
    s.code().is_some_and(|c| ok.contains(&c))
}

fn full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full")
}

#[test]
fn a_full_stderr_does_not_panic() {
    let bad = bad_model();
    let o = cellc()
        .args(["check", &bad])
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{:?}", o.status);
    // a failing run of another command too
    let o = cellc()
        .args(["simulate", "no/such.cell", "--model", "X", "--t-end", "1"])
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{:?}", o.status);
}

#[test]
fn a_closed_stderr_ends_the_command_quietly() {
    let bad = bad_model();
    let mut child = cellc()
        .args(["check", &bad])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // `2>&1 | head -c 0`: the pipe is closed before cellc writes to it
    drop(child.stderr.take());
    let s = child.wait().unwrap();
    assert!(quiet(s, &[1]), "{s:?}");
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    for args in [arms(), vec!["explain", "--list"], vec!["enumerate", "12"]] {
        let mut child = cellc()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // `| head -1`: read a line's worth, then close the pipe
        let mut out = child.stdout.take().unwrap();
        let mut some = [0u8; 20];
        std::io::Read::read_exact(&mut out, &mut some).unwrap();
        drop(out);
        let o = child.wait_with_output().unwrap();
        let err = text(&o.stderr);
        assert!(quiet(o.status, &[0]), "{args:?}: {:?} {err}", o.status);
        assert!(err.is_empty(), "{args:?}: not quiet: {err}");
    }
}

#[test]
fn a_full_stdout_is_an_error() {
    for args in [arms(), vec!["explain", "--list"], vec!["enumerate", "8"]] {
        let o = cellc()
            .args(&args)
            .stdout(full())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(!err.contains("internal error"), "{args:?}: {err}");
        assert_eq!(
            err.matches("No space left on device").count(),
            1,
            "{args:?}: said once: {err}"
        );
    }
}
