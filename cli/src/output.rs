//! Where the CLI's output files go. A missing folder is created only one level deep, and the
//! CLI says so (a mistyped path must not grow a tree of folders, least of all at the root).
//! A file is written under a marked name, `NAME.partial` next to `NAME`, and renamed to
//! `NAME` only once it is complete: a run that fails part way (a divergence, a domain
//! error, a write error, Ctrl-C) leaves no truncated `NAME` and does not destroy the `NAME`
//! that was there; what was written before the failure stays in `NAME.partial`, and a
//! failure the CLI sees says where.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::common::Failure;

/// `NAME.partial` next to `path`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Make sure folder `dir` exists: create it when its parent exists (saying so), refuse when
/// more than the last level is missing.
pub fn ensure_dir(dir: &Path, what: &str) -> Result<(), Failure> {
    if dir.as_os_str().is_empty() || dir.is_dir() {
        return Ok(());
    }
    if dir.exists() {
        eprintln!("error: {what}: {} is not a folder", dir.display());
        return Err(Failure::User);
    }
    let parent = dir.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(p) = parent.filter(|p| !p.is_dir()) {
        eprintln!(
            "error: {what}: folder {} does not exist (nor does {}); only the last folder of \
             a path is created",
            dir.display(),
            p.display()
        );
        eprintln!("  = help: create the folders first (mkdir -p), or check the path");
        return Err(Failure::User);
    }
    match std::fs::create_dir(dir) {
        Ok(()) => {
            eprintln!("note: created folder {}", dir.display());
            Ok(())
        }
        Err(e) => {
            eprintln!("error: {what}: cannot create folder {}: {e}", dir.display());
            Err(Failure::User)
        }
    }
}

/// [`ensure_dir`] for the folder `path` goes in.
pub fn ensure_parent(path: &Path, what: &str) -> Result<(), Failure> {
    match path.parent() {
        Some(dir) => ensure_dir(dir, what),
        None => Ok(()),
    }
}

/// The files being written now, `(partial, final)`: what an interrupt reports.
static ACTIVE: std::sync::Mutex<Vec<(PathBuf, PathBuf)>> = std::sync::Mutex::new(Vec::new());

/// Whether Ctrl-C is caught (a fit keeps its best point) rather than ending the process.
static CATCH: AtomicBool = AtomicBool::new(false);
/// Whether a caught Ctrl-C came.
static CAUGHT: AtomicBool = AtomicBool::new(false);

/// Catch Ctrl-C from now on: [`interrupted`] tells; a second Ctrl-C ends the process.
pub fn catch_interrupts() {
    CATCH.store(true, Ordering::SeqCst);
}

/// Whether a caught Ctrl-C came.
pub fn interrupted() -> bool {
    CAUGHT.load(Ordering::SeqCst)
}

/// On Ctrl-C (SIGINT): say where the partial results of every file being written are and
/// that the files asked for are unchanged, then exit with 130 (unless [`catch_interrupts`]
/// asked to be told, the first time).
pub fn report_interrupts() {
    let _ = ctrlc::set_handler(|| {
        if CATCH.load(Ordering::SeqCst) && !CAUGHT.swap(true, Ordering::SeqCst) {
            eprintln!(
                "\nnote: interrupted: finishing with the best point so far (Ctrl-C again to quit)"
            );
            return;
        }
        let active = ACTIVE.lock().map(|a| a.clone()).unwrap_or_default();
        for (partial, path) in active {
            let kept = if path.exists() {
                format!("; {} is unchanged", path.display())
            } else {
                String::new()
            };
            eprintln!(
                "note: interrupted: the partial results are in {}{kept}",
                partial.display()
            );
        }
        std::process::exit(130);
    });
}

fn track(partial: &Path, path: &Path, on: bool) {
    if let Ok(mut a) = ACTIVE.lock() {
        a.retain(|(p, _)| p != partial);
        if on {
            a.push((partial.to_path_buf(), path.to_path_buf()));
        }
    }
}

/// A file being written under its `.partial` name.
pub struct Staged {
    path: PathBuf,
    partial: PathBuf,
    file: BufWriter<File>,
}

impl Staged {
    /// Start writing `path` (for `what`, e.g. "--out"): its folder is made if needed.
    pub fn create(path: &Path, what: &str) -> Result<Staged, Failure> {
        if path.is_dir() {
            eprintln!("error: {what}: {} is a folder", path.display());
            return Err(Failure::User);
        }
        ensure_parent(path, what)?;
        let partial = partial_path(path);
        match File::create(&partial) {
            Ok(f) => {
                track(&partial, path, true);
                Ok(Staged {
                    path: path.to_path_buf(),
                    partial,
                    file: BufWriter::new(f),
                })
            }
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", partial.display());
                Err(Failure::User)
            }
        }
    }

    /// The file is complete: give it its name.
    pub fn commit(mut self) -> Result<(), Failure> {
        track(&self.partial, &self.path, false);
        if let Err(e) = self.file.flush() {
            eprintln!("error: cannot write {}: {e}", self.partial.display());
            self.abandon();
            return Err(Failure::User);
        }
        std::fs::rename(&self.partial, &self.path).map_err(|e| {
            eprintln!(
                "error: cannot rename {} to {}: {e}",
                self.partial.display(),
                self.path.display()
            );
            Failure::User
        })
    }

    /// The run failed: keep what was written under the `.partial` name and say where.
    pub fn abandon(mut self) {
        track(&self.partial, &self.path, false);
        let _ = self.file.flush();
        let kept = if self.path.exists() {
            format!("; {} is unchanged", self.path.display())
        } else {
            String::new()
        };
        eprintln!(
            "note: the partial results are in {}{kept}",
            self.partial.display()
        );
    }
}

impl Write for Staged {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Write `bytes` to `path` whole: under the `.partial` name, then renamed.
pub fn write_whole(path: &Path, bytes: &[u8], what: &str) -> Result<(), Failure> {
    let mut s = Staged::create(path, what)?;
    if let Err(e) = s.write_all(bytes) {
        eprintln!("error: cannot write {}: {e}", s.partial.display());
        s.abandon();
        return Err(Failure::User);
    }
    s.commit()
}

/// Draw a file with `draw` (given the path to draw at: the `.partial` name), then rename it
/// to `path`; a failed drawing is left under the `.partial` name.
pub fn draw_whole(
    path: &Path,
    what: &str,
    draw: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), Failure> {
    if path.is_dir() {
        eprintln!("error: {what}: {} is a folder", path.display());
        return Err(Failure::User);
    }
    ensure_parent(path, what)?;
    let partial = partial_path(path);
    if let Err(e) = draw(&partial) {
        eprintln!("error: cannot draw {}: {e}", path.display());
        if partial.exists() {
            eprintln!("note: the partial drawing is in {}", partial.display());
        }
        return Err(Failure::User);
    }
    std::fs::rename(&partial, path).map_err(|e| {
        eprintln!(
            "error: cannot rename {} to {}: {e}",
            partial.display(),
            path.display()
        );
        Failure::User
    })
}
