//! `cellc analyze`: the static, stochastic and robustness properties of an array or a
//! two-port system (thesis ch. 5) as JSON or text, and optionally SVG plots.
//!
//! The analysis itself is `cellarray_studio::studies::analysis` (the join of compiler and
//! runtime); this module parses the arguments and writes the report.

use std::io::Write;
use std::path::{Path, PathBuf};

use cellarray::analysis;
use cellarray_studio::studies::analysis::{analyze, Report};

use crate::common::{compile_with_sources, stamp, Failure, Format, Outcome};

#[derive(clap::Args)]
pub struct AnalyzeArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array to analyse, or a system with two `port` nodes (its ends).
    #[arg(long)]
    pub model: String,
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
    /// Also give the exact probability mass function of the tension at this probability.
    #[arg(long, value_name = "P")]
    pub pmf: Option<f64>,
    /// Write SVG plots into this directory: variance.svg, pmf.svg, recruitment.svg.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

pub const HELP: &str = "Examples:
  cellc analyze examples/analysis.cell --model FourParallel
  cellc analyze examples/analysis.cell --model Solenoid18 --format text --pmf 0.5 --plot out/

Conventions: controls are activations u in [0, 1] (a group's gain scales them); fully active
is every control at 1; positions are displacements from the relaxed configuration, left end
fixed. Tension = F_L, positive when the array pulls its ends together.
JSON keys: stiffness, max_force, free_displacement, travel, offset (tension at rest),
required_actuator_force,
required_actuator_displacement, mclu, critical_cell (1-based), critical_cell_loss (0..1),
wfff [{k, broken_cells, max_force, loss, stiffness, sensitivity, exact}], sensitivity
{control: gain}, end_sensitivity {zL, zR}, broadcast [{p, mean, variance, mean_normalized,
variance_normalized}], recruitment [{level, group, tension, tension_normalized}] and, with
--pmf P, pmf {p, points [{tension, probability}]}.";

/// A refusal shown at its place in the source, with the file's summary line.
fn located(
    file: &Path,
    model: &str,
    sources: &cellc::diagnostics::SourceMap,
    d: cellc::diagnostics::Diagnostic,
) -> Failure {
    let shown = file.display().to_string();
    eprint!(
        "{}",
        cellc::driver::located_failure(sources, &d, &shown, model, crate::common::color())
    );
    Failure::User
}

fn fail(file: &Path, e: impl std::fmt::Display) -> Failure {
    eprintln!("error: {}: {e}", file.display());
    Failure::User
}

pub fn run(args: AnalyzeArgs) -> Outcome {
    if let Some(p) = args.pmf {
        if !(0.0..=1.0).contains(&p) {
            eprintln!("error: --pmf takes a probability in [0, 1], not {p}");
            return Err(Failure::User);
        }
    }
    if let Some(dir) = &args.plot {
        crate::output::ensure_dir(dir, "--plot")?;
    }
    let compiled = compile_with_sources(&args.file, Some(&args.model))?;
    // a model that cannot be stamped is reported where its cause is (E0227 …), as every
    // other command does
    if compiled.module.array(&args.model).is_some() || compiled.module.system(&args.model).is_some()
    {
        stamp(&args.file, &compiled, &args.model)?;
    }
    let sites = cellarray_studio::studies::analysis::Sites::of(&compiled.module, &args.model);
    let sources = compiled.sources;
    let a = analyze(compiled.module, &args.model, args.pmf).map_err(|e| {
        match e.diagnostic(&sites) {
            Some(d) => located(&args.file, &args.model, &sources, d),
            None => fail(&args.file, e),
        }
    })?;
    let (r, pmf) = (&a.report, a.pmf.as_ref());
    if let Some(dir) = &args.plot {
        if let Err(e) = plots(dir, &args.model, r) {
            eprintln!("error: cannot draw into {}: {e}", dir.display());
            return Err(Failure::User);
        }
    }
    let mut out = crate::stdio::stdout();
    match args.format {
        Format::Json => {
            let _ = writeln!(out, "{}", a.to_json(&args.model));
        }
        Format::Text => {
            let _ = write!(out, "{}", to_text(&args.model, r, pmf));
        }
    }
    Ok(())
}

fn to_text(name: &str, r: &Report, pmf: Option<&(f64, Vec<(f64, f64)>)>) -> String {
    use std::fmt::Write as _;
    let p = &r.props;
    let rb = &r.robustness;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}: static analysis (tension = F_L, > 0 pulls the ends together)"
    );
    let _ = writeln!(s, "  stiffness            {:.6}", p.stiffness);
    let _ = writeln!(s, "  max force            {:.6}", p.max_force);
    let _ = writeln!(s, "  free displacement    {:.6}", p.free_displacement);
    let _ = writeln!(
        s,
        "  travel               {:.6} (load max_force/2)",
        p.travel
    );
    let _ = writeln!(
        s,
        "  RAF / RAD            {:.6} / {:.6}{}",
        r.raf_rad.0,
        r.raf_rad.1,
        if r.identical_cells {
            ""
        } else {
            " (cells not identical: from the first driven cell)"
        }
    );
    let _ = writeln!(s, "  MCLU                 {}", rb.mclu);
    let _ = writeln!(
        s,
        "  critical cell        {} (loses {:.1}% of max force)",
        rb.critical_cell + 1,
        100.0 * rb.critical_cell_loss
    );
    for w in &rb.wfff {
        let cells: Vec<String> = w.broken.iter().map(|c| (c + 1).to_string()).collect();
        let _ = writeln!(
            s,
            "  WFFF k={}             max force {:.6} (-{:.1}%), cells {}{}",
            w.k,
            w.max_force,
            100.0 * w.loss,
            cells.join(","),
            if w.exact { "" } else { " (heuristic)" }
        );
    }
    let _ = writeln!(s, "  sensitivity");
    for (n, v) in r.controls.iter().zip(&p.sensitivity) {
        let _ = writeln!(s, "    {n:<18} {v:.6}");
    }
    let _ = writeln!(
        s,
        "  broadcast   p     mean        variance    mean/max   var/max²"
    );
    for b in &r.broadcast {
        let _ = writeln!(
            s,
            "            {:.1}  {:<11.6} {:<11.6} {:<10.6} {:.6}",
            b.p, b.mean, b.variance, b.mean_normalized, b.variance_normalized
        );
    }
    let _ = writeln!(s, "  recruitment level  group              tension");
    for st in &r.recruitment {
        let g = if st.level == 0 {
            "-"
        } else {
            r.controls[st.level - 1].as_str()
        };
        let _ = writeln!(s, "              {:<6} {g:<18} {:.6}", st.level, st.tension);
    }
    if let Some((prob, points)) = pmf {
        let _ = writeln!(s, "  pmf at p = {prob}: tension  probability");
        for (t, q) in points {
            let _ = writeln!(s, "    {t:<14.6} {q:.6e}");
        }
    }
    s
}

/// variance.svg (normalised variance against p, like the thesis's Fig. 36), pmf.svg (the
/// PMF strips of Fig. 34: for each p, the reachable normalised tensions shaded by their
/// probability) and recruitment.svg (tension against command level).
fn plots(dir: &Path, title: &str, r: &Report) -> Result<(), String> {
    // the folder is made (one level at most) by the caller
    variance_plot(dir, title, r)?;
    pmf_plot(dir, title, r)?;
    recruitment_plot(dir, title, r)
}

/// `variance.svg`: the tension's variance under broadcast against the input probability.
fn variance_plot(dir: &Path, title: &str, r: &Report) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let sens = &r.props.sensitivity;
    let maxf = r.props.max_force;
    let mut svg = String::new();
    let curve: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let p = i as f64 / 100.0;
            let (_, v) = analysis::stochastic::moments(sens, 0.0, p);
            (p, v / (maxf * maxf))
        })
        .collect();
    let top = curve.iter().fold(0.0f64, |m, c| m.max(c.1)).max(1e-12) * 1.1;
    let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: broadcast variance"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, 0.0..top)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("input probability p")
        .y_desc("variance / max_force²")
        .draw()
        .map_err(|x| e(&x))?;
    let color = Palette99::pick(0).to_rgba();
    chart
        .draw_series(LineSeries::new(curve, color.stroke_width(2)))
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    drop(chart);
    drop(root);
    cellarray::files::write_whole(&dir.join("variance.svg"), svg.as_bytes()).map_err(|x| e(&x))?;

    Ok(())
}

/// `pmf.svg`: the tension's probability mass function under broadcast, as shaded strips.
fn pmf_plot(dir: &Path, title: &str, r: &Report) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let sens = &r.props.sensitivity;
    let maxf = r.props.max_force;
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title}: tension PMF under broadcast"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, -0.02..1.02)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("input probability p")
        .y_desc("tension / max_force")
        .draw()
        .map_err(|x| e(&x))?;
    for i in 1..20 {
        let p = i as f64 / 20.0;
        let Ok(points) = analysis::pmf(sens, r.props.offset, p, 5000) else {
            continue;
        };
        let pmax = points.iter().fold(0.0f64, |m, q| m.max(q.1)).max(1e-300);
        chart
            .draw_series(points.iter().map(|&(t, q)| {
                let shade = (q / pmax).clamp(0.0, 1.0);
                Rectangle::new(
                    [(p - 0.02, t / maxf - 0.004), (p + 0.02, t / maxf + 0.004)],
                    BLUE.mix(0.08 + 0.92 * shade).filled(),
                )
            }))
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    drop(chart);
    drop(root);
    cellarray::files::write_whole(&dir.join("pmf.svg"), svg.as_bytes()).map_err(|x| e(&x))?;

    Ok(())
}

/// `recruitment.svg`: the tension at each command level, as a staircase.
fn recruitment_plot(dir: &Path, title: &str, r: &Report) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let color = Palette99::pick(0).to_rgba();
    let mut svg = String::new();
    let levels = r.recruitment.len().saturating_sub(1).max(1) as f64;
    let (lo, hi) = r.recruitment.iter().fold((0.0f64, 0.0f64), |(l, h), s| {
        (l.min(s.tension), h.max(s.tension))
    });
    let pad = ((hi - lo) * 0.05).max(1e-12);
    let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: recruitment"), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..levels + 0.5, (lo - pad)..(hi + pad))
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("command level (groups on)")
        .y_desc("tension")
        .draw()
        .map_err(|x| e(&x))?;
    let mut stairs = Vec::new();
    for s in &r.recruitment {
        let x = s.level as f64;
        if let Some(&(_, y)) = stairs.last() {
            stairs.push((x, y));
        }
        stairs.push((x, s.tension));
    }
    if let Some(&(x, y)) = stairs.last() {
        stairs.push((x + 0.5, y));
    }
    chart
        .draw_series(LineSeries::new(stairs, color.stroke_width(2)))
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    drop(chart);
    drop(root);
    cellarray::files::write_whole(&dir.join("recruitment.svg"), svg.as_bytes())
        .map_err(|x| e(&x))?;
    Ok(())
}
