//! The error catalogue (`cellc::diagnostics::catalogue`) against the code: every code
//! literal of the sources is catalogued and every entry is used; every entry's example
//! raises exactly its code (compiled, or stamped for what only stamping finds); the README's
//! table is the catalogue's (`UPDATE_GOLDEN=1 cargo test -p cellc --test catalogue` rewrites
//! it between its markers).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use cellc::diagnostics::catalogue::{self, Entry};
use cellc::diagnostics::Severity;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The source folders whose `.rs` files may raise a code.
const SOURCES: &[&str] = &[
    "compiler/src",
    "studio/src",
    "runtime/src",
    "kernel/src",
    "cli/src",
    "python/src",
    "macros/src",
];

/// The catalogue itself lists every code: it is not a use.
const CATALOGUE_FILE: &str = "compiler/src/diagnostics/catalogue.rs";

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for e in entries {
        let p = e.expect("directory entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every `"E0ddd"` / `"W0ddd"` string literal of `text`.
fn code_literals(text: &str) -> Vec<String> {
    let b = text.as_bytes();
    let mut found = Vec::new();
    for i in 0..b.len().saturating_sub(6) {
        let w = &b[i..i + 7];
        if w[0] == b'"'
            && (w[1] == b'E' || w[1] == b'W')
            && w[2] == b'0'
            && w[3..6].iter().all(u8::is_ascii_digit)
            && w[6] == b'"'
        {
            found.push(text[i + 1..i + 6].to_string());
        }
    }
    found
}

/// Each code used in the sources, with the files that use it.
fn codes_in_sources() -> BTreeMap<String, BTreeSet<String>> {
    let root = root();
    let mut files = Vec::new();
    for dir in SOURCES {
        rust_files(&root.join(dir), &mut files);
    }
    let mut used: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        if rel == CATALOGUE_FILE {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{rel}: {e}"));
        for code in code_literals(&text) {
            used.entry(code).or_default().insert(rel.clone());
        }
    }
    used
}

#[test]
fn every_code_of_the_sources_is_catalogued_and_every_entry_is_used() {
    let used = codes_in_sources();
    assert!(used.len() > 80, "found only {} codes", used.len());
    let missing: Vec<String> = used
        .iter()
        .filter(|(c, _)| catalogue::lookup(c).is_none())
        .map(|(c, files)| format!("{c} (in {})", Vec::from_iter(files.clone()).join(", ")))
        .collect();
    assert!(
        missing.is_empty(),
        "codes not in the catalogue: {missing:?}"
    );
    let unused: Vec<&str> = catalogue::entries()
        .map(|e| e.code)
        .filter(|c| !used.contains_key(*c))
        .collect();
    assert!(
        unused.is_empty(),
        "catalogued but raised nowhere: {unused:?}"
    );
}

#[test]
fn entries_are_well_formed_and_in_order() {
    let all: Vec<&Entry> = catalogue::entries().collect();
    for w in all.windows(2) {
        let key = |e: &Entry| (e.code.starts_with('W'), e.code);
        assert!(key(w[0]) < key(w[1]), "{} before {}", w[0].code, w[1].code);
    }
    for e in &all {
        let c = e.code;
        assert!(
            c.len() == 5 && (c.starts_with('E') || c.starts_with('W')),
            "{c}"
        );
        assert!(
            !e.title.is_empty() && !e.title.contains(['\n', '|']),
            "{c}: title"
        );
        assert!(!e.title.ends_with('.'), "{c}: a title is not a sentence");
        assert!(e.explanation.len() > 40, "{c}: explanation");
        assert!(!e.explanation.contains('\n'), "{c}: one paragraph");
        assert!(
            e.example.is_some() != e.raised_by.is_some(),
            "{c}: an example, or (only without one) what raises the code"
        );
        assert_eq!(catalogue::lookup(c), Some(*e));
        assert_eq!(catalogue::lookup(&c.to_lowercase()), Some(*e));
    }
    let without: Vec<&str> = all
        .iter()
        .filter(|e| e.example.is_none())
        .map(|e| e.code)
        .collect();
    // a file that cannot be read, and what only a later stage finds: a run (E0272) and the
    // static analysis (E0501, E0502)
    assert_eq!(
        without,
        ["E0003", "E0272", "E0501", "E0502"],
        "entries without an example are few"
    );
}

/// The codes `src` raises: those of its diagnostics, or, when it compiles without errors,
/// those of stamping each of its arrays and systems.
fn raised(name: &str, src: &str) -> (Vec<&'static str>, String) {
    let c = cellc::compile_str(name, src);
    let mut shown = c.render(false);
    let mut codes: Vec<&'static str> = c.diagnostics.iter().map(|d| d.code).collect();
    if let Some(m) = c.module.as_ref().filter(|_| !c.has_errors()) {
        let names = m.arrays.iter().map(|a| &a.name);
        for model in names.chain(m.systems.iter().map(|s| &s.name)) {
            if let Err(e) = cellc::stamp::stamp(m, model) {
                match e.diagnostic {
                    Some(d) => {
                        shown.push_str(&c.sources.render(&[*d.clone()], false));
                        codes.push(d.code);
                    }
                    None => shown.push_str(&format!("{model}: not located: {}\n", e.message)),
                }
            }
        }
    }
    (codes, shown)
}

#[test]
fn every_example_raises_exactly_its_code() {
    let mut failures = Vec::new();
    for e in catalogue::entries() {
        let Some(src) = e.example else { continue };
        let (codes, shown) = raised(&format!("{}.cell", e.code), src);
        if codes.is_empty() || codes.iter().any(|c| *c != e.code) {
            failures.push(format!(
                "{}: the example raises {codes:?}\n{src}\n{shown}",
                e.code
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn warnings_are_warnings() {
    for e in catalogue::entries() {
        let Some(src) = e.example else { continue };
        let c = cellc::compile_str("m.cell", src);
        for d in c.diagnostics.iter().filter(|d| d.code == e.code) {
            let want = if e.is_warning() {
                Severity::Warning
            } else {
                Severity::Error
            };
            assert_eq!(d.severity, want, "{}", e.code);
        }
    }
}

/// E0003 has no example (no model text raises it): a missing file and one that is not
/// UTF-8 do.
#[test]
fn e0003_is_raised_by_files_that_cannot_be_read() {
    assert!(catalogue::lookup("E0003").unwrap().example.is_none());
    let c = cellc::compile_file(Path::new("/nonexistent/dir/m.cell"));
    assert_eq!(
        c.diagnostics.iter().map(|d| d.code).collect::<Vec<_>>(),
        ["E0003"]
    );
    let dir = std::env::temp_dir().join(format!("cellc-catalogue-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("latin1.cell");
    std::fs::write(&f, b"cell C { force = 0; } // caf\xe9\n").unwrap();
    let c = cellc::compile_file(&f);
    assert_eq!(
        c.diagnostics.iter().map(|d| d.code).collect::<Vec<_>>(),
        ["E0003"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nearest_suggests_a_code_of_the_same_range() {
    let near = |c: &str| catalogue::nearest(c).map(|e| e.code);
    assert_eq!(near("E0239"), Some("E0238"));
    assert_eq!(near("E250"), Some("E0250"));
    assert_eq!(near("e0405"), Some("E0404"));
    assert_eq!(near("W0204"), Some("W0203"));
    assert_eq!(near("E0999"), None);
    assert_eq!(near("E05"), Some("E0005"));
    assert_eq!(near("hello"), None);
    assert_eq!(near(""), None);
}

// ------------------------------------------------------------------------------------------
// the README's table

const START: &str = "<!-- catalogue:start -->\n";
const END: &str = "<!-- catalogue:end -->";

#[test]
fn the_readme_table_is_the_catalogue() {
    let path = root().join("README.md");
    let readme = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("README.md: {e}"));
    let readme = readme.replace("\r\n", "\n");
    let (Some(a), Some(b)) = (readme.find(START), readme.find(END)) else {
        panic!("README.md has no `{}` … `{END}` block", START.trim_end());
    };
    let (lo, hi) = (a + START.len(), b);
    assert!(lo <= hi, "README.md: the markers are out of order");
    let table = catalogue::markdown_table();
    if testkit::golden::updating() {
        let text = format!("{}{table}{}", &readme[..lo], &readme[hi..]);
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("README.md: {e}"));
        return;
    }
    assert!(
        readme[lo..hi] == table,
        "README.md's table differs from the catalogue (- README, + catalogue):\n{}\n\
         If the catalogue is right, rerun with UPDATE_GOLDEN=1 and review the change (git diff).",
        testkit::golden::diff(&readme[lo..hi], &table)
    );
}
