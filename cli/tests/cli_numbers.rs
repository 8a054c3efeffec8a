//! Numbers in messages: shortest round-trip, in exponent form when huge or tiny (never the
//! 309 digits of `1e308` written out); a step longer than the whole run, a signal literal
//! that underflows to 0 and a trim target whose objective would overflow are refused.

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text, write};

/// `cellc args` fails with exit 1; its stderr, checked to hold no run of ten digits.
fn fails(args: &[&str]) -> String {
    let o = cellc(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("internal error"), "{err}");
    let longest = err
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(
        longest < 10,
        "a number written out in {longest} digits: {err}"
    );
    err
}

const SIM: [&str; 4] = ["simulate", "examples/thesis6.cell", "--model", "Thesis6"];

fn sim(more: &[&str]) -> String {
    let dir = cellc_cli::scratch("numbers", "sim");
    let out = dir.join("x.csv").display().to_string();
    let mut args: Vec<&str> = SIM.to_vec();
    args.extend_from_slice(more);
    args.extend_from_slice(&["--out", &out]);
    let err = fails(&args);
    let _ = std::fs::remove_dir_all(dir);
    err
}

#[test]
fn huge_and_tiny_numbers_are_written_short() {
    let dir = cellc_cli::scratch("numbers", "coord");
    let f = write(
        &dir,
        "m.cell",
        "system S {\n    coord q = 1e308 limits [0, 1];\n    link l revolute q { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }\n    element m = Torque along q;\n}\n",
    );
    let err = fails(&["check", &f]);
    assert!(
        err.contains("coordinate `q` starts at 1e308, outside its limits [0, 1]"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
    let err = sim(&["--t-end", "1e-320", "--dt", "1e-3"]);
    assert!(
        err.contains("--dt 0.001 is longer than the whole run (--t-end 1e-320)"),
        "{err}"
    );
    let err = sim(&["--t-end=-1e300"]);
    assert!(
        err.contains("--t-end must be a positive time, not -1e300"),
        "{err}"
    );
}

#[test]
fn a_step_longer_than_the_run_is_refused() {
    let err = sim(&["--t-end", "1", "--dt", "1e308"]);
    assert!(
        err.contains("--dt 1e308 is longer than the whole run (--t-end 1)"),
        "{err}"
    );
    let err = sim(&["--t-end", "1", "--method", "dopri5", "--dt", "2"]);
    assert!(err.contains("--dt 2 is longer than the whole run"), "{err}");
}

#[test]
fn a_signal_number_that_underflows_is_refused() {
    let err = sim(&[
        "--t-end",
        "0.01",
        "--dt",
        "1e-3",
        "--input",
        "theta[1]=step(1e-400, 1)",
    ]);
    assert!(err.contains("`1e-400` underflows to 0"), "{err}");
    let err = sim(&["--t-end", "0.01", "--dt", "1e-3", "--all-inputs", "1e-999"]);
    assert!(err.contains("`1e-999` underflows to 0"), "{err}");
}

#[test]
fn a_trim_target_whose_objective_overflows_is_refused() {
    let err = fails(&[
        "trim",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--hold",
        "psi=76.4deg",
        "--hold",
        "phi=61.1deg",
        "--free",
        "*.u",
        "--u-des",
        "1e308",
    ]);
    assert!(
        err.contains("--u-des must be a finite number near the bounds"),
        "{err}"
    );
    assert!(!err.contains("NaN"), "{err}");
}
