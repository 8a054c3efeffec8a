//! The static, stochastic and robustness analysis of an array or a two-port system (thesis
//! ch. 5; docs/method.md §9–10): the report behind `cellc analyze` and the Python package's
//! `Model.analyze`, and its JSON.
//!
//! The numbers come from `cellarray::analysis`, the arrays it needs from
//! `cellc::transform` (a two-port system as the one cell of an array, its ports the ends; a
//! lone cell for RAF/RAD and, once per cell variant, to learn how many primitive cells a
//! macro-cell flattens into). This module is the join of the two: it stamps those arrays and
//! hands the runtime the stamped structure, topology and control wiring. Broken-cell
//! variants are solved by the runtime from the structure, without re-stamping.

use cellarray::analysis::{self, AnalysisError, Layout, Properties};
use cellarray::StateSpace;
use cellc::diagnostics::{agree, plural, Diagnostic, Span};
use cellc::ir::{Array, Module};
use cellc::stamp::StampError;
use cellc::transform::{self, TwoPortError};
use serde_json::{json, Value};

/// Why a model could not be analysed. `Display` gives the message `cellc analyze` and the
/// Python package print.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalyzeError {
    /// A system with an `input` node: not usable as a cell.
    InputNode { name: String },
    /// A system without exactly two `port` nodes.
    NotTwoPort { name: String },
    /// No array or two-port system of that name; the ones there are.
    NoModel { name: String, models: Vec<String> },
    /// No array of that name; the arrays there are.
    NoArray { name: String, arrays: Vec<String> },
    /// The array (or a variant of it) could not be stamped.
    Stamp(StampError),
    /// The runtime's analysis failed.
    Analysis(AnalysisError),
    /// Some cells are nonlinear: their numbers (from 1; at most 8, `more` if there are more),
    /// how many, and the cell type of the first (a macro-cell or not).
    Nonlinear {
        name: String,
        cells: Vec<usize>,
        count: usize,
        cell_type: String,
        macro_cell: bool,
    },
    /// No control input moves the tension.
    NoMaxForce { name: String },
    /// The PMF's probability is outside [0, 1].
    PmfProbability(f64),
}

/// `names` joined by commas, or `(none)`.
fn list(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names.join(", ")
    }
}

impl std::fmt::Display for AnalyzeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalyzeError::InputNode { name } => write!(
                f,
                "`{name}` cannot be used as a cell: it has an `input` node; a macro-cell's only \
                 prescribed nodes are its two ports"
            ),
            AnalyzeError::NotTwoPort { name } => write!(
                f,
                "`{name}` is a system without exactly two `port` nodes; analyze takes an array \
                 or a two-port system (`node left port; node right port;`), whose ports are \
                 its ends"
            ),
            AnalyzeError::NoModel { name, models } => write!(
                f,
                "no array or two-port system named `{name}`; the models are: {}",
                list(models)
            ),
            AnalyzeError::NoArray { name, arrays } => write!(
                f,
                "no array named `{name}`; the arrays are: {}",
                list(arrays)
            ),
            AnalyzeError::Stamp(e) => write!(f, "{e}"),
            AnalyzeError::Analysis(e) => write!(f, "{e}"),
            AnalyzeError::Nonlinear {
                name,
                cells,
                count,
                cell_type,
                macro_cell,
            } => {
                let shown: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
                write!(
                    f,
                    "cell{} {}{} of `{name}` (`{cell_type}`{}) {} nonlinear: {} equations are not \
                     affine in xL, xR, vL, vR, its states and inputs. Static analysis covers \
                     affine models (linear cells, constant offsets, macro-cells of them), whose \
                     static force function is exact; for a nonlinear array, simulate to steady \
                     state (`cellc simulate`) instead",
                    plural(*count),
                    shown.join(", "),
                    if *count > cells.len() { ", …" } else { "" },
                    if *macro_cell {
                        ", a macro-cell containing a nonlinear cell"
                    } else {
                        ""
                    },
                    agree(*count, "is", "are"),
                    if *macro_cell {
                        "some of its cells'"
                    } else {
                        "its"
                    },
                )
            }
            AnalyzeError::NoMaxForce { name } => write!(
                f,
                "`{name}` has no maximum force (no control input moves the tension); nothing to normalise by"
            ),
            AnalyzeError::PmfProbability(p) => {
                write!(f, "the PMF takes a probability in [0, 1], not {p}")
            }
        }
    }
}

impl std::error::Error for AnalyzeError {}

/// Where in the source an [`AnalyzeError`] points, taken from the module before the analysis
/// consumes it: the analysed model's name, its `input` node (a system's), and every cell
/// type's name.
#[derive(Clone, Debug, Default)]
pub struct Sites {
    model: Option<(String, Span)>,
    input_node: Option<Span>,
    cells: Vec<(String, Span)>,
}

impl Sites {
    /// The sites of model `name` in `model`.
    pub fn of(model: &Module, name: &str) -> Sites {
        let array = model.array(name).map(|a| a.span);
        let system = model.system(name);
        Sites {
            model: array
                .or(system.map(|s| s.span))
                .map(|span| (name.to_string(), span)),
            input_node: system.and_then(|s| {
                s.nodes
                    .iter()
                    .find(|n| n.value == cellc::ir::NodeKind::Input)
                    .map(|n| n.span)
            }),
            cells: model
                .cells
                .iter()
                .map(|c| (c.name.clone(), c.span))
                .collect(),
        }
    }
}

impl AnalyzeError {
    /// The error as a located diagnostic, where one place of the source is its cause: E0501
    /// (a model the analysis does not take: nonlinear cells, not a two-port) at the cell
    /// type or the system, E0502 (a model without an answer: singular, no stiffness, no
    /// force) at the model. A stamping error's own diagnostic; `None` for an unknown name or
    /// a bad probability.
    pub fn diagnostic(&self, sites: &Sites) -> Option<Diagnostic> {
        let model = sites.model.as_ref().map(|m| m.1);
        let message = self.to_string();
        match self {
            AnalyzeError::Stamp(e) => e.diagnostic.as_deref().cloned(),
            AnalyzeError::Nonlinear { cell_type, .. } => {
                let at = sites.cells.iter().find(|c| &c.0 == cell_type).map(|c| c.1)?;
                let mut d = Diagnostic::error("E0501", message).at(at, "a nonlinear cell type");
                if let Some(m) = model {
                    d = d.also(m, "analysed here");
                }
                Some(d.help("simulate it to steady state (`simulate`) instead, or use linear cells"))
            }
            AnalyzeError::InputNode { .. } => {
                let d = Diagnostic::error("E0501", message).at(model?, "not a two-port system");
                Some(match sites.input_node {
                    Some(n) => d.also(n, "an `input` node"),
                    None => d,
                })
            }
            AnalyzeError::NotTwoPort { .. } => Some(
                Diagnostic::error("E0501", message)
                    .at(model?, "not a two-port system")
                    .help("give it exactly two `port` nodes, its ends"),
            ),
            AnalyzeError::Analysis(e) => Some(
                Diagnostic::error("E0502", message)
                    .at(model?, "analysed here")
                    .note(match e {
                        AnalysisError::ZeroStiffness | AnalysisError::Singular { .. } => {
                            "the static force function needs a stiff path between the ends and a determined position of every mass"
                        }
                        _ => "the static analysis of this model has no answer",
                    }),
            ),
            AnalyzeError::NoMaxForce { .. } => Some(
                Diagnostic::error("E0502", message)
                    .at(model?, "analysed here")
                    .help("give its cells an input that moves the tension (and a group)"),
            ),
            AnalyzeError::NoModel { .. }
            | AnalyzeError::NoArray { .. }
            | AnalyzeError::PmfProbability(_) => None,
        }
    }
}

impl From<StampError> for AnalyzeError {
    fn from(e: StampError) -> Self {
        AnalyzeError::Stamp(e)
    }
}

impl From<AnalysisError> for AnalyzeError {
    fn from(e: AnalysisError) -> Self {
        AnalyzeError::Analysis(e)
    }
}

/// Exhaustive WFFF search while there are at most this many k-subsets of cells.
pub const EXACT_LIMIT: usize = 5000;

/// Stamp `replacement` in place of array `ai` of `work` (same name).
fn stamp_as(work: &mut Module, ai: usize, replacement: Array) -> Result<StateSpace, StampError> {
    let name = work.arrays[ai].name.clone();
    work.arrays[ai] = replacement;
    cellc::stamp::stamp(work, &name)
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
pub fn resolve(model: Module, name: &str) -> Result<(Module, String), AnalyzeError> {
    if model.arrays.iter().any(|a| a.name == name) {
        return Ok((model, name.to_string()));
    }
    if model.system(name).is_some() {
        return match transform::two_port_array(&model, name, WRAP) {
            Ok(m) => Ok((m, WRAP.to_string())),
            Err(TwoPortError::InputNode) => Err(AnalyzeError::InputNode {
                name: name.to_string(),
            }),
            Err(_) => Err(AnalyzeError::NotTwoPort {
                name: name.to_string(),
            }),
        };
    }
    let mut models: Vec<String> = model.arrays.iter().map(|a| a.name.clone()).collect();
    models.extend(
        model
            .systems
            .iter()
            .filter(|s| s.ports().is_some())
            .map(|s| s.name.clone()),
    );
    Err(AnalyzeError::NoModel {
        name: name.to_string(),
        models,
    })
}

/// Analyse array `name` of `model`.
pub fn analyze_array(model: &Module, name: &str) -> Result<Report, AnalyzeError> {
    let Some(ai) = model.arrays.iter().position(|a| a.name == name) else {
        return Err(AnalyzeError::NoArray {
            name: name.to_string(),
            arrays: model.arrays.iter().map(|a| a.name.clone()).collect(),
        });
    };
    let a = &model.arrays[ai];
    let lay = transform::layout(a);
    analysis::graph::check(&lay)?;
    let ss = cellc::stamp::stamp(model, name)?;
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
    let mut statics = analysis::StaticArray::new(&ss, &lay, &counts)?;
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
        return Err(AnalyzeError::Nonlinear {
            name: name.to_string(),
            cells: nonlinear.iter().take(8).map(|c| c + 1).collect(),
            count: nonlinear.len(),
            cell_type: ct.name.clone(),
            macro_cell: ct.system.is_some(),
        });
    }
    let ff = statics.force_function()?;
    let props = analysis::properties(&ff)?;
    if props.max_force.abs() < 1e-300 {
        return Err(AnalyzeError::NoMaxForce {
            name: name.to_string(),
        });
    }
    let gain = transform::cell_gains(a);
    // one lone cell (the first driven one) with its controls, for RAF / RAD
    let first = gain.iter().position(|&g| g != 0.0).unwrap_or(0);
    let identical_cells = a.cell_variant.iter().all(|&v| v == a.cell_variant[first])
        && gain.iter().all(|&g| g == 0.0 || g == gain[first]);
    let lone_ss = stamp_as(&mut work, ai, transform::lone_cell(a, first))?;
    let lone_ff = analysis::force_function(&lone_ss, &Layout::lone_cell())?;
    let lone_props = analysis::properties(&lone_ff)?;
    let raf_rad = analysis::raf_rad(&props, &lone_props);
    let robustness = analysis::robustness(&lay, props.max_force, 3, EXACT_LIMIT, |sub| {
        statics.sub_force_function(sub)
    })?;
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

/// The most support points of an exact PMF.
pub const PMF_LIMIT: usize = 200_000;

/// A model analysed by name: the report, and the exact PMF of the tension when asked for.
pub struct Analysis {
    pub report: Report,
    /// `(p, [(tension, probability)])`.
    pub pmf: Option<(f64, Vec<(f64, f64)>)>,
}

/// Analyse model `name` of `model`: an array, or a two-port system (its controls by its own
/// names); with `pmf = Some(p)`, also the exact probability mass function of the tension
/// when every control is on with probability `p`.
pub fn analyze(model: Module, name: &str, pmf: Option<f64>) -> Result<Analysis, AnalyzeError> {
    if let Some(p) = pmf {
        if !(0.0..=1.0).contains(&p) {
            return Err(AnalyzeError::PmfProbability(p));
        }
    }
    let (model, resolved) = resolve(model, name)?;
    let mut report = analyze_array(&model, &resolved)?;
    if resolved != name {
        // a two-port system: its controls by its own names
        if let Some(sys) = model.system(name) {
            if sys.controls.len() == report.controls.len() {
                report.controls = sys.controls.clone();
            }
        }
    }
    let pmf = match pmf {
        Some(p) => Some((
            p,
            analysis::pmf(&report.props.sensitivity, report.props.offset, p, PMF_LIMIT)?,
        )),
        None => None,
    };
    Ok(Analysis { report, pmf })
}

fn named(names: &[String], values: &[f64]) -> Value {
    let mut m = serde_json::Map::new();
    for (n, v) in names.iter().zip(values) {
        m.insert(n.clone(), json!(v));
    }
    Value::Object(m)
}

impl Analysis {
    /// The JSON of `cellc analyze` (and the Python package's `analyze`) for model `name`.
    pub fn to_json(&self, name: &str) -> Value {
        let r = &self.report;
        let pmf = self.pmf.as_ref();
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
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPRING: &str =
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n";

    fn module(text: &str) -> Module {
        let c = cellc::compile_str("<test>", text);
        assert!(!c.has_errors(), "{}", c.render(false));
        c.module.unwrap()
    }

    /// Hooke's law for unit forced springs: n in parallel have stiffness n and pull with n
    /// when all are on; n in series have stiffness 1/n, pull with 1 and shorten by n; one
    /// broken cell stops a chain, all n must break to stop a parallel bundle.
    #[test]
    fn springs_in_parallel_and_in_series_follow_hookes_law() {
        let m = module(&format!(
            "{SPRING}array P {{ cell = Spring; mass = 1; fingerprint = [# | 7 ; 3 | #]; }}\n\
             array S {{ cell = Spring; mass = 1; fingerprint = [# | 1 | 1 | 1 ; 1 | 1 | 1 | #]; }}\n"
        ));
        let p = analyze_array(&m, "P").unwrap();
        assert!(
            (p.props.stiffness - 3.0).abs() < 1e-12,
            "{}",
            p.props.stiffness
        );
        assert!((p.props.max_force - 3.0).abs() < 1e-12);
        assert_eq!(p.robustness.mclu, 3);
        assert!(p.identical_cells);
        let s = analyze_array(&m, "S").unwrap();
        assert!((s.props.stiffness - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.props.max_force - 1.0).abs() < 1e-12);
        assert!((s.props.free_displacement - 3.0).abs() < 1e-9);
        assert_eq!(s.robustness.mclu, 1);
    }

    /// A two-port system is analysed as the one cell of an array between its ports: two
    /// springs in parallel between the ports are the same as the array of two.
    #[test]
    fn a_two_port_system_analyses_like_the_array_it_stands_for() {
        let m = module(&format!(
            "{SPRING}array A {{ cell = Spring; mass = 1; fingerprint = [# | 3 ; 2 | #]; }}\n\
             system Two {{ node left port; node right port; element a = A between left right; }}\n"
        ));
        let (wrapped, name) = resolve(m.clone(), "Two").unwrap();
        assert_ne!(name, "Two");
        let two = analyze_array(&wrapped, &name).unwrap();
        let arr = analyze_array(&m, "A").unwrap();
        assert!((two.props.stiffness - arr.props.stiffness).abs() < 1e-12);
        assert!((two.props.max_force - arr.props.max_force).abs() < 1e-12);
        assert!(resolve(m, "Nope")
            .unwrap_err()
            .to_string()
            .contains("no array or two-port system"));
    }
}
