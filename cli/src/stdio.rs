//! The CLI's standard output and standard error, which never panic. A closed standard
//! output (`cellc … | head`) ends the command quietly with exit 0, as `head` asked for no
//! more; another failure of standard output (`> /dev/full`) is an error, exit 1. A failing
//! standard error (closed, full) is ignored: there is nowhere left to report it, and the
//! command ends with its own exit code. The crate's
//! `println!`, `print!`, `eprintln!` and `eprint!` are defined in `main.rs` over these.

use std::io::Write;

/// Standard output could not be written: end the command (quietly for a closed pipe).
pub fn out_failed(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    err(format_args!(
        "error: cannot write to standard output: {e}\n"
    ));
    std::process::exit(1);
}

/// Write to standard error; a failure is ignored.
pub fn err(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// Write to standard output; a failure ends the command (see [`out_failed`]).
pub fn out(args: std::fmt::Arguments<'_>) {
    if let Err(e) = crate::stdio::stdout().write_fmt(args) {
        out_failed(&e);
    }
}

/// Standard output as a writer whose failures end the command (see [`out_failed`]): what
/// the subcommands write their results to.
pub struct Stdout(std::io::StdoutLock<'static>);

/// Standard output, locked (see [`Stdout`]).
pub fn stdout() -> Stdout {
    Stdout(std::io::stdout().lock())
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(|e| out_failed(&e))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(|e| out_failed(&e))
    }
}
