//! `cellc topology`: the incidence matrices G and H (and the fingerprint, when layered) of a
//! fingerprint or of an array in a file.

use std::io::Write;
use std::path::PathBuf;

use cellc::topology::{Fingerprint, Topology};

use crate::common::{array_topology, color, Failure, Format, Outcome};

pub const HELP: &str = "Examples:\n  cellc topology '[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]'\n  \
                        cellc topology --from examples/thesis6.cell --array Explicit --format json\n\n\
                        G (M×N): G[m][n] = 1 iff mass m is at the left of cell n.\n\
                        H (N×M): H[n][m] = 1 iff mass m is at the right of cell n.";

#[derive(clap::Args)]
pub struct TopologyArgs {
    /// A fingerprint such as `[# | 3 | 1 ; 2 | 1 | #]` (quote it in the shell).
    #[arg(required_unless_present = "from", conflicts_with = "from")]
    pub fingerprint: Option<String>,
    /// Read the array from this `.cell` file instead.
    #[arg(long, requires = "array")]
    pub from: Option<PathBuf>,
    /// The array to show (with `--from`).
    #[arg(long, requires = "from")]
    pub array: Option<String>,
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
}

pub fn run(args: TopologyArgs) -> Outcome {
    let (topo, fp, renumbered): (Topology, Option<Fingerprint>, bool) =
        match (args.fingerprint, args.from, args.array) {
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
    let mut out = crate::stdio::stdout();
    match args.format {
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

fn print_matrix(out: &mut impl Write, m: &[Vec<u8>]) {
    for row in m {
        let line: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(out, "  {}", line.join(" "));
    }
}
