//! `cellc enumerate N --analyze`: the static properties of every topology with N cells, in
//! parallel on all cores, filtered and sorted by property, as CSV or JSON.
//!
//! Each topology becomes an array of one cell type (default: a forced spring of stiffness 1,
//! as in the thesis's Fig. 33; any affine cell or macro-cell with one input) with one
//! control per cell. The cell is stamped once; each thread then builds every topology's
//! static network from it and analyses it with one `cellarray::analysis::Sweep` workspace
//! (force function by sparse LU, MCLU by max-flow, broadcast variance), allocating nothing
//! per topology. Work is split into chunks of the deterministic list; results come out in
//! list order unless sorted.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use cellarray::analysis;
use cellc::diagnostics::Span;
use cellc::ir::Module;
use cellc::topology::enumerate::Enumerator;
use cellc::topology::Fingerprint;
use cellc::transform;
use rayon::prelude::*;

use crate::common::{Failure, Outcome};

/// The name of the array each topology is written into.
const TEMPLATE: &str = "SweepTopology";

/// The properties of one topology, in column order.
pub const COLUMNS: [&str; 8] = [
    "stiffness",
    "max_force",
    "free_displacement",
    "travel",
    "mclu",
    "variance_normalized",
    "masses",
    "layers",
];

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum SweepFormat {
    Csv,
    Json,
}

/// `KEY OP VALUE`, e.g. `mclu>=2`.
#[derive(Clone, Debug)]
pub struct Cond {
    key: usize,
    op: String,
    value: f64,
}

pub fn parse_cond(s: &str) -> Result<Cond, String> {
    let ops = ["<=", ">=", "==", "!=", "<", ">"];
    let (pos, op) = ops
        .iter()
        .filter_map(|op| s.find(op).map(|p| (p, *op)))
        .min_by_key(|(p, op)| (*p, std::cmp::Reverse(op.len())))
        .ok_or_else(|| {
            format!("`{s}`: expected KEY OP VALUE with OP one of < <= > >= == !=, e.g. `mclu>=2`")
        })?;
    let key = s[..pos].trim();
    let value = s[pos + op.len()..].trim();
    let key = COLUMNS.iter().position(|c| *c == key).ok_or_else(|| {
        format!(
            "`{key}` is not a property; the properties are {}",
            COLUMNS.join(", ")
        )
    })?;
    let value: f64 = value
        .parse()
        .map_err(|_| format!("`{value}` is not a number"))?;
    Ok(Cond {
        key,
        op: op.to_string(),
        value,
    })
}

impl Cond {
    fn holds(&self, row: &[f64]) -> bool {
        self.test(row[self.key])
    }

    /// Whether the condition holds for a row of a CSV with this header (false when the
    /// column is missing).
    pub fn holds_named(&self, header: &[String], values: &[f64]) -> bool {
        header
            .iter()
            .position(|h| h == COLUMNS[self.key])
            .is_some_and(|k| self.test(values[k]))
    }

    fn test(&self, v: f64) -> bool {
        match self.op.as_str() {
            "<" => v < self.value,
            "<=" => v <= self.value,
            ">" => v > self.value,
            ">=" => v >= self.value,
            "==" => v == self.value,
            _ => v != self.value,
        }
    }
}

pub struct SweepArgs {
    pub cell: String,
    pub cells_file: Option<PathBuf>,
    pub mass: f64,
    pub conds: Vec<Cond>,
    pub sort: Option<String>,
    pub format: SweepFormat,
    /// Plot the design space of every analysed topology into this directory.
    pub plot: Option<PathBuf>,
}

/// The cell types of the sweep without `--cells`: the forced spring of the thesis's Fig. 33.
const DEFAULT_CELLS: &str =
    "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n";

/// `--cell`: `Name` or `Name(p = v, …)` as after `cell =` in an array, each `v` a constant
/// expression: the cell type name and the params it sets. An error is the located
/// diagnostic, rendered against the argument's text.
fn parse_cell_ref(text: &str) -> Result<(String, Vec<(String, f64)>), String> {
    let mut sources = cellc::diagnostics::SourceMap::new();
    let file = sources.add("--cell", text);
    let rendered = |d: Vec<cellc::diagnostics::Diagnostic>| sources.render(&d, false);
    let r = cellc::syntax::parse_cell_ref(file, text).map_err(|d| rendered(vec![d]))?;
    let mut settings = Vec::new();
    let mut errs = Vec::new();
    for (p, e) in &r.params {
        // a value that is not finite is an error of `constant` already (E0118)
        match cellc::sema::constant(e, &format!("the value of `{}`", p.name)) {
            Ok(v) => settings.push((p.name.clone(), v)),
            Err(mut d) => errs.append(&mut d),
        }
    }
    if !errs.is_empty() {
        return Err(rendered(errs));
    }
    Ok((r.cell.name.clone(), settings))
}

/// The template model: the cell types, and the one-cell array `SweepTopology` of the sweep's
/// cell (built in the IR by `cellc::transform`).
fn template(args: &SweepArgs) -> Result<Module, String> {
    let c = match &args.cells_file {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            cellc::compile_str(&p.display().to_string(), &text)
        }
        None => cellc::compile_str("<enumerate --analyze>", DEFAULT_CELLS),
    };
    if c.has_errors() {
        return Err(format!(
            "the cell for the sweep does not compile:\n{}",
            c.render(false)
        ));
    }
    let mut model = c.module.expect("no errors");
    if !(args.mass > 0.0 && args.mass.is_finite()) {
        return Err(format!(
            "--mass must be a positive mass (kg), not {}",
            args.mass
        ));
    }
    let (cell, settings) = parse_cell_ref(&args.cell)
        .map_err(|e| format!("--cell `{}` is not a cell reference:\n\n{e}", args.cell))?;
    let variant = transform::cell_variant(&model, &cell, &settings)
        .map_err(|e| format!("--cell `{}`: {e}", args.cell))?;
    let ct = &model.cells[variant.cell_type];
    if ct.inputs.len() != 1 {
        return Err(format!(
            "the cell `{}` must have exactly one input for the sweep (it has {})",
            ct.name,
            ct.inputs.len()
        ));
    }
    let array = transform::one_cell_array(&model, TEMPLATE, Span::default(), variant);
    model.arrays.push(array);
    Ok(model)
}

/// The one-cell array of the sweep's cell, stamped, for [`analysis::Sweep`].
fn cell_state_space(model: &Module) -> Result<cellarray::StateSpace, String> {
    cellc::stamp::stamp(model, TEMPLATE).map_err(|e| e.to_string())
}

/// Analyse one topology with the thread's sweep workspace (allocates nothing); `None` when
/// it cannot be analysed (e.g. zero stiffness).
fn analyse(sweep: &mut analysis::Sweep, fp: &Fingerprint) -> Option<[f64; 8]> {
    let layers = fp
        .layers
        .iter()
        .map(|l| l.iter().map(|m| (m.front.as_deref(), m.back)));
    let r = sweep.analyse_layers(layers).ok()?;
    Some([
        r.stiffness,
        r.max_force,
        r.free_displacement,
        r.travel,
        r.mclu as f64,
        r.variance_normalized,
        r.masses as f64,
        fp.layers.len() as f64 - 1.0,
    ])
}

/// Append `fp` as its `Display` writes it (`[# | 3 | 1 ; 2 | 1 | #]`), without the
/// intermediate strings `Display` builds.
fn write_fingerprint(out: &mut String, fp: &Fingerprint) {
    out.push('[');
    for front in [true, false] {
        if !front {
            out.push_str(" ; ");
        }
        for (k, layer) in fp.layers.iter().enumerate() {
            if k > 0 {
                out.push_str(" | ");
            }
            for (i, m) in layer.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                match (front, m.front.as_deref(), m.back) {
                    (true, Some(bits), _) => {
                        let top = bits.iter().copied().max().unwrap_or(0) / 4;
                        for d in (0..=top).rev() {
                            let v = bits
                                .iter()
                                .filter(|&&b| b / 4 == d)
                                .fold(0u32, |v, &b| v | 1 << (b % 4));
                            out.push(char::from_digit(v, 16).unwrap_or('0').to_ascii_uppercase());
                        }
                    }
                    (false, _, Some(n)) => {
                        let _ = write!(out, "{n}");
                    }
                    _ => out.push('#'),
                }
            }
        }
    }
    out.push(']');
}

/// What one chunk of the list gives: the formatted rows (when not sorting), the rows to
/// sort, and how many topologies could not be analysed.
#[derive(Default)]
struct ChunkOut {
    text: String,
    rows: Vec<(String, [f64; 8])>,
    failed: usize,
    /// With --plot: every analysed topology, kept or not.
    points: Vec<cellarray_studio::design::DesignPoint>,
}

pub fn run(n: usize, start: u128, end: u128, args: SweepArgs) -> Outcome {
    let base = template(&args).map_err(|e| {
        eprintln!("error: {e}");
        Failure::User
    })?;
    let sweep = cell_state_space(&base)
        .and_then(|ss| analysis::Sweep::new(&ss).map_err(|e| e.to_string()))
        .map_err(|e| {
            eprintln!("error: the cell for the sweep cannot be analysed: {e}");
            Failure::User
        })?;
    let sort_key = match &args.sort {
        Some(s) => {
            let (desc, key) = s
                .strip_prefix('-')
                .map_or((false, s.as_str()), |k| (true, k));
            match COLUMNS.iter().position(|c| *c == key) {
                Some(k) => Some((k, desc)),
                None => {
                    eprintln!(
                        "error: --sort `{key}` is not a property; the properties are {}",
                        COLUMNS.join(", ")
                    );
                    return Err(Failure::User);
                }
            }
        }
        None => None,
    };
    let total = (end - start) as u64;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    const CHUNK: u128 = 2048;
    let chunks: Vec<(u128, u128)> = (0..(end - start).div_ceil(CHUNK))
        .map(|k| (start + k * CHUNK, (start + (k + 1) * CHUNK).min(end)))
        .collect();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let header = std::iter::once("fingerprint")
        .chain(COLUMNS.iter().copied())
        .collect::<Vec<_>>()
        .join(",");
    let mut rows_all: Vec<(String, [f64; 8])> = Vec::new();
    let mut first_json = true;
    // one row: CSV as `"fp",v,…`; JSON as one object (the separators are added on output)
    let format_row = |out: &mut String, fp: &str, row: &[f64]| match args.format {
        SweepFormat::Csv => {
            let _ = write!(out, "\"{fp}\"");
            for v in row {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        SweepFormat::Json => {
            let mut obj = serde_json::Map::new();
            obj.insert("fingerprint".into(), fp.into());
            for (k, v) in COLUMNS.iter().zip(row) {
                obj.insert(k.to_string(), serde_json::json!(v));
            }
            let _ = writeln!(out, "{}", serde_json::Value::Object(obj));
        }
    };
    // write formatted rows, adding the JSON separators
    let emit = |out: &mut dyn Write, text: &str, first: &mut bool| -> std::io::Result<()> {
        match args.format {
            SweepFormat::Csv => out.write_all(text.as_bytes()),
            SweepFormat::Json => {
                for line in text.lines() {
                    let sep = if *first { "" } else { "," };
                    *first = false;
                    writeln!(out, "{sep}{line}")?;
                }
                Ok(())
            }
        }
    };
    let io = |r: std::io::Result<()>| -> Outcome {
        match r {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::User),
            Err(e) => {
                eprintln!("error: cannot write: {e}");
                Err(Failure::User)
            }
            Ok(()) => Ok(()),
        }
    };
    match args.format {
        SweepFormat::Csv => io(writeln!(out, "{header}"))?,
        SweepFormat::Json => io(writeln!(out, "["))?,
    }
    let mut failed = 0usize;
    let sorting = sort_key.is_some();
    let plotting = args.plot.is_some();
    let fig33 = cellarray_studio::design::Fig33::new();
    let fig33_cells = fig33.has_cells(n);
    let mut points = Vec::new();
    for batch in chunks.chunks(64) {
        let results: Vec<ChunkOut> = batch
            .par_iter()
            .map_init(
                || (sweep.clone(), String::new()),
                |(sweep, fp_text), &(a, b)| {
                    let mut e = Enumerator::range(n, a, b);
                    let mut c = ChunkOut::default();
                    while let Some(fp) = e.advance() {
                        let Some(row) = analyse(sweep, fp) else {
                            c.failed += 1;
                            continue;
                        };
                        let kept = args.conds.iter().all(|k| k.holds(&row));
                        if plotting {
                            c.points.push(cellarray_studio::design::DesignPoint {
                                stiffness: row[0],
                                max_force: row[1],
                                travel: row[3],
                                mclu: row[4] as u32,
                                kept,
                                fig33: if fig33_cells { fig33.which(fp) } else { None },
                            });
                        }
                        if !kept {
                            continue;
                        }
                        fp_text.clear();
                        write_fingerprint(fp_text, fp);
                        if sorting {
                            c.rows.push((fp_text.clone(), row));
                        } else {
                            format_row(&mut c.text, fp_text, &row);
                        }
                    }
                    bar.inc(b as u64 - a as u64);
                    c
                },
            )
            .collect();
        for mut c in results {
            failed += c.failed;
            points.append(&mut c.points);
            rows_all.extend(c.rows);
            if io(emit(&mut out, &c.text, &mut first_json)).is_err() {
                return Ok(());
            }
        }
    }
    bar.finish_and_clear();
    if let Some((k, desc)) = sort_key {
        rows_all.sort_by(|a, b| {
            let o = a.1[k]
                .partial_cmp(&b.1[k])
                .unwrap_or(std::cmp::Ordering::Equal);
            if desc {
                o.reverse()
            } else {
                o
            }
        });
        let mut text = String::new();
        for (fp, row) in &rows_all {
            text.clear();
            format_row(&mut text, fp, row);
            if io(emit(&mut out, &text, &mut first_json)).is_err() {
                return Ok(());
            }
        }
    }
    if args.format == SweepFormat::Json {
        io(writeln!(out, "]"))?;
    }
    io(out.flush().map_err(std::io::Error::other))?;
    if failed > 0 {
        eprintln!("note: {failed} topologies could not be analysed (and are left out)");
    }
    if let Some(dir) = &args.plot {
        let design = cellarray_studio::design::Design {
            points,
            filtered: !args.conds.is_empty(),
        };
        let title = format!("{n}-cell topologies");
        match cellarray_studio::design::plot(&design, &title, dir) {
            Ok(paths) => {
                for p in paths {
                    eprintln!("wrote {}", p.display());
                }
            }
            Err(e) => {
                eprintln!("error: cannot plot into {}: {e}", dir.display());
                return Err(Failure::User);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_refs() {
        let p = |s: &str| parse_cell_ref(s);
        assert_eq!(p("Spring"), Ok(("Spring".into(), vec![])));
        assert_eq!(p(" Spring() "), Ok(("Spring".into(), vec![])));
        assert_eq!(
            p("Hill(k = 2.5, b=-1e-3)"),
            Ok(("Hill".into(), vec![("k".into(), 2.5), ("b".into(), -1e-3)]))
        );
        assert_eq!(
            p("Spring(k = 2*3 - 1)"),
            Ok(("Spring".into(), vec![("k".into(), 5.0)]))
        );
        let e = p("Spring(k = x)").unwrap_err();
        assert!(e.contains("E0206") && e.contains("--cell:1:12"), "{e}");
        assert!(p("Spring(k = 2").is_err());
        assert!(p("Spring(k)").is_err());
        assert!(p("Spring(k = x)").is_err());
        assert!(p("Spring(k = inf)").is_err());
        assert!(p("2Spring").is_err());
        assert!(p("Spring; array X {}").is_err());
    }

    #[test]
    fn write_fingerprint_matches_display() {
        for n in 1..=7 {
            let mut e = Enumerator::range(n, 0, u128::MAX);
            let mut text = String::new();
            let mut count = 0;
            while let Some(fp) = e.advance() {
                text.clear();
                write_fingerprint(&mut text, fp);
                assert_eq!(text, fp.to_string());
                count += 1;
            }
            assert!(count > 0);
        }
        // masks wider than one hex digit, and several masses per layer
        let fp = Fingerprint::from_rows(
            &[vec!["#"], vec!["1", "E", "10"], vec!["1F"]],
            &[vec!["5"], vec!["1", "3", "1"], vec!["#"]],
        )
        .expect("valid");
        let mut text = String::new();
        write_fingerprint(&mut text, &fp);
        assert_eq!(text, fp.to_string());
    }
}
