//! `cellc report`: one self-contained HTML page for a model (drawing, matrices, properties,
//! a step response, and the command behind each number). The page is
//! `cellarray_studio::pictures::report`; this module parses the arguments and writes the file.

use std::path::PathBuf;

use cellarray_studio::pictures::report::{self, ReportOptions};

use crate::common::{compile_with_sources, stamp, Failure, Outcome};

#[derive(clap::Args)]
pub struct ReportArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to report on.
    #[arg(long)]
    pub model: String,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE.html")]
    pub out: PathBuf,
    /// The length of the step response, s.
    #[arg(long, default_value_t = 1.0)]
    pub t_end: f64,
    /// The step of the step response, s (default: t-end / 2000).
    #[arg(long)]
    pub dt: Option<f64>,
    /// In a system's drawing, draw this array element open (repeatable; `all`).
    #[arg(long, value_name = "ELEMENT")]
    pub open: Vec<String>,
}

pub const HELP: &str = "Examples:
  cellc report examples/analysis.cell --model TenCells --out tencells.html
  cellc report examples/loads.cell --model Bench --open act --t-end 2 --out bench.html

One HTML page that needs no network to view (pictures inline): the drawing, the state-space
sizes and the sparsity pattern of A, the static, stochastic and robustness properties with
their plots (an array or a two-port system; for a nonlinear model, why they are absent and
its linearisation at the initial state instead), the response to every control stepping from
0 to 1 at t = 0 (trapezoidal rule), and the cellc command that reproduces each part. The
properties are the numbers `cellc analyze --format json` gives.";

pub fn run(args: ReportArgs) -> Outcome {
    if !(args.t_end > 0.0 && args.t_end.is_finite()) {
        eprintln!("error: --t-end must be a positive time, not {}", args.t_end);
        return Err(Failure::User);
    }
    let dt = args.dt.unwrap_or(args.t_end / 2000.0);
    if !(dt > 0.0 && dt.is_finite() && dt <= args.t_end) {
        eprintln!("error: --dt must be a positive step no longer than --t-end, not {dt}");
        return Err(Failure::User);
    }
    if args.t_end / dt > 1e7 {
        eprintln!("error: --t-end / --dt is more than 10^7 steps; take a larger --dt");
        return Err(Failure::User);
    }
    let compiled = compile_with_sources(&args.file, Some(&args.model))?;
    let module = &compiled.module;
    if module.array(&args.model).is_none() && module.system(&args.model).is_none() {
        let mut names: Vec<&str> = module.arrays.iter().map(|a| a.name.as_str()).collect();
        names.extend(module.systems.iter().map(|s| s.name.as_str()));
        eprintln!(
            "error: {} has no array or system `{}`; its models are: {}",
            args.file.display(),
            args.model,
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names.join(", ")
            }
        );
        return Err(Failure::User);
    }
    // a model that cannot be stamped is reported where its cause is
    stamp(&args.file, &compiled, &args.model)?;
    let opts = ReportOptions {
        file: args.file.display().to_string(),
        model: args.model.clone(),
        t_end: args.t_end,
        dt,
        open: args.open.clone(),
    };
    let html = report::build(module, &opts).map_err(|e| {
        eprintln!("error: {}: {e}", args.file.display());
        Failure::User
    })?;
    crate::output::write_whole(&args.out, html.as_bytes(), "--out")
}
