//! `cellc fmt FILE…`: rewrite model files in the canonical layout
//! (`cellc::syntax::format_source`); `--check` changes nothing and lists the files that
//! would change. A file that does not parse is left untouched, its diagnostics printed.

use std::path::{Path, PathBuf};

use cellc::diagnostics::SourceMap;
use cellc::syntax::{format_source, FormatError};

use crate::common::{color, Failure, Outcome};

pub const HELP: &str =
    "Examples:\n  cellc fmt examples/arm26.cell\n  cellc fmt --check models/*.cell\n\n\
                        Rewrites each file in the one canonical layout (comments kept where they \
                        are).\nWith --check, writes nothing, prints each file that would change \
                        and exits 1 if any would.\nA file with syntax errors is left untouched; \
                        its diagnostics are printed and the exit code is 1.";

#[derive(clap::Args)]
pub struct FmtArgs {
    /// The `.cell` files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Write nothing; list the files that are not formatted and exit 1 if there are any.
    #[arg(long)]
    pub check: bool,
}

/// What became of one file.
enum Done {
    Unchanged,
    Changed,
    Failed,
    Bug,
}

pub fn run(args: FmtArgs) -> Outcome {
    let done: Vec<Done> = args.files.iter().map(|f| one(f, args.check)).collect();
    let count = |f: fn(&Done) -> bool| done.iter().filter(|d| f(d)).count();
    if count(|d| matches!(d, Done::Bug)) > 0 {
        return Err(Failure::Internal);
    }
    let failed = count(|d| matches!(d, Done::Failed));
    let changed = count(|d| matches!(d, Done::Changed));
    if args.check && changed > 0 {
        let s = cellc::diagnostics::plural(changed);
        eprintln!(
            "error: {changed} file{s} would be reformatted (run `cellc fmt` on {})",
            if changed == 1 { "it" } else { "them" }
        );
    }
    if failed > 0 || args.check && changed > 0 {
        return Err(Failure::User);
    }
    Ok(())
}

fn one(file: &Path, check: bool) -> Done {
    let shown = file.display().to_string();
    let text =
        match cellc::files::read_limited(file, cellc::driver::MAX_MODEL_BYTES, "a model file") {
            Ok(bytes) => match String::from_utf8(bytes) {
                Ok(t) => t,
                Err(_) => {
                    eprintln!("error: {shown} is not UTF-8 text; it was left as it was");
                    return Done::Failed;
                }
            },
            Err(e) => {
                eprintln!("error: cannot read {shown}: {e}");
                return Done::Failed;
            }
        };
    let mut sources = SourceMap::new();
    let id = sources.add(shown.clone(), text.clone());
    let formatted = match format_source(id, &text) {
        Ok(f) => f,
        Err(FormatError::Syntax(d)) => {
            eprint!("{}", sources.render(&d, color()));
            let n = d.iter().filter(|d| d.is_error()).count();
            eprintln!(
                "{}; it was left as it was",
                cellc::driver::summary(&shown, n)
            );
            return Done::Failed;
        }
        Err(FormatError::Internal(e)) => {
            eprintln!("internal error: {shown}: {e}");
            return Done::Bug;
        }
    };
    if formatted == text {
        return Done::Unchanged;
    }
    if check {
        println!("{shown}");
        return Done::Changed;
    }
    match write_replacing(file, &formatted) {
        Ok(()) => Done::Changed,
        Err(e) => {
            eprintln!("error: cannot write {shown}: {e}; it was left as it was");
            Done::Failed
        }
    }
}

/// Write `text` over `file` through the one writer (beside it, then renamed over it, so a
/// failed write leaves the original whole), keeping the file's permissions.
fn write_replacing(file: &Path, text: &str) -> Result<(), cellc::files::WriteError> {
    let permissions = std::fs::metadata(file).map(|m| m.permissions()).ok();
    cellc::files::write_whole(file, text.as_bytes())?;
    if let Some(p) = permissions {
        let _ = std::fs::set_permissions(file, p);
    }
    Ok(())
}
