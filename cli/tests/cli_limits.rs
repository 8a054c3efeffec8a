//! The limits the CLI sets on a model's size: `--max-cells` and `CELLC_MAX_CELLS` over the
//! library's expansion limit (E0130), with the CLI's own hint, and a model of 10^11 cells
//! refused within a fraction of the memory its expansion would take.

use std::process::Command;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{root, text, write};

/// Macro-cells nested `wide` × `deep` (`A{deep}` stands for `wide^deep` cells).
fn nested(wide: usize, deep: usize) -> String {
    let mask = format!("{:X}", (1u128 << wide) - 1);
    let mut s =
        String::from("cell C { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n");
    let mut prev = "C".to_string();
    for i in 1..=deep {
        s += &format!("array A{i} {{ cell = {prev}; mass = 1.0; fingerprint = [# | {mask} ; {wide} | #]; }}\n");
        if i < deep {
            s += &format!("system S{i} {{ node left port; node right port; element a = A{i} between left right; }}\n");
            s += &format!("cell M{i} = system S{i};\n");
            prev = format!("M{i}");
        }
    }
    s
}

fn run(args: &[&str], env: Option<&str>) -> (Option<i32>, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_cellc"));
    cmd.args(args)
        .current_dir(root())
        .env_remove("CELLC_MAX_CELLS");
    if let Some(v) = env {
        cmd.env("CELLC_MAX_CELLS", v);
    }
    let o = cmd.output().expect("run cellc");
    (o.status.code(), text(&o.stdout), text(&o.stderr))
}

#[test]
fn max_cells_and_its_environment_variable_set_the_limit() {
    let dir = cellc_cli::scratch("limits", "flag");
    let f = write(&dir, "n3.cell", &nested(10, 3)); // A3: 1000 cells
    let (code, _, err) = run(&["check", &f, "--max-cells", "999"], None);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(
            "error[E0130]: array `A3` expands to 1000 cells and masses, more than the limit of 999"
        ),
        "{err}"
    );
    assert!(err.contains("n3.cell:8:12"), "{err}");
    assert!(err.contains("hint: `--max-cells N` (or the environment variable CELLC_MAX_CELLS) raises the limit of 999"), "{err}");
    let (code, out, err) = run(&["--max-cells", "1000", "check", &f], None);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("A3: 10 cells"), "{out}");
    // the environment variable, and the flag over it
    let (code, _, err) = run(&["check", &f], Some("999"));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("E0130"), "{err}");
    assert_eq!(
        run(&["check", &f, "--max-cells", "1000"], Some("999")).0,
        Some(0)
    );
    let (code, _, err) = run(&["check", &f], Some("many"));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("CELLC_MAX_CELLS=\"many\" is not a count"),
        "{err}"
    );
    // the other commands that compile take it too
    let (code, _, err) = run(
        &[
            "emit",
            &f,
            "--model",
            "A3",
            "--target",
            "c",
            "--out",
            &dir.join("c").display().to_string(),
            "--max-cells",
            "999",
        ],
        None,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("E0130") && err.contains("hint: `--max-cells N`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The campaign's model (10^11 cells, 1.7 KB) under a 1.5 GiB address-space limit: refused
/// with E0130, not killed for memory (its expansion would take terabytes).
#[test]
fn a_model_of_a_hundred_billion_cells_is_refused_within_bounded_memory() {
    let dir = cellc_cli::scratch("limits", "huge");
    let f = write(&dir, "n11.cell", &nested(10, 11));
    let svg = dir.join("n11.svg").display().to_string();
    let draw = format!("draw --model A11 --out '{svg}'");
    for args in ["check", "simulate --model A11 --t-end 1", &draw] {
        let cmd = args.split(' ').next().unwrap();
        let script = format!(
            "ulimit -v 1500000; exec '{}' {args} '{f}'",
            env!("CARGO_BIN_EXE_cellc")
        );
        let o = Command::new("sh")
            .arg("-c")
            .arg(&script)
            .current_dir(root())
            .env_remove("CELLC_MAX_CELLS")
            .output()
            .expect("run sh");
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("error[E0130]: array `A7` expands to 1e7 cells and masses"),
            "{cmd}: {err}"
        );
    }
    assert!(!std::path::Path::new(&svg).exists());
    let _ = std::fs::remove_dir_all(dir);
}

/// `sh -c script` in the repository root (`CELLC` is the binary), its exit code and output.
fn shell(script: &str) -> (Option<i32>, String, String) {
    let o = Command::new("bash")
        .arg("-c")
        .arg(script)
        .env("CELLC", env!("CARGO_BIN_EXE_cellc"))
        .current_dir(root())
        .output()
        .expect("run bash");
    (o.status.code(), text(&o.stdout), text(&o.stderr))
}

#[test]
fn analyzing_more_topologies_than_a_run_can_count_is_refused() {
    for n in ["32", "35", "40", "50"] {
        let (code, out, err) = run(&["enumerate", n, "--analyze", "--allow-long"], None);
        assert_eq!(code, Some(1), "N = {n}: {err}");
        assert!(out.is_empty(), "{out}");
        assert!(!err.contains("internal error"), "{err}");
        assert!(
            err.contains(&format!("error: --analyze with N = {n}: there are "))
                && err.contains("topologies, more than the 2^64"),
            "{err}"
        );
        assert!(err.contains("--shard K/N"), "{err}");
    }
    // the true count of N = 40, as `--count` prints it
    let (_, err_count, err) = run(&["enumerate", "40", "--analyze", "--allow-long"], None);
    assert!(err_count.is_empty());
    assert!(
        err.contains("there are 12506469882707880525708764255 topologies"),
        "{err}"
    );
    // a shard small enough is analysed (its first rows, then the pipe closes)
    let (code, out, err) = shell(
        "set -o pipefail; ulimit -v 1500000; \"$CELLC\" enumerate 40 --analyze --allow-long --shard 1/100000000000 | head -n 2",
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out.lines().count(), 2, "{out}");
}

/// N = 24 (4.5e13 topologies) streams: the first rows come out at once, in bounded memory;
/// the table of every chunk was allocated up front before (hundreds of GB, an abort).
#[test]
fn a_long_analysis_streams_its_rows() {
    let (code, out, err) = shell(
        "set -o pipefail; ulimit -v 1500000; \"$CELLC\" enumerate 24 --analyze --allow-long | head -n 3",
    );
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert!(lines[0].starts_with("fingerprint,stiffness"), "{out}");
    assert!(lines[1].starts_with("\"[# |"), "{out}");
}

#[test]
fn a_sheet_of_too_many_topologies_says_how_many() {
    let (code, _, err) = run(
        &[
            "draw",
            "--enumerate",
            "50",
            "--out",
            "/tmp/never-written.svg",
        ],
        None,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("there are 113872933882691112974117489391910896410 topologies with 50 cells"),
        "{err}"
    );
    assert!(!err.contains("18446744073709551615"), "{err}");
}
