//! `cellc fmt`'s formatter over every model in the repository: the examples, the compiler's,
//! the studio's and the benchmarks' test models, and the diagnostics test files. Each is
//! formatted, formatting again changes nothing, and the formatted text compiles to the same
//! diagnostics and the same stamped equations ([`testkit::format::check`]).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};

use testkit::format::{check, Checked};

fn cell_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("a model folder").flatten() {
        let p = e.path();
        if p.is_dir() {
            cell_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "cell") {
            out.push(p);
        }
    }
}

#[test]
fn every_model_in_the_repository_formats_to_the_same_equations() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in [
        "examples",
        "compiler/tests/models",
        "compiler/tests/diagnostics",
        "studio/tests/models",
    ] {
        cell_files(&root.join(dir), &mut files);
    }
    // the 10,000-cell model stamps slowly without optimisation; its 1,000-cell sibling is
    // written the same way
    files.push(root.join("runtime/benches/models/big1000.cell"));
    files.sort();
    let (mut failures, mut stamped, mut formatted) = (Vec::new(), 0, 0);
    for f in &files {
        let text = std::fs::read_to_string(f).expect("a model file");
        let name = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        match check(&name, &text, f.parent().expect("a folder")) {
            Ok(Checked::Formatted { models, .. }) => {
                formatted += 1;
                stamped += models;
            }
            Ok(Checked::Refused) => {}
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(files.len() >= 25, "{files:?}");
    // only the syntax-error test file is refused, and the examples' models were compared
    assert!(
        formatted >= files.len() - 1,
        "{formatted} of {}",
        files.len()
    );
    assert!(stamped >= 30, "{stamped}");
}

#[test]
fn the_syntax_error_file_is_refused() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let f = root.join("tests/diagnostics/syntax.cell");
    let text = std::fs::read_to_string(&f).expect("the syntax test file");
    assert_eq!(check("syntax.cell", &text, &root), Ok(Checked::Refused));
}
