//! Fingerprints (thesis §2.4; docs/method.md §4): the compact text form of layered arrays.
//!
//! `[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]`: per layer (split by `|`) and per mass of the layer
//! (split by `,`), the front row gives a hex mask over the previous layer's cells (bit 0 = its
//! first cell; `#` for the left end) and the back row how many cells leave the mass to the
//! right (`#` for the right end). This module validates the raw rows, converts a fingerprint
//! to a [`Topology`], recognises layered topologies and prints the canonical text form.

use std::fmt;

use super::Topology;
use crate::diagnostics::{agree, plural, Diagnostic};
use crate::syntax::ast::FingerprintAst;

/// The most cells a fingerprint may describe.
pub const MAX_CELLS: usize = 10_000_000;

/// One mass of a fingerprint: its incoming mask (`None` = `#`, the left end) as 0-based
/// positions among the previous layer's cells, and its outgoing count (`None` = `#`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct FpMass {
    pub front: Option<Vec<usize>>,
    pub back: Option<usize>,
}

/// A validated fingerprint: layers of masses.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Fingerprint {
    pub layers: Vec<Vec<FpMass>>,
}

/// Which row of a fingerprint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    Front,
    Back,
}

/// Where in a fingerprint an error is (0-based layer and entry).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FpEntryRef {
    Whole,
    /// One layer in one row.
    Layer(Row, usize),
    /// One entry.
    Entry(Row, usize, usize),
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FpError {
    pub at: FpEntryRef,
    pub message: String,
    pub label: String,
    pub help: Option<String>,
}

fn err(at: FpEntryRef, message: String, label: impl Into<String>) -> FpError {
    FpError {
        at,
        message,
        label: label.into(),
        help: None,
    }
}

impl FpError {
    fn help(mut self, h: impl Into<String>) -> FpError {
        self.help = Some(h.into());
        self
    }
}

/// A layered topology recognised from G/H, with the renumbering it needed:
/// fingerprint cell `i` is original cell `cell_order[i]`, likewise masses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layered {
    pub fingerprint: Fingerprint,
    pub cell_order: Vec<usize>,
    pub mass_order: Vec<usize>,
}

/// The most errors one fingerprint reports: each error shows the fingerprint's line, so a
/// long line with an error per entry would make the report grow with the square of the text.
pub const MAX_ERRORS: usize = 16;

/// Keep the first [`MAX_ERRORS`] errors; the last one kept says how many were left out.
fn cap(mut errs: Vec<FpError>) -> Vec<FpError> {
    if errs.len() > MAX_ERRORS {
        let left_out = errs.len() - MAX_ERRORS;
        errs.truncate(MAX_ERRORS);
        let last = &mut errs[MAX_ERRORS - 1];
        let more = format!(
            "{left_out} more error{} in this fingerprint {} not shown; fix these first",
            plural(left_out),
            agree(left_out, "is", "are")
        );
        last.help = Some(match last.help.take() {
            Some(h) => format!("{h}\n{more}"),
            None => more,
        });
    }
    errs
}

/// Hex digits of a mask without its `&` and leading zeros: its width.
fn mask_width(s: &str) -> usize {
    s.strip_prefix('&')
        .unwrap_or(s)
        .trim_start_matches('0')
        .len()
}

/// Set bits of a hex mask, least significant digit last (bit 0 = previous layer's first cell).
fn parse_mask(s: &str) -> Option<Vec<usize>> {
    let digits = s.strip_prefix('&').unwrap_or(s);
    if digits.is_empty() {
        return None;
    }
    let mut bits = Vec::new();
    for (k, c) in digits.chars().rev().enumerate() {
        let d = c.to_digit(16)?;
        for j in 0..4 {
            if d & (1 << j) != 0 {
                bits.push(4 * k + j);
            }
        }
    }
    Some(bits)
}

impl Fingerprint {
    /// Validate raw rows (entries as written) into a fingerprint, reporting every error.
    pub fn from_rows(front: &[Vec<&str>], back: &[Vec<&str>]) -> Result<Fingerprint, Vec<FpError>> {
        use FpEntryRef::*;
        let mut errs = Vec::new();
        let nl = front.len();
        if back.len() != nl {
            errs.push(
                err(
                    Whole,
                    format!(
                        "the front row has {} layer{} but the back row has {}",
                        nl,
                        plural(nl),
                        back.len()
                    ),
                    "rows of unequal length",
                )
                .help("both rows list the same layers: separate layers with `|` in each row"),
            );
            return Err(errs);
        }
        if nl < 2 {
            errs.push(
                err(Whole, "a fingerprint needs at least two layers".into(), "only one layer")
                    .help("the first layer is the left end `#`, the last the right end: `[# | 1 ; 1 | #]`"),
            );
            return Err(errs);
        }
        let mut layers: Vec<Vec<FpMass>> = Vec::with_capacity(nl);
        let mut ok = true;
        // cells leaving the previous layer, when it was valid: bounds the width of a mask
        let mut prev_cells: Option<usize> = None;
        for k in 0..nl {
            match layer(k, nl, &front[k], &back[k], prev_cells, &mut errs) {
                Some(masses) => {
                    prev_cells = Some(masses.iter().filter_map(|m| m.back).sum());
                    layers.push(masses);
                }
                None => {
                    ok = false;
                    prev_cells = None;
                }
            }
        }
        if !ok {
            return Err(cap(errs));
        }
        let total: usize = layers.iter().flatten().filter_map(|m| m.back).sum();
        if total > MAX_CELLS {
            errs.push(err(
                Whole,
                format!("the fingerprint has {total} cells; at most {MAX_CELLS} are supported"),
                "too many cells",
            ));
            return Err(errs);
        }
        coverage(&layers, &mut errs);
        if errs.is_empty() {
            Ok(Fingerprint { layers })
        } else {
            Err(cap(errs))
        }
    }

    /// Validate a parsed fingerprint, turning errors into located diagnostics.
    pub fn from_ast(ast: &FingerprintAst) -> Result<Fingerprint, Vec<Diagnostic>> {
        fn rows(r: &[crate::syntax::ast::LayerAst]) -> Vec<Vec<&str>> {
            r.iter()
                .map(|l| l.entries.iter().map(|(s, _)| s.as_str()).collect())
                .collect()
        }
        Fingerprint::from_rows(&rows(&ast.front), &rows(&ast.back)).map_err(|errs| {
            errs.into_iter()
                .map(|e| {
                    let row = |r: Row| match r {
                        Row::Front => &ast.front,
                        Row::Back => &ast.back,
                    };
                    let span = match e.at {
                        FpEntryRef::Whole => ast.span,
                        FpEntryRef::Layer(r, k) => row(r).get(k).map_or(ast.span, |l| {
                            match (l.entries.first(), l.entries.last()) {
                                (Some(a), Some(b)) => a.1.to(b.1),
                                _ => l.span,
                            }
                        }),
                        FpEntryRef::Entry(r, k, i) => row(r)
                            .get(k)
                            .and_then(|l| l.entries.get(i))
                            .map_or(ast.span, |x| x.1),
                    };
                    let d =
                        Diagnostic::error("E0300", format!("malformed fingerprint: {}", e.message))
                            .at(span, e.label);
                    match e.help {
                        Some(h) => d.help(h),
                        None => d,
                    }
                })
                .collect()
        })
    }

    pub fn masses(&self) -> usize {
        self.layers.iter().map(Vec::len).sum()
    }
    pub fn cells(&self) -> usize {
        self.layers.iter().flatten().filter_map(|m| m.back).sum()
    }

    /// Cells numbered layer by layer in the order the masses list them; masses likewise.
    pub fn to_topology(&self) -> Topology {
        let mut left = Vec::with_capacity(self.cells());
        let mut right = vec![0usize; self.cells()];
        let mut mass = 0usize;
        let mut layer_first_cell = 0usize;
        for (k, layer) in self.layers.iter().enumerate() {
            let first_mass = mass;
            if k > 0 {
                for (i, m) in layer.iter().enumerate() {
                    for &b in m.front.as_deref().unwrap_or(&[]) {
                        right[layer_first_cell + b] = first_mass + i;
                    }
                }
                layer_first_cell += self.layer_cells(k - 1);
            }
            for m in layer {
                for _ in 0..m.back.unwrap_or(0) {
                    left.push(mass);
                }
                mass += 1;
            }
        }
        Topology {
            masses: mass,
            left,
            right,
        }
    }

    fn layer_cells(&self, k: usize) -> usize {
        self.layers[k].iter().filter_map(|m| m.back).sum()
    }

    /// Recognise a layered topology: every cell goes from one layer of masses to the next,
    /// the left end alone in the first layer, the right end alone in the last. Masses keep
    /// their relative order within a layer and cells within a mass, so a fingerprint's own
    /// topology gives back the same fingerprint.
    pub fn from_topology(t: &Topology) -> Option<Layered> {
        let m = t.masses;
        if m < 2 || t.cells() == 0 {
            return None;
        }
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); m];
        let mut incoming: Vec<Vec<usize>> = vec![Vec::new(); m];
        for n in 0..t.cells() {
            out[t.left[n]].push(n);
            incoming[t.right[n]].push(n);
        }
        let mut layer = vec![usize::MAX; m];
        layer[0] = 0;
        let mut queue = std::collections::VecDeque::from([0usize]);
        while let Some(a) = queue.pop_front() {
            for &n in &out[a] {
                let b = t.right[n];
                if layer[b] == usize::MAX {
                    layer[b] = layer[a] + 1;
                    queue.push_back(b);
                } else if layer[b] != layer[a] + 1 {
                    return None;
                }
            }
        }
        if layer.contains(&usize::MAX) {
            return None;
        }
        let last = layer[m - 1];
        for k in 0..m {
            let end = k == m - 1;
            if (layer[k] == last) != end || (out[k].is_empty() != end) {
                return None;
            }
        }
        let mut mass_order: Vec<usize> = (0..m).collect();
        mass_order.sort_by_key(|&k| (layer[k], k));
        let mut by_layer: Vec<Vec<usize>> = vec![Vec::new(); last + 1];
        for &k in &mass_order {
            by_layer[layer[k]].push(k);
        }
        let mut cell_order = Vec::with_capacity(t.cells());
        let mut pos = vec![0usize; t.cells()]; // position of a cell among its layer's cells
        let mut layers = Vec::with_capacity(last + 1);
        for (l, masses) in by_layer.iter().enumerate() {
            let mut row = Vec::with_capacity(masses.len());
            for &k in masses {
                let front = (l > 0).then(|| {
                    let mut bits: Vec<usize> = incoming[k].iter().map(|&n| pos[n]).collect();
                    bits.sort_unstable();
                    bits
                });
                row.push(FpMass {
                    front,
                    back: (l < last).then_some(out[k].len()),
                });
            }
            let mut p = 0;
            for &k in masses {
                for &n in &out[k] {
                    pos[n] = p;
                    p += 1;
                    cell_order.push(n);
                }
            }
            layers.push(row);
        }
        Some(Layered {
            fingerprint: Fingerprint { layers },
            cell_order,
            mass_order,
        })
    }
}

/// Layer `k` of `nl` from its front entries `f` and back entries `b` (`prev_cells` cells leave
/// the previous layer, when that layer is valid); `None` once an error is pushed (every entry
/// is still checked).
fn layer(
    k: usize,
    nl: usize,
    f: &[&str],
    b: &[&str],
    prev_cells: Option<usize>,
    errs: &mut Vec<FpError>,
) -> Option<Vec<FpMass>> {
    use FpEntryRef::*;
    if f.is_empty() || b.is_empty() {
        for (row, r) in [(Row::Front, f), (Row::Back, b)] {
            if r.is_empty() {
                errs.push(
                    err(
                        Layer(row, k),
                        format!("layer {} is empty", k + 1),
                        "empty layer",
                    )
                    .help("every layer lists at least one mass; remove the extra `|`"),
                );
            }
        }
        return None;
    }
    if f.len() != b.len() {
        errs.push(
            err(
                Layer(Row::Back, k),
                format!(
                    "layer {} lists {} mass{} in the front row but {} in the back row",
                    k + 1,
                    f.len(),
                    agree(f.len(), "", "es"),
                    b.len()
                ),
                format!("{} entr{} here", b.len(), agree(b.len(), "y", "ies")),
            )
            .help("each mass of a layer has one front entry and one back entry"),
        );
        return None;
    }
    let mut ok = true;
    let mut masses = Vec::with_capacity(f.len());
    for (i, (&fe, &be)) in f.iter().zip(b.iter()).enumerate() {
        let front = front_entry(k, i, fe, prev_cells, errs).unwrap_or_else(|()| {
            ok = false;
            None
        });
        let back = back_entry(k, nl, i, be, errs).unwrap_or_else(|()| {
            ok = false;
            None
        });
        masses.push(FpMass { front, back });
    }
    if (k == 0 || k == nl - 1) && masses.len() != 1 {
        let (row, what) = if k == 0 {
            (Row::Front, "left")
        } else {
            (Row::Back, "right")
        };
        errs.push(
            err(
                Layer(row, k),
                format!(
                    "layer {} is the {what} end and holds exactly one mass, not {}",
                    k + 1,
                    masses.len()
                ),
                "one mass expected",
            )
            .help("an array has one left end and one right end"),
        );
        ok = false;
    }
    ok.then_some(masses)
}

/// Front entry `i` of layer `k`: `#` (the left end, only in layer 0) or the hex mask of the
/// cells of the previous layer it takes (`prev_cells` of them, when known: a mask with more
/// digits than they need is refused before it is decoded). `Err` once an error is pushed.
fn front_entry(
    k: usize,
    i: usize,
    fe: &str,
    prev_cells: Option<usize>,
    errs: &mut Vec<FpError>,
) -> Result<Option<Vec<usize>>, ()> {
    let at = FpEntryRef::Entry(Row::Front, k, i);
    if fe == "#" {
        if k != 0 {
            errs.push(
                err(
                    at,
                    format!("`#` in the front row of layer {}", k + 1),
                    "`#` marks the left end",
                )
                .help("`#` belongs only in the first layer of the front row; write a hex mask of the previous layer's cells"),
            );
            return Err(());
        }
        return Ok(None);
    }
    if let Some(n_prev) = prev_cells.filter(|_| k > 0) {
        let (width, most) = (mask_width(fe), n_prev.div_ceil(4));
        if width > most
            && fe
                .strip_prefix('&')
                .unwrap_or(fe)
                .chars()
                .all(|c| c.is_ascii_hexdigit())
        {
            errs.push(
                err(
                    at,
                    format!(
                        "mask of layer {} is {width} hex digits wide, but only {n_prev} cell{} leave{} layer {k}",
                        k + 1,
                        plural(n_prev),
                        agree(n_prev, "s", ""),
                    ),
                    "mask wider than the previous layer",
                )
                .help(format!(
                    "a mask has one bit per cell of the previous layer: at most {most} hex digit{} here (bits 0..{})",
                    plural(most),
                    n_prev.saturating_sub(1)
                )),
            );
            return Err(());
        }
    }
    match parse_mask(fe) {
        Some(_) if k == 0 => {
            errs.push(
                err(
                    at,
                    "the first layer is the left end and has no incoming cells".into(),
                    "expected `#`",
                )
                .help("write `#` here"),
            );
            Err(())
        }
        Some(bits) if bits.is_empty() => {
            errs.push(
                err(
                    at,
                    format!("mask `{fe}` in layer {} selects no cells", k + 1),
                    "empty mask",
                )
                .help("every mass takes at least one cell of the previous layer"),
            );
            Err(())
        }
        Some(bits) => Ok(Some(bits)),
        None => {
            errs.push(err(
                at,
                format!("`{fe}` is not a hex mask"),
                "expected hex digits",
            ));
            Err(())
        }
    }
}

/// Back entry `i` of layer `k` of `nl`: `#` (the right end, only in the last layer) or how
/// many cells leave the mass. `Err` once an error is pushed.
fn back_entry(
    k: usize,
    nl: usize,
    i: usize,
    be: &str,
    errs: &mut Vec<FpError>,
) -> Result<Option<usize>, ()> {
    let at = FpEntryRef::Entry(Row::Back, k, i);
    if be == "#" {
        if k != nl - 1 {
            errs.push(
                err(
                    at,
                    format!("`#` in the back row of layer {}", k + 1),
                    "`#` marks the right end",
                )
                .help("`#` belongs only in the last layer of the back row; write how many cells leave this mass"),
            );
            return Err(());
        }
        return Ok(None);
    }
    if k == nl - 1 {
        errs.push(
            err(
                at,
                "the last layer is the right end and sends no cells onward".into(),
                "expected `#`",
            )
            .help("write `#` here, or add a layer that takes these cells"),
        );
        return Err(());
    }
    match be.parse::<usize>() {
        Ok(0) => {
            errs.push(
                err(
                    at,
                    format!("a mass of layer {} sends no cells to the right", k + 1),
                    "count 0",
                )
                .help("such a mass would be a dead end; every inner mass sends at least one cell"),
            );
            Err(())
        }
        Ok(n) if n <= 1 << 24 => Ok(Some(n)),
        _ => {
            errs.push(
                err(
                    at,
                    format!("`{be}` is not a cell count"),
                    "expected a decimal count",
                )
                .help("the back row gives, per mass, how many cells leave it, in decimal"),
            );
            Err(())
        }
    }
}

/// Coverage: each cell leaving layer k-1 is taken by exactly one mass of layer k.
fn coverage(layers: &[Vec<FpMass>], errs: &mut Vec<FpError>) {
    let mut first_cell = 0usize;
    let mut first_mass = 0usize;
    for k in 1..layers.len() {
        let prev = &layers[k - 1];
        let n_prev: usize = prev.iter().map(|m| m.back.unwrap_or(0)).sum();
        let prev_first_mass = first_mass;
        first_mass += prev.len();
        let owner = claims(k, &layers[k], n_prev, first_cell, first_mass, errs);
        let missing: Vec<usize> = (0..n_prev).filter(|&b| owner[b].is_none()).collect();
        if !missing.is_empty() {
            errs.push(uncovered(
                k,
                &missing,
                prev.len(),
                n_prev,
                first_cell,
                prev_first_mass,
            ));
        }
        first_cell += n_prev;
    }
}

/// Which mass of layer `k` takes each of the `n_prev` cells leaving layer k-1 (numbered from
/// `first_cell`; the layer's masses from `first_mass`): a bit out of range, or a cell
/// taken twice, is an error.
fn claims(
    k: usize,
    layer: &[FpMass],
    n_prev: usize,
    first_cell: usize,
    first_mass: usize,
    errs: &mut Vec<FpError>,
) -> Vec<Option<usize>> {
    let mut owner: Vec<Option<usize>> = vec![None; n_prev];
    for (i, m) in layer.iter().enumerate() {
        // one error per mass and kind (its first faulty bit), however many bits are faulty
        let (mut out_of_range, mut taken_twice) = (false, false);
        for &b in m.front.as_deref().unwrap_or(&[]) {
            let mass_no = first_mass + i + 1;
            if b >= n_prev {
                if std::mem::replace(&mut out_of_range, true) {
                    continue;
                }
                errs.push(
                    err(
                        FpEntryRef::Entry(Row::Front, k, i),
                        format!(
                            "mass {mass_no} (layer {}) takes cell {} of the previous layer, but only {n_prev} cell{} leave{} layer {k}",
                            k + 1,
                            b + 1,
                            plural(n_prev),
                            agree(n_prev, "s", ""),
                        ),
                        format!("bit {b} names a cell that does not exist"),
                    )
                    .help(format!("masks of layer {} use bits 0..{}", k + 1, n_prev.saturating_sub(1))),
                );
            } else if let Some(o) = owner[b] {
                if std::mem::replace(&mut taken_twice, true) {
                    continue;
                }
                errs.push(
                    err(
                        FpEntryRef::Entry(Row::Front, k, i),
                        format!(
                            "cell {} (cell {} of layer {k}) is taken twice: by mass {} and mass {mass_no}",
                            first_cell + b + 1,
                            b + 1,
                            first_mass + o + 1,
                        ),
                        "second claim",
                    )
                    .help("each cell ends at exactly one mass: clear this bit in one of the masks"),
                );
            } else {
                owner[b] = Some(i);
            }
        }
    }
    owner
}

/// The error for the cells leaving layer k-1 (`n_prev` of them, from its `n_masses` masses
/// numbered from `prev_first_mass`) that no mass of layer `k` takes.
fn uncovered(
    k: usize,
    missing: &[usize],
    n_masses: usize,
    n_prev: usize,
    first_cell: usize,
    prev_first_mass: usize,
) -> FpError {
    let mut list = missing
        .iter()
        .take(8)
        .map(|b| (first_cell + b + 1).to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if missing.len() > 8 {
        list.push_str(&format!(", … ({} in all)", missing.len()));
    }
    err(
        FpEntryRef::Layer(Row::Front, k),
        format!(
            "cell{} {list} leaving layer {k} (from mass{} {}) reach{} no mass of layer {}",
            plural(missing.len()),
            agree(n_masses, "", "es"),
            (prev_first_mass + 1..=prev_first_mass + n_masses)
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            agree(missing.len(), "es", ""),
            k + 1
        ),
        "not every cell is covered",
    )
    .help(format!(
        "the masks of layer {} together must cover all {n_prev} cells of layer {k} (all bits 0..{})",
        k + 1,
        n_prev.saturating_sub(1)
    ))
}

/// `[# | 3 | 1 ; 2 | 1 | #]`: the front row (masks in hexadecimal, `#` for the left end),
/// ` ; `, the back row (counts, `#` for the right end); layers joined by ` | `, masses by `, `.
/// Written straight into the formatter, with no intermediate strings (the topology sweep
/// writes millions).
impl fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use fmt::Write as _;
        f.write_char('[')?;
        for front in [true, false] {
            if !front {
                f.write_str(" ; ")?;
            }
            for (k, layer) in self.layers.iter().enumerate() {
                if k > 0 {
                    f.write_str(" | ")?;
                }
                for (i, m) in layer.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    match (front, m.front.as_deref(), m.back) {
                        (true, Some(bits), _) => write_mask(f, bits)?,
                        (false, _, Some(n)) => write!(f, "{n}")?,
                        _ => f.write_char('#')?,
                    }
                }
            }
        }
        f.write_char(']')
    }
}

/// A mask's hexadecimal digits, most significant first (bit 0 = the previous layer's first
/// cell).
fn write_mask(f: &mut impl fmt::Write, bits: &[usize]) -> fmt::Result {
    let top = bits.iter().copied().max().unwrap_or(0) / 4;
    for d in (0..=top).rev() {
        let v = bits
            .iter()
            .filter(|&&b| b / 4 == d)
            .fold(0u32, |v, &b| v | 1 << (b % 4));
        f.write_char(char::from_digit(v, 16).unwrap_or('0').to_ascii_uppercase())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fp(front: &str, back: &str) -> Result<Fingerprint, Vec<FpError>> {
        let split = |s: &str| -> Vec<Vec<String>> {
            s.split('|')
                .map(|l| {
                    l.split(',')
                        .map(|e| e.trim().to_string())
                        .filter(|e| !e.is_empty())
                        .collect()
                })
                .collect()
        };
        let (f, b) = (split(front), split(back));
        fn refs(r: &[Vec<String>]) -> Vec<Vec<&str>> {
            r.iter()
                .map(|l| l.iter().map(String::as_str).collect())
                .collect()
        }
        Fingerprint::from_rows(&refs(&f), &refs(&b))
    }

    #[test]
    fn thesis_eq51_gives_eq58() {
        let f = fp("# | 3 | 1 | 3 | 1", "2 | 1 | 2 | 1 | #").unwrap();
        let t = f.to_topology();
        assert_eq!(t.masses, 5);
        assert_eq!(t.left, vec![0, 0, 1, 2, 2, 3]);
        assert_eq!(t.right, vec![1, 1, 2, 3, 3, 4]);
        assert_eq!(f.to_string(), "[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]");
    }

    #[test]
    fn masks_in_hex_with_ampersand() {
        let f = fp("# | 1, &E, 10 | 1F", "5 | 1, 3, 1 | #").unwrap();
        let t = f.to_topology();
        assert_eq!(t.masses, 5);
        assert_eq!(t.cells(), 10);
        assert_eq!(&t.right[..5], &[1, 2, 2, 2, 3]);
        assert_eq!(&t.right[5..], &[4; 5]);
        assert_eq!(f.to_string(), "[# | 1, E, 10 | 1F ; 5 | 1, 3, 1 | #]");
    }

    #[test]
    fn layered_recognition_renumbers() {
        // two parallel cells then one, numbered backwards and with masses out of order
        let t = Topology {
            masses: 3,
            left: vec![2, 0, 0],
            right: vec![1, 2, 2],
        };
        assert!(
            Fingerprint::from_topology(&t).is_none(),
            "mass 2 is the right end"
        );
        let t = Topology {
            masses: 3,
            left: vec![1, 0, 0],
            right: vec![2, 1, 1],
        };
        let l = Fingerprint::from_topology(&t).unwrap();
        assert_eq!(l.fingerprint.to_string(), "[# | 3 | 1 ; 2 | 1 | #]");
        assert_eq!(l.cell_order, vec![1, 2, 0]);
    }

    #[test]
    fn non_layered_is_not_recognised() {
        // cell 3 skips the middle mass
        let t = Topology {
            masses: 3,
            left: vec![0, 1, 0],
            right: vec![1, 2, 2],
        };
        assert!(Fingerprint::from_topology(&t).is_none());
    }

    #[test]
    fn errors_name_the_fault() {
        let e = fp("# | 3 | 1", "2 | 1 | 1").unwrap_err();
        assert!(
            e[0].message.contains("last layer is the right end"),
            "{e:?}"
        );
        let e = fp("# | 7 | 1", "2 | 1 | #").unwrap_err();
        assert!(e[0].message.contains("only 2 cells leave layer 1"), "{e:?}");
        let e = fp("# | 1, 1 | 3", "2 | 1, 1 | #").unwrap_err();
        assert!(e.iter().any(|x| x.message.contains("taken twice")), "{e:?}");
        assert!(
            e.iter()
                .any(|x| x.message.contains("cell 2 leaving layer 1")),
            "{e:?}"
        );
    }
}
