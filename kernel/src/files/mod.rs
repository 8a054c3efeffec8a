//! Every file the tools read or write for a user goes through here: [`read`] opens what is
//! read (model files, data files, lists) with a size cap, refusing devices and never
//! blocking on a named pipe; [`write`] writes what is made (CSV, SVG, generated code,
//! FMUs), replacing a regular file atomically and writing a device, a pipe or a symlink's
//! target in place.

pub mod read;
pub mod write;

pub use read::{identity, open_limited, read_limited, read_text, FileId, Limited, MAX_TEXT_BYTES};
pub use write::{ensure_output_dir, partial_path, write_whole, Output, WriteError};
