//! The CLI on mechanisms: a mass matrix that stops being positive definite mid-run is
//! reported with the time and the posture (fixed step and adaptive alike), a coordinate that
//! leaves its limits is reported, and `moment-arms` writes the table and refuses what it
//! cannot sweep.

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, scratch, text, write};

/// A kinetic energy term that turns M indefinite once φ grows past about 0.42.
const INDEFINITE: &str = "system Bad {
    gravity = 9.81;
    coord psi = 0.3;
    coord phi = 0.3 rate 3 limits [0, 0.35];
    link upper revolute psi { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }
    link fore revolute phi on upper { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }
    kinetic = -0.2*phi^2*rate(psi)^2;
    output phi = phi;
}
";

#[test]
fn a_mass_matrix_that_fails_mid_run_is_reported_with_time_and_posture() {
    let d = scratch("mech", "indefinite");
    let f = write(&d, "bad.cell", INDEFINITE);
    for method in ["rk4", "dopri5"] {
        let out = cellc(&[
            "simulate", &f, "--model", "Bad", "--t-end", "1", "--method", method, "--dt", "1e-2",
        ]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{method}: {err}");
        assert!(
            err.contains("the mechanism cannot be evaluated")
                && err.contains("not positive definite at psi = ")
                && err.contains("at t = 4.3"),
            "{method}: {err}"
        );
        // the joint limit [0, 0.35] was left before the failure
        assert!(
            err.contains("warning: coordinate `phi` left its limits [0, 0.35]"),
            "{method}: {err}"
        );
    }
}

#[test]
fn moment_arms_sweeps_and_refuses_what_it_cannot() {
    let out = cellc(&[
        "moment-arms",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--coord",
        "phi",
        "--range",
        "60:80:10",
        "--degrees",
        "--at",
        "psi=57",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = text(&out.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(
        lines[0].starts_with("phi,MEF.length,MEF.arm_psi,MEF.arm_phi,"),
        "{}",
        lines[0]
    );
    // at (57°, 70°) the elbow flexor's moment arm is 5.5 cm
    let row: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(row[0], 70.0);
    assert!((row[3] - 0.0555).abs() < 5e-4, "{row:?}");
    for (args, says) in [
        (
            vec!["--coord", "elbow", "--range", "0:1:1"],
            "has no coordinate `elbow`",
        ),
        (
            vec!["--coord", "phi", "--range", "1:0:1"],
            "needs LOW <= HIGH",
        ),
        (
            vec!["--coord", "phi", "--range", "0:1"],
            "expected LOW:HIGH:STEP",
        ),
        (
            vec!["--coord", "phi", "--range", "0:1:1", "--at", "phi=2"],
            "the swept coordinate",
        ),
    ] {
        let mut all = vec!["moment-arms", "examples/arm26.cell", "--model", "Arm26"];
        all.extend(args);
        let out = cellc(&all);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{all:?}: {err}");
        assert!(err.contains(says), "{all:?}: {err}");
    }
    let out = cellc(&[
        "moment-arms",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--coord",
        "q",
        "--range",
        "0:1:1",
    ]);
    assert!(
        text(&out.stderr).contains("has no generalized coordinates"),
        "{}",
        text(&out.stderr)
    );
}

/// A range whose number of points does not fit (the count overflowed and gave a header-only
/// table with exit 0) is refused at `--range`, before the model is read.
#[test]
fn a_range_whose_count_does_not_fit_is_refused() {
    for range in [
        "0:1:5e-20",
        "0:1:6e-20",
        "0:1:1e-300",
        "0:1e308:1e-308",
        "-1e308:1e308:1",
        "0:1:1e-6",
    ] {
        let o = cellc(&[
            "moment-arms",
            "examples/arm26.cell",
            "--model",
            "Arm26",
            "--coord",
            "phi",
            "--range",
            range,
        ]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{range}: {err}");
        assert!(
            err.contains(&format!("--range `{range}`")) && err.contains("at most 1,000,000"),
            "{range}: {err}"
        );
        assert!(o.stdout.is_empty(), "{range}: no table");
    }
    // the largest range allowed still runs to its end point
    let o = cellc(&[
        "moment-arms",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--coord",
        "phi",
        "--range",
        "0:1:0.25",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout).lines().count(), 6);
}
