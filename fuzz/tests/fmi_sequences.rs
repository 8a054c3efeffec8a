//! A bounded run of random FMI 2.0 call sequences on the FMUs of generated models, checked
//! call by call against the standard's state tables (`cellarray_fuzz::fmi`). The FMI headers
//! are fmpy's (`CELLARRAY_PYTHON`); without it the test is skipped with a notice, except
//! under CI.

use std::path::PathBuf;
use std::process::Command;

fn fmi2_headers() -> Option<PathBuf> {
    let python = match std::env::var("CELLARRAY_PYTHON") {
        Ok(p) if !p.trim().is_empty() => p,
        _ if std::env::var_os("CI").is_some() => {
            panic!("CELLARRAY_PYTHON is not set: the FMI sequences need fmpy's headers")
        }
        _ => {
            eprintln!("note: CELLARRAY_PYTHON is not set; the FMI call sequences are skipped");
            return None;
        }
    };
    let out = Command::new(&python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(PathBuf::from(String::from_utf8(out.stdout).unwrap().trim()))
}

#[test]
fn random_fmi_call_sequences_follow_the_standard() {
    let Some(include) = fmi2_headers() else {
        return;
    };
    let work = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-fmi");
    let _ = std::fs::remove_dir_all(&work);
    match cellarray_fuzz::fmi::sequences(&include, &work, 23, 4, 200) {
        Ok(run) => assert_eq!(run.models, 4, "{run:?}"),
        Err(f) => panic!("finding: {}\n--- input ---\n{}", f.what, f.input),
    }
}
