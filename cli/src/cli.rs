//! The subcommands of `cellc`: their clap definitions and the dispatch to the module of
//! each (one file per subcommand; what they share is in `common`).

use clap::{Parser, Subcommand};

use crate::common::Outcome;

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
    /// The most cells and masses a model may expand to, every macro-cell expanded (default
    /// 1000000, or the environment variable CELLC_MAX_CELLS): a larger model is refused
    /// (E0130) before it is expanded.
    #[arg(long, global = true, value_name = "N")]
    max_cells: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Check a model file and summarise each array.
    #[command(after_help = crate::check::HELP)]
    Check(crate::check::CheckArgs),
    /// Simulate an array or system and write its outputs (CSV) and a plot (SVG).
    #[command(after_help = crate::simulate::HELP)]
    Simulate(crate::simulate::SimulateArgs),
    /// Generate code for an array or system: Rust, C, or an FMI 2.0 source FMU.
    #[command(after_help = crate::emit::HELP)]
    Emit(crate::emit::EmitArgs),
    /// Print the stamped state-space matrices A, B, C, D of an array or system.
    #[command(after_help = crate::matrices::HELP)]
    Matrices(crate::matrices::MatricesArgs),
    /// Show the incidence matrices G and H of a fingerprint or of an array in a file.
    #[command(after_help = crate::topology::HELP)]
    Topology(crate::topology::TopologyArgs),
    /// List every layered topology with N cells (one fingerprint per line), or count them.
    #[command(after_help = crate::explore::ENUMERATE_HELP)]
    Enumerate(crate::explore::EnumerateArgs),
    /// Tell whether two arrays are identical, mirror images of each other, or neither.
    #[command(after_help = crate::explore::SAME_HELP)]
    Same(crate::explore::SameArgs),
    /// Print the mirror image of an array (turned end for end).
    #[command(after_help = crate::explore::MIRROR_HELP)]
    Mirror(crate::explore::MirrorArgs),
    /// How alike two arrays are: the thesis's distance, the common root and the steps to each.
    #[command(after_help = crate::similarity::HELP)]
    Similarity(crate::similarity::SimilarityArgs),
    /// Linearise a model at an operating point: A, B, C, D as `cellc matrices` prints them.
    #[command(after_help = crate::linearize::HELP)]
    Linearize(crate::linearize::LinearizeArgs),
    /// Static, stochastic and robustness properties of an array (thesis ch. 5).
    #[command(after_help = crate::analyze::HELP)]
    Analyze(crate::analyze::AnalyzeArgs),
    /// Draw an array, a system, a fingerprint or a sheet of topologies (SVG).
    #[command(after_help = crate::draw::HELP)]
    Draw(crate::draw::DrawArgs),
    /// Plot a design space written by `enumerate --analyze` (SVG).
    #[command(after_help = crate::plot_design::HELP)]
    PlotDesign(crate::plot_design::PlotDesignArgs),
    /// One self-contained HTML report of a model: drawing, matrices, properties, a step response.
    #[command(after_help = crate::report::HELP)]
    Report(crate::report::ReportArgs),
    /// Morphological computation MC_W and MC_A of trajectories in CSV files.
    #[command(after_help = crate::mc::HELP)]
    Mc(crate::mc::McArgs),
    /// Path lengths and moment arms of a mechanism over a range of one coordinate.
    #[command(after_help = crate::moment_arms::HELP)]
    MomentArms(crate::moment_arms::MomentArmsArgs),
    /// An equilibrium posture: the inputs nearest a desired level that hold it at rest.
    #[command(after_help = crate::trim::HELP)]
    Trim(crate::trim::TrimArgs),
    /// Rewrite model files in the canonical layout (`--check`: list the files that would change).
    #[command(after_help = crate::fmt::HELP)]
    Fmt(crate::fmt::FmtArgs),
    /// A Language Server Protocol server on stdio, for editors (diagnostics, hover, formatting, …).
    #[command(after_help = crate::lsp::HELP)]
    Lsp(crate::lsp::LspArgs),
    /// Explain an error code (what it means, how to fix it, a model that raises it).
    #[command(after_help = crate::explain::HELP)]
    Explain(crate::explain::ExplainArgs),
}

pub fn run(cli: Cli) -> Outcome {
    crate::common::set_max_cells(cli.max_cells)?;
    match cli.command {
        Command::Check(args) => crate::check::run(args),
        Command::Simulate(args) => crate::simulate::run(args),
        Command::Emit(args) => crate::emit::run(args),
        Command::Matrices(args) => crate::matrices::run(args),
        Command::Topology(args) => crate::topology::run(args),
        Command::Enumerate(args) => crate::explore::enumerate(args),
        Command::Same(args) => crate::explore::same(args),
        Command::Mirror(args) => crate::explore::mirror(args),
        Command::Similarity(args) => crate::similarity::run(args),
        Command::Analyze(args) => crate::analyze::run(args),
        Command::Mc(args) => crate::mc::run(args),
        Command::Linearize(args) => crate::linearize::run(args),
        Command::MomentArms(args) => crate::moment_arms::run(args),
        Command::Trim(args) => crate::trim::run(args),
        Command::Draw(args) => crate::draw::run(args),
        Command::PlotDesign(args) => crate::plot_design::run(args),
        Command::Report(args) => crate::report::run(args),
        Command::Explain(args) => crate::explain::run(args),
        Command::Fmt(args) => crate::fmt::run(args),
        Command::Lsp(args) => crate::lsp::run(args),
    }
}
