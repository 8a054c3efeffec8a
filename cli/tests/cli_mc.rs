//! End-to-end tests of `cellc mc` and of `cellc simulate --controls`: the JSON
//! keys and values against exact discrete answers, the text form, pooled files, and bad
//! input (unknown column, malformed CSV with its line number, too few rows) as exit 1 with a
//! clear message, never a panic.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::PathBuf;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text, write};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    cellc_cli::scratch("mc", name)
}

fn json(args: &[&str]) -> serde_json::Value {
    let mut a = vec!["mc"];
    a.extend(args);
    a.extend(["--format", "json"]);
    let o = cellc(&a);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON")
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn fails(args: &[&str], needles: &[&str]) {
    let mut a = vec!["mc"];
    a.extend(args);
    let o = cellc(&a);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(!err.contains("internal error"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

/// `W(t+1) = W(t) xor A(t)` with `A = t mod 2`: every (W, A) pair equally often in each
/// period of four rows, W' determined by both: MC_W = MC_A = 1 bit exactly.
fn xor_csv(rows: usize) -> String {
    let mut s = String::from("t,w,a,noise\n");
    let mut w = 0usize;
    for t in 0..rows {
        let a = t % 2;
        let noise = (t * 7919) % 13;
        s.push_str(&format!("{t},{w},{a},{noise}\n"));
        w ^= a;
    }
    s
}

#[test]
fn binning_json_has_the_keys_and_the_exact_answer() {
    let d = scratch("xor");
    let f = write(&d, "xor.csv", &xor_csv(4001));
    let v = json(&[&f, "--world", "w", "--action", "a", "--bins", "2"]);
    for key in [
        "files",
        "samples",
        "lag",
        "method",
        "bins",
        "k",
        "world",
        "action",
        "world_states",
        "mc_w_bits",
        "mc_w_normalised",
        "mc_a_bits",
        "mc_a_normalised",
        "occupied",
        "samples_per_joint_cell",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["samples"], 4000);
    assert_eq!(v["method"], "binning");
    assert_eq!(num(&v["world_states"]), 2.0);
    assert!((num(&v["mc_w_bits"]) - 1.0).abs() < 1e-3, "{v}");
    assert!((num(&v["mc_a_bits"]) - 1.0).abs() < 1e-3, "{v}");
    assert!(num(&v["mc_a_normalised"]).abs() < 1e-3, "{v}");
    assert_eq!(v["occupied"]["world"], 2);
    assert_eq!(v["occupied"]["action"], 2);
    assert_eq!(v["occupied"]["joint"], 4);
}

#[test]
fn text_form_and_starvation_warning() {
    let d = scratch("text");
    let f = write(&d, "xor.csv", &xor_csv(401));
    let o = cellc(&["mc", &f, "--world", "w", "--action", "a", "--bins", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    for n in [
        "400 samples from 1 file",
        "MC_W = I(W'; W | A) = 1.0000 bits",
        "MC_A = I(W'; A | W) = 1.0000 bits",
        "occupied bins: W 2 of 2, A 2, (W', W, A) 4",
    ] {
        assert!(out.contains(n), "`{n}` not in:\n{out}");
    }
    assert!(!out.contains("starved"), "{out}");
    // 40 samples over 13 noise bins per column: starved
    let f = write(&d, "short.csv", &xor_csv(41));
    let o = cellc(&[
        "mc", &f, "--world", "w,noise", "--action", "a", "--bins", "13",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("starved"), "{}", text(&o.stdout));
}

#[test]
fn a_constant_column_is_named_in_a_warning() {
    let d = scratch("constant");
    let mut csv = String::from("t,w,a,c\n");
    let mut w = 0usize;
    for t in 0..200 {
        csv.push_str(&format!("{t},{w},{},2.5\n", t % 2));
        w ^= t % 2;
    }
    let f = write(&d, "c.csv", &csv);
    let o = cellc(&["mc", &f, "--world", "w", "--action", "c", "--bins", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains(
            "warning: column `c` is constant (2.5) in every file: a constant action says nothing"
        ),
        "{err}"
    );
    // MC_W is then the bound I(W'; W) and MC_A 0
    assert!(
        text(&o.stdout).contains("MC_A = I(W'; A | W) = 0.0000 bits"),
        "{}",
        text(&o.stdout)
    );
    let o = cellc(&["mc", &f, "--world", "c", "--action", "a", "--bins", "2"]);
    assert!(
        text(&o.stderr).contains("a constant world column tells nothing"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn several_files_pool_without_crossing_and_knn_runs() {
    let d = scratch("pool");
    // two runs whose concatenation would add a bogus transition at the seam
    let a = write(&d, "a.csv", &xor_csv(2001));
    let b = write(&d, "b.csv", &xor_csv(2001));
    let v = json(&[&a, &b, "--world", "w", "--action", "a", "--bins", "2"]);
    assert_eq!(v["samples"], 4000);
    assert!((num(&v["mc_w_bits"]) - 1.0).abs() < 1e-3, "{v}");
    let v = json(&[
        &a, "--world", "w", "--action", "a", "--method", "knn", "--k", "3",
    ]);
    assert_eq!(v["method"], "knn");
    assert_eq!(v["k"], 3);
    assert!(v["occupied"].is_null());
    // discrete ties: the kNN estimate (ties counted with ≤) also finds 1 bit each
    assert!((num(&v["mc_w_bits"]) - 1.0).abs() < 0.05, "{v}");
    assert!((num(&v["mc_a_bits"]) - 1.0).abs() < 0.05, "{v}");
}

#[test]
fn lag_picks_the_later_row() {
    // w(t) = a(t - 2): with --lag 2 the action determines W' entirely (MC_A = H(W') = 1 bit
    // given W independent of it), with --lag 1 it says nothing.
    let d = scratch("lag");
    let mut s = String::from("w,a\n");
    let mut hist = vec![0u32, 0];
    let mut z: u64 = 99;
    for _ in 0..4000 {
        z = z
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let a = ((z >> 33) & 1) as u32;
        let w = hist[hist.len() - 2];
        s.push_str(&format!("{w},{a}\n"));
        hist.push(a);
    }
    let f = write(&d, "lag.csv", &s);
    let v2 = json(&[
        &f, "--world", "w", "--action", "a", "--bins", "2", "--lag", "2",
    ]);
    let v1 = json(&[
        &f, "--world", "w", "--action", "a", "--bins", "2", "--lag", "1",
    ]);
    assert!((num(&v2["mc_a_bits"]) - 1.0).abs() < 0.01, "{v2}");
    assert!(num(&v1["mc_a_bits"]) < 0.01, "{v1}");
}

#[test]
fn bad_input_is_a_clear_error() {
    let d = scratch("bad");
    let good = write(&d, "good.csv", &xor_csv(50));
    fails(
        &[&good, "--world", "w", "--action", "speed"],
        &["has no column `speed`", "its columns are: t, w, a, noise"],
    );
    let ragged = write(&d, "ragged.csv", "t,w,a\n0,1,0\n1,0,1\n2,1\n3,0,1\n");
    fails(
        &[&ragged, "--world", "w", "--action", "a"],
        &["ragged.csv", "line 4", "2 fields, but the header has 3"],
    );
    let word = write(&d, "word.csv", "t,w,a\n0,1,0\n1,zero,1\n");
    fails(
        &[&word, "--world", "w", "--action", "a"],
        &[
            "word.csv line 3, column `w`",
            "`zero` is not a finite number",
        ],
    );
    let short = write(&d, "short.csv", "t,w,a\n0,1,0\n1,0,1\n2,1,1\n");
    fails(
        &[&short, "--world", "w", "--action", "a", "--method", "knn"],
        &[
            "too few rows",
            "3 data rows",
            "2 samples",
            "needs at least 5",
        ],
    );
    let empty = write(&d, "empty.csv", "");
    fails(
        &[&empty, "--world", "w", "--action", "a"],
        &["empty.csv is empty"],
    );
    fails(
        &["no/such/file.csv", "--world", "w", "--action", "a"],
        &["cannot read no/such/file.csv"],
    );
    fails(
        &[&good, "--world", "w", "--action", "w"],
        &["in both --world and --action"],
    );
    fails(
        &[&good, "--world", "w", "--action", "a", "--lag", "0"],
        &["--lag must be at least 1"],
    );
    fails(
        &[&good, "--world", "w", "--action", "a", "--bins", "1"],
        &["--bins must be at least 2"],
    );
}

#[test]
fn simulate_writes_every_control_level() {
    let d = scratch("sim");
    let out = d.join("run.csv");
    let out_s = out.display().to_string();
    let o = cellc(&[
        "simulate",
        "examples/mc_load.cell",
        "--model",
        "Rod",
        "--t-end",
        "0.5",
        "--dt",
        "1e-3",
        "--every",
        "10",
        "--all-inputs",
        "broadcast(0.3, 40, 7)",
        "--controls",
        "--out",
        &out_s,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(&out).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column {n} in {header:?}"))
    };
    let (g1, g2, c1, c4, p1) = (
        col("act.g1"),
        col("act.g2"),
        col("cell_input[1]"),
        col("cell_input[4]"),
        col("p[act.g1]"),
    );
    col("x");
    let mut on = 0;
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 51);
    for r in &rows {
        // a group command is 0 or 1 (broadcast v = 1); its cells get gain · command
        assert!(r[g1] == 0.0 || r[g1] == 1.0, "{r:?}");
        assert_eq!(r[c1], 1.0 * r[g1]);
        assert_eq!(r[c4], 2.0 * r[g2]);
        assert_eq!(r[p1], 0.3);
        on += usize::from(r[g1] == 1.0);
    }
    assert!(
        on > 0 && on < rows.len(),
        "the broadcast switches: {on} of {}",
        rows.len()
    );
}

/// Column names that are ambiguous (twice in the header, or given twice) and a range that
/// overflows (every value used to fall into one bin: MC 0 without a word) are errors.
#[test]
fn ambiguous_columns_and_overflowing_ranges_are_errors() {
    let d = scratch("ambiguous");
    let mut dup = String::from("w,a,w\n");
    let mut big = String::from("w,a\n");
    for t in 0..40 {
        dup.push_str(&format!("{},{},{t}\n", t % 3, t % 2));
        let w = if t % 2 == 0 { -1.7e308 } else { 1.7e308 };
        big.push_str(&format!("{w:e},{}\n", t % 3));
    }
    let dup = write(&d, "dup.csv", &dup);
    let big = write(&d, "big.csv", &big);
    fails(
        &[&dup, "--world", "w", "--action", "a"],
        &["dup.csv", "2 columns named `w`", "columns 1 and 3"],
    );
    let ok = write(&d, "ok.csv", &xor_csv(40));
    fails(
        &[&ok, "--world", "w,w", "--action", "a"],
        &["column `w` is given twice in --world"],
    );
    fails(
        &[&ok, "--world", "w", "--action", "a,noise,a"],
        &["column `a` is given twice in --action"],
    );
    for method in ["binning", "knn"] {
        fails(
            &[&big, "--world", "w", "--action", "a", "--method", method],
            &["column `w`", "beyond a 64-bit float", "rescale"],
        );
    }
}
