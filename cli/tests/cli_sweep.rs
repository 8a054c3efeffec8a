//! `cellc enumerate N --analyze`: every topology's static properties, filtered and sorted,
//! checked against closed forms and against `cellc analyze` on the same array.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::process::Output;
#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::cellc;

fn rows(o: &Output) -> Vec<(String, Vec<f64>)> {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("fingerprint,stiffness,max_force,free_displacement,travel,mclu,variance_normalized,masses,layers"));
    lines
        .map(|l| {
            let (fp, rest) = l[1..].split_once("\",").expect("quoted fingerprint");
            (
                fp.to_string(),
                rest.split(',').map(|v| v.parse().unwrap()).collect(),
            )
        })
        .collect()
}

#[test]
fn every_four_cell_topology_with_closed_forms() {
    let r = rows(&cellc(&["enumerate", "4", "--analyze"]));
    assert_eq!(r.len(), 9);
    let get = |fp: &str| {
        r.iter()
            .find(|x| x.0 == fp)
            .unwrap_or_else(|| panic!("{fp} missing"))
            .1
            .clone()
    };
    // four unit springs in parallel: k = 4, F = 4, free contraction 1, MCLU 4, Var/F² = 1/16
    let p = get("[# | F ; 4 | #]");
    assert_eq!((p[0], p[1], p[4]), (4.0, 4.0, 4.0));
    assert!((p[2] - 1.0).abs() < 1e-12 && (p[5] - 0.0625).abs() < 1e-12);
    // four in series: k = 1/4, F = 1, free contraction 4, MCLU 1
    let s = get("[# | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | #]");
    assert!(
        (s[0] - 0.25).abs() < 1e-12
            && (s[1] - 1.0).abs() < 1e-12
            && (s[2] - 4.0).abs() < 1e-12
            && s[4] == 1.0
    );
    // three in parallel then one: the thesis's higher variance (1/12)
    let d = get("[# | 7 | 1 ; 3 | 1 | #]");
    assert!((d[5] - 1.0 / 12.0).abs() < 1e-12, "{d:?}");
}

#[test]
fn filter_sort_json_and_shards() {
    let all = rows(&cellc(&["enumerate", "6", "--analyze"]));
    assert_eq!(all.len(), 65);
    let kept = rows(&cellc(&[
        "enumerate",
        "6",
        "--analyze",
        "--where",
        "mclu>=2",
        "--where",
        "max_force>2",
        "--sort",
        "-stiffness",
    ]));
    assert!(!kept.is_empty() && kept.len() < 65);
    assert!(kept.iter().all(|r| r.1[4] >= 2.0 && r.1[1] > 2.0));
    assert!(
        kept.windows(2).all(|w| w[0].1[0] >= w[1].1[0]),
        "sorted by stiffness, descending"
    );
    let want = all.iter().filter(|r| r.1[4] >= 2.0 && r.1[1] > 2.0).count();
    assert_eq!(kept.len(), want);
    // shards partition the rows, in order
    let mut union = Vec::new();
    for k in 1..=3 {
        union.extend(rows(&cellc(&[
            "enumerate",
            "6",
            "--analyze",
            "--shard",
            &format!("{k}/3"),
        ])));
    }
    assert_eq!(union, all);
    let o = cellc(&["enumerate", "3", "--analyze", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    assert!(v[0]["fingerprint"].is_string() && v[0]["mclu"].is_number());
}

#[test]
fn a_row_equals_cellc_analyze_of_the_same_array() {
    let dir = std::env::temp_dir().join(format!("cellc-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a.cell");
    let fp = "[# | 3 | 1 | 1 ; 2 | 1 | 1 | #]";
    std::fs::write(
        &file,
        format!("cell Spring {{ param k = 2.5; input theta; force = k*(xR - xL) + theta; }}\narray A {{ cell = Spring(k = 2.5); mass = 0.5; fingerprint = {fp}; }}\n"),
    )
    .unwrap();
    let o = cellc(&["analyze", file.to_str().unwrap(), "--model", "A"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = rows(&cellc(&[
        "enumerate",
        "4",
        "--analyze",
        "--cells",
        file.to_str().unwrap(),
        "--cell",
        "Spring(k = 2.5)",
        "--mass",
        "0.5",
    ]));
    let row = &r.iter().find(|x| x.0 == fp).expect("listed").1;
    for (k, key) in [
        (0, "stiffness"),
        (1, "max_force"),
        (2, "free_displacement"),
        (3, "travel"),
        (4, "mclu"),
    ] {
        let want = a[key].as_f64().unwrap();
        assert!(
            (row[k] - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{key}: {} vs {want}",
            row[k]
        );
    }
}

#[test]
fn bad_sweep_arguments() {
    let o = cellc(&["enumerate", "4", "--analyze", "--where", "colour>2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("`colour` is not a property"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = cellc(&["enumerate", "4", "--analyze", "--unique"]);
    assert_eq!(o.status.code(), Some(1));
    let o = cellc(&["enumerate", "4", "--analyze", "--cell", "Nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("unknown cell type `Nope`"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = cellc(&["enumerate", "4", "--cell", "Spring"]);
    assert_eq!(o.status.code(), Some(1), "--cell needs --analyze");
}
