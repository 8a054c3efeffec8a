//! Where every command's output goes: one writer for all of them. A regular file (or a new
//! one) is replaced whole through `NAME.partial`; a device, a named pipe and `/dev/stdout`
//! are written in place; a symlink's target is written and the link kept; no folder is
//! made on the way to an output. Device nodes are made in a scratch folder with `mknod`
//! (the tests run as root), so a regression replaces a scratch node, not `/dev/null`.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly
#![cfg(unix)]

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Command;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text};

fn scratch(name: &str) -> PathBuf {
    cellc_cli::scratch("output", name)
}

/// A character device node `dir/name` with the numbers of `/dev/null` (1, 3) or
/// `/dev/full` (1, 7); `None` where the test may not make one (not root).
fn device(dir: &Path, name: &str, minor: u32) -> Option<PathBuf> {
    let p = dir.join(name);
    let made = Command::new("mknod")
        .arg(&p)
        .args(["c", "1", &minor.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    made.then_some(p)
}

/// A node like `/dev/null` to write to: one made here, else `/dev/null` itself.
fn null_node(dir: &Path) -> PathBuf {
    device(dir, "null", 3).unwrap_or_else(|| PathBuf::from("/dev/null"))
}

fn is_char_device(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_char_device())
}

const SIM: [&str; 8] = [
    "simulate",
    "examples/thesis6.cell",
    "--model",
    "Thesis6",
    "--t-end",
    "0.01",
    "--dt",
    "1e-3",
];

/// Every command that writes a file, with `{}` where its output path goes.
fn writers() -> Vec<Vec<&'static str>> {
    let sim = |flag| {
        let mut a = SIM.to_vec();
        a.extend([flag, "{}"]);
        a
    };
    let arms = |flag| {
        vec![
            "moment-arms",
            "examples/arm26.cell",
            "--model",
            "Arm26",
            "--coord",
            "phi",
            "--range",
            "60:80:10",
            "--degrees",
            flag,
            "{}",
        ]
    };
    let emit = |target| {
        vec![
            "emit",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--target",
            target,
            "--out",
            "{}",
        ]
    };
    vec![
        sim("--out"),
        sim("--plot"),
        sim("--final-state"),
        arms("--csv"),
        arms("--plot"),
        emit("rust"),
        emit("fmu"),
        vec![
            "draw",
            "--fingerprint",
            "[# | 3 | 1 ; 2 | 1 | #]",
            "--out",
            "{}",
        ],
        vec![
            "report",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--out",
            "{}",
        ],
    ]
}

fn with(args: &[&'static str], path: &Path) -> Vec<String> {
    let p = path.display().to_string();
    args.iter()
        .map(|a| if *a == "{}" { p.clone() } else { a.to_string() })
        .collect()
}

fn run(args: &[String]) -> std::process::Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    cellc(&a)
}

#[test]
fn a_device_is_written_in_place_and_stays_a_device() {
    let d = scratch("device");
    let null = null_node(&d);
    for w in writers() {
        let o = run(&with(&w, &null));
        assert!(o.status.success(), "{w:?}: {}", text(&o.stderr));
        assert!(is_char_device(&null), "{w:?} replaced the device node");
        assert!(
            !Path::new(&format!("{}.partial", null.display())).exists(),
            "{w:?} left a .partial next to the device"
        );
    }
}

#[test]
fn a_full_device_is_a_clear_error() {
    let d = scratch("full");
    let Some(full) = device(&d, "full", 7) else {
        return; // not root: /dev/full itself is not put at risk
    };
    for w in writers() {
        let o = run(&with(&w, &full));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{w:?}: {err}");
        assert!(err.contains("No space left on device"), "{w:?}: {err}");
        assert!(!err.contains("internal error"), "{w:?}: {err}");
        assert!(is_char_device(&full), "{w:?} replaced the device node");
    }
}

#[test]
fn a_symlink_is_kept_and_its_target_written() {
    let d = scratch("symlink");
    for (k, w) in writers().into_iter().enumerate() {
        let target = d.join(format!("target{k}"));
        std::fs::write(&target, "old").unwrap();
        let link = d.join(format!("link{k}"));
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let o = run(&with(&w, &link));
        assert!(o.status.success(), "{w:?}: {}", text(&o.stderr));
        let m = std::fs::symlink_metadata(&link).unwrap();
        assert!(m.file_type().is_symlink(), "{w:?} replaced the link");
        let body = std::fs::read(&target).unwrap();
        assert!(
            body.len() > 3 && body != b"old",
            "{w:?} did not write the target"
        );
    }
    // a link whose target does not exist yet: the target is made, the link kept
    let link = d.join("dangling");
    std::os::unix::fs::symlink(d.join("new.csv"), &link).unwrap();
    let o = run(&with(&writers()[0], &link));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(d.join("new.csv"))
        .unwrap()
        .starts_with("t,F_L,F_R"));
}

#[test]
fn a_named_pipe_is_written_to_its_reader() {
    let d = scratch("fifo");
    for (k, w) in writers().into_iter().enumerate() {
        let fifo = d.join(format!("pipe{k}"));
        let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        let at = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read(at).unwrap());
        let o = run(&with(&w, &fifo));
        assert!(o.status.success(), "{w:?}: {}", text(&o.stderr));
        let got = reader.join().unwrap();
        assert!(got.len() > 10, "{w:?}: the reader got {} bytes", got.len());
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "{w:?} replaced the pipe");
    }
}

/// `/dev/stdout` is a link to `/proc/self/fd/1`; a link made here the same way stands in
/// for it, so a regression replaces the scratch link, not the machine's `/dev/stdout`.
#[test]
fn standard_output_named_as_a_file_is_written_in_place() {
    let d = scratch("stdout");
    let link = d.join("stdout");
    std::os::unix::fs::symlink("/proc/self/fd/1", &link).unwrap();
    for out in [link.clone(), PathBuf::from("/dev/fd/1")] {
        let mut a = SIM.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        // stdout a pipe
        let o = cellc(&a);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert!(text(&o.stdout).starts_with("t,F_L,F_R\n0,"), "{out:?}");
        // stdout a regular file: written, not replaced
        let file = d.join("captured.txt");
        std::fs::write(&file, "before\n").unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_cellc"))
            .args(&a)
            .current_dir(cellc_cli::root())
            .stdout(
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(&file)
                    .unwrap(),
            )
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
        let got = std::fs::read_to_string(&file).unwrap();
        assert!(got.starts_with("before\nt,F_L,F_R\n0,"), "{out:?}: {got}");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
    }
}

#[test]
fn no_folder_is_made_on_the_way_to_an_output() {
    let d = scratch("folders");
    for w in writers() {
        let missing = d.join("missing/out");
        let o = run(&with(&w, &missing));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{w:?}: {err}");
        assert!(
            err.contains("does not exist") && err.contains("mkdir -p"),
            "{w:?}: {err}"
        );
        assert!(!d.join("missing").exists(), "{w:?} made a folder");
    }
    // an output that is a folder is made when its parent exists, and only then
    let c = d.join("gen");
    let o = cellc(&[
        "emit",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--target",
        "c",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(c.join("thesis6.h").is_file() || std::fs::read_dir(&c).unwrap().count() == 2);
    let deep = d.join("p/q");
    let o = cellc(&[
        "analyze",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--plot",
        deep.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(!d.join("p").exists());
}
