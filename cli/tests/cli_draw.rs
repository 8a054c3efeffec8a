//! End-to-end tests of `cellc draw`, `cellc plot-design`, `cellc enumerate --analyze --plot`
//! and `cellc report`: files are written where asked; unknown models, bad fingerprints,
//! sheets too large and design CSVs without the needed columns are errors (exit 1) that say
//! what is wrong.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, scratch, text, write};

fn ok(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
    text(&o.stderr)
}

fn fails(args: &[&str]) -> String {
    let o = cellc(args);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o.stdout));
    text(&o.stderr)
}

#[test]
fn draw_writes_models_fingerprints_and_sheets() {
    let d = scratch("draw", "ok");
    let out = d.join("t.svg").display().to_string();
    ok(&[
        "draw",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--out",
        &out,
    ]);
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("fingerprint [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]")
    );
    ok(&[
        "draw",
        "examples/loads.cell",
        "--model",
        "Bench",
        "--open",
        "act",
        "--out",
        &out,
    ]);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("array Thesis6: 6 cells"));
    ok(&[
        "draw",
        "--fingerprint",
        "[# | 3 | 1 ; 2 | 1 | #]",
        "--out",
        &out,
    ]);
    assert_eq!(
        std::fs::read_to_string(&out)
            .unwrap()
            .matches("class=\"wire\"")
            .count(),
        3
    );
    ok(&["draw", "--enumerate", "6", "--unique", "--out", &out]);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("49 unique topologies with 6 cells"));
    let list = write(
        &d,
        "list.txt",
        "[# | 3 ; 2 | #]\n\n[# | 1 | 1 ; 1 | 1 | #]\n",
    );
    ok(&["draw", "--list", &list, "--out", &out]);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("2 topologies from"));
}

#[test]
fn draw_errors_say_what_is_wrong() {
    let d = scratch("draw", "bad");
    let out = d.join("t.svg").display().to_string();
    let e = fails(&[
        "draw",
        "examples/thesis6.cell",
        "--model",
        "Nope",
        "--out",
        &out,
    ]);
    assert!(
        e.contains("no array or system named `Nope`") && e.contains("Thesis6"),
        "{e}"
    );
    let e = fails(&[
        "draw",
        "--fingerprint",
        "[# | 3 | 1 ; 2 | 2 | #]",
        "--out",
        &out,
    ]);
    assert!(
        e.contains("E0300") && e.contains("--fingerprint:1:") && e.contains('^'),
        "{e}"
    );
    let e = fails(&["draw", "--enumerate", "9", "--out", &out]);
    assert!(
        e.contains("2283 topologies with 9 cells") && e.contains("--unique"),
        "{e}"
    );
    let e = fails(&[
        "draw",
        "examples/loads.cell",
        "--model",
        "Bench",
        "--open",
        "k1",
        "--out",
        &out,
    ]);
    assert!(e.contains("no array element") && e.contains("act"), "{e}");
    let bad = write(
        &d,
        "bad.cell",
        "array A { cell = Nope; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let e = fails(&["draw", &bad, "--model", "A", "--out", &out]);
    assert!(e.contains("bad.cell:1:") && e.contains("Nope"), "{e}");
    let list = write(&d, "list.txt", "[# | 3 ; 2 | #]\n[# | 3 ; 3 | #]\n");
    let e = fails(&["draw", "--list", &list, "--out", &out]);
    assert!(e.contains("list.txt:2"), "{e}");
    assert!(!std::path::Path::new(&out).exists());
}

#[test]
fn enumerate_plot_and_plot_design_draw_the_design_space() {
    let d = scratch("draw", "design");
    let dir = d.join("plots").display().to_string();
    let o = cellc(&[
        "enumerate",
        "4",
        "--analyze",
        "--where",
        "mclu>=2",
        "--plot",
        &dir,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let kept = text(&o.stdout).lines().count() - 1;
    let svg = std::fs::read_to_string(d.join("plots/force_travel.svg")).unwrap();
    assert!(
        svg.contains(&format!("9 topologies, {kept} kept")),
        "{kept}"
    );
    for s in [
        "Fig. 33 A",
        "Fig. 33 B",
        "Fig. 33 C",
        "Fig. 33 D",
        "Pareto front",
    ] {
        assert!(svg.contains(s), "{s}");
    }
    assert!(d.join("plots/stiffness_travel.svg").exists());
    // the CSV of a run, plotted afterwards
    let o = cellc(&["enumerate", "5", "--analyze"]);
    let csv = write(&d, "five.csv", &text(&o.stdout));
    let dir2 = d.join("p2").display().to_string();
    ok(&["plot-design", &csv, "--plot", &dir2, "--where", "mclu>=2"]);
    let svg = std::fs::read_to_string(d.join("p2/force_travel.svg")).unwrap();
    assert!(
        svg.contains("23 topologies"),
        "all analysed points are in the plot"
    );
    // columns missing
    let bad = write(
        &d,
        "bad.csv",
        "fingerprint,stiffness\n\"[# | 1 ; 1 | #]\",1\n",
    );
    let e = fails(&["plot-design", &bad, "--plot", &dir2]);
    assert!(e.contains("no columns max_force, travel, mclu"), "{e}");
    let e = fails(&["plot-design", "no/such.csv", "--plot", &dir2]);
    assert!(e.contains("cannot read no/such.csv"), "{e}");
}

#[test]
fn report_notes_a_nonlinear_model_and_refuses_unknown_ones() {
    let d = scratch("draw", "report");
    let out = d.join("r.html").display().to_string();
    ok(&[
        "report",
        "examples/stiffening.cell",
        "--model",
        "Stiffening4",
        "--out",
        &out,
    ]);
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(
        html.contains("id=\"no-properties\"") && html.contains("nonlinear"),
        "why absent"
    );
    assert!(html.contains("Linearisation at the initial state"));
    assert!(html.contains("cellc linearize examples/stiffening.cell --model Stiffening4"));
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("src=\"//"));
    let e = fails(&[
        "report",
        "examples/thesis6.cell",
        "--model",
        "Nope",
        "--out",
        &out,
    ]);
    assert!(
        e.contains("no array or system `Nope`") && e.contains("Thesis6"),
        "{e}"
    );
    let e = fails(&[
        "report",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0",
        "--out",
        &out,
    ]);
    assert!(e.contains("--t-end"), "{e}");
}
