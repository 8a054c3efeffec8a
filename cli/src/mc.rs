//! `cellc mc`: morphological computation MC_W and MC_A of trajectories in CSV
//! files — ours from `cellc simulate`, or measured data — with the estimators of
//! `cellarray::mc`. Owns the CSV reading (columns by name, errors with line numbers) and
//! the text and JSON reports.

use cellc::diagnostics::plural;
use std::io::Write;
use std::path::{Path, PathBuf};

use cellarray::mc::{self, Estimator, McError, McReport, Run};

use crate::common::{Failure, Format, Outcome};

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum McMethod {
    Binning,
    Knn,
}

#[derive(clap::Args)]
pub struct McArgs {
    /// CSV file(s) with a header line; several files are runs, pooled (W' never crosses
    /// from one file into the next).
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// World-state columns W, by name (comma-separated; binned jointly).
    #[arg(long, value_delimiter = ',', required = true)]
    pub world: Vec<String>,
    /// Action columns A, by name (comma-separated).
    #[arg(long, value_delimiter = ',', required = true)]
    pub action: Vec<String>,
    /// W' = W(t + K rows).
    #[arg(long, default_value_t = 1)]
    pub lag: usize,
    /// Estimator: plug-in entropies over uniform bins (the paper's eq 7) or k nearest
    /// neighbours (KSG / Frenzel–Pompe).
    #[arg(long, value_enum, default_value = "binning")]
    pub method: McMethod,
    /// Bins per column (binning); also sets |W| = bins^(world columns) for the normalised
    /// forms.
    #[arg(long, default_value_t = 8)]
    pub bins: usize,
    /// Neighbours (knn).
    #[arg(long, default_value_t = 4)]
    pub k: usize,
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
}

pub const HELP: &str = "Examples:
  cellc simulate examples/mc_load.cell --model Rod --t-end 20 --dt 1e-3 --every 10 \\
      --all-inputs 'broadcast(0.5, 20, 1)' --controls --out run.csv
  cellc mc run.csv --world x,v --action act.g1,act.g2 --lag 3
  cellc mc run*.csv --world x,v --action 'p[act.g1]' --method knn --k 4 --format json

MC_W = I(W'; W | A) (eqs 4-5) and MC_A = I(W'; A | W) (eqs 1-2), in bits, with
W' = W(t + lag rows); normalised: MC_W / log2|W| and MC_A = 1 - I(W'; A | W) / log2|W|
(eq 3), |W| = bins^(world columns). Binning reports the occupied bins so that a starved
estimate (few samples per joint cell) shows. JSON keys: files, samples, lag, method, bins,
k, world, action, world_states, mc_w_bits, mc_w_normalised, mc_a_bits, mc_a_normalised,
occupied ({world, action, joint} or null for knn), samples_per_joint_cell.";

/// Below this many samples per occupied joint cell a binning estimate is called starved.
const STARVED: f64 = 5.0;

pub fn run(args: McArgs) -> Outcome {
    let world: Vec<String> = args.world.iter().map(|s| s.trim().to_string()).collect();
    let action: Vec<String> = args.action.iter().map(|s| s.trim().to_string()).collect();
    if world.iter().chain(&action).any(|c| c.is_empty()) {
        eprintln!("error: an empty column name in --world or --action");
        return Err(Failure::User);
    }
    for (flag, cols) in [("--world", &world), ("--action", &action)] {
        if let Some(c) = cols
            .iter()
            .enumerate()
            .find_map(|(i, c)| cols[..i].contains(c).then_some(c))
        {
            eprintln!("error: column `{c}` is given twice in {flag}");
            return Err(Failure::User);
        }
    }
    if let Some(c) = world.iter().find(|c| action.contains(c)) {
        eprintln!("error: column `{c}` is in both --world and --action");
        return Err(Failure::User);
    }
    if args.lag == 0 {
        eprintln!("error: --lag must be at least 1 row (W' = W(t + lag))");
        return Err(Failure::User);
    }
    if args.bins < 2 {
        eprintln!("error: --bins must be at least 2, not {}", args.bins);
        return Err(Failure::User);
    }
    if args.k == 0 {
        eprintln!("error: --k must be at least 1");
        return Err(Failure::User);
    }
    let mut runs = Vec::new();
    let mut rows = 0;
    let bar = spinner();
    for f in &args.data {
        bar.set_message(format!("reading {}", f.display()));
        let r = read(f, &world, &action).inspect_err(|_| bar.finish_and_clear())?;
        rows += r.world[0].len();
        runs.push(r);
    }
    // the estimators work with differences of values: a column whose range overflows
    // would put every value into one bin (or at an infinite distance)
    let columns = world.iter().enumerate().map(|(i, n)| (n, true, i));
    for (name, is_world, i) in columns.chain(action.iter().enumerate().map(|(i, n)| (n, false, i)))
    {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in &runs {
            let col = if is_world { &r.world[i] } else { &r.action[i] };
            for &v in col {
                (lo, hi) = (lo.min(v), hi.max(v));
            }
        }
        if lo.is_finite() && !(hi - lo).is_finite() {
            eprintln!(
                "error: column `{name}` spans {lo:e} to {hi:e}, a range beyond a 64-bit float; \
                 rescale it"
            );
            return Err(Failure::User);
        }
        if lo == hi {
            let what = if is_world {
                "a constant world column tells nothing about the next state"
            } else {
                "a constant action says nothing: MC_W is then I(W'; W), its bound, and MC_A is 0"
            };
            eprintln!("warning: column `{name}` is constant ({lo}) in every file: {what}");
        }
    }
    let est = match args.method {
        McMethod::Binning => Estimator::Binning { bins: args.bins },
        McMethod::Knn => Estimator::Knn {
            k: args.k,
            bins: args.bins,
        },
    };
    bar.set_message(format!("estimating MC from {rows} rows"));
    let estimate = mc::estimate(&runs, args.lag, est);
    bar.finish_and_clear();
    let report = match estimate {
        Ok(r) => r,
        Err(McError::TooFewSamples { samples, need }) => {
            eprintln!(
                "error: too few rows: {rows} data row{} in {} file{} leave{} {samples} sample{} at --lag {}; {} needs at least {need}",
                plural(rows),
                args.data.len(),
                plural(args.data.len()),
                if rows == 1 && args.data.len() == 1 { "s" } else { "" },
                plural(samples),
                args.lag,
                match args.method {
                    McMethod::Binning => "binning".to_string(),
                    McMethod::Knn => format!("knn with --k {}", args.k),
                }
            );
            return Err(Failure::User);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return Err(Failure::User);
        }
    };
    let mut out = crate::stdio::stdout();
    match args.format {
        Format::Json => {
            let _ = writeln!(out, "{}", json(&args, &world, &action, &report));
        }
        Format::Text => text(&mut out, &args, &world, &action, &report),
    }
    Ok(())
}

fn per_cell(r: &McReport) -> Option<f64> {
    r.occupancy
        .map(|o| r.samples as f64 / o.joint.max(1) as f64)
}

fn json(args: &McArgs, world: &[String], action: &[String], r: &McReport) -> serde_json::Value {
    serde_json::json!({
        "files": args.data.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "samples": r.samples,
        "lag": args.lag,
        "method": match args.method { McMethod::Binning => "binning", McMethod::Knn => "knn" },
        "bins": args.bins,
        "k": if args.method == McMethod::Knn { Some(args.k) } else { None },
        "world": world,
        "action": action,
        "world_states": r.world_states,
        "mc_w_bits": r.mc_w_bits,
        "mc_w_normalised": r.mc_w_normalised,
        "mc_a_bits": r.mc_a_bits,
        "mc_a_normalised": r.mc_a_normalised,
        "occupied": r.occupancy.map(|o| serde_json::json!({
            "world": o.world, "action": o.action, "joint": o.joint,
        })),
        "samples_per_joint_cell": per_cell(r),
    })
}

fn text(out: &mut impl Write, args: &McArgs, world: &[String], action: &[String], r: &McReport) {
    let files = args.data.len();
    let method = match args.method {
        McMethod::Binning => format!("binning, {} bins per column", args.bins),
        McMethod::Knn => format!("knn, k = {}", args.k),
    };
    let _ = writeln!(
        out,
        "{} samples from {files} file{} (lag {} row{}), {method}",
        r.samples,
        plural(files),
        args.lag,
        plural(args.lag)
    );
    let _ = writeln!(
        out,
        "world W:  {}   (|W| = {} binned states, log2|W| = {:.3})",
        world.join(", "),
        r.world_states,
        r.world_states.log2()
    );
    let _ = writeln!(out, "action A: {}", action.join(", "));
    let _ = writeln!(
        out,
        "MC_W = I(W'; W | A) = {:.4} bits   normalised MC_W / log2|W| = {:.4}",
        r.mc_w_bits, r.mc_w_normalised
    );
    let _ = writeln!(
        out,
        "MC_A = I(W'; A | W) = {:.4} bits   normalised 1 - MC_A / log2|W| = {:.4}",
        r.mc_a_bits, r.mc_a_normalised
    );
    if let (Some(o), Some(pc)) = (r.occupancy, per_cell(r)) {
        let _ = writeln!(
            out,
            "occupied bins: W {} of {}, A {}, (W', W, A) {} — {:.1} samples per joint cell",
            o.world, r.world_states, o.action, o.joint, pc
        );
        if pc < STARVED {
            let _ = writeln!(
                out,
                "warning: fewer than {STARVED} samples per occupied joint cell: the estimate is starved (biased upwards); use fewer --bins or more data"
            );
        }
    }
}

/// A spinner with a message on a terminal's stderr (reading and estimating large data takes
/// a while), else a hidden one.
fn spinner() -> indicatif::ProgressBar {
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = indicatif::ProgressBar::new_spinner();
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// The named columns of one CSV file, or a printed error naming the file, line and column.
fn read(path: &Path, world: &[String], action: &[String]) -> Result<Run, Failure> {
    let shown = path.display();
    let file = cellarray::signal::open_data(path).map_err(|e| {
        eprintln!("error: cannot read {shown}: {e}");
        Failure::User
    })?;
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .has_headers(true)
        .from_reader(std::io::BufReader::new(file));
    let header: Vec<String> = match rd.headers() {
        Ok(h) => h.iter().map(|s| s.to_string()).collect(),
        Err(e) => {
            eprintln!("error: {shown}: {}", describe(&e));
            return Err(Failure::User);
        }
    };
    if header.iter().all(|h| h.is_empty()) {
        eprintln!("error: {shown} is empty: it needs a header line naming its columns");
        return Err(Failure::User);
    }
    let find = |name: &String| -> Result<usize, Failure> {
        let at: Vec<usize> = (0..header.len()).filter(|&i| header[i] == *name).collect();
        match at[..] {
            [i] => Ok(i),
            [] => {
                eprintln!(
                    "error: {shown} has no column `{name}`; its columns are: {}",
                    header.join(", ")
                );
                Err(Failure::User)
            }
            [i, j, ..] => {
                eprintln!(
                    "error: {shown} has {} columns named `{name}` (columns {} and {}); rename \
                     them so that each name says which one is meant",
                    at.len(),
                    i + 1,
                    j + 1
                );
                Err(Failure::User)
            }
        }
    };
    let wi: Vec<usize> = world.iter().map(find).collect::<Result<_, _>>()?;
    let ai: Vec<usize> = action.iter().map(find).collect::<Result<_, _>>()?;
    let mut run = Run {
        world: vec![Vec::new(); wi.len()],
        action: vec![Vec::new(); ai.len()],
    };
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            eprintln!("error: {shown}: {}", describe(&e));
            Failure::User
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        for (cols, idx, names) in [(&mut run.world, &wi, world), (&mut run.action, &ai, action)] {
            for ((col, &i), name) in cols.iter_mut().zip(idx).zip(names) {
                let field = rec.get(i).unwrap_or("");
                match field.parse::<f64>() {
                    Ok(v) if v.is_finite() => col.push(v),
                    _ => {
                        eprintln!(
                            "error: {shown} line {line}, column `{name}`: `{field}` is not a finite number"
                        );
                        return Err(Failure::User);
                    }
                }
            }
        }
    }
    Ok(run)
}

fn describe(e: &csv::Error) -> String {
    let line = e.position().map(|p| p.line());
    match (e.kind(), line) {
        (
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            },
            Some(l),
        ) => format!(
            "line {l}: {len} field{}, but the header has {expected_len}",
            plural(usize::try_from(*len).unwrap_or(usize::MAX))
        ),
        (csv::ErrorKind::Utf8 { err, .. }, Some(l)) => format!("line {l}: not UTF-8 ({err})"),
        (_, Some(l)) => format!("line {l}: {e}"),
        (_, None) => e.to_string(),
    }
}

/// What `cellc simulate --controls` adds to each CSV row: the control hierarchy at every
/// level, so that `cellc mc` can take its action from any of them.
pub struct Levels {
    signals: Vec<Option<cellarray::signal::Signal>>,
    /// Model input index of each control input.
    controls: Vec<usize>,
    /// For each cell input: the model inputs driving it, with gains.
    cell_inputs: Vec<Vec<(usize, f64)>>,
    /// Broadcast probability of each input driven by `broadcast`.
    probabilities: Vec<f64>,
    names: Vec<String>,
}

impl Levels {
    pub fn new(
        ss: &cellarray::StateSpace,
        signals: &[Option<cellarray::signal::Signal>],
    ) -> Levels {
        let first = ss.inputs.len() - ss.n_controls;
        let controls: Vec<usize> = (first..ss.inputs.len()).collect();
        let mut names: Vec<String> = controls.iter().map(|&k| ss.inputs[k].clone()).collect();
        let mut cell_inputs = Vec::new();
        for (n, c) in ss.structure.cells.iter().enumerate() {
            for (j, drives) in c.inputs.iter().enumerate() {
                names.push(if c.inputs.len() == 1 {
                    format!("cell_input[{}]", n + 1)
                } else {
                    format!("cell_input[{}].{}", n + 1, j + 1)
                });
                cell_inputs.push(drives.clone());
            }
        }
        let mut probabilities = Vec::new();
        for &k in &controls {
            if let Some(cellarray::signal::Signal::Broadcast { p, .. }) = &signals[k] {
                names.push(format!("p[{}]", ss.inputs[k]));
                probabilities.push(*p);
            }
        }
        Levels {
            signals: signals.to_vec(),
            controls,
            cell_inputs,
            probabilities,
            names,
        }
    }

    pub fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Append `,value` for every column at time `t`.
    pub fn append(&self, t: f64, line: &mut String) {
        use std::fmt::Write as _;
        let u = |k: usize| self.signals[k].as_ref().map_or(0.0, |s| s.value(t));
        for &k in &self.controls {
            let _ = write!(line, ",{}", u(k));
        }
        for drives in &self.cell_inputs {
            let v: f64 = drives.iter().map(|&(k, g)| g * u(k)).sum();
            let _ = write!(line, ",{v}");
        }
        for p in &self.probabilities {
            let _ = write!(line, ",{p}");
        }
    }
}
