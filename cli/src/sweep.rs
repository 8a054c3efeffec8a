//! `cellc enumerate N --analyze`: the static properties of every topology with N cells, in
//! parallel on all cores, filtered and sorted by property, as CSV or JSON.
//!
//! The analysis and its parallel loop are `cellarray_studio::studies::sweep` (the cell stamped once,
//! one allocation-free workspace per thread, chunks of the list in order, the loop Python's
//! `topology_table` runs too); this module filters (`--where`), sorts, formats and plots. Results come out in list order unless
//! sorted.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use cellarray_studio::studies::sweep::{self as core, Analyser, SweepCell, COLUMNS};
use cellc::topology::enumerate::Enumerator;
use cellc::topology::similarity;

use crate::common::{Failure, Outcome};

/// The column `--near A` adds after the properties: the similarity distance to A.
pub const DISTANCE: &str = "distance";

/// The name of column `k` of a row: a property, or (after them) the distance.
fn column(k: usize) -> &'static str {
    COLUMNS.get(k).copied().unwrap_or(DISTANCE)
}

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
    let key = COLUMNS
        .iter()
        .chain(std::iter::once(&DISTANCE))
        .position(|c| *c == key)
        .ok_or_else(|| {
            format!(
                "`{key}` is not a property; the properties are {} (and {DISTANCE}, with --near)",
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
    /// Whether it holds for a row (false for the distance of a row without one).
    fn holds(&self, row: &[f64]) -> bool {
        row.get(self.key).is_some_and(|&v| self.test(v))
    }

    /// Whether the condition is on the distance column.
    pub fn on_distance(&self) -> bool {
        self.key == COLUMNS.len()
    }

    /// Whether the condition holds for a row of a CSV with this header (false when the
    /// column is missing).
    pub fn holds_named(&self, header: &[String], values: &[f64]) -> bool {
        header
            .iter()
            .position(|h| h == column(self.key))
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
    /// `--near A`: the roots of A, for a distance column (and colouring the plots by it).
    pub near: Option<similarity::Roots>,
}

/// The analyser of the sweep's cell: `--cells` read, `--cell` and `--mass` checked.
fn analyser(args: &SweepArgs) -> Result<Analyser, String> {
    let cells = match &args.cells_file {
        Some(p) => Some((
            p.display().to_string(),
            cellarray::files::read_text(p, cellc::driver::MAX_MODEL_BYTES, "a model file")
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?,
        )),
        None => None,
    };
    Analyser::new(&SweepCell {
        cells: cells.as_ref().map(|(n, t)| (n.as_str(), t.as_str())),
        cell: &args.cell,
        mass: args.mass,
    })
    .map_err(|e| format!("--cell `{}` --mass {}: {e}", args.cell, args.mass))
}

/// What one chunk of the list gives: the formatted rows (when not sorting), the rows to
/// sort, and how many topologies could not be analysed.
#[derive(Default)]
struct ChunkOut {
    text: String,
    rows: Vec<(String, Vec<f64>)>,
    failed: usize,
    /// With --plot: every analysed topology, kept or not.
    points: Vec<cellarray_studio::pictures::design::DesignPoint>,
}

/// `--sort KEY` or `--sort -KEY` as (column, descending).
fn sort_key(sort: &Option<String>, near: bool) -> Result<Option<(usize, bool)>, Failure> {
    let Some(s) = sort else { return Ok(None) };
    let (desc, key) = s
        .strip_prefix('-')
        .map_or((false, s.as_str()), |k| (true, k));
    let keys = COLUMNS.len() + usize::from(near);
    match (0..keys).position(|k| column(k) == key) {
        Some(k) => Ok(Some((k, desc))),
        None => {
            eprintln!(
                "error: --sort `{key}` is not a property; the properties are {}{}",
                COLUMNS.join(", "),
                if near {
                    ", distance"
                } else {
                    " (and distance, with --near)"
                }
            );
            Err(Failure::User)
        }
    }
}

/// The rows on stdout as CSV or JSON (the JSON separators added as rows come).
struct RowWriter<W: Write> {
    out: W,
    format: SweepFormat,
    first_json: bool,
    /// With a distance column.
    near: bool,
}

impl<W: Write> RowWriter<W> {
    /// The header line (CSV) or the opening bracket (JSON).
    fn start(&mut self) -> std::io::Result<()> {
        match self.format {
            SweepFormat::Csv => {
                let header = std::iter::once("fingerprint")
                    .chain(COLUMNS.iter().copied())
                    .chain(self.near.then_some(DISTANCE))
                    .collect::<Vec<_>>()
                    .join(",");
                writeln!(self.out, "{header}")
            }
            SweepFormat::Json => writeln!(self.out, "["),
        }
    }

    /// Formatted rows, with the JSON separators.
    fn emit(&mut self, text: &str) -> std::io::Result<()> {
        match self.format {
            SweepFormat::Csv => self.out.write_all(text.as_bytes()),
            SweepFormat::Json => {
                for line in text.lines() {
                    let sep = if self.first_json { "" } else { "," };
                    self.first_json = false;
                    writeln!(self.out, "{sep}{line}")?;
                }
                Ok(())
            }
        }
    }

    /// The closing bracket (JSON) and the flush.
    fn finish(&mut self) -> std::io::Result<()> {
        if self.format == SweepFormat::Json {
            writeln!(self.out, "]")?;
        }
        self.out.flush()
    }
}

/// One row: CSV as `"fp",v,…`; JSON as one object.
fn format_row(format: SweepFormat, out: &mut String, fp: &str, row: &[f64]) {
    match format {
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
            for (k, v) in row.iter().enumerate() {
                obj.insert(column(k).to_string(), serde_json::json!(v));
            }
            let _ = writeln!(out, "{}", serde_json::Value::Object(obj));
        }
    }
}

/// A write's outcome: a closed pipe ends the command quietly, another error is reported.
fn io(r: std::io::Result<()>) -> Outcome {
    match r {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::User),
        Err(e) => {
            eprintln!("error: cannot write: {e}");
            Err(Failure::User)
        }
        Ok(()) => Ok(()),
    }
}

/// What the sweep keeps besides the rows it writes as it goes.
struct Kept {
    failed: usize,
    rows: Vec<(String, Vec<f64>)>,
    points: Vec<cellarray_studio::pictures::design::DesignPoint>,
}

/// One chunk of the list analysed: its rows filtered, formatted (or kept to sort) and,
/// with --plot, every topology's design point.
fn chunk(
    sweep: &mut Analyser,
    (n, a, b): (usize, u128, u128),
    args: &SweepArgs,
    fig33: &cellarray_studio::pictures::design::Fig33,
    sorting: bool,
) -> ChunkOut {
    let plotting = args.plot.is_some();
    let fig33_cells = fig33.has_cells(n);
    let mut fp_text = String::new();
    let mut e = Enumerator::range(n, a, b);
    let mut c = ChunkOut::default();
    while let Some(fp) = e.advance() {
        let Some(props) = sweep.analyse(fp) else {
            c.failed += 1;
            continue;
        };
        let mut row = props.to_vec();
        let distance = args
            .near
            .as_ref()
            .map(|a| distance_to(a, &fp.to_topology()));
        row.extend(distance.map(f64::from));
        let kept = args.conds.iter().all(|k| k.holds(&row));
        if plotting {
            c.points
                .push(cellarray_studio::pictures::design::DesignPoint {
                    stiffness: row[0],
                    max_force: row[1],
                    travel: row[3],
                    mclu: row[4] as u32,
                    distance,
                    kept,
                    fig33: if fig33_cells { fig33.which(fp) } else { None },
                });
        }
        if !kept {
            continue;
        }
        fp_text.clear();
        core::write_fingerprint(&mut fp_text, fp);
        if sorting {
            c.rows.push((fp_text.clone(), row));
        } else {
            format_row(args.format, &mut c.text, &fp_text, &row);
        }
    }
    c
}

pub fn run(n: usize, start: u128, end: u128, args: SweepArgs) -> Outcome {
    let sweep = analyser(&args).map_err(|e| {
        eprintln!("error: {e}");
        Failure::User
    })?;
    let sort_key = sort_key(&args.sort, args.near.is_some())?;
    if args.near.is_none() && args.conds.iter().any(Cond::on_distance) {
        eprintln!("error: --where on the distance needs --near A (the array it is measured to)");
        return Err(Failure::User);
    }
    // `enumerate` refuses more than u64::MAX (check_countable)
    let total = u64::try_from(end - start).unwrap_or(u64::MAX);
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut writer = RowWriter {
        out: std::io::BufWriter::new(crate::stdio::stdout()),
        format: args.format,
        first_json: true,
        near: args.near.is_some(),
    };
    io(writer.start())?;
    let mut kept = Kept {
        failed: 0,
        rows: Vec::new(),
        points: Vec::new(),
    };
    let mut stopped = false;
    let sorting = sort_key.is_some();
    let fig33 = cellarray_studio::pictures::design::Fig33::new();
    core::par_chunks(
        &sweep,
        start,
        end,
        |sweep, a, b| {
            let c = chunk(sweep, (n, a, b), &args, &fig33, sorting);
            bar.inc(b as u64 - a as u64);
            c
        },
        |results| {
            for mut c in results {
                kept.failed += c.failed;
                kept.points.append(&mut c.points);
                kept.rows.extend(c.rows);
                if io(writer.emit(&c.text)).is_err() {
                    stopped = true;
                    return false;
                }
            }
            true
        },
    );
    bar.finish_and_clear();
    if stopped {
        return Ok(());
    }
    if let Some((k, desc)) = sort_key {
        if write_sorted(&mut writer, &mut kept.rows, k, desc).is_err() {
            return Ok(());
        }
    }
    io(writer.finish())?;
    if kept.failed > 0 {
        eprintln!(
            "note: {} topologies could not be analysed (and are left out)",
            kept.failed
        );
    }
    match &args.plot {
        Some(dir) => plot(n, dir, kept.points, !args.conds.is_empty()),
        None => Ok(()),
    }
}

/// The kept rows sorted by column `k` (descending with `desc`), written.
fn write_sorted<W: Write>(
    writer: &mut RowWriter<W>,
    rows: &mut [(String, Vec<f64>)],
    k: usize,
    desc: bool,
) -> Outcome {
    rows.sort_by(|a, b| {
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
    for (fp, row) in rows.iter() {
        text.clear();
        format_row(writer.format, &mut text, fp, row);
        io(writer.emit(&text))?;
    }
    Ok(())
}

/// The similarity distance of a topology to the array whose roots are `near` (both of at
/// most 16 cells: `enumerate` checks N before).
pub fn distance_to(near: &similarity::Roots, t: &cellc::topology::Topology) -> u32 {
    similarity::distance_to(near, t).map_or(u32::MAX, |d| u32::try_from(d).unwrap_or(u32::MAX))
}

/// `--plot DIR`: the design space of every analysed topology.
fn plot(
    n: usize,
    dir: &std::path::Path,
    points: Vec<cellarray_studio::pictures::design::DesignPoint>,
    filtered: bool,
) -> Outcome {
    let design = cellarray_studio::pictures::design::Design { points, filtered };
    let title = format!("{n}-cell topologies");
    match cellarray_studio::pictures::design::plot(&design, &title, dir) {
        Ok(paths) => {
            for p in paths {
                eprintln!("wrote {}", p.display());
            }
            Ok(())
        }
        Err(e) => {
            eprintln!("error: cannot plot into {}: {e}", dir.display());
            Err(Failure::User)
        }
    }
}
