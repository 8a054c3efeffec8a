//! `cellc fit`: read the measurements and the variables, call the studio's fit, print the
//! report (text or JSON), draw measured against fitted; a progress line on a terminal, and
//! Ctrl-C keeps the best point so far.

use std::io::IsTerminal;
use std::path::PathBuf;

use cellarray_studio::control::fit::{fit, FitRequest, Progress, Solver, Variable};
use cellarray_studio::control::fit_data::{read_measurements, ColumnSpec, DataSpec};
use cellarray_studio::control::fit_solve::{End, Limits};

use crate::common::{compile_with_sources, stamp, Failure, Outcome};
use crate::simulate::{input_texts, method_error, param_values, DriveArgs, MethodArgs, StartArgs};

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum SolverArg {
    /// Levenberg–Marquardt with bounds; derivatives from forward sensitivities.
    Lm,
    /// Nelder–Mead within the bounds, derivative-free.
    NelderMead,
}

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum FormatArg {
    Text,
    Json,
}

#[derive(clap::Args)]
pub struct FitArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to fit.
    #[arg(long)]
    pub model: String,
    /// The measurements: a CSV with a header line, a time column and measured columns.
    #[arg(long, value_name = "FILE.csv")]
    pub data: PathBuf,
    /// A variable: a tunable param or a signal placeholder `$NAME`, its start and optional
    /// bounds: NAME=START[,LO,HI] (an empty bound is none; repeatable).
    #[arg(
        long = "var",
        value_name = "NAME=START[,LO,HI]",
        allow_hyphen_values = true
    )]
    pub vars: Vec<String>,
    /// The header of the time column.
    #[arg(long, default_value = "t")]
    pub time_column: String,
    /// A measured column and the output or state it measures: COLUMN[=TARGET] (repeatable;
    /// default: every column named like an output or state).
    #[arg(long = "column", value_name = "COLUMN[=TARGET]")]
    pub columns: Vec<String>,
    /// The noise level (standard deviation) of a column: COLUMN=SIGMA (weight 1/σ²; with a
    /// noise level on every column the standard errors are absolute).
    #[arg(long = "sigma", value_name = "COLUMN=SIGMA")]
    pub sigmas: Vec<String>,
    /// A relative weight of a column: COLUMN=WEIGHT.
    #[arg(long = "weight", value_name = "COLUMN=WEIGHT")]
    pub weights: Vec<String>,
    /// Keep the measurements in [T0, T1] only.
    #[arg(long, value_name = "T0,T1")]
    pub window: Option<String>,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub integrator: MethodArgs,
    #[command(flatten)]
    pub drive: DriveArgs,
    /// The minimiser.
    #[arg(long, value_enum, default_value = "lm")]
    pub solver: SolverArg,
    /// Difference whole runs for every variable, not only where sensitivities are missing.
    #[arg(long)]
    pub differences: bool,
    /// At most this many iterations (Nelder–Mead: times 5·(variables + 1)).
    #[arg(long, default_value_t = 200)]
    pub max_iterations: usize,
    /// The report's format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: FormatArg,
    /// Draw measured against fitted, one panel per column, as an SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

pub const HELP: &str = "Examples:
  cellc fit examples/tunable.cell --model TunedBench --data measured.csv --dt 1e-4 \\
      --all-inputs 'step(0.01, 1)' --var kload=20,1,100 --column x --sigma x=1e-4
  cellc fit rig.cell --model Rig --data m.csv --dt 1e-3 --all-inputs 'steps(0: 0, $t_sw: 2)' \\
      --var t_sw=0.2,0.01,0.3 --var act.k=30,1,100 --solver nelder-mead --format json
  cellc fit examples/arm26.cell --model ArmMechanics --data fall.csv --dt 1e-3 \
      --state psi=30deg,phi=90deg --var kp=1,0,10    (start elsewhere: --init, --state)

Variables: tunable params by name; a placeholder `$NAME` in any number of a signal is a
variable NAME. The objective is Σ weight·(model − measured)² over the columns and times;
standard errors and correlations come from the Jacobian at the optimum. With --solver lm
the Jacobian of the tunable params comes from forward sensitivities integrated beside the
state (through mechanisms and delay lines too, by every integrator); placeholders
difference whole runs (the report says which). Every run starts from the model's initial state, or from
--init FILE.json (a posture: what `cellc trim --format json` or `cellc simulate
--final-state` writes; --init-inputs also holds its inputs) and --state NAME=VALUE, as in
`cellc simulate`; the start is not fitted. Ctrl-C stops the search after the iteration
under way, reports the best point so far (and draws it with --plot), then exits with 130.";

fn user(msg: String) -> Failure {
    eprintln!("error: {msg}");
    Failure::User
}

pub fn run(args: FitArgs) -> Outcome {
    let variables = args
        .vars
        .iter()
        .map(|v| variable(v))
        .collect::<Result<Vec<_>, _>>()?;
    let compiled = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &compiled, &args.model)?;
    let shown = args.data.display().to_string();
    let text = cellarray::signal::read_data(&args.data)
        .map_err(|e| user(format!("--data: cannot read {shown}: {e}")))?;
    let data = read_measurements(&text, &shown, &data_spec(&args)?, &ss).map_err(user)?;
    let t_end = data.t.last().copied().unwrap_or(0.0);
    let method = args
        .integrator
        .request(t_end)
        .resolve()
        .map_err(|e| method_error(e, t_end))?;
    let mut signals: Vec<(usize, String)> =
        input_texts(&ss, args.drive.all_inputs.as_deref(), &args.drive.inputs)?
            .into_iter()
            .map(|d| (d.input, d.text))
            .collect();
    let (x0, held) = args.start.resolve(&ss)?;
    for (k, v) in held {
        // the user's signals take precedence over the held inputs of --init-inputs
        if !signals.iter().any(|(i, _)| *i == k) {
            signals.push((k, format!("{v:?}")));
        }
    }
    let request = FitRequest {
        variables,
        signals,
        params: param_values(&args.drive.params)?,
        x0: (x0 != ss.x0).then_some(x0),
        method,
        solver: match args.solver {
            SolverArg::Lm => Solver::LevenbergMarquardt,
            SolverArg::NelderMead => Solver::NelderMead,
        },
        limits: Limits {
            max_iterations: args.max_iterations.max(1),
            ..Limits::default()
        },
        differences: args.differences,
    };
    if let Some(p) = &args.plot {
        crate::output::check_path(p, "--plot")?;
    }
    crate::output::catch_interrupts();
    let bar = progress_bar();
    if bar.is_hidden() {
        // (on a terminal the progress line says it)
        eprintln!(
            "note: fitting {} variables to {} measured values; Ctrl-C stops at the best point so far",
            request.variables.len(),
            data.len()
        );
    }
    let mut watch = |p: &Progress| {
        bar.set_message(format!(
            "iteration {}, {} runs, cost {:.6e}",
            p.iteration, p.runs, p.cost
        ));
        bar.tick();
        !crate::output::interrupted()
    };
    let result = fit(&ss, &data, &request, &mut watch);
    bar.finish_and_clear();
    let result = result.map_err(|e| user(e.to_string()))?;
    match args.format {
        FormatArg::Text => print!("{}", result.to_text()),
        FormatArg::Json => println!("{:#}", result.to_json()),
    }
    if let Some(p) = &args.plot {
        let title = format!("{}: measured and fitted", ss.model);
        let svg = cellarray_studio::pictures::fit_plot::fit_svg(&result, &title)
            .map_err(|e| user(format!("cannot draw {}: {e}", p.display())))?;
        crate::output::write_whole(p, svg.as_bytes(), "--plot")?;
    }
    // the best point so far is reported, and the exit code says it is not an optimum
    match result.end {
        End::Stopped => Err(Failure::Interrupted),
        _ => Ok(()),
    }
}

/// `NAME=START[,LO,HI]`.
fn variable(spec: &str) -> Result<Variable, Failure> {
    let bad = |why: &str| {
        user(format!(
            "--var `{spec}`: {why}; write NAME=START or NAME=START,LO,HI (e.g. --var k=30,1,100, --var t_sw=0.2,0,)"
        ))
    };
    let Some((name, rest)) = spec.split_once('=') else {
        return Err(bad("no `=`"));
    };
    let name = name.trim().trim_start_matches('$');
    let parts: Vec<&str> = rest.split(',').map(str::trim).collect();
    if name.is_empty() || !(parts.len() == 1 || parts.len() == 3) {
        return Err(bad("expected a name, a start and either no bounds or two"));
    }
    let number = |s: &str, empty: f64| -> Result<f64, Failure> {
        match s {
            "" => Ok(empty),
            _ => s
                .parse::<f64>()
                .ok()
                .filter(|v| !v.is_nan())
                .ok_or_else(|| bad(&format!("`{s}` is not a number"))),
        }
    };
    let start = number(parts[0], f64::NAN)?;
    let (lo, hi) = match parts.len() {
        3 => (
            number(parts[1], f64::NEG_INFINITY)?,
            number(parts[2], f64::INFINITY)?,
        ),
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    };
    if !start.is_finite() {
        return Err(bad("the start must be a finite number"));
    }
    Ok(Variable {
        name: name.to_string(),
        start,
        lo,
        hi,
    })
}

/// `NAME=NUMBER` of a flag.
fn named_number(flag: &str, spec: &str) -> Result<(String, f64), Failure> {
    let parsed = spec
        .split_once('=')
        .and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
    parsed.ok_or_else(|| user(format!("{flag} `{spec}`: expected COLUMN=NUMBER")))
}

/// What to read from the measurements, from the flags.
fn data_spec(args: &FitArgs) -> Result<DataSpec, Failure> {
    let mut columns: Vec<ColumnSpec> = args
        .columns
        .iter()
        .map(|c| match c.split_once('=') {
            Some((col, target)) => ColumnSpec {
                column: col.trim().into(),
                target: Some(target.trim().into()),
                ..ColumnSpec::default()
            },
            None => ColumnSpec {
                column: c.trim().into(),
                ..ColumnSpec::default()
            },
        })
        .collect();
    for (flag, list, sigma) in [
        ("--sigma", &args.sigmas, true),
        ("--weight", &args.weights, false),
    ] {
        for spec in list {
            let (name, v) = named_number(flag, spec)?;
            let Some(c) = columns.iter_mut().find(|c| c.column == name) else {
                return Err(user(format!(
                    "{flag} `{spec}`: `{name}` is not a measured column; name it with --column {name}"
                )));
            };
            if sigma {
                c.sigma = Some(v);
            } else {
                c.weight = Some(v);
            }
        }
    }
    let window = match &args.window {
        None => None,
        Some(w) => {
            let parsed = w.split_once(',').and_then(|(a, b)| {
                Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?))
            });
            match parsed {
                Some((a, b)) if a < b => Some((a, b)),
                _ => return Err(user(format!("--window `{w}`: expected T0,T1 with T0 < T1"))),
            }
        }
    };
    Ok(DataSpec {
        time: args.time_column.clone(),
        columns,
        window,
    })
}

/// A spinner with the search's state on a terminal's stderr, else a hidden one.
fn progress_bar() -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} fitting: {msg} ({elapsed})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}
