//! `cellc matrices`: the stamped state-space matrices A, B, C, D of an array or system.

use std::path::PathBuf;

use crate::common::{compile_with_sources, print_state_space, stamp, Format, Outcome};

pub const HELP: &str = "Examples:\n  cellc matrices examples/thesis6.cell --model Thesis6\n  \
                        cellc matrices examples/loads.cell --model Outside --format text\n\n\
                        dX = A X + B U, Y = C X + D U. JSON: {\"model\", \"states\", \"inputs\", \"outputs\",\n\
                        \"A\": {\"shape\": [rows, cols], \"entries\": [[i, j, v], …]}, \"B\", \"C\", \"D\"} with 0-based\n\
                        indices and zeros left out. Nonlinear remainders are not part of these matrices.";

#[derive(clap::Args)]
pub struct MatricesArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to stamp.
    #[arg(long)]
    pub model: String,
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
}

pub fn run(args: MatricesArgs) -> Outcome {
    let c = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &c, &args.model)?;
    print_state_space(&ss, ss.to_json(), args.format);
    Ok(())
}
