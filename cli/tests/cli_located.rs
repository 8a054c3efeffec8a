//! Model-level refusals point into the model: `analyze` on a nonlinear array, a system that
//! is not a two-port, an array without stiffness or force (at the cell type or the model,
//! with a caret), and an equation that cannot be evaluated during `simulate` (at the
//! equation).

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text, write};

const MODELS: &str = "\
cell R {
    param k = 1.0;
    state w = 0;
    force = k*(xR - xL) + w;
    der(w) = -w + sqrt(0.001 - t);
}
array A { cell = R; mass = 1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }
cell N { input u; force = u*(xR - xL)^3; }
array NL { cell = N; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
cell Z { input u; force = u; }
array Zero { cell = Z; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
system Three { node a port; node b port; node c port; element s = Spring between a b; element t = Spring between b c; }
cell S { force = xR - xL; }
array Idle { cell = S; mass = 1; fingerprint = [# | 1 ; 1 | #]; }
";

/// `cellc args` fails with exit 1; its stderr.
fn fails(args: &[&str]) -> String {
    let o = cellc(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("internal error"), "{err}");
    err
}

/// `err` holds `error[CODE]: …message…`, located at `at` (`file:line:col`) with a caret line.
fn located(err: &str, code: &str, message: &str, at: &str) {
    assert!(err.contains(&format!("error[{code}]: ")), "{err}");
    assert!(err.contains(message), "`{message}` not in:\n{err}");
    assert!(err.contains(&format!("/{at}\n")), "not at {at}:\n{err}");
    assert!(err.contains('^'), "no caret:\n{err}");
}

#[test]
fn analyze_refusals_point_at_the_model_or_the_cell() {
    let dir = cellc_cli::scratch("located", "analyze");
    let f = write(&dir, "m.cell", MODELS);
    let run = |m: &str| fails(&["analyze", &f, "--model", m]);
    located(
        &run("NL"),
        "E0501",
        "cell 1 of `NL` (`N`) is nonlinear",
        "m.cell:8:6",
    );
    located(
        &run("Three"),
        "E0501",
        "`Three` is a system without exactly two `port` nodes",
        "m.cell:12:8",
    );
    located(
        &run("Zero"),
        "E0502",
        "zero end-to-end stiffness",
        "m.cell:11:7",
    );
    located(
        &run("Idle"),
        "E0502",
        "`Idle` has no maximum force",
        "m.cell:14:7",
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_equation_that_fails_during_a_run_is_shown() {
    let dir = cellc_cli::scratch("located", "simulate");
    let f = write(&dir, "m.cell", MODELS);
    let out = dir.join("a.csv").display().to_string();
    let err = fails(&[
        "simulate", &f, "--model", "A", "--t-end", "0.01", "--dt", "1e-3", "--out", &out,
    ]);
    located(
        &err,
        "E0272",
        "equation `der(w)` cannot be evaluated",
        "m.cell:5:5",
    );
    assert!(err.contains("der(w) = -w + sqrt(0.001 - t);"), "{err}");
    assert!(err.contains("help: guard the expression"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
