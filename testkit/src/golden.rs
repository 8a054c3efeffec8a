//! The golden-file harness of every test that compares a text with a checked-in file
//! (generated code, rendered diagnostics, stamped models as JSON): equal passes; a
//! difference fails and shows a line diff (`-` checked in, `+` actual); a missing file
//! fails. `UPDATE_GOLDEN=1` writes the actual text instead (review the change with
//! `git diff`). Line endings of the checked-in file (`\r\n` after a Windows checkout) do not
//! count as a difference.

use std::path::Path;

/// Whether this run rewrites golden files (`UPDATE_GOLDEN=1`).
pub fn updating() -> bool {
    std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1")
}

/// Compare `actual` with the golden file at `path` (under `UPDATE_GOLDEN=1`: write it, and
/// any missing folder). `Err` describes the difference with a diff, or why the file cannot
/// be read; a test that checks several files collects these and fails once.
pub fn check(path: &Path, actual: &str) -> Result<(), String> {
    if updating() {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        }
        std::fs::write(path, actual).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return Ok(());
    }
    match std::fs::read_to_string(path) {
        Ok(expected) => {
            let expected = expected.replace("\r\n", "\n");
            if expected == actual {
                Ok(())
            } else {
                Err(format!(
                    "{} differs (- checked in, + actual):\n{}",
                    path.display(),
                    diff(&expected, actual)
                ))
            }
        }
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

/// [`check`] and panic on a difference.
#[track_caller]
pub fn assert(path: &Path, actual: &str) {
    if let Err(e) = check(path, actual) {
        panic!("{e}\n{}", HINT);
    }
}

/// Panic with every collected [`check`] failure at once, if there is any.
#[track_caller]
pub fn assert_all(failures: &[String]) {
    assert!(failures.is_empty(), "{}\n\n{}", failures.join("\n\n"), HINT);
}

/// What to do when the new text is right.
const HINT: &str = "If the new output is right, rerun with UPDATE_GOLDEN=1 and review the \
                    changed files (git diff).";

/// A unified line diff (`-` expected, `+` actual) of the changed lines with 3 lines of
/// context.
pub fn diff(expected: &str, actual: &str) -> String {
    similar::TextDiff::from_lines(expected, actual)
        .unified_diff()
        .context_radius(3)
        .to_string()
}
