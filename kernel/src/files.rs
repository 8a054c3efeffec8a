//! Opening the files a user names (model files, data files): regular files, pipes and a
//! terminal are read; a directory or a device such as `/dev/zero` is refused before
//! anything is read; reading past a size limit is an error that names the limit, never a
//! silent truncation.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// `path` opened for reading at most `limit` bytes; `what` names the kind of file in the
/// error past the limit ("a model file").
pub fn open_limited(
    path: &Path,
    limit: u64,
    what: &'static str,
) -> std::io::Result<Limited<std::fs::File>> {
    let file = std::fs::File::open(path)?;
    let kind = file.metadata()?.file_type();
    if kind.is_dir() {
        return Err(Error::new(ErrorKind::InvalidInput, "it is a directory"));
    }
    #[cfg(unix)]
    {
        use std::io::IsTerminal;
        use std::os::unix::fs::FileTypeExt;
        if kind.is_block_device() || (kind.is_char_device() && !file.is_terminal()) {
            return Err(Error::new(
                ErrorKind::InvalidInput,
                "it is a device, not a file (pipes and standard input are read)",
            ));
        }
    }
    Ok(Limited {
        inner: file,
        left: limit,
        limit,
        what,
    })
}

/// A reader that fails once more than its limit has been read.
pub struct Limited<R> {
    inner: R,
    left: u64,
    limit: u64,
    what: &'static str,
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
        self.left -= n as u64;
        Ok(n)
    }
}
