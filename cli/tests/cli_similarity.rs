//! End-to-end tests of `cellc similarity` and `cellc mirror --sub`: the distance and the
//! route printed, the JSON, and bad input (a malformed fingerprint, arrays of different cell
//! types, cells that are not a sub-array) exiting 1 with a located message.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, scratch, text};

fn ok(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
    text(&o.stdout)
}

fn fails(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o.stdout));
    assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o.stdout));
    text(&o.stderr)
}

const A: &str = "[# | 3 | 1 ; 2 | 1 | #]";

#[test]
fn identical_is_zero_a_mirror_image_one_and_growth_is_listed() {
    assert!(ok(&["similarity", A, A]).starts_with("distance: 0\n"));
    let out = ok(&["similarity", A, "[# | 1 | 3 ; 1 | 2 | #]"]);
    assert!(out.starts_with("distance: 1\n"), "{out}");
    assert!(
        out.contains("1. mirror cells 1, 2, 3 between masses 1 and 3"),
        "{out}"
    );
    let out = ok(&["similarity", A, "[# | 3 | 1 | 3 ; 2 | 1 | 2 | #]"]);
    assert!(
        out.starts_with("distance: 3\nroot: [# | 3 | 1 ; 2 | 1 | #]"),
        "{out}"
    );
    assert!(
        out.contains("  1. add mass 4\n  2. add cell 4 from mass 3 to mass 4\n"),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "similarity",
        A,
        "[# | 1 ; 1 | #]",
        "--format",
        "json",
    ]))
    .unwrap();
    // the root is one cell: A adds a mass and two cells, B is the root
    assert_eq!(v["distance"], 3);
    assert_eq!(v["root"], "[# | 1 ; 1 | #]");
    assert_eq!(v["a"]["steps"].as_array().unwrap().len(), 3);
    assert_eq!(v["b"]["steps"].as_array().unwrap().len(), 0);
}

#[test]
fn bad_input_is_located() {
    let e = fails(&["similarity", A, "[# | 7 | 1 ; 1 | 1 | #]"]);
    assert!(e.contains("error[E0300]") && e.contains("<B>:1:6"), "{e}");
    let dir = scratch("similarity", "types");
    let file = dir.join("two.cell");
    std::fs::write(
        &file,
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n\
         cell Stiff { param k = 9.0; input theta; force = k*(xR - xL) + theta; }\n\
         array P { cell = Spring; mass = 1.0; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; }\n\
         array Q { cell = Stiff; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let e = fails(&[
        "similarity",
        "--from",
        f,
        "--array-a",
        "P",
        "--array-b",
        "Q",
    ]);
    assert!(
        e.contains("different cell types: A's cells are `Spring`, B's are `Stiff`")
            && e.contains("two.cell:3:7 (A)\n")
            && e.contains("two.cell:4:7 (B)\n"),
        "{e}"
    );
    // a fingerprint side has no cell type: compared with either
    assert!(ok(&["similarity", "--from", f, "--array-a", "P", A]).starts_with("distance: 0"));
    let _ = std::fs::remove_dir_all(&dir);
    let e = fails(&["mirror", "[# | 3 | 1 | 3 ; 2 | 1 | 2 | #]", "--sub", "3,4"]);
    assert!(
        e.contains("error: --sub: cells 3, 4 are not a sub-array: mass 3 is inside the set")
            && e.contains("\n  3,4\n  ^\n"),
        "{e}"
    );
    let e = fails(&["mirror", A, "--sub", "1,x"]);
    assert!(
        e.contains("`x` is not a cell number") && e.contains("\n  1,x\n    ^\n"),
        "{e}"
    );
    let e = fails(&["mirror", A, "--sub", "2..4"]);
    assert!(
        e.contains("there is no cell 4: the array has cells 1 to 3"),
        "{e}"
    );
}

#[test]
fn mirror_sub_turns_a_block_end_for_end_and_back() {
    let fp = "[# | 3 | 1 | 3 ; 2 | 1 | 2 | #]";
    let once = ok(&["mirror", fp, "--sub", "1..3"]);
    assert_eq!(once, "[# | 1 | 3 | 3 ; 1 | 2 | 2 | #]\n");
    assert_eq!(ok(&["mirror", once.trim(), "--sub", "1..3"]).trim(), fp);
    // the whole array: the same as `cellc mirror`
    assert_eq!(ok(&["mirror", fp, "--sub", "1..5"]), ok(&["mirror", fp]));
}

/// The distance of `similarity A B`, read from its first line.
fn distance(a: &str, b: &str) -> u32 {
    let out = ok(&["similarity", a, b]);
    out.lines()
        .next()
        .unwrap()
        .trim_start_matches("distance: ")
        .parse()
        .unwrap()
}

#[test]
fn enumerate_near_within_lists_what_similarity_measures() {
    let near: Vec<String> = ok(&["enumerate", "4", "--near", A, "--within", "2"])
        .lines()
        .map(str::to_string)
        .collect();
    let all = ok(&["enumerate", "4"]);
    let expected: Vec<String> = all
        .lines()
        .filter(|fp| distance(A, fp) <= 2)
        .map(str::to_string)
        .collect();
    assert_eq!(near, expected);
    assert_eq!(
        ok(&["enumerate", "4", "--near", A, "--within", "2", "--count"]),
        format!("{}\n", near.len())
    );
    assert!(!near.is_empty() && near.len() < all.lines().count());
    // the --analyze table's distance column is the same distance
    let csv = ok(&["enumerate", "4", "--analyze", "--near", A]);
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().ends_with(",layers,distance"));
    for line in lines {
        let (fp, rest) = line[1..].split_once("\",").unwrap();
        let d: f64 = rest.rsplit(',').next().unwrap().parse().unwrap();
        assert_eq!(d as u32, distance(A, fp), "{fp}");
    }
    let e = fails(&["enumerate", "4", "--near", A]);
    assert!(e.contains("add --within D"), "{e}");
    let e = fails(&["enumerate", "4", "--analyze", "--where", "distance<2"]);
    assert!(e.contains("needs --near A"), "{e}");
    let e = fails(&[
        "enumerate",
        "4",
        "--near",
        "[# | 3 ; 1 | #]",
        "--within",
        "1",
    ]);
    assert!(e.contains("error[E0300]") && e.contains("<--near>"), "{e}");
}
