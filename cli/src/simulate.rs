//! `cellc simulate`: compile, stamp, hand the model to the runtime, integrate, write CSV
//! and an SVG plot.

use std::io::{BufWriter, IsTerminal, Write};
use std::path::PathBuf;

use cellarray::files::MAX_TEXT_BYTES;
use cellarray::integrate::{NewtonError, TrapezoidError};
use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method, SimError};
use cellarray::start::{start_state, LimitWatch, Posture, StateValue};
use cellarray::{Model, SparseModel};

use crate::common::{compile_with_sources, stamp, Failure, Outcome};
use cellc::diagnostics::number;

use cellarray::method::{MethodError, MethodName, MethodRequest, MAX_STEPS};

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum MethodArg {
    Rk4,
    Dopri5,
    Trapezoid,
}

impl MethodArg {
    pub fn method(self) -> MethodName {
        match self {
            MethodArg::Rk4 => MethodName::Rk4,
            MethodArg::Dopri5 => MethodName::Dopri5,
            MethodArg::Trapezoid => MethodName::Trapezoid,
        }
    }
}

#[derive(clap::Args)]
pub struct SimulateArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to simulate.
    #[arg(long)]
    pub model: String,
    /// End time, s.
    #[arg(long)]
    pub t_end: f64,
    #[command(flatten)]
    pub integrator: MethodArgs,
    #[command(flatten)]
    pub drive: DriveArgs,
    /// Write the CSV here instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the outputs against time as an SVG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Keep every K-th step (or output interval).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Also write every state.
    #[arg(long)]
    pub states: bool,
    /// Also write the control hierarchy (for `cellc mc`): every control input (group
    /// command), every cell's input `cell_input[n]` (Σ gain·command), and `p[NAME]` for each
    /// input driven by `broadcast`.
    #[arg(long)]
    pub controls: bool,
    #[command(flatten)]
    pub start: StartArgs,
    /// Write the final state (and the inputs at the end) here, in the JSON form --init reads.
    #[arg(long, value_name = "FILE.json")]
    pub final_state: Option<PathBuf>,
}

/// The integrator of a run (`cellc simulate`, `cellc fit`).
#[derive(clap::Args)]
pub struct MethodArgs {
    /// Step (rk4, trapezoid) or output interval (dopri5), s.
    #[arg(long)]
    pub dt: Option<f64>,
    /// Relative tolerance (dopri5) [default: 1e-6].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (dopri5) [default: 1e-9].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Integrator; default rk4 with --dt alone, else dopri5 (where --dt is the output
    /// interval).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
}

impl MethodArgs {
    /// The request `cellarray::method` checks, for a run to `t_end`.
    pub fn request(&self, t_end: f64) -> MethodRequest {
        MethodRequest {
            name: self.method.map(MethodArg::method),
            dt: self.dt,
            rtol: self.rtol,
            atol: self.atol,
            t_end,
        }
    }
}

/// What drives a run's inputs and sets its tunable params (`cellc simulate`, `cellc fit`).
#[derive(clap::Args)]
pub struct DriveArgs {
    /// Drive one input: NAME=SIGNAL (repeatable; in `cellc fit` a signal may hold
    /// placeholders `$NAME`).
    #[arg(long = "input", value_name = "NAME=SIGNAL")]
    pub inputs: Vec<String>,
    /// Drive every control input (groups) with this signal.
    #[arg(long, value_name = "SIGNAL")]
    pub all_inputs: Option<String>,
    /// Set a tunable param for the run: NAME=VALUE (repeatable; `cellc fit` holds it there).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
}

/// Where a run starts (`cellc simulate`, `cellc fit`).
#[derive(clap::Args)]
pub struct StartArgs {
    /// Start from the states of a posture file: what `cellc trim --format json` or
    /// `--final-state` writes (states not in it keep their initial values).
    #[arg(long, value_name = "FILE.json")]
    pub init: Option<PathBuf>,
    /// Also hold each input of the --init file at its value there (an input given a signal
    /// by --input or --all-inputs takes that signal instead).
    #[arg(long, requires = "init")]
    pub init_inputs: bool,
    /// Start a state at a value: NAME=VALUE, a coordinate in degrees with `deg` (`psi` is
    /// `psi.q`; repeatable or comma-joined; overrides --init).
    #[arg(long = "state", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub state: Vec<String>,
}

pub const HELP: &str = "Examples:
  cellc simulate examples/thesis6.cell --model Thesis6 --t-end 5 --dt 1e-3 --all-inputs 'step(0.5, 1)' --out f.csv --plot f.svg
  cellc simulate examples/loads.cell --model Bench --t-end 2 --input 'act.all=sine(0.5, 2, 0)'
  cellc simulate examples/tunable.cell --model Tuned --t-end 1 --dt 1e-4 --param k=70

Signals: 2.5 | const(v) | step(t0, v) | ramp(t0, t1, v) | pulse(period, width, v[, delay])
         | sine(amp, freq_hz, phase[, offset]) | sma(F, t_on[, t_off]) | table(file.csv[, column])
         | broadcast(p, rate_hz, seed[, v])
Inputs not named stay 0: the ends of a bare array are fixed (the isometric case) unless
driven with --input zR=… (and vR=…). The CSV header is t,<outputs…>[,<states…>][,<controls…>,cell_input[n]…,p[NAME]…].

Starting from a posture, and chaining runs:
  cellc trim examples/arm26.cell --model Arm26 --hold psi=76.4deg --hold phi=61.1deg \\
      --free '*.u' --u-des 0.1 --format json > ep.json
  cellc simulate examples/arm26.cell --model Arm26 --t-end 1 --dt 1e-4 --init ep.json --init-inputs
  cellc simulate examples/arm26.cell --model ArmMechanics --t-end 1 --dt 1e-3 --state psi=30deg,phi=90deg \\
      --final-state end.json
  cellc simulate examples/arm26.cell --model ArmMechanics --t-end 1 --dt 1e-3 --init end.json";

fn bad_signal(what: &str, text: &str, e: &cellarray::signal::SignalError) -> Failure {
    eprintln!("error: {}", e.explain(what, text));
    Failure::User
}

pub fn run(args: SimulateArgs) -> Outcome {
    let method = method(&args)?;
    let compiled = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &compiled, &args.model)?;
    let signals = signals(&args, &ss)?;
    if args.plot.is_some() && ss.outputs.is_empty() {
        eprintln!(
            "error: {} has no outputs to plot; declare some with `output … = …;`",
            ss.model
        );
        return Err(Failure::User);
    }
    let mut rt = runtime_model(&args, &ss)?;
    let (x0, held) = args.start.resolve(&ss)?;
    rt.set_initial_state(&x0);
    let mut signals = signals;
    for (k, v) in held {
        // the user's signals take precedence over the held inputs of --init-inputs
        if signals[k].is_none() {
            signals[k] = Some(Signal::Const(v));
        }
    }
    cellarray::method::check_delays(method, rt.delay_times(), args.t_end)
        .map_err(|e| method_error(e, args.t_end))?;
    let levels = args.controls.then(|| crate::mc::Levels::new(&ss, &signals));
    let mut drive = Drive { signals };
    // the plot's (and the final state's) folder is checked before the run, not after it
    if let Some(p) = &args.plot {
        crate::output::check_path(p, "--plot")?;
    }
    if let Some(p) = &args.final_state {
        crate::output::check_path(p, "--final-state")?;
    }
    let mut out = open_csv(&args)?;
    let _ = writeln!(out, "{}", header(&args, &ss, levels.as_ref()).join(","));
    let mut series: Vec<(f64, Vec<f64>)> = Vec::new();
    let want_plot = args.plot.is_some();
    let mut write_err = None;
    // joint limits, checked at every sample: the first crossing of each coordinate
    let mut limits = LimitWatch::new(rt.mechanism());
    let mut last = (0.0, x0.clone());
    let mut on_sample = |t: f64, x: &[f64], y: &[f64]| {
        limits.observe(t, x);
        if args.final_state.is_some() {
            last.0 = t;
            last.1.copy_from_slice(x);
        }
        let line = csv_line(t, y, args.states.then_some(x), levels.as_ref());
        if let Err(e) = writeln!(out, "{line}") {
            write_err.get_or_insert(e);
        }
        if want_plot {
            series.push((t, y.to_vec()));
        }
    };
    let bar = progress_bar();
    let t_end = args.t_end;
    let result = simulate(
        &mut rt,
        &mut drive,
        method,
        t_end,
        args.every,
        &mut on_sample,
        &mut |t| {
            bar.set_position((t / t_end * 1000.0) as u64);
        },
    );
    bar.finish_and_clear();
    let _ = out.flush();
    for c in limits.crossings() {
        eprintln!("warning: {c}");
    }
    if let Some(e) = write_err {
        eprintln!("error: writing the CSV failed: {e}");
        out.abandon();
        return Err(Failure::User);
    }
    if let Err(e) = result {
        report(
            &e,
            &rt,
            &|d| {
                let shown = args.file.display().to_string();
                eprint!(
                    "{}",
                    cellc::driver::located_failure(
                        &compiled.sources,
                        &d,
                        &shown,
                        &args.model,
                        crate::common::color()
                    )
                );
            },
            &compiled.module,
        );
        out.abandon();
        return Err(Failure::User);
    }
    out.commit()?;
    if let Some(p) = &args.plot {
        crate::output::draw_whole(p, "--plot", || {
            crate::common::line_plot(&ss.model, ("t (s)", "output"), &ss.outputs, &series)
        })?;
    }
    if let Some(p) = &args.final_state {
        // the inputs at the last sample, as the run's signals give them
        let (t, x) = last;
        let mut u = vec![0.0; ss.inputs.len()];
        cellarray::integrate::Inputs::eval(&mut drive, t, &mut u);
        let text = Posture::to_json(&ss.model, t, &ss.states, &x, &ss.inputs, &u);
        crate::output::write_whole(p, text.as_bytes(), "--final-state")?;
    }
    Ok(())
}

/// `(input, value)` of each input `--init-inputs` holds.
pub type Held = Vec<(usize, f64)>;

impl StartArgs {
    /// The run's initial state from `--init` and `--state` (over the model's initial values),
    /// and the inputs `--init-inputs` holds.
    pub fn resolve(&self, ss: &cellarray::StateSpace) -> Result<(Vec<f64>, Held), Failure> {
        let args = self;
        let user = |msg: String| {
            eprintln!("error: {msg}");
            Failure::User
        };
        let mut file_states = Vec::new();
        let mut held = Vec::new();
        let shown = args.init.as_ref().map(|p| p.display().to_string());
        if let (Some(path), Some(shown)) = (&args.init, &shown) {
            let text = cellarray::files::read_text(path, MAX_TEXT_BYTES, "a posture file")
                .map_err(|e| user(format!("--init: cannot read {shown}: {e}")))?;
            let posture =
                Posture::parse(&text).map_err(|e| user(format!("--init {shown}: {e}")))?;
            if let Some(m) = posture.model.as_deref().filter(|m| *m != ss.model) {
                eprintln!(
                    "warning: --init {shown} is a posture of `{m}`, and this run is of `{}`",
                    ss.model
                );
            }
            if args.init_inputs {
                held = posture
                    .input_values(&ss.inputs)
                    .map_err(|e| user(format!("--init {shown}: {e}")))?;
            }
            file_states = posture.states;
        }
        let mut given = Vec::new();
        for (name, value) in crate::moment_arms::postures("--state", &args.state, 1.0)? {
            // limits are shown in degrees where the value was given in degrees
            let degrees = args.state.iter().flat_map(|w| w.split(',')).any(|a| {
                a.trim_start().starts_with(&format!("{name}=")) && a.trim_end().ends_with("deg")
            });
            given.push(StateValue {
                name,
                value,
                degrees,
            });
        }
        let init = shown.map(|s| format!("--init {s}")).unwrap_or_default();
        let sources: [(&str, &[StateValue]); 2] = [(&init, &file_states), ("--state", &given)];
        let x0 = start_state(&ss.model, &ss.states, &ss.x0, &ss.mechanism, &sources)
            .map_err(|e| user(e.to_string()))?;
        Ok((x0, held))
    }
}

/// Where the CSV goes: stdout, or a file written whole (see [`crate::output`]).
enum Csv {
    Stdout(BufWriter<crate::stdio::Stdout>),
    File(crate::output::Staged),
}

impl Csv {
    fn commit(self) -> Outcome {
        match self {
            Csv::Stdout(mut w) => w.flush().map_err(|e| {
                eprintln!("error: writing the CSV failed: {e}");
                Failure::User
            }),
            Csv::File(f) => f.commit(),
        }
    }
    fn abandon(self) {
        if let Csv::File(f) = self {
            f.abandon();
        }
    }
}

impl Write for Csv {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Csv::Stdout(w) => w.write(buf),
            Csv::File(f) => f.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Csv::Stdout(w) => w.flush(),
            Csv::File(f) => f.flush(),
        }
    }
}

/// The method of the run (`cellarray::method` checks the request), its errors worded with
/// the CLI's flags; `--every` checked first.
fn method(args: &SimulateArgs) -> Result<Method, Failure> {
    if args.every == 0 {
        eprintln!("error: --every 0 keeps no step; give a whole number ≥ 1 (1 keeps every step)");
        return Err(Failure::User);
    }
    let req = args.integrator.request(args.t_end);
    req.resolve().map_err(|e| method_error(e, args.t_end))
}

/// A method error in the CLI's words.
pub fn method_error(e: MethodError, t_end: f64) -> Failure {
    match e {
        MethodError::BadTEnd => {
            eprintln!(
                "error: --t-end must be a positive time, not {}",
                number(t_end)
            )
        }
        MethodError::BadDt { dt } => {
            eprintln!("error: --dt must be a positive step, not {}", number(dt))
        }
        MethodError::StepLongerThanRun { dt } => {
            eprintln!(
                "error: --dt {} is longer than the whole run (--t-end {})",
                number(dt),
                number(t_end)
            );
            eprintln!(
                "  = help: give a step shorter than --t-end, e.g. --dt {}",
                number(t_end / 1000.0)
            );
        }
        MethodError::TolerancesIgnored { method } => {
            eprintln!(
                "error: --rtol and --atol set dopri5's tolerances; --method {} takes a fixed \
                 step and would ignore them",
                method.name()
            );
            eprintln!("  = help: drop --rtol/--atol, or use --method dopri5 (--dt is then the output interval)");
        }
        MethodError::NeedsStep { method } => {
            eprintln!("error: --method {} needs a step: add --dt", method.name())
        }
        MethodError::TooManySteps { dt, steps } => {
            eprintln!(
                "error: --t-end {t_end:e} with --dt {dt:e} is {steps:.1e} steps: this run would not end"
            );
            eprintln!(
                "  = help: at most {MAX_STEPS:.0e} steps; raise --dt or shorten --t-end (a \
                 stiff model runs with a large step under --method trapezoid)"
            );
        }
        MethodError::BadTolerances => eprintln!("error: --rtol and --atol must be positive"),
        MethodError::TooManySamples { dt, samples } => eprintln!(
            "error: --dt {dt:e} is dopri5's output interval: {samples:.1e} samples to --t-end \
             {t_end:e} would not end"
        ),
        MethodError::DelayTooShort { tau, steps } => {
            eprintln!(
                "error: the shortest delay time is {tau:e} s, and dopri5 keeps its steps below \
                 a hundredth of it: {steps:.1e} steps to --t-end {}",
                number(t_end)
            );
            eprintln!("  = help: use a fixed step (--method rk4 --dt …), or a longer delay time");
        }
    }
    Failure::User
}

/// The signal of each input (`None`: it stays 0) from `--all-inputs` and `--input`.
fn signals(
    args: &SimulateArgs,
    ss: &cellarray::StateSpace,
) -> Result<Vec<Option<Signal>>, Failure> {
    let mut signals: Vec<Option<Signal>> = vec![None; ss.inputs.len()];
    for d in input_texts(ss, args.drive.all_inputs.as_deref(), &args.drive.inputs)? {
        let s = Signal::parse(&d.text).map_err(|e| bad_signal(&d.what, &d.text, &e))?;
        signals[d.input] = Some(s.with_stream(d.input as u64));
    }
    Ok(signals)
}

/// The signal text of a driven input, and the flag it came from (for messages).
pub struct InputText {
    pub input: usize,
    pub text: String,
    pub what: String,
}

/// The signal text of each driven input from `--all-inputs` (every control input) and
/// `--input NAME=SIGNAL` (which take precedence), the names checked.
pub fn input_texts(
    ss: &cellarray::StateSpace,
    all_inputs: Option<&str>,
    inputs: &[String],
) -> Result<Vec<InputText>, Failure> {
    let mut texts: Vec<Option<(String, String)>> = vec![None; ss.inputs.len()];
    let first_control = ss.inputs.len() - ss.n_controls;
    if let Some(text) = all_inputs {
        if ss.n_controls == 0 {
            eprintln!(
                "warning: {} has no control inputs; --all-inputs drives nothing",
                ss.model
            );
        }
        for slot in texts.iter_mut().skip(first_control) {
            *slot = Some((text.to_string(), "--all-inputs".to_string()));
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for spec in inputs {
        let Some((name, text)) = spec.split_once('=') else {
            eprintln!(
                "error: --input takes NAME=SIGNAL, e.g. --input 'g1=step(0.1, 11.1)'; got `{spec}`"
            );
            return Err(Failure::User);
        };
        let name = name.trim();
        if seen.contains(&name) {
            eprintln!("error: --input `{spec}`: `{name}` is driven twice; give each input once");
            return Err(Failure::User);
        }
        seen.push(name);
        let Some(k) = ss.inputs.iter().position(|i| i == name) else {
            eprintln!(
                "error: {} has no input `{name}`; its inputs are: {}",
                ss.model,
                ss.inputs.join(", ")
            );
            return Err(Failure::User);
        };
        texts[k] = Some((text.to_string(), format!("input `{name}`")));
    }
    Ok(texts
        .into_iter()
        .enumerate()
        .filter_map(|(input, t)| t.map(|(text, what)| InputText { input, text, what }))
        .collect())
}

/// `--param NAME=VALUE` settings, each a finite number, each name once.
pub fn param_values(params: &[String]) -> Result<Vec<(String, f64)>, Failure> {
    let mut found: Vec<(String, f64)> = Vec::new();
    for spec in params {
        let Some((name, value)) = spec.split_once('=') else {
            eprintln!("error: --param `{spec}`: expected NAME=VALUE");
            return Err(Failure::User);
        };
        if found.iter().any(|(n, _)| n == name.trim()) {
            eprintln!(
                "error: --param `{spec}`: `{}` is set twice; give each param once",
                name.trim()
            );
            return Err(Failure::User);
        }
        let value: f64 = match value.trim().parse() {
            Ok(v) if f64::is_finite(v) => v,
            _ => {
                eprintln!(
                    "error: --param `{spec}`: `{}` is not a finite number",
                    value.trim()
                );
                return Err(Failure::User);
            }
        };
        found.push((name.trim().to_string(), value));
    }
    Ok(found)
}

/// The runtime model of `ss` with the `--param` values set (every tunable mass still
/// positive).
fn runtime_model(args: &SimulateArgs, ss: &cellarray::StateSpace) -> Result<SparseModel, Failure> {
    let mut rt = SparseModel::new(ss);
    for (name, value) in param_values(&args.drive.params)? {
        if let Err(e) = rt.set_param(&name, value) {
            eprintln!("error: --param `{name}={value}`: {e}");
            return Err(Failure::User);
        }
    }
    // a tunable mass or delay time must stay positive (constant ones are checked when
    // compiled, E0216 and E0225)
    if let Err(e) = rt.check_params() {
        eprintln!(
            "error: --param {}: {e}",
            args.drive.params.join(" --param ")
        );
        return Err(Failure::User);
    }
    Ok(rt)
}

/// Where the CSV goes: `--out`, else stdout.
fn open_csv(args: &SimulateArgs) -> Result<Csv, Failure> {
    Ok(match &args.out {
        Some(p) => Csv::File(crate::output::Staged::create(p, "--out")?),
        None => Csv::Stdout(BufWriter::new(crate::stdio::stdout())),
    })
}

/// The CSV's column names: `t`, the outputs, then (as asked) the states and the controls.
fn header(
    args: &SimulateArgs,
    ss: &cellarray::StateSpace,
    levels: Option<&crate::mc::Levels>,
) -> Vec<String> {
    let mut header = vec!["t".to_string()];
    header.extend(ss.outputs.iter().cloned());
    if args.states {
        header.extend(ss.states.iter().cloned());
    }
    if let Some(l) = levels {
        header.extend(l.names());
    }
    header
}

/// One CSV line: `t`, the outputs `y`, then the states `x` and the controls when given.
fn csv_line(t: f64, y: &[f64], x: Option<&[f64]>, levels: Option<&crate::mc::Levels>) -> String {
    let mut line = format!("{t}");
    for v in y {
        line.push(',');
        line.push_str(&format!("{v}"));
    }
    for v in x.unwrap_or_default() {
        line.push(',');
        line.push_str(&format!("{v}"));
    }
    if let Some(l) = levels {
        l.append(t, &mut line);
    }
    line
}

/// A progress bar on a terminal's stderr, else a hidden one.
fn progress_bar() -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulating [{bar:40}] {percent}% ({elapsed} / ~{duration})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// Why the run failed, with a hint in terms of this command's flags; an equation that
/// cannot be evaluated is shown at its place in `module` through `located`.
fn report(
    e: &SimError,
    rt: &SparseModel,
    located: &dyn Fn(cellc::diagnostics::Diagnostic),
    module: &cellc::ir::Module,
) {
    match e {
        SimError::Diverged { t, state, value } => {
            eprintln!(
                "error: the simulation diverged at t = {t:.6e} s: state `{}` became {}",
                rt.state_names()[*state],
                number(*value)
            );
            eprintln!("  = help: try a smaller --dt (or tighter --rtol with dopri5), or the implicit --method trapezoid (stiff springs between light masses need it)");
        }
        SimError::Domain { t, cell, equation } if cell == cellarray::MECHANISM => {
            eprintln!("error: at t = {t:.6e} s, the mechanism cannot be evaluated: {equation}");
            eprintln!(
                "  = help: a mass matrix stops being positive definite where the inertia is \
                 wrong (a `kinetic` term that can turn negative, a body without mass); a path \
                 whose points meet has no direction"
            );
        }
        SimError::Domain { t, cell, equation } => {
            let message = format!(
                "at t = {t:.6e} s, {cell}: equation `{equation}` cannot be evaluated (a \
                 square root or logarithm of a negative number, a division by zero, …)"
            );
            let help = "guard the expression (e.g. `sqrt(max(x, 0))`, `if(…)`), or check the params and initial state";
            match cellc::stamp::run_failure(
                module,
                cell,
                equation,
                message.clone(),
                "not a finite number here",
            ) {
                Some(d) => located(d.help(help)),
                None => {
                    eprintln!("error: {message}");
                    eprintln!("  = help: {help}");
                }
            }
        }
        SimError::StepTooSmall { t, blow_up } => {
            eprintln!("error: dopri5 stopped at t = {t:.6e} s: its step fell to rounding level");
            match blow_up {
                Some((state, value, rate)) => {
                    let names = rt.state_names();
                    let name = names.get(*state).map_or("?", |s| s.as_str());
                    eprintln!(
                        "  = note: state `{name}` is {value:e} and grows at {rate:e} per second: \
                         the solution grows without bound (a blow-up in finite time)"
                    );
                    eprintln!("  = help: check the signs of the model's equations and its params");
                }
                None => {
                    eprintln!(
                        "  = note: every state stays tame, so most likely a discontinuity \
                         in an input or equation against tolerances too tight for it"
                    );
                    eprintln!("  = help: loosen --atol/--rtol, or use a fixed step (--dt with --method rk4 or trapezoid)");
                }
            }
        }
        SimError::Trapezoid(e) => {
            let hint = match e {
                TrapezoidError::Nonlinear => "use --method rk4 or dopri5",
                TrapezoidError::Singular => "change --dt",
            };
            eprintln!("error: {e}; {hint}");
        }
        SimError::Stopped { t } => eprintln!("error: the run was stopped at t = {t:.6e} s"),
        SimError::Newton(e) => match e {
            NewtonError::Pattern => eprintln!("error: {e}"),
            NewtonError::Singular { .. } => eprintln!("error: {e}; change --dt"),
            NewtonError::NoConvergence { .. } => {
                eprintln!("error: {e}; try a smaller --dt, or --method dopri5")
            }
        },
    }
}
