//! `cellc enumerate N --analyze`: the static properties of every topology with N cells, in
//! parallel on all cores, filtered and sorted by property, as CSV or JSON.
//!
//! Each topology becomes an array of one cell type (default: a forced spring of stiffness 1,
//! as in the thesis's Fig. 33) with one control per cell; it is stamped and analysed with
//! `cellarray::analysis` (force function by sparse LU, MCLU by max-flow, broadcast
//! variance). Work is split into chunks of the deterministic list; results come out in list
//! order unless sorted.

use std::io::Write;
use std::path::PathBuf;

use cellarray::analysis;
use cellc::ir::{Control, Model};
use cellc::topology::enumerate::Enumerator;
use cellc::topology::Fingerprint;
use rayon::prelude::*;

use crate::commands::{Failure, Outcome};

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
        let v = row[self.key];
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
}

/// The template model: the cell types, and an array `T` whose topology each job replaces.
fn template(args: &SweepArgs) -> Result<Model, String> {
    let cells =
        match &args.cells_file {
            Some(p) => std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?,
            None => "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n"
                .to_string(),
        };
    let src = format!(
        "{cells}\narray {TEMPLATE} {{ cell = {}; mass = {}; fingerprint = [# | 1 ; 1 | #]; }}\n",
        args.cell, args.mass
    );
    let c = cellc::compile_str("<enumerate --analyze>", &src);
    if c.has_errors() {
        return Err(format!(
            "the cell for the sweep does not compile:\n{}",
            c.render(false)
        ));
    }
    let model = c.model.expect("no errors");
    let a = model.array(TEMPLATE).expect("template array");
    let ct = &model.cells[a.variants[0].cell_type];
    if ct.inputs.len() != 1 {
        return Err(format!(
            "the cell `{}` must have exactly one input for the sweep (it has {})",
            ct.name,
            ct.inputs.len()
        ));
    }
    Ok(model)
}

/// Analyse one topology; `None` when it cannot be (e.g. a floating mass).
fn analyse(model: &mut Model, fp: &Fingerprint, mass: f64, input: &str) -> Option<Vec<f64>> {
    let topo = fp.to_topology();
    let n = topo.cells();
    let ai = model.arrays.iter().position(|a| a.name == TEMPLATE)?;
    let a = &mut model.arrays[ai];
    a.mass = (0..topo.masses)
        .map(|m| {
            if m == 0 || m + 1 == topo.masses {
                None
            } else {
                Some(mass)
            }
        })
        .collect();
    a.topology = topo;
    a.fingerprint = None;
    a.cell_variant = vec![0; n];
    a.controls = (0..n)
        .map(|k| Control {
            name: format!("{input}[{}]", k + 1),
            span: a.span,
            targets: vec![(k, 0)],
            gain: 1.0,
        })
        .collect();
    let lay = crate::analyze::layout(a);
    let ss = cellc::stamp::stamp(model, TEMPLATE).ok()?;
    let ff = analysis::force_function(&ss, &lay).ok()?;
    let p = analysis::properties(&ff).ok()?;
    let (_, var) = analysis::stochastic::moments(&p.sensitivity, 0.0, 0.5);
    Some(vec![
        p.stiffness,
        p.max_force,
        p.free_displacement,
        p.travel,
        analysis::mclu(&lay) as f64,
        var / (p.max_force * p.max_force),
        lay.masses as f64,
        fp.layers.len() as f64 - 1.0,
    ])
}

pub fn run(n: usize, start: u128, end: u128, args: SweepArgs) -> Outcome {
    let base = template(&args).map_err(|e| {
        eprintln!("error: {e}");
        Failure::User
    })?;
    let input = {
        let a = base.array(TEMPLATE).expect("template array");
        base.cells[a.variants[0].cell_type].inputs[0].name.clone()
    };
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
    let mut rows_all: Vec<(String, Vec<f64>)> = Vec::new();
    let mut first_json = true;
    let emit =
        |out: &mut dyn Write, fp: &str, row: &[f64], first: &mut bool| -> std::io::Result<()> {
            match args.format {
                SweepFormat::Csv => {
                    write!(out, "\"{fp}\"")?;
                    for v in row {
                        write!(out, ",{v}")?;
                    }
                    writeln!(out)
                }
                SweepFormat::Json => {
                    let mut obj = serde_json::Map::new();
                    obj.insert("fingerprint".into(), fp.into());
                    for (k, v) in COLUMNS.iter().zip(row) {
                        obj.insert(k.to_string(), serde_json::json!(v));
                    }
                    let sep = if *first { "" } else { "," };
                    *first = false;
                    writeln!(out, "{sep}{}", serde_json::Value::Object(obj))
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
    for batch in chunks.chunks(64) {
        let results: Vec<Vec<(String, Option<Vec<f64>>)>> = batch
            .par_iter()
            .map_init(
                || base.clone(),
                |model, &(a, b)| {
                    let mut e = Enumerator::range(n, a, b);
                    let mut v = Vec::with_capacity((b - a) as usize);
                    while let Some(fp) = e.advance() {
                        let fp = fp.clone();
                        let row = analyse(model, &fp, args.mass, &input);
                        v.push((fp.to_string(), row));
                    }
                    bar.inc(b as u64 - a as u64);
                    v
                },
            )
            .collect();
        for (fp, row) in results.into_iter().flatten() {
            let Some(row) = row else {
                failed += 1;
                continue;
            };
            if !args.conds.iter().all(|c| c.holds(&row)) {
                continue;
            }
            if sort_key.is_some() {
                rows_all.push((fp, row));
            } else if io(emit(&mut out, &fp, &row, &mut first_json)).is_err() {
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
        for (fp, row) in &rows_all {
            if io(emit(&mut out, fp, row, &mut first_json)).is_err() {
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
    Ok(())
}
