//! `cellc plot-design`: the design-space plots of a CSV that `enumerate --analyze` wrote
//! (max force and stiffness against travel, by MCLU, the Pareto front, Fig. 33 marked).
//! The plots are `cellarray_studio::pictures::design`; this module parses the arguments.

use std::path::PathBuf;

use cellarray::files::{Limited, MAX_TEXT_BYTES};
use cellarray_studio::pictures::design;

use crate::common::{Failure, Outcome};

#[derive(clap::Args)]
pub struct PlotDesignArgs {
    /// The CSV of `cellc enumerate N --analyze` (`-` for stdin).
    #[arg(value_name = "CSV")]
    pub csv: PathBuf,
    /// The directory to write force_travel.svg and stiffness_travel.svg into.
    #[arg(long, value_name = "DIR")]
    pub plot: PathBuf,
    /// Highlight the rows where KEY OP VALUE holds (repeatable, all must hold) among all.
    #[arg(long = "where", value_name = "COND", value_parser = crate::sweep::parse_cond)]
    pub conds: Vec<crate::sweep::Cond>,
    /// The plots' title (default: the CSV's name).
    #[arg(long)]
    pub title: Option<String>,
}

pub const HELP: &str = "Examples:
  cellc enumerate 7 --analyze > seven.csv
  cellc plot-design seven.csv --plot plots/
  cellc plot-design seven.csv --plot plots/ --where 'mclu>=2'

The CSV needs the columns fingerprint, max_force, travel, stiffness and mclu. Above 50,000
rows the plots show density (a grid of bins shaded by count, coloured by the MCLU most of
their points have) instead of one mark per row, so the files stay small. The Pareto front of
(max force, travel), both maximised, is marked; the thesis's Fig. 33 arrays are labelled
when they are among the rows. A CSV with a `distance` column (`enumerate --analyze --near A`)
is coloured by distance instead of MCLU. `enumerate --analyze --plot DIR` draws the same
plots of the run itself, with the rows --where keeps highlighted among all analysed.";

pub fn run(args: PlotDesignArgs) -> Outcome {
    let source = args.csv.display().to_string();
    let conds = args.conds.clone();
    let keep = move |h: &[String], v: &[f64]| conds.iter().all(|c| c.holds_named(h, v));
    let keep_ref: Option<design::Keep<'_>> = if args.conds.is_empty() {
        None
    } else {
        Some(&keep)
    };
    let what = "a design CSV";
    let read = if args.csv.as_os_str() == "-" {
        let stdin = Limited::new(std::io::stdin().lock(), MAX_TEXT_BYTES, what);
        design::read_csv(stdin, "<stdin>", keep_ref).map_err(|e| e.to_string())
    } else {
        match cellarray::files::open_limited(&args.csv, MAX_TEXT_BYTES, what) {
            Ok(f) => design::read_csv(f, &source, keep_ref).map_err(|e| e.to_string()),
            Err(e) => Err(format!("cannot read {source}: {e}")),
        }
    };
    let d = read.map_err(|e| {
        eprintln!("error: {e}");
        Failure::User
    })?;
    if d.points.is_empty() {
        eprintln!("error: {source} has no rows to plot");
        return Err(Failure::User);
    }
    let title = args.title.clone().unwrap_or_else(|| {
        args.csv
            .file_stem()
            .map_or("design".to_string(), |s| s.to_string_lossy().into_owned())
    });
    let paths = design::plot(&d, &title, &args.plot).map_err(|e| {
        eprintln!("error: {e}");
        Failure::User
    })?;
    for p in paths {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
