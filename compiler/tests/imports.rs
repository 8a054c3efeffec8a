//! `import "path";`: items of other files, paths relative to the importing file, each file
//! read once (diamonds and cycles are harmless), and every problem located in the right file.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cellc-imports-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(d.join("lib")).unwrap();
    d
}

#[test]
fn imported_cells_are_usable_and_paths_are_relative_to_the_importer() {
    let d = dir("ok");
    std::fs::write(
        d.join("lib/springs.cell"),
        "import \"more.cell\";\ncell Soft { param k = 2.0; input u; force = k*(xR - xL) + u; }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("lib/more.cell"),
        "import \"springs.cell\"; // a cycle: read once\ncell Stiff { param k = 9.0; force = k*(xR - xL); }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("main.cell"),
        "import \"lib/springs.cell\";\nimport \"lib/more.cell\"; // a diamond\n\
         array A { cell = Soft; mass = 1.0; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; cell 2 = Stiff; }\n",
    )
    .unwrap();
    let c = cellc::compile_file(&d.join("main.cell"));
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "A").unwrap();
    // two springs in series with one mass between them
    assert_eq!(ss.states.len(), 2);
    let v = ss.states.iter().position(|s| s.starts_with('v')).unwrap();
    let p = ss.states.iter().position(|s| s.starts_with('p')).unwrap();
    assert_eq!(ss.a.get(v, p), -(2.0 + 9.0));
}

#[test]
fn import_problems_are_located() {
    let d = dir("bad");
    std::fs::write(d.join("lib/broken.cell"), "cell Broken { force = ; }\n").unwrap();
    std::fs::write(d.join("lib/dup.cell"), "cell Twice { force = xR - xL; }\n").unwrap();
    std::fs::write(
        d.join("main.cell"),
        "import \"lib/missing.cell\";\nimport \"lib/broken.cell\";\nimport \"lib/dup.cell\";\n\
         cell Twice { force = 2*(xR - xL); }\n",
    )
    .unwrap();
    let c = cellc::compile_file(&d.join("main.cell"));
    assert!(c.has_errors());
    let text = c.render(false);
    // the missing file: at the import string, line 1
    assert!(text.contains("E0005"), "{text}");
    assert!(text.contains("main.cell:1:8"), "{text}");
    // the syntax error: in the imported file
    assert!(text.contains("broken.cell:1:"), "{text}");
    // the duplicate: both files named
    assert!(
        text.contains("dup.cell") && text.contains("main.cell:4:"),
        "{text}"
    );
}

/// A broken item is reported once, where it is: the items that use it (in the importing
/// file, or later in the same file) do not add "unknown cell type" or a system's
/// unattached nodes on top.
#[test]
fn a_broken_imported_item_is_reported_once_in_its_file() {
    let d = dir("cascade");
    std::fs::write(
        d.join("lib/syntax.cell"),
        "cell Q { force = xR - xL }\ncell Big { param k = 1e999; force = k*(xR - xL); }\n",
    )
    .unwrap();
    std::fs::write(
        d.join("main.cell"),
        "import \"lib/syntax.cell\";\n\
         array A { cell = Q; fingerprint = [# | 1 ; 1 | #]; }\n\
         array B { cell = Big; fingerprint = [# | 1 ; 1 | #]; }\n\
         system S { node a fixed; node b mass 1; element e = Q between a b; }\n\
         cell Local { force = (xR - xL) +; }\n\
         array C { cell = Local; fingerprint = [# | 1 ; 1 | #]; }\n",
    )
    .unwrap();
    let c = cellc::compile_file(&d.join("main.cell"));
    let text = c.render(false);
    let mut codes: Vec<&str> = c.errors().map(|e| e.code).collect();
    codes.sort_unstable();
    // the missing `;`, the local syntax error, the number too large: nothing else
    assert_eq!(codes, ["E0001", "E0001", "E0002"], "{text}");
    assert!(text.contains("syntax.cell:1:26"), "{text}");
    assert!(text.contains("syntax.cell:2:22"), "{text}");
    assert!(text.contains("main.cell:5:"), "{text}");
    assert!(!text.contains("E0204") && !text.contains("E0233"), "{text}");
}

/// A broken item after a brace-less one (`cell X = system S;` shares its chunk): the broken
/// item's users still add nothing.
#[test]
fn a_broken_item_after_a_cell_alias_is_reported_once() {
    let src =
        "system Sys { node a fixed; node b mass 1; element s = Spring(k = 1) between a b; }\n\
               cell S1 { force = xR - xL; }\n\
               cell X = system Sys;\n\
               array A { cell = S1 fingerprint = [# | 1 ; 1 | #]; }\n\
               system U { node a fixed; node b mass 1; element e = A between a b; }\n";
    let c = cellc::compile_str("m.cell", src);
    let text = c.render(false);
    let codes: Vec<&str> = c.errors().map(|e| e.code).collect();
    assert_eq!(codes, ["E0001"], "{text}");
    assert!(text.contains("m.cell:4:"), "{text}");
}
