//! Bad input to the newer commands and language features (`linearize --at`, `mc`,
//! `simulate --param`, `state … steady`, `delay`): each is exit 1 with a clear message that
//! names the place, never a panic, a silent wrong answer or a misleading hint.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cellc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run cellc")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cellc_bad_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

fn write(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).expect("write");
    p.display().to_string()
}

/// Exit 1, no internal error, and every needle in stderr.
fn fails(args: &[&str], needles: &[&str]) -> String {
    let o = cellc(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: stderr: {err}");
    assert!(!err.contains("internal error"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    err
}

/// A cell whose state `w` is `steady` with the derivative `der`.
fn steady_model(der: &str) -> String {
    format!(
        "cell R {{\n    input u;\n    state w = 1.0 steady;\n    force = 50*(xR - xL) + w;\n    \
         der(w) = {der};\n}}\narray D {{ cell = R; mass = 0.01; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; group all = [1, 2]; }}\n"
    )
}

#[test]
fn a_steady_state_without_a_solution_is_located_at_its_declaration() {
    let d = scratch("steady");
    // no root (w² + 1 > 0), a derivative independent of w, and no root reached (exp)
    for (name, der, what) in [
        ("noroot", "w*w + 1", "is not determined"),
        ("const", "5 + u", "is not determined"),
        ("exp", "exp(w)", "no steady initial value"),
    ] {
        let f = write(&d, &format!("{name}.cell"), &steady_model(der));
        let at = format!("{name}.cell:3:11");
        for cmd in [
            vec!["check", f.as_str()],
            vec![
                "simulate", &f, "--model", "D", "--t-end", "0.1", "--dt", "0.01",
            ],
            vec!["linearize", &f, "--model", "D"],
            vec!["matrices", &f, "--model", "D"],
        ] {
            fails(
                &cmd,
                &[
                    "error[E0227]",
                    what,
                    "`w[",
                    &at,
                    "state w = 1.0 steady;",
                    "declared `steady` here",
                    "help:",
                ],
            );
        }
    }
}
