//! `cellc enumerate N --analyze`: the static properties of every topology with N cells, in
//! parallel on all cores, filtered and sorted by property, as CSV or JSON.
//!
//! The analysis is `cellarray_studio::studies::sweep` (the cell stamped once, one allocation-free
//! workspace per thread); this module splits the deterministic list into chunks for rayon,
//! filters (`--where`), sorts, formats and plots. Results come out in list order unless
//! sorted.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use cellarray_studio::studies::sweep::{self as core, Analyser, SweepCell, COLUMNS};
use cellc::topology::enumerate::Enumerator;
use rayon::prelude::*;

use crate::common::{Failure, Outcome};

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

/// The analyser of the sweep's cell: `--cells` read, `--cell` and `--mass` checked.
fn analyser(args: &SweepArgs) -> Result<Analyser, String> {
    let cells = match &args.cells_file {
        Some(p) => Some((
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?,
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
    rows: Vec<(String, core::Row)>,
    failed: usize,
    /// With --plot: every analysed topology, kept or not.
    points: Vec<cellarray_studio::pictures::design::DesignPoint>,
}

pub fn run(n: usize, start: u128, end: u128, args: SweepArgs) -> Outcome {
    let sweep = analyser(&args).map_err(|e| {
        eprintln!("error: {e}");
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
    let chunks = core::chunks(start, end);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let header = std::iter::once("fingerprint")
        .chain(COLUMNS.iter().copied())
        .collect::<Vec<_>>()
        .join(",");
    let mut rows_all: Vec<(String, core::Row)> = Vec::new();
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
    let fig33 = cellarray_studio::pictures::design::Fig33::new();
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
                        let Some(row) = sweep.analyse(fp) else {
                            c.failed += 1;
                            continue;
                        };
                        let kept = args.conds.iter().all(|k| k.holds(&row));
                        if plotting {
                            c.points
                                .push(cellarray_studio::pictures::design::DesignPoint {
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
                        core::write_fingerprint(fp_text, fp);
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
        let design = cellarray_studio::pictures::design::Design {
            points,
            filtered: !args.conds.is_empty(),
        };
        let title = format!("{n}-cell topologies");
        match cellarray_studio::pictures::design::plot(&design, &title, dir) {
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
