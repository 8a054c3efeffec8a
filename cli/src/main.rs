//! `cellc`: the command-line front end of the cellarray compiler.
//!
//! Parses arguments (clap), calls the `cellc` library's entry points, prints results on
//! stdout and diagnostics on stderr. Exit codes: 0 success, 1 user error (bad model, bad
//! arguments), 2 internal error (a bug: a panic is caught and reported as one).

/// `println!` and friends for the whole crate (they shadow std's): standard output and
/// error through [`stdio`], which never panics on a closed pipe or a full device.
macro_rules! println {
    () => { $crate::stdio::out(format_args!("\n")) };
    ($($t:tt)*) => { $crate::stdio::out(format_args!("{}\n", format_args!($($t)*))) };
}
macro_rules! print {
    ($($t:tt)*) => { $crate::stdio::out(format_args!($($t)*)) };
}
macro_rules! eprintln {
    () => { $crate::stdio::err(format_args!("\n")) };
    ($($t:tt)*) => { $crate::stdio::err(format_args!("{}\n", format_args!($($t)*))) };
}
macro_rules! eprint {
    ($($t:tt)*) => { $crate::stdio::err(format_args!($($t)*)) };
}

mod analyze;
mod check;
mod cli;
mod common;
mod draw;
mod emit;
mod explain;
mod explore;
mod fit;
mod fmt;
mod linearize;
mod lsp;
mod matrices;
mod mc;
mod moment_arms;
mod output;
mod plot_design;
mod report;
mod similarity;
mod simulate;
mod stdio;
mod sweep;
mod topology;
mod trim;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    output::report_interrupts();
    std::panic::set_hook(Box::new(|info| {
        eprintln!("internal error: {info}");
        eprintln!("this is a bug in cellc; please report it with the input that caused it");
    }));
    let cli = match cli::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 1 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match std::panic::catch_unwind(move || cli::run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(common::Failure::User)) => ExitCode::from(1),
        Ok(Err(common::Failure::Internal)) => ExitCode::from(2),
        Ok(Err(common::Failure::Interrupted)) => ExitCode::from(130),
        Err(_) => ExitCode::from(2),
    }
}
