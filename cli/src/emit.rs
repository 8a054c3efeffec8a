//! `cellc emit`: write a model as Rust, C, or an FMI 2.0 source FMU.

use std::path::{Path, PathBuf};

use cellc::codegen::{self, Options};
use cellc::driver::{self, EmitError, Generated, Input, Target};

use crate::common::{color, Failure, Outcome};

#[derive(Clone, Copy, clap::ValueEnum, PartialEq)]
pub enum TargetArg {
    Rust,
    C,
    Fmu,
}

#[derive(clap::Args)]
pub struct EmitArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to emit.
    #[arg(long)]
    pub model: String,
    #[arg(long, value_enum)]
    pub target: TargetArg,
    /// Rust: the `.rs` file; C: the directory for `<model>.h` and `<model>.c`; FMU: the `.fmu` file.
    #[arg(long)]
    pub out: PathBuf,
    /// Straight-line statements (`inline`), static CSR tables and loops (`csr`), or one loop
    /// per cell variant over index tables (`cells`); `auto` chooses by the model (`cells`
    /// with nonlinear cells, else `inline` while small).
    #[arg(long, default_value = "auto",
          value_parser = clap::builder::PossibleValuesParser::new(codegen::STRATEGY_NAMES))]
    pub strategy: String,
    /// The FMU's internal RK4 step for co-simulation, s.
    #[arg(long, default_value_t = 1e-4)]
    pub cs_step: f64,
}

pub const HELP: &str = "Examples:
  cellc emit examples/thesis6.cell --model Thesis6 --target c --out gen/
  cellc emit examples/thesis6.cell --model Thesis6 --target rust --out src/thesis6.rs
  cellc emit examples/loads.cell --model Bench --target fmu --out Bench.fmu

The C target is C99 and re-entrant (state in a caller-owned struct, no globals, no malloc).
The FMU is an FMI 2.0 source FMU for Model Exchange and Co-Simulation (compile it with
`fmpy compile`); its variables keep the model's names.";

fn write(path: &Path, bytes: &[u8]) -> Outcome {
    crate::output::write_whole(path, bytes, "--out")
}

pub fn run(args: EmitArgs) -> Outcome {
    if !(args.cs_step > 0.0 && args.cs_step.is_finite()) {
        eprintln!(
            "error: --cs-step must be a positive step, not {}",
            args.cs_step
        );
        return Err(Failure::User);
    }
    let opts = Options {
        source: args.file.file_name().map_or_else(
            || args.file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        ),
        strategy: codegen::parse_strategy(&args.strategy).expect("clap checks the name"),
        cs_step: args.cs_step,
    };
    let target = match args.target {
        TargetArg::Rust => Target::Rust {
            runtime: "::cellarray",
        },
        TargetArg::C => Target::C,
        TargetArg::Fmu => Target::Fmu,
    };
    let (c, result) = driver::emit_with(
        Input::File(&args.file),
        &args.model,
        target,
        &opts,
        &crate::common::compile_options(),
    );
    let file = args.file.display();
    let emitted = match result {
        Ok(emitted) => {
            if !c.diagnostics.is_empty() {
                eprint!("{}", c.render_for(&args.model, color()));
            }
            emitted
        }
        Err(e) => {
            if matches!(e, EmitError::Stamp(_)) {
                eprint!("{}", c.warnings_for(&args.model, color()));
            }
            eprint!(
                "{}",
                c.failure_text(&e, &file.to_string(), &args.model, color())
            );
            crate::common::limit_hint(&c);
            return Err(Failure::User);
        }
    };
    let ss = &emitted.state_space;
    match emitted.generated {
        Generated::Rust(text) => write(&args.out, text.as_bytes()),
        Generated::C(files) => {
            if args.out.is_file() {
                eprintln!("error: --out {} is a file; the C target writes a header and a source into a directory", args.out.display());
                return Err(Failure::User);
            }
            crate::output::ensure_dir(&args.out, "--out")?;
            for (name, text) in files {
                write(&args.out.join(name), text.as_bytes())?;
            }
            Ok(())
        }
        Generated::Fmu(bytes) => {
            if ss.inputs.is_empty() || ss.outputs.is_empty() {
                eprintln!(
                    "note: {} has {} inputs and {} outputs; the FMU will expose only its states{}",
                    ss.model,
                    ss.inputs.len(),
                    ss.outputs.len(),
                    if ss.outputs.is_empty() {
                        " (declare outputs with `output … = …;`)"
                    } else {
                        ""
                    }
                );
            }
            write(&args.out, &bytes)
        }
    }
}
