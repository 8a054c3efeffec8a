//! `cellc similarity`: the thesis's similarity distance of two arrays (§2.5.2), the best
//! common root and the steps from it to each (`cellc::topology::similarity`).

use std::io::Write;

use cellc::topology::similarity::{self, array_text, Route};

use crate::common::{Failure, Format, Outcome};
use crate::explore::{sides, PairArgs};

pub const HELP: &str = "Examples:
  cellc similarity '[# | 3 | 1 ; 2 | 1 | #]' '[# | 1 | 3 ; 1 | 2 | #]'     # 1: mirror images
  cellc similarity '[# | 2 | 1 ; 1 | 2 | #]' '[# | 3 | 1 ; 1 | 3 | #]' --format json
  cellc similarity --from examples/tour.cell --array-a Explicit '[# | 3 | 1 ; 2 | 1 | #]'

The distance is the least number of steps from a common root to A plus to B. A root is a
valid array made of some of an array's cells (its ends need not be the array's); a step adds
a mass, adds a cell between two masses, or mirrors a sub-array with one mass on each side
(`cellc mirror --sub`). Each array's steps are its additions, then its mirrors. Identical
arrays are at 0, mirror images at 1. Exact: every set of cells is tried, so each array has
at most 16 cells. Arrays read from files must be of one and the same cell type.";

#[derive(clap::Args)]
pub struct SimilarityArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
}

pub fn run(args: SimilarityArgs) -> Outcome {
    let ((a, read_a), (b, read_b)) = sides(&args.pair)?;
    let types = |r: &Option<crate::common::ArrayRead>| -> Vec<String> {
        r.as_ref().map(|r| r.cell_types.clone()).unwrap_or_default()
    };
    let (ta, tb) = (types(&read_a), types(&read_b));
    let ta: Vec<&str> = ta.iter().map(String::as_str).collect();
    let tb: Vec<&str> = tb.iter().map(String::as_str).collect();
    if let Err(e) = similarity::same_cell_type(&ta, &tb) {
        eprintln!("error: {e}");
        for (name, r) in [("A", &read_a), ("B", &read_b)] {
            if let Some(r) = r {
                eprintln!("  --> {} ({name})", r.at);
            }
        }
        return Err(Failure::User);
    }
    let s = match similarity::similarity(&a, &b) {
        Ok(s) => s,
        Err((is_a, e)) => {
            eprintln!(
                "error: array {} cannot be compared: {e}",
                if is_a { "A" } else { "B" }
            );
            return Err(Failure::User);
        }
    };
    let mut out = std::io::stdout().lock();
    if args.format == Format::Json {
        let _ = writeln!(out, "{}", s.to_json());
        return Ok(());
    }
    let _ = writeln!(out, "distance: {}", s.distance);
    let _ = writeln!(
        out,
        "root: {} ({} cells, {} masses)",
        array_text(&s.root),
        s.root.cells(),
        s.root.masses
    );
    for (name, t, route) in [("A", &a, &s.a), ("B", &b, &s.b)] {
        print_route(&mut out, name, t, route);
    }
    Ok(())
}

fn print_route(out: &mut impl Write, name: &str, t: &cellc::topology::Topology, r: &Route) {
    let _ = writeln!(
        out,
        "\n{name} = {}: {} step{} from the root",
        array_text(t),
        r.steps.len(),
        if r.steps.len() == 1 { "" } else { "s" }
    );
    let mirrored = r
        .steps
        .iter()
        .any(|s| matches!(s, similarity::Step::Mirror { .. }));
    let _ = writeln!(
        out,
        "  the root is cells {} of {name}{}",
        similarity::one_based(&r.root_cells),
        if mirrored {
            format!(" with its mirrors undone, {}", array_text(&r.grown))
        } else {
            String::new()
        }
    );
    for (i, step) in r.steps.iter().enumerate() {
        let _ = writeln!(out, "  {}. {}", i + 1, step.describe());
    }
}
