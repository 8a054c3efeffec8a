//! `cellc moment-arms`: path lengths and moment arms of a mechanism's elements over a range
//! of one coordinate, the others held — as CSV, and as an SVG plot of the moment arms.

use std::path::PathBuf;

use clap::Args;

use crate::common::{compile_with_sources, line_plot, stamp, Failure, Outcome};

pub const HELP: &str = "Examples:
  cellc moment-arms examples/arm26.cell --model Arm26 --coord phi --range 0:150:1 --degrees \\
      --at psi=57 --plot docs/arm26_elbow_arms.svg
  cellc moment-arms examples/arm26.cell --model Arm26 --coord psi --range -30:150:1 --degrees \\
      --at phi=70 --csv shoulder.csv

A moment arm is r = -dl/dq of the element's path length l: positive when the element's tension
drives the coordinate positive. With --degrees, --range and --at are in degrees (for angle
coordinates) and the CSV's first column too; lengths and moment arms are in metres (the plot
shows centimetres). Without --csv the table goes to standard output.";

#[derive(Args)]
pub struct MomentArmsArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The system with the mechanism.
    #[arg(long)]
    pub model: String,
    /// The coordinate to sweep.
    #[arg(long)]
    pub coord: String,
    /// The sweep: LOW:HIGH:STEP.
    #[arg(long, value_name = "LOW:HIGH:STEP", allow_hyphen_values = true)]
    pub range: String,
    /// Hold another coordinate: NAME=VALUE (repeatable or comma-separated; `30deg`, `0.5rad`
    /// give the unit; the others keep their initial value).
    #[arg(long = "at", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub at: Vec<String>,
    /// Angles in degrees (--range, --at and the first CSV column).
    #[arg(long)]
    pub degrees: bool,
    /// Write the table here instead of standard output.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Plot the moment arms about the swept coordinate (elements whose arm is not zero).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

fn user(msg: String) -> Failure {
    eprintln!("error: {msg}");
    Failure::User
}

fn number(s: &str, what: &str) -> Result<f64, Failure> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(user(format!("{what}: `{s}` is not a finite number"))),
    }
}

/// The coordinates an option (`--at`, `--hold`) sets: `NAME=VALUE` items, repeated or joined
/// by commas (`psi=30deg,phi=90deg`). A value is multiplied by `scale` (π/180 under
/// `--degrees`) unless it ends in `deg` (degrees) or `rad` (taken as it is). `cellc
/// moment-arms`, `cellc draw` and `cellc trim` read postures with it.
pub(crate) fn postures(
    option: &str,
    items: &[String],
    scale: f64,
) -> Result<Vec<(String, f64)>, Failure> {
    let mut at: Vec<(String, f64)> = Vec::new();
    for (whole, a) in items.iter().flat_map(|w| w.split(',').map(move |a| (w, a))) {
        if a.trim().is_empty() {
            return Err(user(format!(
                "{option} `{whole}` has an empty item (two commas, or one at an end)"
            )));
        }
        let Some((name, v)) = a.split_once('=') else {
            return Err(user(format!(
                "{option} `{a}`: expected NAME=VALUE (e.g. psi=30deg), several joined by commas"
            )));
        };
        let name = name.trim();
        if name.is_empty() {
            return Err(user(format!(
                "{option} `{a}`: the coordinate's name is missing"
            )));
        }
        if at.iter().any(|(n, _)| n == name) {
            return Err(user(format!("{option} `{name}` is given twice")));
        }
        let v = v.trim();
        let value = if let Some(d) = v.strip_suffix("deg") {
            number(d, &format!("{option} {name}"))?.to_radians()
        } else if let Some(r) = v.strip_suffix("rad") {
            number(r, &format!("{option} {name}"))?
        } else {
            number(v, &format!("{option} {name}"))? * scale
        };
        at.push((name.to_string(), value));
    }
    Ok(at)
}

/// The most points `--range` may have.
const MAX_POINTS: usize = 1_000_000;

/// The values of LOW:HIGH:STEP (HIGH included when the steps reach it), at most
/// [`MAX_POINTS`].
fn range(s: &str) -> Result<Vec<f64>, Failure> {
    let parts: Vec<&str> = s.split(':').collect();
    let [lo, hi, step] = parts[..] else {
        return Err(user(format!(
            "--range `{s}`: expected LOW:HIGH:STEP, e.g. 0:150:1"
        )));
    };
    let (lo, hi, step) = (
        number(lo, "--range")?,
        number(hi, "--range")?,
        number(step, "--range")?,
    );
    if step <= 0.0 || hi < lo {
        return Err(user(format!(
            "--range `{s}`: needs LOW <= HIGH and a positive STEP"
        )));
    }
    // counted in floating point first: (HIGH − LOW)/STEP may be past any integer (or inf;
    // never NaN: the three are finite and STEP > 0)
    let steps = ((hi - lo) / step + 1e-9).floor();
    if steps >= MAX_POINTS as f64 {
        return Err(user(format!(
            "--range `{s}` has {} points; at most 1,000,000 (take a larger STEP)",
            if steps < 1e15 {
                (steps as u64 + 1).to_string()
            } else if steps.is_finite() {
                format!("about {steps:.1e}")
            } else {
                "too many".to_string()
            }
        )));
    }
    let n = steps as usize + 1;
    Ok((0..n).map(|k| lo + k as f64 * step).collect())
}

pub fn run(args: MomentArmsArgs) -> Outcome {
    let scale = if args.degrees {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    let shown = range(&args.range)?;
    let values: Vec<f64> = shown.iter().map(|v| v * scale).collect();
    let at = postures("--at", &args.at, scale)?;
    let c = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &c, &args.model)?;
    let table = cellarray_studio::studies::moment_arms::moment_arms(&ss, &args.coord, &values, &at)
        .map_err(|e| user(e.to_string()))?;
    let csv = table.csv(&shown);
    match &args.csv {
        Some(p) => crate::output::write_whole(p, csv.as_bytes(), "--csv")?,
        None => print!("{csv}"),
    }
    if let Some(p) = &args.plot {
        let c = table
            .coords
            .iter()
            .position(|n| *n == args.coord)
            .unwrap_or(0);
        // the elements that have a moment arm about this coordinate somewhere in the range
        let keep: Vec<usize> = (0..table.elements.len())
            .filter(|&e| table.rows.iter().any(|(_, per)| per[e].1[c] != 0.0))
            .collect();
        let names: Vec<String> = keep.iter().map(|&e| table.elements[e].0.clone()).collect();
        let series: Vec<(f64, Vec<f64>)> = table
            .rows
            .iter()
            .zip(&shown)
            .map(|((_, per), q)| (*q, keep.iter().map(|&e| 100.0 * per[e].1[c]).collect()))
            .collect();
        let unit = if args.degrees { "°" } else { "" };
        let title = format!("{}: moment arms about {}", ss.model, args.coord);
        let x_desc = format!(
            "{}{}",
            args.coord,
            if unit.is_empty() {
                String::new()
            } else {
                format!(" ({unit})")
            }
        );
        crate::output::draw_whole(p, "--plot", || {
            line_plot(&title, (&x_desc, "moment arm (cm)"), &names, &series)
        })?;
    }
    Ok(())
}
