//! Macro-cells nested to random widths and depths: a few lines of text that stand for up to
//! 10^k cells. Each must be refused with E0130 when its expansion passes the limit — found
//! before anything is expanded, so the refusal is as quick as a small model — and compile
//! and stamp when it does not. A model past the limit that compiles, a refusal without
//! E0130, or a panic is a finding.

use std::path::Path;

use crate::{panic_text, Finding, Rng};

/// A nested model and the cells and masses its top array stands for (saturating).
pub struct Nested {
    pub text: String,
    pub size: u64,
}

/// `depth` levels of arrays of `width` cells (in parallel, or some in series with masses),
/// each level's cell the macro-cell of a system around the level below.
pub fn generate(rng: &mut Rng) -> Nested {
    let width = 2 + rng.below(11);
    let depth = 1 + rng.below(12);
    let series = rng.chance(30);
    let mut text = String::from("cell C { param k = 1.0; input u; force = k*(xR - xL) + u; }\n");
    let mut prev = "C".to_string();
    let mut size: u64 = 1;
    let mut single = true;
    for i in 1..=depth {
        let (fp, masses) = if series {
            let front = std::iter::once("#".to_string())
                .chain((0..width).map(|_| "1".to_string()))
                .collect::<Vec<_>>()
                .join(" | ");
            let back = (0..width)
                .map(|_| "1".to_string())
                .chain(std::iter::once("#".to_string()))
                .collect::<Vec<_>>()
                .join(" | ");
            (format!("[{front} ; {back}]"), width as u64 - 1)
        } else {
            (format!("[# | {:X} ; {width} | #]", (1u64 << width) - 1), 0)
        };
        // a group needs cells of one input: every level below grouped too
        let group = if single && rng.chance(60) {
            format!(" group all = [1..{width}];")
        } else {
            single = false;
            String::new()
        };
        text +=
            &format!("array A{i} {{ cell = {prev}; mass = 1.0; fingerprint = {fp};{group} }}\n");
        size = size.saturating_mul(width as u64).saturating_add(masses);
        if i < depth {
            text += &format!(
                "system S{i} {{ node left port; node right port; element a = A{i} between left right; }}\ncell M{i} = system S{i};\n"
            );
            prev = format!("M{i}");
        }
    }
    Nested { text, size }
}

/// Compile `n` and check the limit's answer: refused past the limit; below it, compiled
/// (when small enough to compile quickly) and refused by a limit one less than its size, so
/// the count is exact.
pub fn check(n: &Nested, dir: &Path) -> Result<(), Finding> {
    let finding = |what: String| Finding {
        what,
        input: n.text.clone(),
    };
    let compile = |max_cells: u64| {
        std::panic::catch_unwind(|| {
            cellc::driver::compile_str_in_with(
                "nested.cell",
                &n.text,
                dir,
                None,
                &cellc::CompileOptions { max_cells },
            )
        })
        .map_err(|p| finding(format!("panic: {}", panic_text(p))))
    };
    let refused = |c: &cellc::Compilation| c.errors().any(|d| d.code == "E0130");
    let limit = cellc::sema::size::MAX_CELLS;
    if n.size > limit {
        if !refused(&compile(limit)?) {
            return Err(finding(format!(
                "a model of {} cells and masses (limit {limit}) was not refused with E0130",
                n.size
            )));
        }
        return Ok(());
    }
    if n.size <= 100_000 {
        let c = compile(limit)?;
        if c.has_errors() {
            return Err(finding(format!(
                "a model of {} cells and masses, under the limit, has errors: {}",
                n.size,
                c.render(false)
            )));
        }
    }
    if !refused(&compile(n.size - 1)?) {
        return Err(finding(format!(
            "a model of {} cells and masses was not refused by a limit of {}",
            n.size,
            n.size - 1
        )));
    }
    Ok(())
}
