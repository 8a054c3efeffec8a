//! End-to-end tests of the `cellc` binary: exit codes, stdout, and diagnostics on stderr.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;
use std::process::Output;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, root, text};

#[test]
fn check_summarises_the_thesis_example() {
    let o = cellc(&["check", "examples/thesis6.cell"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout),
        "Thesis6: 6 cells, 5 masses, 6 control inputs, 12 states\n"
    );
}

#[test]
fn check_reports_every_error_with_location_and_exit_1() {
    let dir = std::env::temp_dir().join(format!("cellc-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.cell");
    std::fs::write(
        &f,
        "cell A { state w; force = w; }\narray B { cell = A; mass = 1; fingerprint = [# | 3 ; 2 | #]; group g = [7]; }\n",
    )
    .unwrap();
    let o = cellc(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("error[E0110]: state `w` has no `der` equation"),
        "{err}"
    );
    assert!(err.contains("bad.cell:1:16"), "{err}");
    assert!(err.contains("1 │ cell A { state w; force = w; }"), "{err}");
    assert!(err.contains("help: add `der(w) = …;`"), "{err}");
    assert!(o.stdout.is_empty());
}

#[test]
fn missing_file_is_a_user_error() {
    let o = cellc(&["check", "no/such/file.cell"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("cannot read no/such/file.cell"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn bad_arguments_exit_1() {
    assert_eq!(cellc(&["frobnicate"]).status.code(), Some(1));
    assert_eq!(cellc(&["topology"]).status.code(), Some(1));
    assert_eq!(
        cellc(&["topology", "--from", "examples/thesis6.cell"])
            .status
            .code(),
        Some(1)
    );
    let o = cellc(&[
        "topology",
        "--from",
        "examples/thesis6.cell",
        "--array",
        "Nope",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("its arrays are: Thesis6"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn topology_of_eq51_is_eq58() {
    let o = cellc(&[
        "topology",
        "[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["masses"], 5);
    assert_eq!(v["cells"], 6);
    assert_eq!(
        v["G"],
        serde_json::json!([
            [1, 1, 0, 0, 0, 0],
            [0, 0, 1, 0, 0, 0],
            [0, 0, 0, 1, 1, 0],
            [0, 0, 0, 0, 0, 1],
            [0, 0, 0, 0, 0, 0]
        ])
    );
    assert_eq!(
        v["H"],
        serde_json::json!([
            [0, 1, 0, 0, 0],
            [0, 1, 0, 0, 0],
            [0, 0, 1, 0, 0],
            [0, 0, 0, 1, 0],
            [0, 0, 0, 1, 0],
            [0, 0, 0, 0, 1]
        ])
    );
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(&keys[..4], &["masses", "cells", "G", "H"]);
}

#[test]
fn topology_text_form() {
    let o = cellc(&["topology", "[# | 3 | 1 ; 2 | 1 | #]"]);
    assert_eq!(o.status.code(), Some(0));
    let out = text(&o.stdout);
    assert!(
        out.starts_with("fingerprint: [# | 3 | 1 ; 2 | 1 | #]\nmasses: 3, cells: 3\n"),
        "{out}"
    );
    assert!(out.contains("G (3×3)"), "{out}");
    assert!(out.contains("  1 1 0\n  0 0 1\n  0 0 0\n"), "{out}");
}

#[test]
fn topology_from_file_recognises_layered_connects() {
    let o = cellc(&[
        "topology",
        "--from",
        "examples/tour.cell",
        "--array",
        "Explicit",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["fingerprint"], "[# | 3 | 1 ; 2 | 1 | #]");
    let o = cellc(&[
        "topology",
        "--from",
        "examples/tour.cell",
        "--array",
        "Bridge",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["fingerprint"], serde_json::Value::Null);
    assert_eq!(v["masses"], 4);
}

#[test]
fn malformed_fingerprint_on_the_command_line() {
    let o = cellc(&["topology", "[# | 3 | 1 ; 2 | 1 | 1]"]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("malformed fingerprint: the last layer is the right end"),
        "{err}"
    );
    assert!(err.contains("<fingerprint>:1:22"), "{err}");
    let o = cellc(&["topology", "[# | 3 ; 2 "]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("syntax error"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn help_has_examples() {
    for cmd in [
        &["--help"][..],
        &["check", "--help"],
        &["topology", "--help"],
    ] {
        let o = cellc(cmd);
        assert_eq!(o.status.code(), Some(0));
        assert!(
            text(&o.stdout).contains("cellc "),
            "{:?}: {}",
            cmd,
            text(&o.stdout)
        );
        assert!(
            text(&o.stdout).contains("Example"),
            "{:?}: {}",
            cmd,
            text(&o.stdout)
        );
    }
}

#[test]
fn matrices_json_has_the_documented_shape() {
    let o = cellc(&["matrices", "examples/thesis6.cell", "--model", "Thesis6"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        ["model", "states", "inputs", "outputs", "A", "B", "C", "D"]
    );
    assert_eq!(v["model"], "Thesis6");
    assert_eq!(v["states"][0], "p2");
    assert_eq!(v["states"][6], "w[1]");
    assert_eq!(v["inputs"][4], "theta[1]");
    assert_eq!(v["outputs"], serde_json::json!(["F_L", "F_R"]));
    assert_eq!(v["A"]["shape"], serde_json::json!([12, 12]));
    // 0-based [i, j, v]; A[0][3] = 1 (dp2/dt = v2)
    assert_eq!(v["A"]["entries"][0], serde_json::json!([0, 3, 1.0]));
    assert!(v["D"]["entries"]
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e[2] != 0.0));
}

#[test]
fn matrices_of_a_system_and_text_form() {
    let o = cellc(&[
        "matrices",
        "examples/loads.cell",
        "--model",
        "Outside",
        "--format",
        "text",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.starts_with("Outside: 14 states, 1 inputs, 2 outputs\n"),
        "{out}"
    );
    assert!(out.contains("outputs: x force"), "{out}");
    let o = cellc(&["matrices", "examples/loads.cell", "--model", "Nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("no array or system named `Nope`"),
        "{}",
        text(&o.stderr)
    );
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cellc-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn simulate_writes_csv_and_plot() {
    let (csv, svg) = (tmp("t6.csv"), tmp("t6.svg"));
    let o = cellc(&[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "1",
        "--dt",
        "1e-3",
        "--all-inputs",
        "step(0.5, 1)",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--every",
        "10",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let data = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = data.lines().collect();
    assert_eq!(lines[0], "t,F_L,F_R");
    assert_eq!(
        lines.len(),
        1 + 101,
        "header, t = 0, and every 10th of 1000 steps"
    );
    let last: Vec<f64> = lines[101].split(',').map(|v| v.parse().unwrap()).collect();
    assert!(
        (last[0] - 1.0).abs() < 1e-12 && last[1] > 0.0 && last[2] < 0.0,
        "{last:?}"
    );
    let before: Vec<f64> = lines[50].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(
        (before[1], before[2]),
        (0.0, 0.0),
        "nothing happens before the step at 0.5 s"
    );
    let pic = std::fs::read_to_string(&svg).unwrap();
    assert!(
        pic.starts_with("<svg") && pic.contains("F_L") && pic.contains("polyline"),
        "{}",
        &pic[..200.min(pic.len())]
    );
}

#[test]
fn simulate_to_stdout_with_states_and_dopri5() {
    let o = cellc(&[
        "simulate",
        "examples/loads.cell",
        "--model",
        "Bench",
        "--t-end",
        "0.5",
        "--dt",
        "0.1",
        "--input",
        "act.all=sine(1, 2, 0)",
        "--states",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let header = out.lines().next().unwrap();
    assert!(
        header.starts_with("t,force,x,tip.x,tip.v,act.p2"),
        "{header}"
    );
    assert_eq!(
        out.lines().count(),
        1 + 6,
        "dopri5 samples at 0, 0.1, …, 0.5"
    );
}

#[test]
fn simulate_rejects_bad_input_clearly() {
    let base = ["simulate", "examples/thesis6.cell", "--model", "Thesis6"];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        cellc(&a)
    };
    let o = run(&["--t-end", "1", "--input", "g9=step(0, 1)"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("has no input `g9`; its inputs are: zL, zR, vL, vR, theta[1]"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["--t-end", "1", "--all-inputs", "step(0.5, x)"]);
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    assert!(
        e.contains("`x` is not a number") && e.contains("  step(0.5, x)\n            ^"),
        "{e}"
    );
    assert_eq!(run(&["--t-end", "0"]).status.code(), Some(1));
    assert_eq!(run(&["--t-end", "1", "--dt", "-1"]).status.code(), Some(1));
    assert_eq!(
        run(&["--t-end", "1", "--method", "rk4"]).status.code(),
        Some(1)
    );
    let o = run(&["--t-end", "1", "--input", "nonsense"]);
    assert!(
        text(&o.stderr).contains("--input takes NAME=SIGNAL"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn simulate_reports_divergence_and_missing_outputs() {
    let o = cellc(&[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "5000",
        "--dt",
        "0.5",
        "--all-inputs",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    assert!(
        e.contains("the simulation diverged at t = ")
            && e.contains("became")
            && e.contains("--method trapezoid"),
        "{e}"
    );
    let o = cellc(&[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "10",
        "--dt",
        "0.5",
        "--all-inputs",
        "1",
        "--method",
        "trapezoid",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "the implicit method is stable at this step: {}",
        text(&o.stderr)
    );
    let o = cellc(&[
        "simulate",
        "examples/pzt_positioner.cell",
        "--model",
        "Stage2",
        "--t-end",
        "1",
        "--plot",
        tmp("none.svg").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("has no outputs to plot"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn linearize_a_linear_model_gives_its_matrices() {
    let m = cellc(&["matrices", "examples/thesis6.cell", "--model", "Thesis6"]);
    let l = cellc(&["linearize", "examples/thesis6.cell", "--model", "Thesis6"]);
    assert_eq!(l.status.code(), Some(0), "{}", text(&l.stderr));
    let m: serde_json::Value = serde_json::from_slice(&m.stdout).unwrap();
    let l: serde_json::Value = serde_json::from_slice(&l.stdout).unwrap();
    for key in ["states", "inputs", "outputs", "A", "B", "C", "D"] {
        assert_eq!(m[key], l[key], "{key}");
    }
    assert_eq!(l["operating_point"]["t"], 0.0);
    assert!(l["operating_point"]["dx"]
        .as_array()
        .unwrap()
        .iter()
        .all(|v| v == 0.0));
}

#[test]
fn linearize_a_nonlinear_model_at_a_point() {
    let dir = std::env::temp_dir().join(format!("cellc-lin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("nl.cell");
    std::fs::write(
        &f,
        "cell Cubic { param k = 3.0; input u; state w = 0.0; force = k*(xR - xL)^3 + w; der(w) = -w^2 + u; }\n\
         array One { cell = Cubic; mass = 2.0; fingerprint = [# | 1 ; 1 | #]; group g = [1]; }\n",
    )
    .unwrap();
    let at = dir.join("at.json");
    std::fs::write(&at, r#"{"x": {"w[1]": 0.5}, "u": {"zR": 0.2}}"#).unwrap();
    let (fs, ats) = (f.to_str().unwrap(), at.to_str().unwrap());
    let o = cellc(&[
        "linearize",
        fs,
        "--model",
        "One",
        "--at",
        ats,
        "--input",
        "g=1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let states: Vec<String> = serde_json::from_value(j["states"].clone()).unwrap();
    let inputs: Vec<String> = serde_json::from_value(j["inputs"].clone()).unwrap();
    let w = states.iter().position(|s| s == "w[1]").unwrap();
    let zr = inputs.iter().position(|s| s == "zR").unwrap();
    let entry = |m: &str, i: usize, k: usize| {
        j[m]["entries"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e[0] == i && e[1] == k)
            .map_or(0.0, |e| e[2].as_f64().unwrap())
    };
    // d(der w)/dw = -2w = -1 at w = 0.5
    assert!((entry("A", w, w) + 1.0).abs() < 1e-12);
    // F_R = -(k (zR - 0)^3 + w)... the right end force's sensitivity to zR is 3k zR² = 0.36
    let outputs: Vec<String> = serde_json::from_value(j["outputs"].clone()).unwrap();
    let fr = outputs.iter().position(|s| s == "F_R").unwrap();
    assert!(
        (entry("D", fr, zr).abs() - 0.36).abs() < 1e-12,
        "{}",
        entry("D", fr, zr)
    );
    assert_eq!(j["operating_point"]["u"]["g"], 1.0);
    // dx at the point: der w = -0.25 + 1
    assert!((j["operating_point"]["dx"][w].as_f64().unwrap() - 0.75).abs() < 1e-12);

    // bad operating points: exit 1 with a message naming the problem
    std::fs::write(&at, r#"{"x": {"q": 1}}"#).unwrap();
    let o = cellc(&["linearize", fs, "--model", "One", "--at", ats]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("no state `q`"),
        "{}",
        text(&o.stderr)
    );
    std::fs::write(&at, "{\"x\": \n {\"w[1]\": }}").unwrap();
    let o = cellc(&["linearize", fs, "--model", "One", "--at", ats]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("at.json:2:"),
        "{}",
        text(&o.stderr)
    );
    let o = cellc(&["linearize", fs, "--model", "One", "--input", "nope=1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("no input `nope`"),
        "{}",
        text(&o.stderr)
    );
    // equations that cannot be evaluated at the point
    std::fs::write(&at, r#"{"x": {"w[1]": -1}}"#).unwrap();
    std::fs::write(
        &f,
        "cell Root { state w = 0.0; force = sqrt(w); der(w) = -w; }\n\
         array One { cell = Root; mass = 2.0; fingerprint = [# | 1 ; 1 | #]; }\n",
    )
    .unwrap();
    let o = cellc(&["linearize", fs, "--model", "One", "--at", ats]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("cannot be evaluated"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn simulate_param_sets_a_tunable_param_like_folding_it_in() {
    let dir = std::env::temp_dir().join(format!("cellc-param-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let source = std::fs::read_to_string(root().join("examples/tunable.cell")).unwrap();
    let folded = dir.join("folded.cell");
    std::fs::write(
        &folded,
        source.replace("tunable param k = 50.0;", "param k = 70.0;"),
    )
    .unwrap();
    let args = [
        "--t-end",
        "0.05",
        "--dt",
        "1e-4",
        "--all-inputs",
        "1",
        "--states",
    ];
    let mut a = vec![
        "simulate",
        "examples/tunable.cell",
        "--model",
        "Tuned",
        "--param",
        "k=70",
    ];
    a.extend(args);
    let tuned = cellc(&a);
    assert_eq!(tuned.status.code(), Some(0), "{}", text(&tuned.stderr));
    let mut b = vec!["simulate", folded.to_str().unwrap(), "--model", "Tuned"];
    b.extend(args);
    let reference = cellc(&b);
    assert_eq!(
        reference.status.code(),
        Some(0),
        "{}",
        text(&reference.stderr)
    );
    let rows = |o: &Output| -> Vec<Vec<f64>> {
        text(&o.stdout)
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let (x, y) = (rows(&tuned), rows(&reference));
    assert_eq!(x.len(), y.len());
    let worst = x
        .iter()
        .flatten()
        .zip(y.iter().flatten())
        .map(|(a, b)| (a - b).abs() / b.abs().max(1e-6))
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-12, "--param k=70 vs k folded at 70: {worst:e}");
    // the default run differs: the flag did something
    let mut c = vec!["simulate", "examples/tunable.cell", "--model", "Tuned"];
    c.extend(args);
    assert_ne!(rows(&cellc(&c)), x);
    // unknown or malformed: exit 1 with the model's params named
    let o = cellc(&[
        "simulate",
        "examples/tunable.cell",
        "--model",
        "Tuned",
        "--t-end",
        "1",
        "--param",
        "q=1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("the model's are k, m"),
        "{}",
        text(&o.stderr)
    );
    let o = cellc(&[
        "simulate",
        "examples/tunable.cell",
        "--model",
        "Tuned",
        "--t-end",
        "1",
        "--param",
        "k=x",
    ]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn dopri5_that_cannot_pass_a_discontinuity_is_an_error_not_a_short_run() {
    // the pulse ends at t = 30 s; rtol 1e-11 with atol 1e-16 cannot be met across it
    let o = cellc(&[
        "simulate",
        "examples/sma_dynamic.cell",
        "--model",
        "SmaDynamic",
        "--t-end",
        "40",
        "--method",
        "dopri5",
        "--rtol",
        "1e-11",
        "--atol",
        "1e-16",
        "--dt",
        "1",
        "--input",
        "a=pulse(100, 30, 1)",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("dopri5 stopped at t = 3.0"),
        "{}",
        text(&o.stderr)
    );
}

/// A command on one model of a file does not print the warnings about the file's other
/// models; `check` (the whole file) and a command on the warned-about array still do.
#[test]
fn a_command_on_one_model_leaves_out_the_other_models_warnings() {
    let file = "examples/analysis.cell";
    let warned = "cells 11, 12, 14 of array `Recruit14` are in no group";
    let out = cellc(&["matrices", file, "--model", "FourParallel"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("Recruit14"),
        "{}",
        text(&out.stderr)
    );
    let out = cellc(&["matrices", file, "--model", "Recruit14"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains(warned), "{}", text(&out.stderr));
    let out = cellc(&["check", file]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains(warned), "{}", text(&out.stderr));
}
