//! `cellc analyze`: the static, stochastic and robustness properties of an array or a
//! two-port system (thesis ch. 5) as JSON or text, and optionally SVG plots.
//!
//! The numbers come from `cellarray::analysis`, the arrays it needs from
//! `cellc::transform` (a two-port system as the one cell of an array, its ports the ends; a
//! lone cell for RAF/RAD and, once per cell variant, to learn how many primitive cells a
//! macro-cell flattens into). This layer is the join of the two: it stamps those arrays
//! and hands the runtime the stamped structure, topology and control wiring. Broken-cell
//! variants are solved by the runtime from the structure, without re-stamping.

use cellc::diagnostics::{agree, plural};
use std::io::Write;
use std::path::{Path, PathBuf};

use cellarray::analysis::{self, AnalysisError, Layout, Properties};
use cellarray::StateSpace;
use cellc::ir::{Array, Module};
use cellc::transform::{self, TwoPortError};
use serde_json::{json, Value};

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

/// Exhaustive WFFF search while there are at most this many k-subsets of cells.
const EXACT_LIMIT: usize = 5000;
/// The most support points of an exact PMF.
const PMF_LIMIT: usize = 200_000;

fn fail(file: &Path, e: impl std::fmt::Display) -> Failure {
    eprintln!("error: {}: {e}", file.display());
    Failure::User
}

/// Stamp `replacement` in place of array `ai` of `work` (same name).
fn stamp_as(work: &mut Module, ai: usize, replacement: Array) -> Result<StateSpace, String> {
    let name = work.arrays[ai].name.clone();
    work.arrays[ai] = replacement;
    cellc::stamp::stamp(work, &name).map_err(|e| e.to_string())
}

/// Everything `analyze` prints, computed.
pub struct Report {
    pub props: Properties,
    pub controls: Vec<String>,
    pub raf_rad: (f64, f64),
    pub identical_cells: bool,
    pub robustness: analysis::Robustness,
    pub broadcast: Vec<analysis::BroadcastRow>,
    pub recruitment: Vec<analysis::RecruitmentStep>,
}

/// The name of the one-cell array a two-port system is analysed as.
const WRAP: &str = "AnalyzeTwoPort";

/// What `analyze NAME` analyses: an array, or a two-port system as a one-cell array.
fn resolve(model: Module, name: &str) -> Result<(Module, String), String> {
    if model.arrays.iter().any(|a| a.name == name) {
        return Ok((model, name.to_string()));
    }
    if model.system(name).is_some() {
        return match transform::two_port_array(&model, name, WRAP) {
            Ok(m) => Ok((m, WRAP.to_string())),
            Err(TwoPortError::InputNode) => Err(format!(
                "`{name}` cannot be used as a cell: it has an `input` node; a macro-cell's only \
                 prescribed nodes are its two ports"
            )),
            Err(_) => Err(format!(
                "`{name}` is a system without exactly two `port` nodes; analyze takes an array \
                 or a two-port system (`node left port; node right port;`), whose ports are \
                 its ends"
            )),
        };
    }
    let mut names: Vec<&str> = model.arrays.iter().map(|a| a.name.as_str()).collect();
    names.extend(
        model
            .systems
            .iter()
            .filter(|s| s.ports().is_some())
            .map(|s| s.name.as_str()),
    );
    Err(format!(
        "no array or two-port system named `{name}`; the models are: {}",
        if names.is_empty() {
            "(none)".to_string()
        } else {
            names.join(", ")
        }
    ))
}

/// Analyse array `name` of `model`.
pub fn analyze_array(model: &Module, name: &str) -> Result<Report, String> {
    let Some(ai) = model.arrays.iter().position(|a| a.name == name) else {
        let names: Vec<&str> = model.arrays.iter().map(|a| a.name.as_str()).collect();
        return Err(format!(
            "no array named `{name}`; the arrays are: {}",
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names.join(", ")
            }
        ));
    };
    let a = &model.arrays[ai];
    let lay = transform::layout(a);
    let err = |e: AnalysisError| e.to_string();
    analysis::graph::check(&lay).map_err(err)?;
    let ss = cellc::stamp::stamp(model, name).map_err(|e| e.to_string())?;
    // how many primitive cells each cell variant flattens into (a macro-cell: several)
    let mut work = model.clone();
    let mut prims_of_variant: Vec<Option<usize>> = vec![None; a.variants.len()];
    for (c, &v) in a.cell_variant.iter().enumerate() {
        if prims_of_variant[v.index()].is_none() {
            let one = stamp_as(&mut work, ai, transform::lone_cell(a, c))?;
            prims_of_variant[v.index()] = Some(one.structure.cells.len());
        }
    }
    let counts: Vec<usize> = a
        .cell_variant
        .iter()
        .map(|&v| prims_of_variant[v.index()].unwrap_or(1))
        .collect();
    let mut statics = analysis::StaticArray::new(&ss, &lay, &counts).map_err(err)?;
    // nonlinear cells: name them (array numbering) and their types
    let nonlinear: Vec<usize> = (0..a.topology.cells())
        .filter(|&c| {
            statics.cell_prims[c]
                .clone()
                .any(|p| statics.net.nonlinear[statics.net.prim_variant[p]])
        })
        .collect();
    if let Some(&c) = nonlinear.first() {
        let ct = &model.cells[a.variant_of(c).cell_type];
        let list: Vec<String> = nonlinear
            .iter()
            .take(8)
            .map(|c| (c + 1).to_string())
            .collect();
        return Err(format!(
            "cell{} {}{} of `{name}` (`{}`{}) {} nonlinear: {} equations are not affine in \
             xL, xR, vL, vR, its states and inputs. Static analysis covers affine models \
             (linear cells, constant offsets, macro-cells of them), whose static force \
             function is exact; for a nonlinear array, simulate to steady state \
             (`cellc simulate`) instead",
            plural(nonlinear.len()),
            list.join(", "),
            if nonlinear.len() > 8 { ", …" } else { "" },
            ct.name,
            if ct.system.is_some() {
                ", a macro-cell containing a nonlinear cell"
            } else {
                ""
            },
            agree(nonlinear.len(), "is", "are"),
            if ct.system.is_some() {
                "some of its cells'"
            } else {
                "its"
            },
        ));
    }
    let ff = statics.force_function().map_err(err)?;
    let props = analysis::properties(&ff).map_err(err)?;
    if props.max_force.abs() < 1e-300 {
        return Err(format!(
            "`{name}` has no maximum force (no control input moves the tension); nothing to normalise by"
        ));
    }
    let gain = transform::cell_gains(a);
    // one lone cell (the first driven one) with its controls, for RAF / RAD
    let first = gain.iter().position(|&g| g != 0.0).unwrap_or(0);
    let identical_cells = a.cell_variant.iter().all(|&v| v == a.cell_variant[first])
        && gain.iter().all(|&g| g == 0.0 || g == gain[first]);
    let lone_ss = stamp_as(&mut work, ai, transform::lone_cell(a, first))?;
    let lone_ff = analysis::force_function(&lone_ss, &Layout::lone_cell()).map_err(err)?;
    let lone_props = analysis::properties(&lone_ff).map_err(err)?;
    let raf_rad = analysis::raf_rad(&props, &lone_props);
    let robustness = analysis::robustness(&lay, props.max_force, 3, EXACT_LIMIT, |sub| {
        statics.sub_force_function(sub)
    })
    .map_err(err)?;
    let base = props.offset; // the tension at relaxed length with every control off
    Ok(Report {
        broadcast: analysis::broadcast_rows(&props.sensitivity, base, props.max_force),
        recruitment: analysis::recruitment(&props.sensitivity, base, props.max_force),
        controls: a.controls.iter().map(|c| c.name.clone()).collect(),
        props,
        raf_rad,
        identical_cells,
        robustness,
    })
}

pub fn run(args: AnalyzeArgs) -> Outcome {
    if let Some(p) = args.pmf {
        if !(0.0..=1.0).contains(&p) {
            eprintln!("error: --pmf takes a probability in [0, 1], not {p}");
            return Err(Failure::User);
        }
    }
    let compiled = compile_with_sources(&args.file)?;
    // a model that cannot be stamped is reported where its cause is (E0227 …), as every
    // other command does
    if compiled.module.array(&args.model).is_some() || compiled.module.system(&args.model).is_some()
    {
        stamp(&args.file, &compiled, &args.model)?;
    }
    let model = compiled.module;
    let (model, name) = resolve(model, &args.model).map_err(|e| fail(&args.file, e))?;
    let mut r = analyze_array(&model, &name).map_err(|e| fail(&args.file, e))?;
    if name != args.model {
        // a two-port system: its controls by its own names
        if let Some(sys) = model.system(&args.model) {
            if sys.controls.len() == r.controls.len() {
                r.controls = sys.controls.clone();
            }
        }
    }
    let pmf = match args.pmf {
        Some(p) => Some((
            p,
            analysis::pmf(&r.props.sensitivity, r.props.offset, p, PMF_LIMIT)
                .map_err(|e| fail(&args.file, e))?,
        )),
        None => None,
    };
    if let Some(dir) = &args.plot {
        if let Err(e) = plots(dir, &args.model, &r) {
            eprintln!("error: cannot draw into {}: {e}", dir.display());
            return Err(Failure::User);
        }
    }
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => {
            let _ = writeln!(out, "{}", to_json(&args.model, &r, pmf.as_ref()));
        }
        Format::Text => {
            let _ = write!(out, "{}", to_text(&args.model, &r, pmf.as_ref()));
        }
    }
    Ok(())
}

fn named(names: &[String], values: &[f64]) -> Value {
    let mut m = serde_json::Map::new();
    for (n, v) in names.iter().zip(values) {
        m.insert(n.clone(), json!(v));
    }
    Value::Object(m)
}

/// The JSON report (the keys `HELP` lists, and a few more).
pub fn to_json(name: &str, r: &Report, pmf: Option<&(f64, Vec<(f64, f64)>)>) -> Value {
    let p = &r.props;
    let rb = &r.robustness;
    let mut v = json!({
        "model": name,
        "stiffness": p.stiffness,
        "max_force": p.max_force,
        "free_displacement": p.free_displacement,
        "travel": p.travel,
        "travel_normalized": p.travel / p.max_force,
        "offset": p.offset,
        "required_actuator_force": r.raf_rad.0,
        "required_actuator_displacement": r.raf_rad.1,
        "identical_cells": r.identical_cells,
        "mclu": rb.mclu,
        "critical_cell": rb.critical_cell + 1,
        "critical_cell_loss": rb.critical_cell_loss,
        "wfff": rb.wfff.iter().map(|w| json!({
            "k": w.k,
            "broken_cells": w.broken.iter().map(|c| c + 1).collect::<Vec<_>>(),
            "max_force": w.max_force,
            "loss": w.loss,
            "stiffness": w.stiffness,
            "sensitivity": named(&r.controls, &w.sensitivity),
            "exact": w.exact,
        })).collect::<Vec<_>>(),
        "sensitivity": named(&r.controls, &p.sensitivity),
        "end_sensitivity": {"zL": p.end_sensitivity[0], "zR": p.end_sensitivity[1]},
        "broadcast": r.broadcast.iter().map(|b| json!({
            "p": b.p,
            "mean": b.mean,
            "variance": b.variance,
            "mean_normalized": b.mean_normalized,
            "variance_normalized": b.variance_normalized,
        })).collect::<Vec<_>>(),
        "recruitment": r.recruitment.iter().map(|s| json!({
            "level": s.level,
            "group": if s.level == 0 { Value::Null } else { json!(r.controls[s.level - 1]) },
            "tension": s.tension,
            "tension_normalized": s.tension_normalized,
        })).collect::<Vec<_>>(),
    });
    if let Some((prob, points)) = pmf {
        v["pmf"] = json!({
            "p": prob,
            "points": points.iter().map(|(t, q)| json!({"tension": t, "probability": q})).collect::<Vec<_>>(),
        });
    }
    v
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
    use plotters::prelude::*;
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let sens = &r.props.sensitivity;
    let maxf = r.props.max_force;

    // variance
    let path = dir.join("variance.svg");
    let curve: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let p = i as f64 / 100.0;
            let (_, v) = analysis::stochastic::moments(sens, 0.0, p);
            (p, v / (maxf * maxf))
        })
        .collect();
    let top = curve.iter().fold(0.0f64, |m, c| m.max(c.1)).max(1e-12) * 1.1;
    let root = SVGBackend::new(&path, (900, 540)).into_drawing_area();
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

    // pmf strips
    let path = dir.join("pmf.svg");
    let root = SVGBackend::new(&path, (900, 540)).into_drawing_area();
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

    // recruitment staircase
    let path = dir.join("recruitment.svg");
    let levels = r.recruitment.len().saturating_sub(1).max(1) as f64;
    let (lo, hi) = r.recruitment.iter().fold((0.0f64, 0.0f64), |(l, h), s| {
        (l.min(s.tension), h.max(s.tension))
    });
    let pad = ((hi - lo) * 0.05).max(1e-12);
    let root = SVGBackend::new(&path, (900, 540)).into_drawing_area();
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
    Ok(())
}
