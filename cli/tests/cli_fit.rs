//! `cellc fit`: measurements written by `cellc simulate` (from t = 0) give back the params
//! they were made with, as text, as JSON and with a plot; and the refusals — a data file
//! without the named column, a malformed `--var`, a variable that is not tunable, bounds
//! that exclude the start, a placeholder without a variable — each with exit code 1 and a
//! message, never a panic.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, scratch, text, write};

const TUNED: &str = "examples/tunable.cell";

/// Measurements of TunedBench (kload = 30, act.k = 50) at every 2 ms from t = 0.
fn measured(dir: &std::path::Path) -> String {
    let out = dir.join("m.csv").display().to_string();
    let o = cellc(&[
        "simulate",
        TUNED,
        "--model",
        "TunedBench",
        "--t-end",
        "0.2",
        "--dt",
        "1e-4",
        "--every",
        "20",
        "--all-inputs",
        "step(0.01, 1)",
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    out
}

fn fit(data: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "fit",
        TUNED,
        "--model",
        "TunedBench",
        "--data",
        data,
        "--dt",
        "1e-4",
        "--all-inputs",
        "step(0.01, 1)",
    ];
    a.extend_from_slice(extra);
    cellc(&a)
}

#[test]
fn a_fit_gives_back_the_params_of_the_measurements() {
    let dir = scratch("fit", "back");
    let data = measured(&dir);
    let plot = dir.join("fit.svg").display().to_string();
    let vars = [
        "--var",
        "kload=20,1,100",
        "--var",
        "act.k=60,1,200",
        "--column",
        "x",
    ];
    let mut args = vars.to_vec();
    args.extend(["--format", "json", "--plot", &plot]);
    let o = fit(&data, &args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["end"], "converged");
    for (k, truth) in [(0, 30.0), (1, 50.0)] {
        let v = j["variables"][k]["value"].as_f64().unwrap();
        assert!((v / truth - 1.0).abs() < 1e-6, "{k}: {v}");
        assert_eq!(j["variables"][k]["derivatives"], "sensitivities");
    }
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("measured") && svg.contains("fitted"));
    let o = fit(&data, &vars);
    let shown = text(&o.stdout);
    assert!(
        shown.contains("converged") && shown.contains("kload") && shown.contains("residual RMS")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn refused(o: std::process::Output, expect: &str) {
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains(expect), "expected `{expect}` in:\n{e}");
    assert!(!e.contains("internal error"), "{e}");
}

#[test]
fn bad_fits_are_refused_with_a_message() {
    let dir = scratch("fit", "bad");
    let data = measured(&dir);
    refused(
        fit(&data, &["--var", "kload=20,1,100", "--column", "y"]),
        "no column `y`",
    );
    refused(fit(&data, &["--var", "kload=20,1"]), "--var `kload=20,1`");
    refused(
        fit(&data, &["--var", "b=450"]),
        "`b` is neither a tunable param",
    );
    refused(
        fit(&data, &["--var", "kload=200,1,100"]),
        "the start 200 is not within the bounds [1, 100]",
    );
    refused(
        fit(
            &data,
            &["--var", "kload=20", "--input", "act.all=step($t_on, 1)"],
        ),
        "placeholder `$t_on` has no value",
    );
    let nan = write(&dir, "nan.csv", "t,x\n0,0\n0.1,nan\n");
    refused(
        fit(&nan, &["--var", "kload=20"]),
        "nan.csv:3: column `x`: `nan`",
    );
    let back = write(&dir, "back.csv", "t,x\n0.1,0\n0.05,1\n");
    refused(
        fit(&back, &["--var", "kload=20"]),
        "back.csv:3: times must increase",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
