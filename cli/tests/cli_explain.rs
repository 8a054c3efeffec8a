//! `cellc explain`: an entry of the error catalogue, the list of codes, the README's table,
//! and exit 1 with a suggestion for a code that is not in it; the example each entry prints
//! raises its code through `cellc check`.

#[path = "support/cellc_cli.rs"]
mod cellc_cli;

use cellc::diagnostics::catalogue;
use cellc_cli::{cellc, scratch, text, write};

/// `cellc explain ARGS…`: exit code, stdout, stderr.
fn explain(args: &[&str]) -> (i32, String, String) {
    let mut all = vec!["explain"];
    all.extend_from_slice(args);
    let o = cellc(&all);
    (
        o.status.code().unwrap_or(-1),
        text(&o.stdout),
        text(&o.stderr),
    )
}

#[test]
fn an_entry_has_its_title_explanation_and_example() {
    let (code, out, err) = explain(&["E0250"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("error[E0250]: an unknown name in a mechanism\n\n"),
        "{out}"
    );
    assert!(
        out.contains("A joint, point, path, element, energy or output"),
        "{out}"
    );
    assert!(
        out.lines().all(|l| l.chars().count() <= 80),
        "wrapped at 80:\n{out}"
    );
    assert!(
        out.contains("\nA model that raises E0250:\n\n    system S { coord q = 0;"),
        "{out}"
    );
    // lower case is the same code
    assert_eq!(explain(&["e0250"]).1, out);
    let (code, out, _) = explain(&["W0202"]);
    assert_eq!(code, 0);
    assert!(
        out.starts_with("warning[W0202]: cells in no group\n"),
        "{out}"
    );
}

#[test]
fn an_entry_without_an_example_says_what_raises_it() {
    let (code, out, _) = explain(&["E0003"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("No model text raises it: it comes from reading a model file"),
        "{out}"
    );
    assert!(!out.contains("A model that raises"), "{out}");
    assert!(
        out.lines().all(|l| l.chars().count() <= 80),
        "wrapped at 80:\n{out}"
    );
}

#[test]
fn an_unknown_code_is_a_user_error_with_the_nearest_code() {
    let (code, out, err) = explain(&["E0239"]);
    assert_eq!(code, 1);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("error: `E0239` is not an error code of cellc"),
        "{err}"
    );
    assert!(err.contains("help: did you mean E0238 ("), "{err}");
    let (code, _, err) = explain(&["E9999"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("help: `cellc explain --list` lists every code"),
        "{err}"
    );
    // no code at all: clap's usage error
    assert_eq!(explain(&[]).0, 1);
    assert_eq!(explain(&["E0250", "--list"]).0, 1);
}

#[test]
fn the_list_has_every_code_and_the_markdown_is_the_readme_table() {
    let (code, out, _) = explain(&["--list"]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), catalogue::entries().count());
    assert_eq!(lines[0], "E0001  syntax error");
    for (line, e) in lines.iter().zip(catalogue::entries()) {
        assert_eq!(*line, format!("{}  {}", e.code, e.title));
    }
    let (code, out, _) = explain(&["--list", "--markdown"]);
    assert_eq!(code, 0);
    assert_eq!(out, catalogue::markdown_table());
    assert!(out.starts_with("| code | meaning |\n|---|---|\n| E0001 | syntax error |\n"));
}

/// What `cellc check` reports on each example is the example's code (what only stamping
/// finds too: `check` stamps every model).
#[test]
fn every_example_raises_its_code_through_cellc_check() {
    let dir = scratch("explain", "examples");
    let mut failures = Vec::new();
    for e in catalogue::entries() {
        let Some(example) = e.example else { continue };
        let f = write(&dir, &format!("{}.cell", e.code), example);
        let o = cellc(&["check", &f]);
        let err = text(&o.stderr);
        let (kind, exit) = if e.is_warning() {
            ("warning", 0)
        } else {
            ("error", 1)
        };
        let shown = format!("{kind}[{}]", e.code);
        if o.status.code() != Some(exit) || !err.contains(&shown) {
            failures.push(format!("{}: exit {:?}\n{err}", e.code, o.status.code()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
