//! `cellc trim`: an equilibrium posture of the arm as JSON (every derivative at the returned
//! state and inputs is zero when recomputed from the model), and the refusals: a posture
//! outside the joint limits, an unknown coordinate or input pattern, and a posture the
//! bounded inputs cannot hold.

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text};

const ARM: &str = "examples/arm26.cell";

fn trim(extra: &[&str]) -> std::process::Output {
    let mut a = vec!["trim", ARM, "--model", "Arm26"];
    a.extend_from_slice(extra);
    cellc(&a)
}

#[test]
fn the_first_equilibrium_point_as_json_is_at_rest() {
    let out = trim(&[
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
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = cellc::compile_file(&cellc_cli::root().join(ARM));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "Arm26").unwrap();
    let x: Vec<f64> = ss
        .states
        .iter()
        .map(|n| j["states"][n].as_f64().unwrap())
        .collect();
    let u: Vec<f64> = ss
        .inputs
        .iter()
        .map(|n| j["inputs"][n].as_f64().unwrap())
        .collect();
    assert!((x[0] - 76.4f64.to_radians()).abs() < 1e-15);
    let dx = ss.derivatives(0.0, &x, &u);
    let worst = dx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // MSR's tendon is just taut at this posture (0.7 mm past slack), and the differenced
    // SQP stops near 1e-6 rad/s² there: a drift of 2e-6 rad over 2 s
    assert!(worst < 1e-5, "{dx:?}");
    assert_eq!(j["free"].as_array().unwrap().len(), 6);
    for m in ["MEF", "MEE", "MSA", "MSR", "BEFSA", "BEESR"] {
        let v = j["inputs"][format!("{m}.u")].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&v), "{m}: {v}");
    }
}

#[test]
fn trim_refuses_what_it_cannot_do() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["--hold", "phi=170deg", "--hold", "psi=0", "--free", "*.u"],
            "outside the limits of `phi`, [0.0°, 160.0°]",
        ),
        (&["--hold", "elbow=1", "--free", "*.u"], "has no coordinate or state `elbow`"),
        (&["--hold", "psi=1", "--free", "*.x"], "`*.x`: matches no input"),
        (&["--hold", "psi=1deg"], "no free inputs"),
        (
            &["--hold", "psi=120deg", "--hold", "phi=10deg", "--free", "*.u", "--bounds", "0,0.02"],
            "no inputs in [0, 0.02] hold Arm26 at rest: the generalized force about `psi` cannot be balanced",
        ),
    ];
    for (args, needle) in cases {
        let out = trim(args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
    }
}
