//! `cellc simulate` started from a posture: `--init` reads what `cellc trim --format json`
//! writes (its states, and with `--init-inputs` its inputs held constant), `--state
//! NAME=VALUE[deg]` sets states and coordinates (overriding `--init`), `--final-state`
//! writes the end of a run in the form `--init` reads, so that runs chain — one run of 2T
//! equals two chained runs of T (RK4, an ODE without delays) — and the refusals: unknown
//! names (with a suggestion), values that are not finite, coordinates outside their limits.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, scratch, text, write};

const ARM: &str = "examples/arm26.cell";

/// Run `cellc simulate ARM --model MODEL …` expecting success; the CSV's header and rows.
fn run(model: &str, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut a = vec!["simulate", ARM, "--model", model, "--states"];
    a.extend_from_slice(extra);
    let out = cellc(&a);
    assert!(out.status.success(), "{a:?}: {}", text(&out.stderr));
    let csv = text(&out.stdout);
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The value of column `name` in `row`.
fn col(header: &[String], row: &[f64], name: &str) -> f64 {
    row[header.iter().position(|h| h == name).unwrap()]
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Run expecting exit 1 and an error containing `needle`.
fn refused(model: &str, extra: &[&str], needle: &str) {
    let mut a = vec![
        "simulate", ARM, "--model", model, "--t-end", "0.01", "--dt", "1e-3",
    ];
    a.extend_from_slice(extra);
    let out = cellc(&a);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{extra:?}: {err}");
    assert!(err.contains(needle), "{extra:?}: `{needle}` not in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_run_starts_at_a_trimmed_posture_and_stays_there() {
    let d = scratch("start", "trim");
    let out = cellc(&[
        "trim",
        ARM,
        "--model",
        "Arm26",
        "--hold",
        "psi=76.4deg",
        "--hold",
        "phi=61.1deg",
        "--free",
        "*.u",
        "--u-des",
        "0.1",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let ep = d.join("ep.json");
    std::fs::write(&ep, &out.stdout).unwrap();
    let trim = json(&ep);
    let ep = ep.display().to_string();
    let (h, rows) = run(
        "Arm26",
        &[
            "--t-end",
            "0.5",
            "--dt",
            "1e-3",
            "--every",
            "100",
            "--init",
            &ep,
            "--init-inputs",
        ],
    );
    // the first sample is the trimmed state exactly, every state of it
    for (name, v) in trim["states"].as_object().unwrap() {
        assert_eq!(col(&h, &rows[0], name), v.as_f64().unwrap(), "{name}");
    }
    // held at rest by the trimmed inputs (the reflex off): it stays within 1e-4 degrees
    let last = rows.last().unwrap();
    for q in ["psi.q", "phi.q"] {
        let moved = (col(&h, last, q) - trim["states"][q].as_f64().unwrap()).to_degrees();
        assert!(moved.abs() < 1e-4, "{q} moved {moved}°");
    }
    // without --init-inputs the muscles are off (inputs 0) and the arm falls
    let (h, rows) = run("Arm26", &["--t-end", "0.5", "--dt", "1e-3", "--init", &ep]);
    let fell = col(&h, rows.last().unwrap(), "psi.q") - trim["states"]["psi.q"].as_f64().unwrap();
    assert!(
        fell.to_degrees().abs() > 1.0,
        "psi moved only {}°",
        fell.to_degrees()
    );
    // an input given a signal takes it instead of the held value
    let (h, rows) = run(
        "Arm26",
        &[
            "--t-end",
            "0.01",
            "--dt",
            "1e-3",
            "--init",
            &ep,
            "--init-inputs",
            "--input",
            "MEF.u=0.9",
            "--all-inputs",
            "0",
            "--controls",
        ],
    );
    let mef = h.iter().position(|n| n == "MEF.u").unwrap();
    assert!(h.iter().filter(|n| *n == "MEF.u").count() == 1);
    assert_eq!(rows[0][mef], 0.9);
    assert_eq!(
        col(&h, &rows[0], "MEE.u"),
        0.0,
        "--all-inputs beats the held value"
    );
}

#[test]
fn states_are_set_by_name_in_degrees_and_override_the_file() {
    let d = scratch("start", "state");
    let f = write(
        &d,
        "p.json",
        r#"{"states": {"psi.q": 0.5, "phi.rate": 2.0}, "inputs": {"elbow.tau": 0.1}}"#,
    );
    let (h, rows) = run(
        "ArmMechanics",
        &[
            "--t-end",
            "0.01",
            "--dt",
            "1e-3",
            "--init",
            &f,
            "--state",
            "psi=30deg,phi.q=1.25",
        ],
    );
    let r = &rows[0];
    assert_eq!(
        col(&h, r, "psi.q"),
        30f64.to_radians(),
        "--state overrides --init"
    );
    assert_eq!(col(&h, r, "phi.q"), 1.25);
    assert_eq!(col(&h, r, "phi.rate"), 2.0, "from the file");
    assert_eq!(
        col(&h, r, "psi.rate"),
        0.0,
        "not given: the model's initial value"
    );
    // the model's own start where nothing is given
    let (h, rows) = run("ArmMechanics", &["--t-end", "0.01", "--dt", "1e-3"]);
    assert!((col(&h, &rows[0], "phi.q") - 61.1f64.to_radians()).abs() < 1e-15);
}

#[test]
fn runs_chain_through_the_final_state() {
    let d = scratch("start", "chain");
    let p = |n: &str| d.join(n).display().to_string();
    let common = [
        "--dt",
        "1e-3",
        "--every",
        "50",
        "--state",
        "psi=40deg,phi=80deg",
    ];
    let mut a: Vec<&str> = vec!["--t-end", "0.8"];
    a.extend_from_slice(&common);
    let whole = p("whole.json");
    a.extend_from_slice(&["--final-state", &whole]);
    let (h, rows_whole) = run("ArmMechanics", &a);
    let mut a: Vec<&str> = vec!["--t-end", "0.4"];
    a.extend_from_slice(&common);
    let half = p("half.json");
    a.extend_from_slice(&["--final-state", &half]);
    let (_, rows_first) = run("ArmMechanics", &a);
    let second_end = p("second.json");
    let (_, rows_second) = run(
        "ArmMechanics",
        &[
            "--t-end",
            "0.4",
            "--dt",
            "1e-3",
            "--every",
            "50",
            "--init",
            &half,
            "--final-state",
            &second_end,
        ],
    );
    // the second run starts where the first ended, exactly
    let end_first = rows_first.last().unwrap();
    assert_eq!(&rows_second[0][1..], &end_first[1..]);
    let h1 = json(std::path::Path::new(&half));
    assert_eq!(h1["model"], "ArmMechanics");
    assert_eq!(h1["t"], 0.4);
    for s in ["psi.q", "phi.q", "psi.rate", "phi.rate"] {
        assert_eq!(
            h1["states"][s].as_f64().unwrap(),
            col(&h, end_first, s),
            "{s}"
        );
    }
    // and the two halves are the whole run, to rounding (the last step's length)
    let (w, c) = (
        json(std::path::Path::new(&whole)),
        json(std::path::Path::new(&second_end)),
    );
    for s in ["psi.q", "phi.q", "psi.rate", "phi.rate"] {
        let (a, b) = (
            w["states"][s].as_f64().unwrap(),
            c["states"][s].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{s}: {a} vs {b}");
    }
    // the arm moved, so the comparison means something
    let moved = rows_whole.last().unwrap()[1] - rows_whole[0][1];
    assert!(moved.abs() > 0.1, "{moved}");
}

#[test]
fn bad_start_values_are_refused_by_name() {
    let d = scratch("start", "bad");
    let nan = write(&d, "nan.json", r#"{"states": {"phi.q": null}}"#);
    let outside = write(
        &d,
        "out.json",
        r#"{"model": "Arm26", "states": {"phi.q": 3.0}}"#,
    );
    let unknown = write(&d, "unk.json", r#"{"states": {"MEF.lce": 0.1}}"#);
    let input = write(
        &d,
        "in.json",
        r#"{"states": {}, "inputs": {"MEF.uu": 0.1}}"#,
    );
    let notjson = write(&d, "bad.json", "{\"states\": ");
    let nostates = write(&d, "none.json", r#"{"x": {"psi.q": 1}}"#);
    let cases: [(&str, &[&str], &str); 12] = [
        (
            "Arm26",
            &["--state", "elbow=1"],
            "Arm26 has no state or coordinate `elbow`",
        ),
        (
            "Arm26",
            &["--state", "ph=1"],
            "no state or coordinate `ph`; did you mean `phi`?",
        ),
        (
            "Arm26",
            &["--state", "psi=nan"],
            "--state psi: `nan` is not a finite number",
        ),
        (
            "Arm26",
            &["--state", "psi.rate=inf"],
            "`inf` is not a finite number",
        ),
        (
            "Arm26",
            &["--state", "phi=170deg"],
            "--state: `phi` = 170.0° is outside the limits of `phi`, [0.0°, 160.0°]",
        ),
        (
            "Arm26",
            &["--init", &nan],
            "`phi.q` = NaN is not a finite number",
        ),
        (
            "Arm26",
            &["--init", &outside],
            "`phi` = 3 is outside the limits of `phi`",
        ),
        ("Arm26", &["--init", &unknown], "did you mean `MEF.lCE`?"),
        (
            "Arm26",
            &["--init", &input, "--init-inputs"],
            "no input `MEF.uu`; did you mean `MEF.u`?",
        ),
        ("Arm26", &["--init", &notjson], "not valid JSON"),
        ("Arm26", &["--init", &nostates], "no \"states\""),
        ("Arm26", &["--init-inputs"], "--init"),
    ];
    for (model, args, needle) in cases {
        refused(model, args, needle);
    }
    // a posture of another model is named in a warning; its unknown states are errors
    let out = cellc(&[
        "simulate",
        ARM,
        "--model",
        "ArmMechanics",
        "--t-end",
        "0.01",
        "--dt",
        "1e-3",
        "--init",
        &outside,
    ]);
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("is a posture of `Arm26`, and this run is of `ArmMechanics`"),
        "{err}"
    );
}
