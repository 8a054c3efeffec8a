//! End-to-end tests of `cellc enumerate`, `cellc same` and `cellc mirror`: the
//! listing streams fingerprints that `cellc topology` reads back, counts, classes and shards
//! agree, comparisons name identical, mirror and unrelated arrays, and bad arguments exit 1
//! with a clear message.

use std::process::Command;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text};

/// Runs and expects exit 0; gives stdout.
fn ok(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
    text(&o.stdout)
}

/// Runs and expects exit 1 and nothing on stdout; gives stderr.
fn fails(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o.stdout));
    assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o.stdout));
    text(&o.stderr)
}

fn lines(s: &str) -> Vec<&str> {
    s.lines().collect()
}

#[test]
fn enumerate_lists_fingerprints_that_topology_reads_back() {
    let out = ok(&["enumerate", "5"]);
    let all = lines(&out);
    assert_eq!(all.len(), 23);
    assert_eq!(all[0], "[# | 1 | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | 1 | #]");
    assert_eq!(all[22], "[# | 1F ; 5 | #]");
    for fp in &all {
        let t = ok(&["topology", fp, "--format", "json"]);
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert_eq!(v["cells"], 5);
        assert_eq!(v["fingerprint"], *fp, "round trip");
    }
    let mut distinct = all.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 23);
}

#[test]
fn counts_match_the_design_table() {
    for (n, c) in [("2", "2"), ("10", "8467"), ("14", "2681903")] {
        assert_eq!(ok(&["enumerate", n, "--count"]), format!("{c}\n"));
    }
    assert_eq!(lines(&ok(&["enumerate", "9"])).len(), 2283);
    let t = std::time::Instant::now();
    assert_eq!(ok(&["enumerate", "30", "--count"]), "8182772147662505182\n");
    assert!(t.elapsed().as_secs() < 5);
    assert_eq!(
        ok(&["enumerate", "10", "--count", "--shard", "2/4"]),
        "2117\n"
    );
}

#[test]
fn shards_concatenate_to_the_list() {
    let all = ok(&["enumerate", "7"]);
    let mut joined = String::new();
    for k in 1..=3 {
        joined.push_str(&ok(&["enumerate", "7", "--shard", &format!("{k}/3")]));
    }
    assert_eq!(joined, all);
    // more shards than topologies: some are empty, still the whole list once
    let mut joined = String::new();
    for k in 1..=5 {
        joined.push_str(&ok(&["enumerate", "3", "--shard", &format!("{k}/5")]));
    }
    assert_eq!(joined, ok(&["enumerate", "3"]));
}

#[test]
fn unique_keeps_one_per_class_and_counts_them() {
    let o = cellc(&["enumerate", "6", "--unique"]);
    assert_eq!(o.status.code(), Some(0));
    let reps = text(&o.stdout);
    assert_eq!(lines(&reps).len(), 49);
    assert_eq!(
        text(&o.stderr),
        "49 classes of identical topologies among the 65 fingerprints with 6 cells\n"
    );
    assert_eq!(ok(&["enumerate", "9", "--unique", "--count"]), "783\n");
    // representatives are listed fingerprints, and no two are identical
    let all = ok(&["enumerate", "6"]);
    let reps = lines(&reps);
    assert!(reps.iter().all(|r| all.lines().any(|l| l == *r)));
    for (i, a) in reps.iter().enumerate().take(12) {
        for b in &reps[i + 1..] {
            assert_ne!(ok(&["same", a, b]), "identical\n", "{a} {b}");
        }
    }
    // shards of --unique: their union is the whole set of representatives
    let mut joined = String::new();
    for k in 1..=4 {
        let o = cellc(&["enumerate", "6", "--unique", "--shard", &format!("{k}/4")]);
        assert!(text(&o.stderr).contains(&format!("of shard {k}/4")));
        joined.push_str(&text(&o.stdout));
    }
    assert_eq!(lines(&joined), reps);
}

#[test]
fn listing_into_a_closed_pipe_stops_quietly() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_cellc"))
        .args(["enumerate", "14"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 100];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(o.stderr.is_empty(), "{}", text(&o.stderr));
}

#[test]
fn bad_enumerate_arguments_exit_1() {
    assert!(fails(&["enumerate", "0"]).contains("N must be at least 1"));
    assert!(fails(&["enumerate", "51"]).contains("at most 50"));
    assert!(fails(&["enumerate", "five"]).contains("`five` is not a number of cells"));
    assert!(fails(&["enumerate", "5", "--shard", "4/3"]).contains("K runs from 1 to N = 3"));
    assert!(fails(&["enumerate", "5", "--shard", "0/3"]).contains("does not exist"));
    assert!(fails(&["enumerate", "5", "--shard", "1/0"]).contains("at least 1"));
    assert!(fails(&["enumerate", "5", "--shard", "2"]).contains("is not K/N"));
    assert!(fails(&["enumerate"]).contains("<N>"));
}

#[test]
fn same_names_identical_mirror_and_neither() {
    assert_eq!(
        ok(&["same", "[# | 3 | 1 ; 2 | 1 | #]", "[# | 1 | 3 ; 1 | 2 | #]"]),
        "mirror\n"
    );
    assert_eq!(
        ok(&[
            "same",
            "[# | 1, 2 | 7 ; 2 | 2, 1 | #]",
            "[# | 1, 2 | 7 ; 2 | 1, 2 | #]"
        ]),
        "identical\n"
    );
    assert_eq!(
        ok(&[
            "same",
            "[# | 1 | 1 | 3 ; 1 | 1 | 2 | #]",
            "[# | 1 | 3 | 1 ; 1 | 2 | 1 | #]"
        ]),
        "neither\n"
    );
    let e = ok(&[
        "same",
        "[# | 1, 2 | 7 ; 2 | 2, 1 | #]",
        "[# | 1, 2 | 7 ; 2 | 1, 2 | #]",
        "--explain",
    ]);
    assert!(
        e.starts_with("identical\nB is A with its masses and cells renumbered"),
        "{e}"
    );
    assert!(e.contains("masses A→B: 1→1 2→3 3→2 4→4"), "{e}");
    assert!(e.contains("cells  A→B: 1→2 2→1"), "{e}");
    let e = ok(&[
        "same",
        "[# | 3 | 1 ; 2 | 1 | #]",
        "[# | 1 | 3 ; 1 | 2 | #]",
        "--explain",
    ]);
    assert!(e.contains("masses A→B: 1→3 2→2 3→1"), "{e}");
    assert!(e.contains("not identical"), "{e}");
    let e = ok(&[
        "same",
        "[# | 3 | 1 ; 2 | 1 | #]",
        "[# | F ; 4 | #]",
        "--explain",
    ]);
    assert_eq!(e, "neither\nA has 3 cells, B has 4\n");
}

#[test]
fn same_reads_arrays_from_files() {
    // Explicit is written with `connect` and is layered: two cells in parallel, then one
    let e = ok(&[
        "same",
        "--from",
        "examples/tour.cell",
        "--array-a",
        "Explicit",
        "[# | 3 | 1 ; 2 | 1 | #]",
    ]);
    assert_eq!(e, "identical\n");
    // the bridge is not layered, and is its own mirror image
    let e = ok(&[
        "same",
        "--from-a",
        "examples/tour.cell",
        "--array-a",
        "Bridge",
        "--from-b",
        "examples/tour.cell",
        "--array-b",
        "Bridge",
        "--explain",
    ]);
    assert!(e.starts_with("identical\n"), "{e}");
    assert!(e.contains("its own mirror image"), "{e}");
    assert_eq!(
        ok(&[
            "same",
            "[# | 3 | 1 ; 2 | 1 | #]",
            "--from",
            "examples/thesis6.cell",
            "--array-b",
            "Thesis6"
        ]),
        "neither\n"
    );
}

#[test]
fn bad_same_arguments_exit_1() {
    let e = fails(&["same", "[# | 3 | 1 ; 2 | 1 | ]", "[# | 7 ; 3 | #]"]);
    assert!(
        e.contains("error[E0300]: malformed fingerprint: layer 3 is empty"),
        "{e}"
    );
    assert!(e.contains("<A>:1:22"), "{e}");
    assert!(e.contains("^ empty layer"), "{e}");
    assert!(fails(&["same", "[# | 7 ; 3 | #]"]).contains("B is missing"));
    assert!(fails(&["same", "[# | 7 ; 3 | #]", "--array-b", "X"])
        .contains("--from-b FILE or --from FILE"));
    assert!(fails(&[
        "same",
        "--from",
        "examples/tour.cell",
        "--array-a",
        "Nope",
        "[# | 7 ; 3 | #]"
    ])
    .contains("has no array `Nope`"));
    assert!(fails(&["same", "--from", "examples/tour.cell"]).contains("--array-a NAME"));
    assert_eq!(cellc(&["same", "a", "b", "c"]).status.code(), Some(1));
}

#[test]
fn mirror_prints_the_mirror_image() {
    assert_eq!(
        ok(&["mirror", "[# | 3 | 1 ; 2 | 1 | #]"]),
        "[# | 1 | 3 ; 1 | 2 | #]\n"
    );
    let fp = "[# | 1, 6 | 1, 6 | 7 ; 3 | 1, 2 | 2, 1 | #]";
    let m = ok(&["mirror", fp]);
    assert_eq!(m, "[# | 3, 4 | 1, 6 | 7 ; 3 | 1, 2 | 1, 2 | #]\n");
    assert_eq!(ok(&["mirror", m.trim()]), format!("{fp}\n"), "mirror twice");
    assert_eq!(ok(&["same", fp, m.trim()]), "mirror\n");
    let o = cellc(&[
        "mirror",
        "--from",
        "examples/tour.cell",
        "--array",
        "Bridge",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let out = text(&o.stdout);
    assert!(out.starts_with("not layered"), "{out}");
    assert!(out.contains("connect 1: 3 -> 4;"), "{out}");
    assert!(text(&o.stderr).contains("its own mirror image"));
    let e = fails(&["mirror", "[# | 3 | 1 ; 2 | 2 | #]"]);
    assert!(e.contains("error[E0300]"), "{e}");
    assert!(e.contains('^'), "{e}");
    assert_eq!(cellc(&["mirror"]).status.code(), Some(1));
}

#[test]
fn every_command_has_help_with_an_example() {
    for cmd in ["enumerate", "same", "mirror"] {
        let h = ok(&[cmd, "--help"]);
        assert!(h.contains("Example"), "{cmd}: {h}");
        assert!(h.contains(&format!("cellc {cmd} ")), "{cmd}: {h}");
    }
    let h = ok(&["--help"]);
    for cmd in ["enumerate", "same", "mirror"] {
        assert!(h.contains(cmd), "{h}");
    }
}
