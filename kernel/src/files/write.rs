//! Writing the files a user asks for (CSV, SVG, JSON, generated code, FMUs), one rule for
//! every command:
//!
//! - a regular file, or a new one, is written under `NAME.partial` in the same folder and
//!   renamed to `NAME` once complete, so a failed run leaves no truncated `NAME` and does
//!   not destroy the old one;
//! - a device (`/dev/null`, `/dev/full`), a named pipe, a socket, and `/dev/stdout`,
//!   `/dev/stderr`, `/dev/fd/N`, `/proc/self/fd/N` are written in place (opened for
//!   appending, never replaced or created);
//! - a symlink is followed and the same rule applied to its target: the link stays;
//! - no folder is created on the way to an output: the folder an output goes in must
//!   exist. An output that is itself a folder (the C target, a folder of plots) is created
//!   by [`ensure_output_dir`] when its parent exists.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written; its `Display` is the message a front end prints.
#[derive(Debug)]
pub enum WriteError {
    /// The folder the output goes in does not exist.
    NoFolder { folder: PathBuf },
    /// An output file was asked for at a folder.
    IsFolder { path: PathBuf },
    /// An output folder (or the folder of an output) is something else.
    NotFolder { path: PathBuf },
    /// The system refused (permissions, a full disk, `/dev/full`, a symlink loop).
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WriteError::NoFolder { folder } => write!(
                f,
                "folder {} does not exist; cellc creates no folder on the way to an output \
                 (create it first: mkdir -p {})",
                folder.display(),
                folder.display()
            ),
            WriteError::IsFolder { path } => write!(f, "{} is a folder", path.display()),
            WriteError::NotFolder { path } => write!(f, "{} is not a folder", path.display()),
            WriteError::Io { path, error } => {
                write!(f, "cannot write {}: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for WriteError {}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |error| WriteError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// `NAME.partial` next to `path`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Where an output goes.
enum Place {
    /// Written in place: a device, a pipe, `/dev/stdout`.
    Direct(PathBuf),
    /// Written under `partial`, renamed to `path` (a regular file's real path) when done.
    Staged { path: PathBuf, partial: PathBuf },
}

/// An output file being written (see the module's rules).
pub struct Output {
    file: BufWriter<File>,
    place: Place,
}

impl Output {
    /// Start writing `path`.
    pub fn create(path: &Path) -> Result<Output, WriteError> {
        let place = place(path)?;
        let file = match &place {
            Place::Direct(p) => std::fs::OpenOptions::new()
                .append(true)
                .open(p)
                .map_err(io(p))?,
            Place::Staged { path, partial } => {
                #[allow(clippy::disallowed_methods)] // the one writer of a user's files
                let file = File::create(partial).map_err(io(partial))?;
                if let Ok(m) = std::fs::metadata(path) {
                    // a replaced file keeps its permissions
                    let _ = file.set_permissions(m.permissions());
                }
                file
            }
        };
        Ok(Output {
            file: BufWriter::new(file),
            place,
        })
    }

    /// The file the output ends up in (a symlink's target).
    pub fn path(&self) -> &Path {
        match &self.place {
            Place::Direct(p) => p,
            Place::Staged { path, .. } => path,
        }
    }

    /// The `.partial` name it is written under, if it is staged.
    pub fn partial(&self) -> Option<&Path> {
        match &self.place {
            Place::Direct(_) => None,
            Place::Staged { partial, .. } => Some(partial),
        }
    }

    /// The output is complete: flush it and (if staged) give it its name.
    pub fn commit(mut self) -> Result<(), WriteError> {
        let at = self.partial().unwrap_or(self.path()).to_path_buf();
        self.file.flush().map_err(io(&at))?;
        match &self.place {
            Place::Direct(_) => Ok(()),
            Place::Staged { path, partial } => std::fs::rename(partial, path).map_err(io(path)),
        }
    }

    /// The run failed: flush what was written and give the `.partial` name it is under
    /// (`None` for an output written in place).
    pub fn abandon(mut self) -> Option<PathBuf> {
        let _ = self.file.flush();
        self.partial().map(Path::to_path_buf)
    }

    /// The run failed and what was written is of no use: remove the `.partial` file.
    pub fn discard(self) {
        if let Some(p) = self.abandon() {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Write `bytes` to `path` whole (see the module's rules); a failed write leaves no
/// `.partial` file behind.
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let mut out = Output::create(path)?;
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        let at = out.partial().unwrap_or(out.path()).to_path_buf();
        out.discard();
        return Err(WriteError::Io { path: at, error: e });
    }
    out.commit()
}

/// Make sure output folder `dir` exists: create it when its parent exists (`Ok(true)`), or
/// refuse when more is missing.
pub fn ensure_output_dir(dir: &Path) -> Result<bool, WriteError> {
    if dir.as_os_str().is_empty() || dir.is_dir() {
        return Ok(false);
    }
    if dir.exists() {
        return Err(WriteError::NotFolder {
            path: dir.to_path_buf(),
        });
    }
    check_folder(dir.parent())?;
    std::fs::create_dir(dir).map_err(io(dir))?;
    Ok(true)
}

/// The folder an output goes in must exist.
fn check_folder(folder: Option<&Path>) -> Result<(), WriteError> {
    let Some(folder) = folder.filter(|f| !f.as_os_str().is_empty()) else {
        return Ok(());
    };
    if folder.is_dir() {
        Ok(())
    } else if folder.exists() {
        Err(WriteError::NotFolder {
            path: folder.to_path_buf(),
        })
    } else {
        Err(WriteError::NoFolder {
            folder: folder.to_path_buf(),
        })
    }
}

/// How `path` is written: in place for anything but a regular file (or a new one), else
/// staged next to the file a chain of symlinks ends at.
fn place(path: &Path) -> Result<Place, WriteError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(WriteError::IsFolder {
                path: path.to_path_buf(),
            })
        }
        Ok(m) if !m.is_file() => return Ok(Place::Direct(path.to_path_buf())),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(path)(e)),
    }
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        if is_descriptor(&at) {
            return Ok(Place::Direct(path.to_path_buf()));
        }
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&at).map_err(io(&at))?;
                at = at.parent().unwrap_or(Path::new("")).join(to);
            }
            _ => {
                check_folder(at.parent())?;
                let partial = partial_path(&at);
                return Ok(Place::Staged { path: at, partial });
            }
        }
    }
    Err(io(path)(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        "too many levels of symbolic links",
    )))
}

/// A name for an open descriptor (`/dev/stdout`, `/dev/fd/1`, `/proc/self/fd/1`): written
/// in place even when it leads to a regular file.
fn is_descriptor(p: &Path) -> bool {
    p.starts_with("/proc")
        || p.starts_with("/dev/fd")
        || ["/dev/stdout", "/dev/stderr", "/dev/stdin"]
            .iter()
            .any(|d| p == Path::new(d))
}
