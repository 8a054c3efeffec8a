//! Opening the files a user names for reading (model files, imports, data files, lists,
//! postures): regular files, pipes and a terminal are read; a directory, a socket or a
//! device such as `/dev/zero` is refused before anything is read; a named pipe is opened
//! without blocking (a pipe nobody writes to is an error, not a hang); reading past a size
//! limit is an error that names the limit, never a silent truncation. Nothing else in the
//! workspace opens a user's file for reading (`clippy.toml` forbids the direct calls).

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The most bytes a text file that is neither a model nor a data file may have (64 MiB):
/// a fingerprint list (`draw --list`, `enumerate --cells`), a posture (`linearize --at`),
/// a design CSV (`plot-design`).
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// `path` opened for reading at most `limit` bytes; `what` names the kind of file in the
/// error past the limit ("a model file").
pub fn open_limited(
    path: &Path,
    limit: u64,
    what: &'static str,
) -> std::io::Result<Limited<std::fs::File>> {
    let file = open_without_blocking(path)?;
    let kind = file.metadata()?.file_type();
    if kind.is_dir() {
        return Err(Error::new(ErrorKind::InvalidInput, "it is a directory"));
    }
    let pipe = streamed(&file, kind)?;
    let mut limited = Limited::new(file, limit, what);
    limited.pipe = pipe;
    Ok(limited)
}

/// Whether `file` is a pipe (read as a stream); a device that is not a terminal, or a
/// socket, is refused.
#[cfg(unix)]
fn streamed(file: &std::fs::File, kind: std::fs::FileType) -> std::io::Result<bool> {
    use std::io::IsTerminal;
    use std::os::unix::fs::FileTypeExt;
    if kind.is_block_device() || (kind.is_char_device() && !file.is_terminal()) {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "it is a device, not a file (pipes and standard input are read)",
        ));
    }
    if kind.is_socket() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "it is a socket, not a file (pipes and standard input are read)",
        ));
    }
    Ok(kind.is_fifo())
}

#[cfg(not(unix))]
fn streamed(_: &std::fs::File, _: std::fs::FileType) -> std::io::Result<bool> {
    Ok(false)
}

/// The bytes of `path`, read through [`open_limited`].
pub fn read_limited(path: &Path, limit: u64, what: &'static str) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    open_limited(path, limit, what)?.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The UTF-8 text of `path`, read through [`open_limited`].
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> std::io::Result<String> {
    String::from_utf8(read_limited(path, limit, what)?)
        .map_err(|_| Error::new(ErrorKind::InvalidData, "it is not UTF-8 text"))
}

/// What identifies a file however it is named (symlinks, `..`, `/dev/stdin` for a pipe):
/// its device and inode on Unix, its canonical path elsewhere.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileId(
    #[cfg(unix)] (u64, u64),
    #[cfg(not(unix))] std::path::PathBuf,
);

/// The [`FileId`] of `path` (an error when it does not exist).
pub fn identity(path: &Path) -> std::io::Result<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path)?;
        Ok(FileId((m.dev(), m.ino())))
    }
    #[cfg(not(unix))]
    {
        path.canonicalize().map(FileId)
    }
}

/// Open for reading without waiting for a named pipe's writer (`O_NONBLOCK`), then make
/// reads block again, so a pipe with a writer is read as a stream and one without reads
/// as empty.
#[cfg(unix)]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    #[allow(clippy::disallowed_methods)] // the one place a user's file is opened for reading
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let fd = file.as_raw_fd();
    // SAFETY: `fd` is open (owned by `file`, alive for both calls); F_GETFL/F_SETFL only
    // read and set the descriptor's status flags.
    let ok = unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) >= 0
    };
    if !ok {
        return Err(Error::last_os_error());
    }
    Ok(file)
}

#[cfg(not(unix))]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    #[allow(clippy::disallowed_methods)] // the one place a user's file is opened for reading
    std::fs::File::open(path)
}

/// A reader that fails once more than its limit has been read, and (for a pipe) when the
/// pipe ends before anything was written to it.
pub struct Limited<R> {
    inner: R,
    left: u64,
    limit: u64,
    what: &'static str,
    pipe: bool,
}

impl<R: Read> Limited<R> {
    /// `inner` (standard input, say) read at most `limit` bytes.
    pub fn new(inner: R, limit: u64, what: &'static str) -> Limited<R> {
        Limited {
            inner,
            left: limit,
            limit,
            what,
            pipe: false,
        }
    }
}

impl<R: Read> Read for Limited<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n as u64 > self.left {
            return Err(Error::new(
                ErrorKind::InvalidData,
                format!(
                    "it is longer than {} MiB, the most {} may have",
                    self.limit >> 20,
                    self.what
                ),
            ));
        }
        if n == 0 && !buf.is_empty() && self.pipe && self.left == self.limit {
            return Err(Error::new(
                ErrorKind::InvalidInput,
                "it is a pipe and nothing was written to it (a named pipe needs its writer \
                 running when cellc reads it)",
            ));
        }
        self.left -= n as u64;
        Ok(n)
    }
}
