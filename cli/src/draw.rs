//! `cellc draw`: an SVG drawing of an array or system of a file, of a fingerprint, or a
//! sheet of many fingerprints (every topology of N cells, or a list). The drawing is
//! `cellarray_studio::pictures::draw`; this module parses the arguments and writes the file.

use std::path::{Path, PathBuf};

use cellarray_studio::pictures::draw::{self, Picture, SystemOptions};
use cellc::topology::canon;
use cellc::topology::enumerate::{self, Enumerator};

use crate::common::{compile, fingerprint_arg, Failure, Outcome};

/// The most drawings on one sheet.
const SHEET_LIMIT: usize = 1000;

#[derive(clap::Args)]
pub struct DrawArgs {
    /// The `.cell` file (with --model).
    #[arg(value_name = "FILE")]
    pub file: Option<PathBuf>,
    /// The array or system of FILE to draw.
    #[arg(long, requires = "file")]
    pub model: Option<String>,
    /// A fingerprint to draw instead of a model, e.g. '[# | 3 | 1 ; 2 | 1 | #]'.
    #[arg(long, value_name = "FINGERPRINT", conflicts_with_all = ["file", "enumerate", "list"])]
    pub fingerprint: Option<String>,
    /// A sheet of every layered topology with N cells.
    #[arg(long, value_name = "N", conflicts_with_all = ["file", "list"])]
    pub enumerate: Option<usize>,
    /// With --enumerate: one representative per class of identical topologies.
    #[arg(long, requires = "enumerate")]
    pub unique: bool,
    /// A sheet of the fingerprints in this file, one per line (`-` for stdin), e.g. the
    /// output of `cellc enumerate`.
    #[arg(long, value_name = "FILE", conflicts_with = "file")]
    pub list: Option<PathBuf>,
    /// In a system, draw this array element open, with its cells (repeatable; `all`).
    #[arg(long, value_name = "ELEMENT")]
    pub open: Vec<String>,
    /// For a system with a mechanism: the posture its linkage is drawn at, NAME=VALUE
    /// (comma-separated or repeated; radians or metres, `30deg` for degrees); the other
    /// coordinates keep their initial values.
    #[arg(
        long = "at",
        value_name = "NAME=VALUE,…",
        allow_hyphen_values = true,
        requires = "model"
    )]
    pub at: Vec<String>,
    /// The SVG file to write.
    #[arg(long, value_name = "FILE.svg")]
    pub out: PathBuf,
}

pub const HELP: &str = "Examples:
  cellc draw examples/thesis6.cell --model Thesis6 --out thesis6.svg
  cellc draw examples/loads.cell --model Bench --open act --out bench.svg
  cellc draw examples/arm26.cell --model Arm26 --at psi=30deg,phi=90deg --out arm26.svg
  cellc draw --fingerprint '[# | 3 | 1 ; 2 | 1 | #]' --out fp.svg
  cellc draw --enumerate 5 --out five.svg              # every 5-cell topology (23)
  cellc draw --enumerate 6 --unique --out six.svg      # one per class of identical ones
  cellc enumerate 7 --unique | cellc draw --list - --out seven.svg

An array: masses numbered (the ends as walls, the prescribed zL and zR), cells as boxes with
their numbers, groups coloured with their gains in a legend, cell types told apart by their
outline, the fingerprint as caption; laid out left to right by layer with as few crossing
wires as any order of the masses within their layers allows (exact for small layers). A
system: nodes (fixed, prescribed, port, mass) and elements; arrays closed unless --open,
macro-cells nested; a system with a mechanism has its linkage drawn beside the network, at
the initial posture or the one --at gives (links, joints, points, and every path through the
via points it uses there, with a legend). Above 400 cells an array is drawn as a summary (layers as blocks with
their counts). The output is deterministic.";

fn write(out: &Path, pic: &Picture) -> Outcome {
    crate::output::write_whole(out, pic.to_svg().as_bytes(), "--out")
}

fn too_many(what: &str, k: impl std::fmt::Display) -> Failure {
    eprintln!(
        "error: there are {k} topologies {what}, more than the {SHEET_LIMIT} one sheet draws; \
         use --unique, fewer cells, or a shorter --list (e.g. `cellc enumerate N --shard 1/10`)"
    );
    Failure::User
}

pub fn run(args: DrawArgs) -> Outcome {
    let pic = if let Some(text) = &args.fingerprint {
        draw::draw_fingerprint(&fingerprint_arg("--fingerprint", text)?)
    } else if let Some(n) = args.enumerate {
        if n == 0 || n > enumerate::MAX_N {
            eprintln!(
                "error: --enumerate takes a number of cells from 1 to {}",
                enumerate::MAX_N
            );
            return Err(Failure::User);
        }
        let total = enumerate::count(n);
        if !args.unique && total > SHEET_LIMIT as u128 {
            return Err(too_many(&format!("with {n} cells"), total));
        }
        let mut e = Enumerator::range(n, 0, total);
        let mut fps = Vec::new();
        while let Some(fp) = e.advance() {
            if args.unique && canon::representative(&fp.to_topology()).as_ref() != Some(fp) {
                continue;
            }
            fps.push(fp.clone());
            if fps.len() > SHEET_LIMIT {
                return Err(too_many(
                    &format!("with {n} cells, one per class (at least)"),
                    fps.len(),
                ));
            }
        }
        let title = format!(
            "{} {}topologies with {n} cell{}",
            fps.len(),
            if args.unique { "unique " } else { "" },
            if n == 1 { "" } else { "s" }
        );
        draw::draw_sheet(&title, &fps)
    } else if let Some(list) = &args.list {
        let text = crate::common::read_text(list, "a fingerprint list")?;
        let mut fps = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim().trim_matches('"');
            if line.is_empty() || line == "fingerprint" || line.starts_with("fingerprint,") {
                continue;
            }
            // a CSV row of `enumerate --analyze`: the fingerprint is its first field
            let fp_text = line.split("\",").next().unwrap_or(line).trim_matches('"');
            fps.push(fingerprint_arg(
                &format!("{}:{}", list.display(), i + 1),
                fp_text,
            )?);
            if fps.len() > SHEET_LIMIT {
                return Err(too_many(
                    &format!("in {} (at least)", list.display()),
                    fps.len(),
                ));
            }
        }
        if fps.is_empty() {
            eprintln!("error: {} has no fingerprints", list.display());
            return Err(Failure::User);
        }
        draw::draw_sheet(
            &format!("{} topologies from {}", fps.len(), list.display()),
            &fps,
        )
    } else {
        let (Some(file), Some(model)) = (&args.file, &args.model) else {
            eprintln!(
                "error: draw needs FILE --model NAME, --fingerprint FP, --enumerate N or --list FILE"
            );
            return Err(Failure::User);
        };
        let module = compile(file)?;
        let opts = SystemOptions {
            open: args.open.clone(),
            at: crate::moment_arms::postures("--at", &args.at, 1.0)?,
        };
        if module.array(model).is_some() && !args.open.is_empty() {
            eprintln!("error: --open names elements of a system; `{model}` is an array");
            return Err(Failure::User);
        }
        draw::draw_model(&module, model, &opts).map_err(|e| {
            eprintln!("error: {}: {e}", file.display());
            Failure::User
        })?
    };
    write(&args.out, &pic)
}
