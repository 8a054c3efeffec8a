//! `cellc enumerate`, `cellc same`, `cellc mirror`: exploring topologies.
//!
//! `enumerate` streams every layered fingerprint with N cells (thesis §2.4.3) to a buffered
//! stdout, one per line, in the library's deterministic order; `--count` is combinatorial;
//! `--unique` keeps each class's representative (a streaming filter, constant memory) and
//! reports the class count on stderr; `--shard K/N` lists the K-th of N contiguous, balanced
//! slices, reached by unranking, so a sweep splits over a job array. `same` compares two
//! arrays up to renumbering and mirror image (thesis §2.5.1, §2.5.2.1) through their canonical
//! forms; `mirror` prints the mirror image.

use cellc::diagnostics::plural;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use cellc::topology::canon::{self, Same};
use cellc::topology::enumerate::{self, Enumerator, Shard};
use cellc::topology::{similarity, subarray};
use cellc::topology::{Fingerprint, Topology};

use crate::common::{Failure, Outcome};

pub const ENUMERATE_HELP: &str = "Examples:
  cellc enumerate 5                    # the 23 five-cell topologies, one fingerprint per line
  cellc enumerate 14 --count           # 2681903, computed without listing
  cellc enumerate 9 --unique           # one per class of identical topologies; count on stderr
  cellc enumerate 14 --shard 3/8       # the third of eight contiguous slices of the list
  cellc enumerate 6 --near '[# | 3 | 1 ; 2 | 1 | #]' --within 4   # within similarity distance 4

Each line is a fingerprint that `cellc topology` accepts. The order is fixed: cells leaving the
left end ascending, then per layer the set partition (restricted-growth order), the cells sent
and their split. Shards K/N (K = 1…N) are contiguous and balanced; shards 1/N…N/N in order
concatenate to the whole list, each topology once. With --unique, stdout has the
representatives only (also per shard: the union over all shards is one per class) and stderr
a last line `C classes of identical topologies among the T fingerprints …`; with --unique
--count, stdout has C alone (counted by listing, so it takes as long as the listing).";

pub const SAME_HELP: &str = "Examples:
  cellc same '[# | 3 | 1 ; 2 | 1 | #]' '[# | 1 | 3 ; 1 | 2 | #]'          # mirror
  cellc same '[# | 1, 2 | 7 ; 2 | 2, 1 | #]' '[# | 1, 2 | 7 ; 2 | 1, 2 | #]' --explain
  cellc same --from examples/tour.cell --array-a Explicit '[# | 3 | 1 ; 2 | 1 | #]'
  cellc same --from-a a.cell --array-a X --from-b b.cell --array-b Y

Prints `identical` (B is A with masses and cells renumbered, thesis §2.5.1), `mirror` (B is
A turned end for end, renumbered, and not identical to A, §2.5.2.1) or `neither`. A side given
by --array-a/--array-b is read from --from-a/--from-b, or from --from for both; the other
sides are FINGERPRINT arguments, A first. --explain adds the renumbering from A to B
(1-based, as masses and cells are numbered in .cell files and fingerprints).";

pub const MIRROR_HELP: &str = "Examples:
  cellc mirror '[# | 3 | 1 ; 2 | 1 | #]'                   # [# | 1 | 3 ; 1 | 2 | #]
  cellc mirror --from examples/tour.cell --array Bridge
  cellc mirror '[# | 3 | 1 | 3 ; 2 | 1 | 2 | #]' --sub 1..3  # [# | 1 | 3 | 3 ; 1 | 2 | 2 | #]

The mirror image (thesis §2.5.2.1) turns the array end for end: G and H exchange roles and
the mass order reverses, so the left end becomes the right end. Prints its fingerprint when
layered (always, for a layered array), else its G and H and `connect` lines. It has the
same static properties as the original but in general different end-force dynamics.

--sub CELLS mirrors only the sub-array of those cells (thesis eq 8; 1-based, `3,4,5` or
`3..5`): they must meet the rest of the array at one mass on each side, every other mass
they touch touched by them alone; it is turned end for end between those two masses. A set
that is not such a sub-array is refused with the reason.";

/// N for `enumerate`: 1 to `MAX_N`.
fn parse_cells(s: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of cells"))?;
    if n == 0 {
        return Err("N must be at least 1: an array has at least one cell".into());
    }
    if n > enumerate::MAX_N {
        return Err(format!(
            "N = {n} is too large: there are more than 2^128 topologies with {n} cells \
             (at most {})",
            enumerate::MAX_N
        ));
    }
    Ok(n)
}

#[derive(clap::Args)]
pub struct EnumerateArgs {
    /// The number of cells N (1 to 50).
    #[arg(value_name = "N", value_parser = parse_cells)]
    pub cells: usize,
    /// Print how many topologies there are instead of listing them (instant, combinatorial;
    /// with --unique, the number of classes, and with --near, the number within the
    /// distance, counted by listing).
    #[arg(long)]
    pub count: bool,
    /// Only one representative per class of identical topologies (the same array up to
    /// renumbering masses and cells; a mirror image is a different array); the number of
    /// classes goes to stderr.
    #[arg(long)]
    pub unique: bool,
    /// Only the K-th of N contiguous, balanced parts of the list (K from 1 to N).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Analyse every topology (static properties, in parallel): one row per topology.
    #[arg(long)]
    pub analyze: bool,
    /// With --analyze: the cell of every position, e.g. `Spring(k = 2)` (default: the
    /// forced spring `Spring` of stiffness 1, as in the thesis's Fig. 33).
    #[arg(
        long,
        value_name = "CELLREF",
        default_value = "Spring",
        requires = "analyze"
    )]
    pub cell: String,
    /// With --analyze: a `.cell` file whose cell types --cell may name.
    #[arg(long = "cells", value_name = "FILE", requires = "analyze")]
    pub cells_file: Option<std::path::PathBuf>,
    /// With --analyze: the value of every inner mass, kg.
    #[arg(long, value_name = "M", default_value_t = 1.0, requires = "analyze")]
    pub mass: f64,
    /// With --analyze: keep rows where KEY OP VALUE holds (repeatable, all must hold), e.g.
    /// `--where 'mclu>=2'`. Keys: stiffness, max_force, free_displacement, travel, mclu,
    /// variance_normalized (at p = 0.5), masses, layers.
    #[arg(long = "where", value_name = "COND", value_parser = crate::sweep::parse_cond, requires = "analyze")]
    pub conds: Vec<crate::sweep::Cond>,
    /// With --analyze: sort by a key (`-key` for descending).
    #[arg(
        long,
        value_name = "KEY",
        requires = "analyze",
        allow_hyphen_values = true
    )]
    pub sort: Option<String>,
    /// With --analyze: csv or json.
    #[arg(long, value_enum, default_value = "csv", requires = "analyze")]
    pub format: crate::sweep::SweepFormat,
    /// With --analyze: plot the design space of every analysed topology into DIR
    /// (force_travel.svg, stiffness_travel.svg; the rows --where keeps highlighted).
    #[arg(long, value_name = "DIR", requires = "analyze")]
    pub plot: Option<PathBuf>,
    /// Measure the similarity distance of every topology to this array (a fingerprint): with
    /// --within, list only those within the distance; with --analyze, a `distance` column
    /// (and the plots coloured by it). N and A have at most 16 cells.
    #[arg(long, value_name = "FINGERPRINT")]
    pub near: Option<String>,
    /// With --near: only the topologies at most this distance from it.
    #[arg(long, value_name = "D", requires = "near")]
    pub within: Option<u32>,
    /// Run even when the estimate (from the count) is longer than ten minutes.
    #[arg(long)]
    pub allow_long: bool,
}

/// Runs estimated longer than this (seconds) need `--allow-long`.
const LONG_RUN: f64 = 600.0;

/// What one fingerprint costs (seconds, release build, one core; measured in
/// BENCHMARKS.md): listing, `--unique` (a canonical form each), `--analyze` (on two cores).
const PER_LISTED: f64 = 3e-7;
const PER_UNIQUE: f64 = 3e-6;
const PER_ANALYZED: f64 = 2e-5;
/// A similarity distance (`--near`), per topology and per set of its cells (2^N sets; a
/// mirror orbit of about ten arrays): 9 ms a ten-cell topology in BENCHMARKS.md.
const PER_NEAR_SET: f64 = 1e-5;

/// A duration for a message: seconds, minutes, hours, days or years.
fn human(secs: f64) -> String {
    let (v, unit) = match secs {
        s if s < 120.0 => (s, "s"),
        s if s < 7_200.0 => (s / 60.0, "min"),
        s if s < 172_800.0 => (s / 3_600.0, "h"),
        s if s < 3.2e7 * 2.0 => (s / 86_400.0, "days"),
        s => (s / 3.156e7, "years"),
    };
    if v >= 1e4 {
        format!("{v:.1e} {unit}")
    } else {
        format!("{v:.0} {unit}")
    }
}

/// Refuse a listing estimated to take longer than [`LONG_RUN`] unless `--allow-long`.
fn check_long(args: &EnumerateArgs, items: u128) -> Outcome {
    let (per, what) = if args.near.is_some() {
        (
            PER_NEAR_SET * 2f64.powi(args.cells.min(64) as i32),
            "measure the distance of",
        )
    } else if args.analyze {
        (PER_ANALYZED, "analyse")
    } else if args.unique {
        (PER_UNIQUE, "check for identical topologies")
    } else {
        (PER_LISTED, "list")
    };
    let secs = items as f64 * per;
    if secs <= LONG_RUN || args.allow_long {
        return Ok(());
    }
    eprintln!(
        "error: this would {what} {items} fingerprints with {} cells: about {} at {:.1} µs each on a fast machine",
        args.cells,
        human(secs),
        per * 1e6
    );
    eprintln!(
        "  = help: add --allow-long to run it anyway, take a part with --shard K/N, or use --count alone (the number of topologies, computed without listing)"
    );
    Err(Failure::User)
}

/// Refuse `--analyze` over more topologies than a run can count (2^64: its rows, its
/// progress and the `failed` note are counted in 64 bits), whatever `--allow-long` says.
fn check_countable(args: &EnumerateArgs, items: u128) -> Outcome {
    if u64::try_from(items).is_ok() {
        return Ok(());
    }
    let part = if args.shard.is_some() {
        "this shard has"
    } else {
        "there are"
    };
    eprintln!(
        "error: --analyze with N = {}: {part} {items} topologies, more than the 2^64 (about 1.8e19) one run can count",
        args.cells
    );
    eprintln!(
        "  = help: take a part with --shard K/N (each part under 2^64 topologies), or use --count alone"
    );
    Err(Failure::User)
}

/// A progress bar over `total` fingerprints on a terminal's stderr, else a hidden one.
fn progress(total: u128) -> indicatif::ProgressBar {
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new(u64::try_from(total).unwrap_or(u64::MAX));
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {pos}/{len} fingerprints [{bar:40}] {percent}% ({elapsed} / ~{duration})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}

pub fn enumerate(args: EnumerateArgs) -> Outcome {
    let n = args.cells;
    let shard = args.shard.unwrap_or(Shard::ALL);
    let total = enumerate::count(n);
    let (start, end) = shard.range(total);
    if args.count && !args.unique && args.near.is_none() {
        println!("{}", end - start);
        return Ok(());
    }
    check_long(&args, end - start)?;
    let near = near_roots(&args)?;
    if args.analyze {
        check_countable(&args, end - start)?;
        let mut conds = args.conds;
        if let Some(d) = args.within {
            conds.push(
                crate::sweep::parse_cond(&format!("distance<={d}")).map_err(|e| {
                    eprintln!("error: {e}");
                    Failure::User
                })?,
            );
        }
        if args.unique || args.count {
            eprintln!("error: --analyze lists every topology of the shard; it does not combine with --unique or --count");
            return Err(Failure::User);
        }
        return crate::sweep::run(
            n,
            start,
            end,
            crate::sweep::SweepArgs {
                cell: args.cell,
                cells_file: args.cells_file,
                mass: args.mass,
                conds,
                sort: args.sort,
                format: args.format,
                plot: args.plot,
                near,
            },
        );
    }
    let mut e = Enumerator::range(n, start, end);
    let mut out = BufWriter::with_capacity(1 << 16, crate::stdio::stdout());
    let mut line = Vec::with_capacity(256);
    let mut kept: u128 = 0;
    let (bar, mut seen) = (progress(end - start), 0u64);
    while let Some(fp) = e.advance() {
        seen += 1;
        if seen % 4096 == 0 {
            bar.set_position(seen);
        }
        if args.unique && canon::representative(&fp.to_topology()).as_ref() != Some(fp) {
            continue;
        }
        if let (Some(a), Some(d)) = (&near, args.within) {
            if crate::sweep::distance_to(a, &fp.to_topology()) > d {
                continue;
            }
        }
        kept += 1;
        if args.count {
            continue;
        }
        line.clear();
        enumerate::write_text(fp, &mut line);
        line.push(b'\n');
        if let Err(err) = out.write_all(&line) {
            return write_failed(err);
        }
    }
    bar.finish_and_clear();
    if let Err(err) = out.flush() {
        return write_failed(err);
    }
    drop(out);
    if args.count {
        println!("{kept}");
    } else if args.unique {
        let part = if shard == Shard::ALL {
            String::new()
        } else {
            format!(
                " of shard {shard} (fingerprints {}–{} of {total})",
                start + 1,
                end
            )
        };
        eprintln!(
            "{kept} classes of identical topologies among the {} fingerprints{part} with {n} cell{}",
            end - start,
            plural(n)
        );
    }
    Ok(())
}

/// `--near A`: A's roots, once; `--within` becomes a `--where` on the distance of an
/// analysis. A listing without --analyze needs --within.
fn near_roots(args: &EnumerateArgs) -> Result<Option<similarity::Roots>, Failure> {
    let Some(text) = &args.near else {
        return Ok(None);
    };
    if !args.analyze && args.within.is_none() {
        eprintln!(
            "error: --near lists the topologies within a distance of A: add --within D (or \
             --analyze, for a distance column)"
        );
        return Err(Failure::User);
    }
    if args.cells > similarity::MAX_CELLS {
        eprintln!(
            "error: --near measures exact distances, which take topologies of at most {} \
             cells, not {}",
            similarity::MAX_CELLS,
            args.cells
        );
        return Err(Failure::User);
    }
    let a = fingerprint_arg("--near", text)?.to_topology();
    similarity::Roots::new(&a).map(Some).map_err(|e| {
        eprintln!("error: --near: the array cannot be compared: {e}");
        Failure::User
    })
}

/// A closed pipe (`| head`) ends the listing quietly; other write errors are reported
/// (both by [`crate::stdio::out_failed`], once).
fn write_failed(err: std::io::Error) -> Outcome {
    crate::stdio::out_failed(&err)
}

#[derive(clap::Args)]
pub struct SameArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    /// Also print how masses and cells of A map to those of B.
    #[arg(long)]
    pub explain: bool,
}

/// Two arrays A and B, each a fingerprint or an array of a file.
#[derive(clap::Args)]
pub struct PairArgs {
    /// A and B as fingerprints, e.g. '[# | 3 | 1 ; 2 | 1 | #]' (the sides not given with
    /// --array-a/--array-b, A first; quote them in the shell).
    #[arg(value_name = "FINGERPRINT", num_args = 0..=2)]
    pub fingerprints: Vec<String>,
    /// The `.cell` file of both arrays named with --array-a and --array-b.
    #[arg(long, value_name = "FILE")]
    pub from: Option<PathBuf>,
    /// The `.cell` file of A (instead of --from).
    #[arg(long, value_name = "FILE", requires = "array_a")]
    pub from_a: Option<PathBuf>,
    /// The `.cell` file of B (instead of --from).
    #[arg(long, value_name = "FILE", requires = "array_b")]
    pub from_b: Option<PathBuf>,
    /// Read A as this array of --from-a or --from.
    #[arg(long, value_name = "NAME")]
    pub array_a: Option<String>,
    /// Read B as this array of --from-b or --from.
    #[arg(long, value_name = "NAME")]
    pub array_b: Option<String>,
}

/// A fingerprint argument, its diagnostics shown as from `<what>`.
fn fingerprint_arg(what: &str, text: &str) -> Result<Fingerprint, Failure> {
    crate::common::fingerprint_arg(&format!("<{what}>"), text)
}

/// One side of a comparison: from `--array-X NAME` (with its file) or the next FINGERPRINT
/// argument; with its cell types and place when it comes from a file.
pub(crate) fn side(
    what: &str,
    array: Option<&str>,
    file: Option<&Path>,
    fingerprints: &mut std::vec::IntoIter<String>,
) -> Result<Side, Failure> {
    let flag = what.to_lowercase();
    match (array, file) {
        (Some(name), Some(file)) => {
            crate::common::array_with_cell_types(file, name).map(|a| (a.topology.clone(), Some(a)))
        }
        (Some(_), None) => {
            eprintln!(
                "error: --array-{flag} needs the file it is in: add --from-{flag} FILE or --from FILE"
            );
            Err(Failure::User)
        }
        (None, _) => match fingerprints.next() {
            Some(text) => Ok((fingerprint_arg(what, &text)?.to_topology(), None)),
            None => {
                eprintln!(
                    "error: {what} is missing: give it as a FINGERPRINT argument or with \
                     --array-{flag} NAME (and --from FILE)"
                );
                Err(Failure::User)
            }
        },
    }
}

/// One side: its topology, and what a file says of it when it was read from one.
pub(crate) type Side = (Topology, Option<crate::common::ArrayRead>);

/// A and B of `same` and `similarity`.
pub(crate) type Sides = (Side, Side);

/// Read A and B as `same` takes them.
pub(crate) fn sides(args: &PairArgs) -> Result<Sides, Failure> {
    let mut fps = args.fingerprints.clone().into_iter();
    let file_a = args.from_a.as_deref().or(args.from.as_deref());
    let file_b = args.from_b.as_deref().or(args.from.as_deref());
    if args.from.is_some() && args.array_a.is_none() && args.array_b.is_none() {
        eprintln!("error: --from names the file; add --array-a NAME and/or --array-b NAME");
        return Err(Failure::User);
    }
    let a = side("A", args.array_a.as_deref(), file_a, &mut fps)?;
    let b = side("B", args.array_b.as_deref(), file_b, &mut fps)?;
    if let Some(extra) = fps.next() {
        eprintln!(
            "error: too many fingerprints: `{extra}` is a third topology (A and B are already given)"
        );
        return Err(Failure::User);
    }
    Ok((a, b))
}

pub fn same(args: SameArgs) -> Outcome {
    let ((a, _), (b, _)) = sides(&args.pair)?;
    let verdict = canon::same(&a, &b);
    let mut out = crate::stdio::stdout();
    let word = match verdict {
        Same::Identical(_) => "identical",
        Same::Mirror(_) => "mirror",
        Same::Neither => "neither",
    };
    let _ = writeln!(out, "{word}");
    if !args.explain {
        return Ok(());
    }
    let list = |v: &[usize]| {
        v.iter()
            .enumerate()
            .map(|(i, j)| format!("{}→{}", i + 1, j + 1))
            .collect::<Vec<_>>()
            .join(" ")
    };
    match &verdict {
        Same::Identical(r) => {
            let _ = writeln!(
                out,
                "B is A with its masses and cells renumbered (the ends stay the ends):"
            );
            let _ = writeln!(out, "  masses A→B: {}", list(&r.masses));
            let _ = writeln!(out, "  cells  A→B: {}", list(&r.cells));
            if canon::is_symmetric(&a) {
                let _ = writeln!(
                    out,
                    "A is also its own mirror image (symmetric end for end)"
                );
            }
        }
        Same::Mirror(r) => {
            let _ = writeln!(
                out,
                "B is A turned end for end (A's left end is B's right end), renumbered; \
                 each cell's left and right masses swap:"
            );
            let _ = writeln!(out, "  masses A→B: {}", list(&r.masses));
            let _ = writeln!(out, "  cells  A→B: {}", list(&r.cells));
            let _ = writeln!(
                out,
                "Mirror images share static properties, not dynamics: they are not identical"
            );
        }
        Same::Neither => {
            if a.cells() != b.cells() {
                let _ = writeln!(out, "A has {} cells, B has {}", a.cells(), b.cells());
            } else if a.masses != b.masses {
                let _ = writeln!(out, "A has {} masses, B has {}", a.masses, b.masses);
            } else {
                let _ = writeln!(
                    out,
                    "no renumbering of masses and cells turns A into B or into B's mirror image"
                );
                let _ = writeln!(
                    out,
                    "  canonical forms (masses: left>right per cell, 0-based):"
                );
                let _ = writeln!(out, "  A {}", canon::certificate(&a));
                let _ = writeln!(out, "  B {}", canon::certificate(&b));
            }
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct MirrorArgs {
    /// A fingerprint such as '[# | 3 | 1 ; 2 | 1 | #]' (quote it in the shell).
    #[arg(required_unless_present = "from", conflicts_with = "from")]
    pub fingerprint: Option<String>,
    /// Read the array from this `.cell` file instead.
    #[arg(long, value_name = "FILE", requires = "array")]
    pub from: Option<PathBuf>,
    /// The array to mirror (with --from).
    #[arg(long, value_name = "NAME", requires = "from")]
    pub array: Option<String>,
    /// Mirror only the sub-array of these cells (1-based, e.g. `3,4,5` or `3..5`) end for
    /// end between the one mass on each of its sides (thesis eq 8).
    #[arg(long, value_name = "CELLS")]
    pub sub: Option<String>,
}

pub fn mirror(args: MirrorArgs) -> Outcome {
    let t = match (&args.fingerprint, &args.from, &args.array) {
        (Some(text), _, _) => fingerprint_arg("fingerprint", text)?.to_topology(),
        (None, Some(file), Some(name)) => crate::common::array_topology(file, name)?,
        _ => {
            eprintln!("error: give a FINGERPRINT, or --from FILE --array NAME");
            return Err(Failure::User);
        }
    };
    if let Some(cells) = &args.sub {
        return mirror_sub(&t, cells);
    }
    let m = canon::mirror(&t);
    print_array(&m, "the mirror image");
    if canon::is_symmetric(&t) {
        eprintln!("note: this array is its own mirror image (identical up to renumbering)");
    }
    Ok(())
}

/// The sub-array mirror of `t` (`--sub CELLS`), or the located reason the cells are not a
/// sub-array.
fn mirror_sub(t: &Topology, text: &str) -> Outcome {
    let bad = |message: &str, at: std::ops::Range<usize>, help: &str| {
        let width = at.end.saturating_sub(at.start).max(1);
        eprintln!(
            "error: --sub: {message}\n  {text}\n  {}{}\n  = help: {help}",
            " ".repeat(at.start.min(text.len())),
            "^".repeat(width)
        );
        Err(Failure::User)
    };
    let given = match subarray::parse_cell_set(text) {
        Ok(g) => g,
        Err((message, at)) => {
            return bad(
                &message,
                at..at + 1,
                "list cells by number, 1-based: `3,4,5` or `3..5`",
            )
        }
    };
    let cells: Vec<usize> = given.iter().map(|g| g.0).collect();
    let s = match subarray::sub_array(t, &cells) {
        Ok(s) => s,
        Err(e) => {
            let blamed = subarray::blamed_cell(t, &cells, &e);
            let mut spans = given.iter().filter(|g| Some(g.0) == blamed);
            let at = match e {
                subarray::SubArrayError::Repeated { .. } => spans.next_back(),
                _ => spans.next(),
            }
            .map_or(0..text.len(), |g| g.1.clone());
            return bad(
                &format!(
                    "cells {} are not a sub-array: {e}",
                    similarity::one_based(&cells)
                ),
                at,
                "a sub-array is cells that meet the rest of the array at one mass on each \
                 side, every other mass they touch touched by them alone (cellc topology \
                 shows which masses each cell joins)",
            );
        }
    };
    eprintln!(
        "note: cells {} turned end for end between masses {} and {}",
        similarity::one_based(&s.cells),
        s.left + 1,
        s.right + 1
    );
    print_array(&subarray::mirror_sub(t, &s), "the result");
    Ok(())
}

/// An array as its fingerprint when layered, else its G and H and `connect` lines.
fn print_array(m: &Topology, what: &str) {
    let mut out = crate::stdio::stdout();
    match Fingerprint::from_topology(m) {
        Some(l) => {
            let _ = writeln!(out, "{}", canon::tidy(&l.fingerprint));
        }
        None => {
            let _ = writeln!(
                out,
                "not layered: {what} as G and H, and as `connect` lines"
            );
            let _ = writeln!(out, "masses: {}, cells: {}", m.masses, m.cells());
            let _ = writeln!(out);
            let _ = writeln!(
                out,
                "G ({}×{}): G[m][n] = 1 iff mass m is at the left of cell n",
                m.masses,
                m.cells()
            );
            for row in m.g() {
                let _ = writeln!(out, "  {}", join(&row));
            }
            let _ = writeln!(out);
            let _ = writeln!(
                out,
                "H ({}×{}): H[n][m] = 1 iff mass m is at the right of cell n",
                m.cells(),
                m.masses
            );
            for row in m.h() {
                let _ = writeln!(out, "  {}", join(&row));
            }
            let _ = writeln!(out);
            for n in 0..m.cells() {
                let _ = writeln!(
                    out,
                    "connect {}: {} -> {};",
                    n + 1,
                    m.left[n] + 1,
                    m.right[n] + 1
                );
            }
        }
    }
}

fn join(row: &[u8]) -> String {
    row.iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}
