//! The formatter's promises checked on one model text: it formats, formatting again changes
//! nothing, and the formatted text compiles to the same diagnostics (codes and messages) and
//! to the same stamped equations (every array and system, compared as `StateSpace` Debug text).

use std::path::Path;

use cellc::driver::{compile_str_in, Compilation};
use cellc::syntax::{format_source, FormatError};

/// What [`check`] found about a text whose promises hold.
#[derive(Debug, PartialEq, Eq)]
pub enum Checked {
    /// Formatted; `models` arrays and systems stamped the same before and after.
    Formatted { models: usize, changed: bool },
    /// Refused: the text has syntax errors.
    Refused,
}

/// Check the formatter on `text` (imports relative to `dir`); a broken promise is an `Err`.
pub fn check(name: &str, text: &str, dir: &Path) -> Result<Checked, String> {
    let once = match format_source(0, text) {
        Ok(s) => s,
        Err(FormatError::Syntax(_)) => return Ok(Checked::Refused),
        Err(FormatError::Internal(e)) => return Err(format!("{name}: {e}")),
    };
    let twice = format_source(0, &once).map_err(|e| format!("{name}: formatted text: {e:?}"))?;
    if twice != once {
        return Err(format!(
            "{name}: formatting is not idempotent:\n{}",
            crate::golden::diff(&once, &twice)
        ));
    }
    let before = compile_str_in(name, text, dir, None);
    let after = compile_str_in(name, &once, dir, None);
    let (b, a) = (outline(&before), outline(&after));
    if b != a {
        return Err(format!(
            "{name}: the formatted model differs:\n{}\n--- formatted ---\n{once}",
            crate::golden::diff(&b, &a)
        ));
    }
    Ok(Checked::Formatted {
        models: models(&before).len(),
        changed: once != text,
    })
}

fn models(c: &Compilation) -> Vec<String> {
    c.module.as_ref().map_or_else(Vec::new, |m| {
        let arrays = m.arrays.iter().map(|a| a.name.clone());
        arrays
            .chain(m.systems.iter().map(|s| s.name.clone()))
            .collect()
    })
}

/// The diagnostics' codes and messages, and every model's stamped equations (or stamping
/// error), as text.
fn outline(c: &Compilation) -> String {
    let mut out = String::new();
    for d in &c.diagnostics {
        out.push_str(&format!("{} {}\n", d.code, d.message));
    }
    if c.has_errors() {
        return out;
    }
    for name in models(c) {
        match cellc::driver::stamp_compiled(c, &name) {
            Ok(ss) => out.push_str(&format!("{name}: {ss:?}\n")),
            Err(e) => out.push_str(&format!("{name}: cannot stamp: {}\n", stamp_error(&e))),
        }
    }
    out
}

fn stamp_error(e: &cellc::driver::EmitError) -> String {
    match e {
        cellc::driver::EmitError::Source { count } => format!("{count} errors"),
        cellc::driver::EmitError::Stamp(e) => e.to_string(),
    }
}
