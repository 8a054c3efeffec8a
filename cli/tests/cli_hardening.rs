//! The edges an outside test found in the CLI: devices and directories as input, caps on
//! what is read, flags given twice or out of range, the same rules for `table()` data as
//! for `cellc mc`, no folder made on the way to an output, runs that would not end
//! refused up front, and failed runs that leave neither a truncated file under the name
//! asked for nor a destroyed old one. Each is exit 1 with a message that says what to do.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, root, text, write};

fn scratch(name: &str) -> PathBuf {
    cellc_cli::scratch("hard", name)
}

/// `cellc args` with a hang guard (killed after `secs`: a guard, not a timing assertion).
fn guarded(args: &[&str], secs: u64) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(args)
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run cellc");
    let start = std::time::Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            panic!("cellc {args:?} still running after {secs} s: hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn fails(args: &[&str], needles: &[&str]) -> String {
    let o = guarded(args, 120);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: stderr: {err}");
    assert!(!err.contains("internal error"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    err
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

fn sim(extra: &[&str]) -> Vec<String> {
    SIM.iter().chain(extra).map(|s| s.to_string()).collect()
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[cfg(unix)]
#[test]
fn devices_and_directories_are_refused_pipes_still_read() {
    fails(&["check", "/dev/zero"], &["/dev/zero", "it is a device"]);
    fails(&["check", "examples"], &["it is a directory"]);
    let a = sim(&["--all-inputs", "table(/dev/zero)"]);
    fails(&refs(&a), &["cannot read `/dev/zero`", "it is a device"]);
    fails(
        &["mc", "/dev/zero", "--world", "a", "--action", "b"],
        &["it is a device"],
    );
    // standard input through a pipe is still read
    let model = std::fs::read(root().join("examples/thesis6.cell")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(["check", "/dev/stdin"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::io::Write::write_all(&mut child.stdin.take().unwrap(), &model).unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    assert!(
        text(&o.stdout).contains("Thesis6: 6 cells"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn every_zero_is_refused() {
    fails(&refs(&sim(&["--every", "0"])), &["--every 0 keeps no step"]);
}

#[test]
fn an_input_given_twice_is_an_error_like_a_param_given_twice() {
    let a = sim(&["--input", "zR=1", "--input", "zR=2"]);
    fails(&refs(&a), &["`zR` is driven twice"]);
    let a = [
        "linearize",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--input",
        "zR=1",
        "--input",
        "zR=2",
    ];
    fails(&a, &["`zR` is set twice"]);
}

#[test]
fn table_data_follows_the_rules_of_mc() {
    let d = scratch("table");
    for (name, body, needle) in [
        (
            "ragged.csv",
            "t,u\n0,1\n1,2,3\n",
            "line 3: 3 fields, but the first line has 2",
        ),
        (
            "nan.csv",
            "t,u\n0,1\n1,NaN\n",
            "line 3: `NaN` is not a finite number",
        ),
        (
            "inf.csv",
            "t,u\n0,1\ninf,2\n",
            "line 3: `inf` is not a finite number",
        ),
    ] {
        let f = write(&d, name, body);
        let a = sim(&["--all-inputs", &format!("table({f})")]);
        fails(&refs(&a), &[needle]);
        // mc refuses the same files
        fails(&["mc", &f, "--world", "t", "--action", "u"], &[name]);
    }
}

#[test]
fn no_folder_is_made_on_the_way_to_an_output_and_an_output_folder_is_said() {
    let d = scratch("folders");
    let one = d.join("a/out.csv").display().to_string();
    fails(
        &refs(&sim(&["--out", &one])),
        &["folder", "does not exist", "mkdir -p"],
    );
    assert!(!d.join("a").exists(), "no folder made");
    let deep = d.join("x/y/gen.rs").display().to_string();
    fails(
        &[
            "emit",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--target",
            "rust",
            "--out",
            &deep,
        ],
        &["does not exist"],
    );
    let deep = d.join("p/q").display().to_string();
    fails(
        &[
            "analyze",
            "examples/thesis6.cell",
            "--model",
            "Thesis6",
            "--plot",
            &deep,
        ],
        &["does not exist"],
    );
    // the folder of plots itself is made when its parent exists, and said
    let dir = d.join("p").display().to_string();
    let o = cellc(&[
        "analyze",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--plot",
        &dir,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("note: created folder"),
        "{}",
        text(&o.stderr)
    );
    assert!(d.join("p/variance.svg").is_file());
}

#[test]
fn a_listing_that_cannot_finish_says_so_up_front() {
    let err = fails(
        &["enumerate", "40", "--unique", "--count"],
        &["--allow-long", "years"],
    );
    assert!(err.contains("fingerprints with 40 cells"), "{err}");
    fails(&["enumerate", "24"], &["--allow-long", "--shard"]);
    // the count alone is instant and stays allowed
    let o = cellc(&["enumerate", "40", "--count"]);
    assert!(o.status.success());
}

#[test]
fn a_failed_run_keeps_the_old_file_and_the_partial_results_apart() {
    let d = scratch("partial");
    let out = d.join("run.csv");
    std::fs::write(&out, "the old results\n").unwrap();
    let shown = out.display().to_string();
    // rk4 with a step far too large diverges part way
    let a = [
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "100",
        "--dt",
        "0.5",
        "--all-inputs",
        "step(0, 1)",
        "--out",
        &shown,
    ];
    let err = fails(
        &a,
        &[
            "diverged",
            "the partial results are in",
            "run.csv.partial",
            "is unchanged",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "the old results\n",
        "{err}"
    );
    let partial = std::fs::read_to_string(d.join("run.csv.partial")).unwrap();
    assert!(partial.starts_with("t,F_L,F_R\n0,"), "{partial}");
    // a run that succeeds replaces the file whole
    let a = sim(&["--out", &shown]);
    let o = cellc(&refs(&a));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let new = std::fs::read_to_string(&out).unwrap();
    assert!(new.starts_with("t,F_L,F_R\n"), "{new}");
}

/// Ctrl-C in the middle of a run: the file asked for keeps its old contents, the partial
/// results stay under the `.partial` name, and the run says where (exit 130).
#[test]
fn an_interrupted_run_says_where_its_partial_results_are() {
    let dir = std::env::temp_dir().join(format!("cellc_interrupt_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("run.csv");
    std::fs::write(&out, "old\n").unwrap();
    let partial = dir.join("run.csv.partial");
    let child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args([
            "simulate",
            "examples/arm26.cell",
            "--model",
            "Arm26",
            "--t-end",
            "1000",
        ])
        .args([
            "--method",
            "rk4",
            "--dt",
            "1e-4",
            "--all-inputs",
            "const(0.2)",
            "--out",
        ])
        .arg(&out)
        .current_dir(root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run cellc");
    // wait (generously) until the run is writing, then interrupt it
    let mut waited = Duration::ZERO;
    while !partial.exists() && waited < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(50));
        waited += Duration::from_millis(50);
    }
    assert!(partial.exists(), "the run never started writing");
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let done = child.wait_with_output().unwrap();
    let err = text(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(
        err.contains(&format!(
            "interrupted: the partial results are in {}; {} is unchanged",
            partial.display(),
            out.display()
        )),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old\n");
    let _ = std::fs::remove_dir_all(&dir);
}
