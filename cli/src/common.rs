//! What the subcommands share: the failure type, the one output format, compiling a file
//! with its sources kept, stamping with located errors, and printing a state space.

use std::io::{IsTerminal, Write};
use std::path::Path;

use cellc::topology::Topology;

/// A failure whose message has already been printed: the user's (exit 1) or a bug (exit 2).
pub enum Failure {
    User,
    Internal,
    /// Ctrl-C ended the work early, its results so far written (exit code 130).
    Interrupted,
}

pub type Outcome = Result<(), Failure>;

/// How a subcommand prints its result (`--format`).
#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum Format {
    Text,
    Json,
}

/// The text of `path` (`-`: standard input), through the one opener
/// (`cellarray::files::read`: devices refused, at most `MAX_TEXT_BYTES`); `what` names the
/// kind of file in the error past the limit.
pub fn read_text(path: &Path, what: &'static str) -> Result<String, Failure> {
    use cellarray::files::{Limited, MAX_TEXT_BYTES};
    let shown = path.display();
    let text = if path.as_os_str() == "-" {
        let mut s = String::new();
        std::io::Read::read_to_string(
            &mut Limited::new(std::io::stdin().lock(), MAX_TEXT_BYTES, what),
            &mut s,
        )
        .map(|_| s)
    } else {
        cellarray::files::read_text(path, MAX_TEXT_BYTES, what)
    };
    text.map_err(|e| {
        eprintln!("error: cannot read {shown}: {e}");
        Failure::User
    })
}

/// Whether diagnostics on stderr are coloured.
pub fn color() -> bool {
    std::io::stderr().is_terminal()
}

/// The compile options of this run: `--max-cells`, else `CELLC_MAX_CELLS`, else the default.
static COMPILE_OPTIONS: std::sync::OnceLock<cellc::CompileOptions> = std::sync::OnceLock::new();

/// Settle the expansion limit from `--max-cells` or the environment variable
/// `CELLC_MAX_CELLS` (the flag wins); an environment value that is not a count is an error.
pub fn set_max_cells(flag: Option<u64>) -> Outcome {
    let env = std::env::var("CELLC_MAX_CELLS").ok();
    let max_cells = match (flag, env) {
        (Some(n), _) => n,
        (None, Some(v)) => v.trim().parse().map_err(|_| {
            eprintln!(
                "error: CELLC_MAX_CELLS={v:?} is not a count\n  = help: give a whole number like 10000000, or unset it for the default of {}",
                cellc::sema::size::MAX_CELLS
            );
            Failure::User
        })?,
        (None, None) => cellc::sema::size::MAX_CELLS,
    };
    let _ = COMPILE_OPTIONS.set(cellc::CompileOptions { max_cells });
    Ok(())
}

/// The compile options of this run (see [`set_max_cells`]).
pub fn compile_options() -> cellc::CompileOptions {
    COMPILE_OPTIONS.get().copied().unwrap_or_default()
}

/// After a model refused as too large (E0130): how to raise the limit from the command line.
pub fn limit_hint(c: &cellc::Compilation) {
    if c.errors().any(|d| d.code == "E0130") {
        eprintln!(
            "hint: `--max-cells N` (or the environment variable CELLC_MAX_CELLS) raises the limit of {} cells and masses",
            compile_options().max_cells
        );
    }
}

/// A model that compiled, with the sources its diagnostics point into.
pub struct Compiled {
    pub module: cellc::ir::Module,
    pub sources: cellc::diagnostics::SourceMap,
}

/// Compile a file, print its diagnostics, and give back the model when it has no errors.
pub fn compile(file: &Path) -> Result<cellc::ir::Module, Failure> {
    compile_with_sources(file, None).map(|c| c.module)
}

/// [`compile`], keeping the sources for located errors of later stages ([`stamp`]). With
/// `model`, the warnings about the file's other models are left out.
pub fn compile_with_sources(file: &Path, model: Option<&str>) -> Result<Compiled, Failure> {
    let c = cellc::compile_file_with(file, &compile_options());
    if !c.diagnostics.is_empty() {
        eprint!(
            "{}",
            match model {
                Some(m) => c.render_for(m, color()),
                None => c.render(color()),
            }
        );
    }
    if c.has_errors() {
        let n = c.errors().count();
        eprintln!("{}", cellc::driver::summary(&file.display().to_string(), n));
        limit_hint(&c);
        return Err(Failure::User);
    }
    match c.module {
        Some(module) => Ok(Compiled {
            module,
            sources: c.sources,
        }),
        None => Err(Failure::User),
    }
}

/// Stamp model `name` of `c` (compiled from `file`), printing why it cannot be: a located
/// diagnostic where the cause is one place in the source, else `file: message`.
pub fn stamp(file: &Path, c: &Compiled, name: &str) -> Result<cellc::stamp::StateSpace, Failure> {
    cellc::stamp::stamp(&c.module, name).map_err(|e| {
        let shown = file.display().to_string();
        eprint!(
            "{}",
            cellc::driver::stamp_failure(&c.sources, &e, &shown, name, color())
        );
        Failure::User
    })
}

/// The topology of array `name` in `file`, or a message listing the file's arrays.
pub fn array_topology(file: &Path, name: &str) -> Result<Topology, Failure> {
    array_with_cell_types(file, name).map(|a| a.topology)
}

/// An array read from a file for a comparison: its topology, the cell type of each cell (by
/// name) and where it is declared (`file:line:col`).
pub struct ArrayRead {
    pub topology: Topology,
    pub cell_types: Vec<String>,
    pub at: String,
}

/// [`array_topology`], the cell type of each cell and where the array is.
pub fn array_with_cell_types(file: &Path, name: &str) -> Result<ArrayRead, Failure> {
    let compiled = compile_with_sources(file, None)?;
    let model = &compiled.module;
    let Some(a) = model.array(name) else {
        let names: Vec<&str> = model.arrays.iter().map(|a| a.name.as_str()).collect();
        eprintln!(
            "error: {} has no array `{name}`; its arrays are: {}",
            file.display(),
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names.join(", ")
            }
        );
        return Err(Failure::User);
    };
    Ok(ArrayRead {
        topology: a.topology.clone(),
        cell_types: model
            .array_cell_types(a)
            .iter()
            .map(|t| t.to_string())
            .collect(),
        at: compiled.sources.location(a.span),
    })
}

/// Print a state space as `cellc matrices` does: `json` as given, or the text form.
pub fn print_state_space(ss: &cellc::stamp::StateSpace, json: serde_json::Value, format: Format) {
    let mut out = crate::stdio::stdout();
    match format {
        Format::Json => {
            let _ = writeln!(out, "{json}");
        }
        Format::Text => {
            let _ = writeln!(
                out,
                "{}: {} states, {} inputs, {} outputs{}",
                ss.model,
                ss.states.len(),
                ss.inputs.len(),
                ss.outputs.len(),
                if ss.nonlinear.is_empty() {
                    String::new()
                } else {
                    format!(
                        " ({} cells with nonlinear remainders, not shown)",
                        ss.nonlinear.instances.len()
                    )
                }
            );
            let _ = writeln!(out, "states:  {}", ss.states.join(" "));
            let _ = writeln!(out, "inputs:  {}", ss.inputs.join(" "));
            let _ = writeln!(out, "outputs: {}", ss.outputs.join(" "));
            for (label, m, rows, cols) in [
                ("A", &ss.a, &ss.states, &ss.states),
                ("B", &ss.b, &ss.states, &ss.inputs),
                ("C", &ss.c, &ss.outputs, &ss.states),
                ("D", &ss.d, &ss.outputs, &ss.inputs),
            ] {
                let _ = writeln!(out);
                print_sparse(&mut out, label, m, rows, cols);
            }
        }
    }
}

/// Dense with row and column names when small, else one `row col value` line per entry.
fn print_sparse(
    out: &mut impl Write,
    label: &str,
    m: &cellc::stamp::Sparse,
    rows: &[String],
    cols: &[String],
) {
    let _ = writeln!(
        out,
        "{label} ({}×{}, {} nonzeros):",
        m.rows,
        m.cols,
        m.nnz()
    );
    if m.rows <= 30 && m.cols <= 30 {
        let w = 10;
        let rw = rows.iter().map(|r| r.len()).max().unwrap_or(1).max(1);
        let _ = write!(out, "  {:rw$}", "");
        for c in cols {
            let _ = write!(out, " {c:>w$}");
        }
        let _ = writeln!(out);
        for (i, row) in m.to_dense().iter().enumerate() {
            let _ = write!(out, "  {:rw$}", rows[i]);
            for v in row {
                if *v == 0.0 {
                    let _ = write!(out, " {:>w$}", "·");
                } else {
                    let _ = write!(out, " {:>w$}", format!("{v:.4e}"));
                }
            }
            let _ = writeln!(out);
        }
    } else {
        for &(i, j, v) in &m.entries {
            let _ = writeln!(out, "  {} {} {v:e}", rows[i], cols[j]);
        }
    }
}

/// Lines against one abscissa, one per name, as an SVG: `series` holds `(x, y per name)`;
/// `axes` are the axis descriptions.
pub fn line_plot(
    title: &str,
    axes: (&str, &str),
    names: &[String],
    series: &[(f64, Vec<f64>)],
) -> Result<String, String> {
    use plotters::prelude::*;
    let (t0, t1) = (
        series.first().map_or(0.0, |s| s.0),
        series.last().map_or(1.0, |s| s.0),
    );
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, y) in series {
        for &v in y {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12);
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1.max(t0 + 1e-12), (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(axes.0)
        .y_desc(axes.1)
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, name) in names.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                series.iter().map(|(t, y)| (*t, y[k])),
                color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    drop(chart);
    drop(root);
    Ok(svg)
}

/// A fingerprint argument parsed, its diagnostics rendered as from file `shown`.
pub fn fingerprint_arg(shown: &str, text: &str) -> Result<cellc::topology::Fingerprint, Failure> {
    let (sources, r) = cellc::fingerprint_str(shown, text);
    r.map_err(|d| {
        eprint!("{}", sources.render(&d, color()));
        Failure::User
    })
}
