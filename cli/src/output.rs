//! Where the CLI's output files go: a thin shell over `cellarray_kernel::files::write` (one
//! rule for every command: a regular or new file replaced whole through `NAME.partial`, a
//! device, a pipe or `/dev/stdout` written in place, a symlink's target written, no folder
//! made on the way) that prints its errors and, on Ctrl-C, says where the partial results
//! of the files being written are.

use std::io::Write;
use std::path::{Path, PathBuf};

use cellarray::files::{Output, WriteError};

use crate::common::Failure;

/// Print a write error for `what` (e.g. "--out"), with the way out where there is one.
fn failed(what: &str, e: &WriteError) -> Failure {
    eprintln!("error: {what}: {e}");
    if let WriteError::NoFolder { .. } = e {
        eprintln!("  = help: create the folder first, or check the path");
    }
    Failure::User
}

/// Make sure output folder `dir` (the C target's, a folder of plots) exists: create it
/// when its parent exists (saying so), refuse when more is missing.
pub fn ensure_dir(dir: &Path, what: &str) -> Result<(), Failure> {
    match cellarray::files::ensure_output_dir(dir) {
        Ok(true) => {
            eprintln!("note: created folder {}", dir.display());
            Ok(())
        }
        Ok(false) => Ok(()),
        Err(e) => Err(failed(what, &e)),
    }
}

/// Check before a long run that `path` could be written: its folder exists and it is not
/// a folder (nothing is created).
pub fn check_path(path: &Path, what: &str) -> Result<(), Failure> {
    if path.is_dir() {
        return Err(failed(
            what,
            &WriteError::IsFolder {
                path: path.to_path_buf(),
            },
        ));
    }
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(dir) if !dir.is_dir() => Err(failed(
            what,
            &WriteError::NoFolder {
                folder: dir.to_path_buf(),
            },
        )),
        _ => Ok(()),
    }
}

/// The files being written now, `(partial, final)`: what an interrupt reports.
static ACTIVE: std::sync::Mutex<Vec<(PathBuf, PathBuf)>> = std::sync::Mutex::new(Vec::new());

/// On Ctrl-C (SIGINT): say where the partial results of every file being written are and
/// that the files asked for are unchanged, then exit with 130.
pub fn report_interrupts() {
    let _ = ctrlc::set_handler(|| {
        let active = ACTIVE.lock().map(|a| a.clone()).unwrap_or_default();
        for (partial, path) in active {
            eprintln!(
                "note: interrupted: the partial results are in {}{}",
                partial.display(),
                kept(&path)
            );
        }
        std::process::exit(130);
    });
}

/// "; NAME is unchanged" when there is a `NAME` a failed run left alone.
fn kept(path: &Path) -> String {
    if path.exists() {
        format!("; {} is unchanged", path.display())
    } else {
        String::new()
    }
}

fn track(out: &Output, on: bool) {
    let Some(partial) = out.partial() else {
        return;
    };
    if let Ok(mut a) = ACTIVE.lock() {
        a.retain(|(p, _)| p != partial);
        if on {
            a.push((partial.to_path_buf(), out.path().to_path_buf()));
        }
    }
}

/// An output file being written (see [`Output`]).
pub struct Staged {
    out: Output,
    what: String,
}

impl Staged {
    /// Start writing `path` (for `what`, e.g. "--out").
    pub fn create(path: &Path, what: &str) -> Result<Staged, Failure> {
        let out = Output::create(path).map_err(|e| failed(what, &e))?;
        track(&out, true);
        Ok(Staged {
            out,
            what: what.to_string(),
        })
    }

    /// The file is complete: give it its name.
    pub fn commit(self) -> Result<(), Failure> {
        track(&self.out, false);
        self.out.commit().map_err(|e| failed(&self.what, &e))
    }

    /// The run failed: keep what was written under the `.partial` name and say where.
    pub fn abandon(self) {
        track(&self.out, false);
        let path = self.out.path().to_path_buf();
        if let Some(partial) = self.out.abandon() {
            eprintln!(
                "note: the partial results are in {}{}",
                partial.display(),
                kept(&path)
            );
        }
    }
}

impl Write for Staged {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Write `bytes` to `path` whole.
pub fn write_whole(path: &Path, bytes: &[u8], what: &str) -> Result<(), Failure> {
    cellarray::files::write_whole(path, bytes).map_err(|e| failed(what, &e))
}

/// Draw a file with `draw` (which gives its text), then write it whole to `path`.
pub fn draw_whole(
    path: &Path,
    what: &str,
    draw: impl FnOnce() -> Result<String, String>,
) -> Result<(), Failure> {
    let text = draw().map_err(|e| {
        eprintln!("error: cannot draw {}: {e}", path.display());
        Failure::User
    })?;
    write_whole(path, text.as_bytes(), what)
}
