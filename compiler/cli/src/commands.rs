//! The subcommands of `cellc` and how each prints its result.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use cellc::topology::{Fingerprint, Topology};
use clap::{Parser, Subcommand, ValueEnum};

/// A user error whose message has already been printed.
pub enum Failure {
    User,
}

pub type Outcome = Result<(), Failure>;

#[derive(Parser)]
#[command(
    name = "cellc",
    version,
    about = "Model compiler for cellular actuator arrays",
    long_about = "Model compiler for cellular actuator arrays: checks .cell models, shows their topology.\n\n\
                  Example:\n  cellc check examples/thesis6.cell\n  cellc topology '[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]'"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

#[derive(Subcommand)]
enum Command {
    /// Check a model file and summarise each array.
    #[command(after_help = "Example:\n  cellc check examples/thesis6.cell\n\n\
                            Prints one line per array (cells, masses, control inputs, states) and exits 0,\n\
                            or prints every diagnostic on stderr and exits 1.")]
    Check {
        /// The `.cell` file.
        file: PathBuf,
    },
    /// Simulate an array or system and write its outputs (CSV) and a plot (SVG).
    #[command(after_help = crate::simulate::HELP)]
    Simulate(crate::simulate::SimulateArgs),
    /// Generate code for an array or system: Rust, C, or an FMI 2.0 source FMU.
    #[command(after_help = crate::emit::HELP)]
    Emit(crate::emit::EmitArgs),
    /// Print the stamped state-space matrices A, B, C, D of an array or system.
    #[command(
        after_help = "Examples:\n  cellc matrices examples/thesis6.cell --model Thesis6\n  \
                            cellc matrices examples/loads.cell --model Outside --format text\n\n\
                            dX = A X + B U, Y = C X + D U. JSON: {\"model\", \"states\", \"inputs\", \"outputs\",\n\
                            \"A\": {\"shape\": [rows, cols], \"entries\": [[i, j, v], …]}, \"B\", \"C\", \"D\"} with 0-based\n\
                            indices and zeros left out. Nonlinear remainders are not part of these matrices."
    )]
    Matrices {
        /// The `.cell` file.
        file: PathBuf,
        /// The array or system to stamp.
        #[arg(long)]
        model: String,
        #[arg(long, value_enum, default_value = "json")]
        format: Format,
    },
    /// Show the incidence matrices G and H of a fingerprint or of an array in a file.
    #[command(
        after_help = "Examples:\n  cellc topology '[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]'\n  \
                            cellc topology --from examples/thesis6.cell --array Explicit --format json\n\n\
                            G (M×N): G[m][n] = 1 iff mass m is at the left of cell n.\n\
                            H (N×M): H[n][m] = 1 iff mass m is at the right of cell n."
    )]
    Topology {
        /// A fingerprint such as `[# | 3 | 1 ; 2 | 1 | #]` (quote it in the shell).
        #[arg(required_unless_present = "from", conflicts_with = "from")]
        fingerprint: Option<String>,
        /// Read the array from this `.cell` file instead.
        #[arg(long, requires = "array")]
        from: Option<PathBuf>,
        /// The array to show (with `--from`).
        #[arg(long, requires = "from")]
        array: Option<String>,
        #[arg(long, value_enum, default_value = "text")]
        format: Format,
    },
    /// List every layered topology with N cells (one fingerprint per line), or count them.
    #[command(after_help = crate::explore::ENUMERATE_HELP)]
    Enumerate(crate::explore::EnumerateArgs),
    /// Tell whether two arrays are identical, mirror images of each other, or neither.
    #[command(after_help = crate::explore::SAME_HELP)]
    Same(crate::explore::SameArgs),
    /// Print the mirror image of an array (turned end for end).
    #[command(after_help = crate::explore::MIRROR_HELP)]
    Mirror(crate::explore::MirrorArgs),
    /// Linearise a model at an operating point: A, B, C, D as `cellc matrices` prints them.
    #[command(after_help = crate::linearize::HELP)]
    Linearize(crate::linearize::LinearizeArgs),
    /// Static, stochastic and robustness properties of an array (thesis ch. 5).
    #[command(after_help = crate::analyze::HELP)]
    Analyze(crate::analyze::AnalyzeArgs),
    /// Morphological computation MC_W and MC_A of trajectories in CSV files.
    #[command(after_help = crate::mc::HELP)]
    Mc(crate::mc::McArgs),
}

pub fn run(cli: Cli) -> Outcome {
    match cli.command {
        Command::Check { file } => check(file),
        Command::Simulate(args) => crate::simulate::run(args),
        Command::Emit(args) => crate::emit::run(args),
        Command::Matrices {
            file,
            model,
            format,
        } => matrices(file, model, format),
        Command::Topology {
            fingerprint,
            from,
            array,
            format,
        } => topology(fingerprint, from, array, format),
        Command::Enumerate(args) => crate::explore::enumerate(args),
        Command::Same(args) => crate::explore::same(args),
        Command::Mirror(args) => crate::explore::mirror(args),
        Command::Analyze(args) => crate::analyze::run(args),
        Command::Mc(args) => crate::mc::run(args),
        Command::Linearize(args) => crate::linearize::run(args),
    }
}

pub fn color() -> bool {
    std::io::stderr().is_terminal()
}

/// A model that compiled, with the sources its diagnostics point into.
pub struct Compiled {
    pub model: cellc::ir::Model,
    pub sources: cellc::diagnostics::SourceMap,
}

/// Compile a file, print its diagnostics, and give back the model when it has no errors.
pub fn compile(file: &std::path::Path) -> Result<cellc::ir::Model, Failure> {
    compile_keep(file).map(|c| c.model)
}

/// [`compile`], keeping the sources for located errors of later stages ([`stamp`]).
pub fn compile_keep(file: &std::path::Path) -> Result<Compiled, Failure> {
    let c = cellc::compile_file(file);
    if !c.diagnostics.is_empty() {
        eprint!("{}", c.render(color()));
    }
    if c.has_errors() {
        let n = c.errors().count();
        eprintln!(
            "error: {} has {n} error{}",
            file.display(),
            if n == 1 { "" } else { "s" }
        );
        return Err(Failure::User);
    }
    match c.model {
        Some(model) => Ok(Compiled {
            model,
            sources: c.sources,
        }),
        None => Err(Failure::User),
    }
}

/// Stamp model `name` of `c` (compiled from `file`), printing why it cannot be: a located
/// diagnostic where the cause is one place in the source, else `file: message`.
pub fn stamp(
    file: &std::path::Path,
    c: &Compiled,
    name: &str,
) -> Result<cellc::stamp::StateSpace, Failure> {
    cellc::stamp::stamp(&c.model, name).map_err(|e| {
        print_stamp_error(file, c, &e);
        if e.diagnostic.is_some() {
            eprintln!("error: {} has 1 error (in model `{name}`)", file.display());
        }
        Failure::User
    })
}

/// A stamping error: its located diagnostic rendered, else `file: message`.
fn print_stamp_error(file: &std::path::Path, c: &Compiled, e: &cellc::stamp::StampError) {
    match &e.diagnostic {
        Some(d) => eprint!("{}", c.sources.render(std::slice::from_ref(d), color())),
        None => eprintln!("error: {}: {e}", file.display()),
    }
}

fn check(file: PathBuf) -> Outcome {
    let c = compile_keep(&file)?;
    // what only stamping finds (a `steady` state without a solution, …) is an error too
    let names = c.model.arrays.iter().map(|a| &a.name);
    let names: Vec<String> = names
        .chain(c.model.systems.iter().map(|s| &s.name))
        .cloned()
        .collect();
    // one cause shared by several models (a cell type used by each) is reported once
    let mut seen: Vec<cellc::diagnostics::Diagnostic> = Vec::new();
    let mut failed = 0;
    for name in &names {
        let Err(e) = cellc::stamp::stamp(&c.model, name) else {
            continue;
        };
        failed += 1;
        match &e.diagnostic {
            Some(d) if seen.contains(d) => continue,
            Some(_) => print_stamp_error(&file, &c, &e),
            None => eprintln!("error: {}: model `{name}`: {e}", file.display()),
        }
        seen.extend(e.diagnostic);
    }
    if failed > 0 {
        eprintln!(
            "error: {} has {failed} model{} that cannot be stamped",
            file.display(),
            if failed == 1 { "" } else { "s" }
        );
        return Err(Failure::User);
    }
    let model = c.model;
    let mut out = std::io::stdout().lock();
    for a in &model.arrays {
        let ctrl = a.controls.len();
        let _ = writeln!(
            out,
            "{}: {} cells, {} masses, {} control input{}, {} states",
            a.name,
            a.topology.cells(),
            a.topology.masses,
            ctrl,
            if ctrl == 1 { "" } else { "s" },
            a.state_count(&model.cells)
        );
    }
    for s in &model.systems {
        let _ = writeln!(
            out,
            "{}: system, {} nodes, {} element{}, {} states, {} control input{}, {} output{}",
            s.name,
            s.nodes.len(),
            s.elements.len(),
            if s.elements.len() == 1 { "" } else { "s" },
            s.states.len(),
            s.controls.len(),
            if s.controls.len() == 1 { "" } else { "s" },
            s.outputs.len(),
            if s.outputs.len() == 1 { "" } else { "s" }
        );
    }
    if model.arrays.is_empty() && model.systems.is_empty() {
        let _ = writeln!(
            out,
            "{}: {} cell type{}, no arrays",
            file.display(),
            model.cells.len(),
            if model.cells.len() == 1 { "" } else { "s" }
        );
    }
    Ok(())
}

/// The topology of array `name` in `file`, or a message listing the file's arrays.
pub fn array_topology(file: &std::path::Path, name: &str) -> Result<Topology, Failure> {
    let model = compile(file)?;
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
    Ok(a.topology.clone())
}

fn topology(
    fingerprint: Option<String>,
    from: Option<PathBuf>,
    array: Option<String>,
    format: Format,
) -> Outcome {
    let (topo, fp, renumbered): (Topology, Option<Fingerprint>, bool) =
        match (fingerprint, from, array) {
            (Some(text), _, _) => {
                let (sources, r) = cellc::fingerprint_str("<fingerprint>", &text);
                match r {
                    Ok(fp) => (fp.to_topology(), Some(fp), false),
                    Err(d) => {
                        eprint!("{}", sources.render(&d, color()));
                        return Err(Failure::User);
                    }
                }
            }
            (None, Some(file), Some(name)) => {
                let topology = array_topology(&file, &name)?;
                let layered = Fingerprint::from_topology(&topology);
                let renumbered = layered.as_ref().is_some_and(|l| {
                    l.cell_order.iter().enumerate().any(|(i, &c)| i != c)
                        || l.mass_order.iter().enumerate().any(|(i, &m)| i != m)
                });
                (topology, layered.map(|l| l.fingerprint), renumbered)
            }
            _ => {
                eprintln!("error: give a FINGERPRINT, or --from FILE --array NAME");
                return Err(Failure::User);
            }
        };
    let mut out = std::io::stdout().lock();
    match format {
        Format::Json => {
            let v = serde_json::json!({
                "masses": topo.masses,
                "cells": topo.cells(),
                "G": topo.g(),
                "H": topo.h(),
                "fingerprint": fp.as_ref().map(|f| f.to_string()),
            });
            let _ = writeln!(out, "{v}");
        }
        Format::Text => {
            match &fp {
                Some(f) if renumbered => {
                    let _ = writeln!(
                        out,
                        "fingerprint: {f}  (layered after renumbering cells and masses)"
                    );
                }
                Some(f) => {
                    let _ = writeln!(out, "fingerprint: {f}");
                }
                None => {
                    let _ = writeln!(out, "fingerprint: none (not a layered array)");
                }
            }
            let _ = writeln!(out, "masses: {}, cells: {}", topo.masses, topo.cells());
            let _ = writeln!(out);
            let _ = writeln!(
                out,
                "G ({}×{}): G[m][n] = 1 iff mass m is at the left of cell n",
                topo.masses,
                topo.cells()
            );
            print_matrix(&mut out, &topo.g());
            let _ = writeln!(out);
            let _ = writeln!(
                out,
                "H ({}×{}): H[n][m] = 1 iff mass m is at the right of cell n",
                topo.cells(),
                topo.masses
            );
            print_matrix(&mut out, &topo.h());
        }
    }
    Ok(())
}

fn matrices(file: PathBuf, name: String, format: Format) -> Outcome {
    let c = compile_keep(&file)?;
    let ss = stamp(&file, &c, &name)?;
    print_state_space(&ss, ss.to_json(), format);
    Ok(())
}

/// Print a state space as `cellc matrices` does: `json` as given, or the text form.
pub fn print_state_space(ss: &cellc::stamp::StateSpace, json: serde_json::Value, format: Format) {
    let mut out = std::io::stdout().lock();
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

fn print_matrix(out: &mut impl Write, m: &[Vec<u8>]) {
    for row in m {
        let line: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(out, "  {}", line.join(" "));
    }
}
