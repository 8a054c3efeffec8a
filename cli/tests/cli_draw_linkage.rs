//! End-to-end tests of `cellc draw --at`: a system with a mechanism is drawn with its linkage
//! at the posture given (degrees with `deg`, radians otherwise; comma-separated or repeated),
//! at the initial posture without it; an unknown coordinate, a value that is missing, not a
//! number or not finite, a coordinate given twice, or a posture for a model without
//! coordinates is an error (exit 1) that says what is wrong, and writes no file. The
//! README's picture `docs/arm26_drawing.svg` is what the README's command draws
//! (`UPDATE_GOLDEN=1` rewrites it).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, root, scratch, text};

const ARM: &str = "examples/arm26.cell";

fn draw(model: &str, at: &[&str], out: &str) -> std::process::Output {
    let mut args = vec!["draw", ARM, "--model", model, "--out", out];
    for a in at {
        args.push("--at");
        args.push(a);
    }
    cellc(&args)
}

fn svg_of(model: &str, at: &[&str], out: &str) -> String {
    let o = draw(model, at, out);
    assert_eq!(o.status.code(), Some(0), "{at:?}: {}", text(&o.stderr));
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn draw_puts_the_linkage_at_the_posture_given() {
    let d = scratch("draw_linkage", "ok");
    let out = d.join("arm.svg").display().to_string();
    let svg = svg_of("Arm26", &["psi=30deg,phi=90deg"], &out);
    assert!(svg.contains("linkage of Arm26") && svg.contains("psi = 30°, phi = 90°"));
    assert!(!svg.contains("not drawn yet"));
    // repeated, in radians and with `rad`: the same posture, the same bytes
    let again = svg_of(
        "Arm26",
        &[
            &format!("psi={}", 30f64.to_radians()),
            &format!("phi={}rad", 90f64.to_radians()),
        ],
        &out,
    );
    assert_eq!(svg, again);
    // one coordinate set, the other at its initial value (phi = 70°)
    assert!(svg_of("Arm26", &["psi=-20deg"], &out).contains("psi = -20°, phi = 70°"));
    // without --at: the initial posture
    assert!(svg_of("ArmMechanics", &[], &out).contains("psi = 76.4°, phi = 61.1°"));
}

#[test]
fn bad_postures_are_errors_that_say_what_is_wrong() {
    let d = scratch("draw_linkage", "bad");
    let out = d.join("arm.svg");
    let o = out.display().to_string();
    let cases: [(&str, &[&str], &[&str]); 9] = [
        (
            "Arm26",
            &["elbow=10deg"],
            &["no coordinate `elbow`", "its coordinates are: psi, phi"],
        ),
        (
            "Arm26",
            &["psi=abc"],
            &["--at psi", "`abc` is not a finite number"],
        ),
        ("Arm26", &["psi=inf"], &["`inf` is not a finite number"]),
        (
            "Arm26",
            &["psi=1e999deg"],
            &["`1e999` is not a finite number"],
        ),
        ("Arm26", &["psi="], &["`` is not a finite number"]),
        ("Arm26", &["psi"], &["--at `psi`: expected NAME=VALUE"]),
        ("Arm26", &["psi=1,psi=2"], &["--at `psi` is given twice"]),
        ("Arm26", &["psi=1,"], &["--at `psi=1,` has an empty item"]),
        (
            "Twitch_Iso",
            &["psi=1"],
            &["no array or system named `Twitch_Iso`"],
        ),
    ];
    for (model, at, want) in cases {
        let r = draw(model, at, &o);
        let err = text(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{at:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{at:?}: `{w}` not in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{at:?}: a file was written");
    }
    // a posture for an array of the same file's imports (no coordinates)
    let r = cellc(&[
        "draw",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--at",
        "psi=1",
        "--out",
        &o,
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        text(&r.stderr).contains("is an array"),
        "{}",
        text(&r.stderr)
    );
    // --at needs a model
    let r = cellc(&[
        "draw",
        "--fingerprint",
        "[# | 1 ; 1 | #]",
        "--at",
        "psi=1",
        "--out",
        &o,
    ]);
    assert_eq!(r.status.code(), Some(1), "{}", text(&r.stderr));
    assert!(text(&r.stderr).contains("--model"), "{}", text(&r.stderr));
}

/// `cellc draw examples/arm26.cell --model Arm26 --at psi=30deg,phi=90deg --out
/// docs/arm26_drawing.svg`, as the README shows it.
#[test]
fn the_readme_picture_is_what_the_readme_command_draws() {
    let d = scratch("draw_linkage", "readme");
    let out = d.join("arm26_drawing.svg").display().to_string();
    let svg = svg_of("Arm26", &["psi=30deg,phi=90deg"], &out);
    testkit::golden::assert(&root().join("docs/arm26_drawing.svg"), &svg);
}
