//! `cellc check`: compile a file, stamp every model in it, and summarise each array and
//! system on one line.

use cellc::diagnostics::plural;
use std::io::Write;
use std::path::PathBuf;

use crate::common::{color, compile_with_sources, Failure, Outcome};

pub const HELP: &str = "Example:\n  cellc check examples/thesis6.cell\n\n\
                        Prints one line per array (cells, masses, control inputs, states) and exits 0,\n\
                        or prints every diagnostic on stderr and exits 1.";

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The `.cell` file.
    pub file: PathBuf,
}

pub fn run(args: CheckArgs) -> Outcome {
    let file = args.file;
    let c = compile_with_sources(&file, None)?;
    // what only stamping finds (a `steady` state without a solution, …) is an error too
    let names = c.module.arrays.iter().map(|a| &a.name);
    let names: Vec<String> = names
        .chain(c.module.systems.iter().map(|s| &s.name))
        .cloned()
        .collect();
    // one cause shared by several models (a cell type used by each) is reported once
    let mut seen: Vec<cellc::diagnostics::Diagnostic> = Vec::new();
    let mut failed = 0;
    for name in &names {
        let Err(e) = cellc::stamp::stamp(&c.module, name) else {
            continue;
        };
        failed += 1;
        match e.diagnostic.as_deref() {
            Some(d) if seen.contains(d) => continue,
            Some(d) => eprint!("{}", c.sources.render(std::slice::from_ref(d), color())),
            None => eprintln!("error: {}: model `{name}`: {e}", file.display()),
        }
        seen.extend(e.diagnostic.map(|d| *d));
    }
    if failed > 0 {
        eprintln!(
            "error: {} has {failed} model{} that cannot be stamped",
            file.display(),
            plural(failed)
        );
        return Err(Failure::User);
    }
    let model = c.module;
    let mut out = crate::stdio::stdout();
    for a in &model.arrays {
        let ctrl = a.controls.len();
        let _ = writeln!(
            out,
            "{}: {} cells, {} masses, {} control input{}, {} states",
            a.name,
            a.topology.cells(),
            a.topology.masses,
            ctrl,
            plural(ctrl),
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
            plural(s.elements.len()),
            s.states.len(),
            s.controls.len(),
            plural(s.controls.len()),
            s.outputs.len(),
            plural(s.outputs.len())
        );
    }
    if model.arrays.is_empty() && model.systems.is_empty() {
        let _ = writeln!(
            out,
            "{}: {} cell type{}, no arrays",
            file.display(),
            model.cells.len(),
            plural(model.cells.len())
        );
    }
    Ok(())
}
