//! Every file cellc reads goes through the one opener: a device is refused before it is
//! read (`/dev/zero` once read until memory ran out), standard input is capped, a named
//! pipe nobody writes to is an error instead of a hang, one with a writer is read, and
//! `import "/dev/stdin"` reads a piped standard input.
#![cfg(unix)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{root, text, write};

/// `cellc args` with `stdin` fed (when given), killed after 60 s (a hang guard, not a
/// timing assertion).
fn guarded(args: &[&str], stdin: Option<&str>) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(args)
        .current_dir(root())
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run cellc");
    if let Some(body) = stdin {
        let mut pipe = child.stdin.take().unwrap();
        pipe.write_all(body.as_bytes()).unwrap();
    }
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("cellc {args:?} still running after 60 s: hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn refused(args: &[&str], needle: &str) {
    let o = guarded(args, None);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
}

#[test]
fn devices_are_refused_before_they_are_read() {
    let d = cellc_cli::scratch("input", "devices");
    let out = d.join("x.svg").display().to_string();
    let plots = d.join("plots").display().to_string();
    let device = "it is a device, not a file";
    refused(&["draw", "--list", "/dev/zero", "--out", &out], device);
    refused(
        &[
            "linearize",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--at",
            "/dev/zero",
        ],
        device,
    );
    refused(
        &["enumerate", "3", "--analyze", "--cells", "/dev/zero"],
        device,
    );
    refused(&["plot-design", "/dev/zero", "--plot", &plots], device);
    refused(
        &[
            "simulate",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--t-end",
            "0.01",
            "--init",
            "/dev/zero",
        ],
        device,
    );
    refused(&["check", "/dev/zero"], device);
}

fn fifo(dir: &Path, name: &str) -> String {
    let p = dir.join(name);
    assert!(Command::new("mkfifo").arg(&p).status().unwrap().success());
    p.display().to_string()
}

const MODEL: &str = "cell S { input theta; force = xR - xL + theta; }\n\
                     array A { cell = S; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n";

#[test]
fn a_named_pipe_without_a_writer_is_an_error_not_a_hang() {
    let d = cellc_cli::scratch("input", "fifo");
    let f = fifo(&d, "model.cell");
    refused(&["check", &f], "nothing was written to it");
    let main = write(&d, "main.cell", &format!("import \"{f}\";\n"));
    refused(&["check", &main], "cannot import");
}

#[test]
fn a_named_pipe_with_a_writer_is_read() {
    let d = cellc_cli::scratch("input", "fifo_writer");
    let f = fifo(&d, "model.cell");
    let at = f.clone();
    let writer = std::thread::spawn(move || {
        // opening for writing waits for cellc to open the pipe
        let mut w = std::fs::OpenOptions::new().write(true).open(at).unwrap();
        w.write_all(MODEL.as_bytes()).unwrap();
    });
    let o = guarded(&["check", &f], None);
    writer.join().unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
fn an_import_of_dev_stdin_reads_the_pipe() {
    let d = cellc_cli::scratch("input", "stdin");
    let main = write(
        &d,
        "main.cell",
        "import \"/dev/stdin\";\narray B { cell = S; mass = 1; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; }\n",
    );
    let o = guarded(&["check", &main], Some(MODEL));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("No such file"), "{err}");
}

#[test]
fn standard_input_is_capped() {
    // 65 MiB of fingerprint-list lines on stdin: over the 64 MiB a list may have
    let d = cellc_cli::scratch("input", "cap");
    let out = d.join("x.svg").display().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(["draw", "--list", "-", "--out", &out])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        let chunk = vec![b'\n'; 1 << 20];
        for _ in 0..65 {
            if pipe.write_all(&chunk).is_err() {
                break; // cellc stopped reading: refused
            }
        }
    });
    let o = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("longer than 64 MiB"), "{err}");
}
