//! The VS Code extension's TextMate grammar (`editors/vscode/syntaxes/cell.tmLanguage.json`)
//! checked by the engine VS Code uses (`vscode-textmate` with `vscode-oniguruma`, run by
//! `editors/vscode/test/tokenize.js` under Node.js) on every example and test model:
//! keywords, numbers, comments and strings get their scopes; and a grammar without its
//! number rule fails the same check. Without node or the test's node modules (`npm install` in
//! `editors/vscode/test`, which `scripts/test` runs) the test is skipped, loudly, unless
//! `CELLARRAY_REQUIRE_NODE=1` says they must be there.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `node tokenize.js FILES…` (with `grammar` instead of the extension's, if given), or
/// `None` (having said why) when node or the modules are missing.
fn tokenize(files: &[PathBuf], grammar: Option<&Path>) -> Option<Output> {
    let test = root().join("editors/vscode/test");
    let required = std::env::var_os("CELLARRAY_REQUIRE_NODE").is_some_and(|v| v == "1");
    let missing = |why: &str| {
        assert!(!required, "CELLARRAY_REQUIRE_NODE=1 but {why}");
        eprintln!("SKIPPED: {why}: the TextMate grammar is not checked (run `npm install` in editors/vscode/test)");
        None
    };
    if !test.join("node_modules/vscode-textmate").is_dir() {
        return missing("editors/vscode/test/node_modules is not installed");
    }
    let mut cmd = Command::new("node");
    cmd.arg(test.join("tokenize.js")).args(files);
    if let Some(g) = grammar {
        cmd.env("CELL_GRAMMAR", g);
    }
    match cmd.output() {
        Ok(o) => Some(o),
        Err(_) => missing("node is not installed"),
    }
}

fn models() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).expect("a folder").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "cell") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&root().join("examples"), &mut out);
    walk(&root().join("compiler/tests/models"), &mut out);
    out
}

#[test]
fn keywords_numbers_comments_and_strings_get_their_scopes() {
    let Some(o) = tokenize(&models(), None) else {
        return;
    };
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let counts: serde_json::Value = serde_json::from_str(out.trim()).expect("the counts");
    for (what, least) in [
        ("keyword", 500),
        ("number", 500),
        ("comment", 100),
        ("string", 1),
    ] {
        let n = counts[what].as_u64().unwrap_or(0);
        assert!(n >= least, "{n} {what} tokens scoped: {counts}");
    }
}

#[test]
fn a_grammar_without_numbers_fails_the_check() {
    let grammar = root().join("editors/vscode/syntaxes/cell.tmLanguage.json");
    let text = std::fs::read_to_string(&grammar).expect("the grammar");
    let broken = text.replace("{ \"include\": \"#numbers\" },", "");
    assert_ne!(broken, text, "the grammar includes #numbers");
    let path = std::env::temp_dir().join(format!("cell_no_numbers_{}.json", std::process::id()));
    std::fs::write(&path, broken).expect("a scratch grammar");
    let out = tokenize(&[root().join("examples/thesis6.cell")], Some(&path));
    let _ = std::fs::remove_file(&path);
    let Some(o) = out else {
        return;
    };
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a grammar without numbers passed");
    assert!(err.contains("(a number)"), "{err}");
}
