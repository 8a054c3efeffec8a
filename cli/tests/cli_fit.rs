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
    simulated(dir, "m.csv", &["--all-inputs", "step(0.01, 1)"])
}

/// `cellc fit TunedBench --data DATA --dt 1e-4` and `extra`.
fn fit_tuned(data: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "fit",
        TUNED,
        "--model",
        "TunedBench",
        "--data",
        data,
        "--dt",
        "1e-4",
    ];
    a.extend_from_slice(extra);
    cellc(&a)
}

/// [`fit_tuned`] under the step of the measurements.
fn fit(data: &str, extra: &[&str]) -> std::process::Output {
    fit_tuned(data, &[&["--all-inputs", "step(0.01, 1)"], extra].concat())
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

/// `cellc simulate TunedBench` over 0.2 s with `extra` flags, every 2 ms, into `dir/name`.
fn simulated(dir: &std::path::Path, name: &str, extra: &[&str]) -> String {
    let out = dir.join(name).display().to_string();
    let mut a = vec![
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
        "--out",
        &out,
    ];
    a.extend_from_slice(extra);
    let o = cellc(&a);
    assert!(o.status.success(), "{}", text(&o.stderr));
    out
}

/// The fitted `kload` of a fit of TunedBench to `data` with `extra` flags, from 20.
fn kload(data: &str, extra: &[&str]) -> f64 {
    let json = [
        "--var",
        "kload=20,1,100",
        "--column",
        "x",
        "--format",
        "json",
    ];
    let o = fit_tuned(data, &[&json[..], extra].concat());
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    j["variables"][0]["value"].as_f64().unwrap()
}

/// Runs start where `--init` (a posture file, with `--init-inputs` its inputs held) and
/// `--state` say, as in `cellc simulate`: measurements made from elsewhere give back the
/// truth only when the fit starts there too.
#[test]
fn a_fit_starts_where_init_and_state_say() {
    let dir = scratch("fit", "start");
    // a posture: the end of a run under a held command
    let end = dir.join("end.json").display().to_string();
    simulated(
        &dir,
        "before.csv",
        &["--all-inputs", "const(0.5)", "--final-state", &end],
    );
    let from_posture = simulated(&dir, "posture.csv", &["--init", &end, "--init-inputs"]);
    let v = kload(&from_posture, &["--init", &end, "--init-inputs"]);
    assert!((v / 30.0 - 1.0).abs() < 1e-6, "--init: {v}");
    // the same data fitted from the model's own start under the same held command
    let v = kload(&from_posture, &["--all-inputs", "const(0.5)"]);
    assert!(
        (v / 30.0 - 1.0).abs() > 1e-3,
        "the start made no difference: {v}"
    );

    let step = ["--all-inputs", "step(0.01, 1)"];
    let moved = simulated(
        &dir,
        "moved.csv",
        &[&step[..], &["--state", "tip.x=0.002"]].concat(),
    );
    let v = kload(&moved, &[&step[..], &["--state", "tip.x=0.002"]].concat());
    assert!((v / 30.0 - 1.0).abs() < 1e-6, "--state: {v}");
    let v = kload(&moved, &step);
    assert!(
        (v / 30.0 - 1.0).abs() > 1e-3,
        "the start made no difference: {v}"
    );
    // a state the model does not have is refused
    refused(
        fit(&moved, &["--state", "tip.y=1", "--var", "kload=20"]),
        "tip.y",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ctrl-C during a long fit: the search stops after the iteration under way, the report of
/// the best point so far is printed (JSON, with its warning) and drawn, and the exit code is
/// 130. The child's SIGINT handler is its own (`ctrlc`), whatever the test runner's is.
#[test]
fn ctrl_c_reports_the_best_point_so_far_and_exits_130() {
    use std::io::BufRead;
    use std::process::{Command, Stdio};
    use std::time::Duration;
    let dir = scratch("fit", "ctrlc");
    let data = measured(&dir);
    let plot = dir.join("fit.svg");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(["fit", TUNED, "--model", "TunedBench", "--data", &data])
        .args([
            "--dt",
            "1e-6",
            "--all-inputs",
            "step(0.01, 1)",
            "--column",
            "x",
        ])
        .args(["--var", "kload=20,1,100", "--var", "act.k=60,1,200"])
        .args(["--solver", "nelder-mead", "--max-iterations", "100000"])
        .args(["--format", "json", "--plot"])
        .arg(&plot)
        .current_dir(cellc_cli::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run cellc");
    // the note that the search has started, then a second into it
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            if line.starts_with("note: fitting") {
                let _ = tx.send(());
            }
            all += &line;
            all.push('\n');
        }
        all
    });
    // (a hang guard, not a timing assertion)
    rx.recv_timeout(Duration::from_secs(120))
        .expect("the fit never started");
    std::thread::sleep(Duration::from_secs(1));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let done = child.wait_with_output().unwrap();
    let err = reader.join().unwrap();
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted: finishing with the best point so far"),
        "{err}"
    );
    let j: serde_json::Value = serde_json::from_slice(&done.stdout).expect("a JSON report");
    assert_eq!(j["end"], "stopped");
    assert!(j["iterations"].as_u64().unwrap() >= 1);
    assert!(
        j["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("best values found so far")),
        "{j}"
    );
    let svg = std::fs::read_to_string(&plot).expect("the plot of the best point");
    assert!(svg.starts_with("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}
