//! End-to-end tests of `cellc analyze`: the JSON keys and values for the thesis's arrays,
//! the text form, `--pmf`, `--plot`, and bad input.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, text};

fn json(model: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "analyze",
        "examples/analysis.cell",
        "--model",
        model,
        "--format",
        "json",
    ];
    args.extend(extra);
    let o = cellc(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON")
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
}

#[test]
fn json_has_every_documented_key() {
    let v = json("TwoPairs", &["--pmf", "0.5"]);
    for key in [
        "stiffness",
        "max_force",
        "free_displacement",
        "travel",
        "required_actuator_force",
        "required_actuator_displacement",
        "mclu",
        "critical_cell",
        "critical_cell_loss",
        "wfff",
        "sensitivity",
        "broadcast",
        "recruitment",
        "pmf",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    close(num(&v["stiffness"]), 1.0);
    close(num(&v["max_force"]), 2.0);
    close(num(&v["free_displacement"]), 2.0);
    close(num(&v["travel"]), 1.0);
    close(num(&v["required_actuator_force"]), 0.5);
    close(num(&v["required_actuator_displacement"]), 0.5);
    assert_eq!(v["mclu"], 2);
    assert_eq!(v["critical_cell"], 1);
    close(num(&v["critical_cell_loss"]), 1.0 / 3.0);
    let w = v["wfff"].as_array().unwrap();
    assert_eq!(w.len(), 2);
    assert_eq!(w[0]["exact"], true);
    close(num(&w[1]["max_force"]), 0.0);
    close(num(&v["sensitivity"]["theta[3]"]), 0.5);
    let b = v["broadcast"].as_array().unwrap();
    assert_eq!(b.len(), 11);
    for (i, row) in b.iter().enumerate() {
        let p = i as f64 / 10.0;
        close(num(&row["p"]), p);
        close(num(&row["mean"]), 2.0 * p);
        close(num(&row["variance"]), p * (1.0 - p));
        close(num(&row["mean_normalized"]), p);
        close(num(&row["variance_normalized"]), p * (1.0 - p) / 4.0);
    }
    let r = v["recruitment"].as_array().unwrap();
    assert_eq!(r.len(), 5);
    close(num(&r[4]["tension"]), 2.0);
    let pts = v["pmf"]["points"].as_array().unwrap();
    let want = [1.0, 4.0, 6.0, 4.0, 1.0];
    assert_eq!(pts.len(), 5);
    for (k, (p, w)) in pts.iter().zip(want).enumerate() {
        close(num(&p["tension"]), 0.5 * k as f64);
        close(num(&p["probability"]), w / 16.0);
    }
}

#[test]
fn the_fig33_arrays_and_the_example_models() {
    let a = json("FourParallel", &[]);
    let b = json("FourSeries", &[]);
    let d = json("ThreeThenOne", &[]);
    let e = json("TenCells", &[]);
    let vn = |v: &serde_json::Value| num(&v["broadcast"][5]["variance_normalized"]);
    close(vn(&a), 0.0625);
    close(vn(&b), 0.0625);
    assert!(vn(&d) > vn(&a) && vn(&e) < vn(&a));
    assert_eq!(a["mclu"], 4);
    assert_eq!(d["critical_cell"], 4);
    close(num(&d["critical_cell_loss"]), 1.0);
    let s = json("Solenoid18", &[]);
    close(num(&s["max_force"]), 99.9);
    assert_eq!(s["mclu"], 9);
    assert_eq!(s["wfff"].as_array().unwrap().len(), 3);
    let r = json("Recruit14", &[]);
    let t: Vec<f64> = r["recruitment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| num(&x["tension"]))
        .collect();
    assert_eq!(t.len(), 6);
    for k in 1..5 {
        close(t[k + 1] / t[k], 2.0);
    }
}

#[test]
fn text_form_and_plots() {
    let dir = std::env::temp_dir().join(format!("cellc-analyze-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = cellc(&[
        "analyze",
        "examples/analysis.cell",
        "--model",
        "ThreeThenOne",
        "--format",
        "text",
        "--pmf",
        "0.3",
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    for line in [
        "max force            1.500000",
        "MCLU                 1",
        "critical cell        4",
        "pmf at p = 0.3",
    ] {
        assert!(out.contains(line), "no `{line}` in\n{out}");
    }
    for f in ["variance.svg", "pmf.svg", "recruitment.svg"] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.starts_with("<svg") && svg.len() > 1000, "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("cellc-analyze-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.cell");
    std::fs::write(
        &f,
        "cell Pure { input theta; force = theta; }\n\
         array P { cell = Pure; mass = 1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }\n\
         cell N { input theta; force = (xR - xL)^3 + (xR - xL) + theta; }\n\
         array Q { cell = N; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n\
         system S { node a fixed; node b mass 1.0; element e = Q between a b; output x = b.x; }\n",
    )
    .unwrap();
    let f = f.to_str().unwrap();
    for (model, msg) in [
        ("P", "singular: state `p2`"),
        ("Q", "cell 1 of `Q` (`N`) is nonlinear"),
        ("S", "`S` is a system without exactly two `port` nodes"),
        ("Nope", "no array or two-port system named `Nope`"),
    ] {
        let o = cellc(&["analyze", f, "--model", model]);
        assert_eq!(o.status.code(), Some(1), "{model}");
        let err = text(&o.stderr);
        assert!(err.contains(msg), "{model}: {err}");
        assert!(!text(&o.stdout).contains("NaN"));
    }
    let o = cellc(&[
        "analyze",
        "examples/analysis.cell",
        "--model",
        "TwoPairs",
        "--pmf",
        "1.5",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("--pmf"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn macro_cells_and_two_port_systems_match_the_closed_form() {
    // examples/analysis_macro.cell: a stage of stiffness 3·4/7 + 1.5 and isometric force
    // 4/7 per unit activation
    let (ks, fs) = (3.0 * 4.0 / 7.0 + 1.5, 4.0 / 7.0);
    let run = |model: &str| {
        let o = cellc(&["analyze", "examples/analysis_macro.cell", "--model", model]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).expect("JSON")
    };
    // the system itself, its ports the ends, its control by its own name
    let v = run("Frame");
    close(num(&v["stiffness"]), ks);
    close(num(&v["max_force"]), fs);
    close(num(&v["free_displacement"]), fs / ks);
    close(num(&v["sensitivity"]["arr.all"]), fs);
    assert_eq!(v["mclu"], 1);
    // six stages: two layers of three, gain 2
    let v = run("StageGrid");
    close(num(&v["stiffness"]), 3.0 * ks / 2.0);
    close(num(&v["max_force"]), 3.0 * 2.0 * fs);
    close(num(&v["travel"]), 3.0 * 2.0 * fs / (3.0 * ks / 2.0) / 2.0);
    assert_eq!(v["mclu"], 3);
    // one stage lost: a layer of two (stiffness 2ks, force 2·2fs) in series with one of three
    let (k3, f3, k2, f2) = (3.0 * ks, 6.0 * fs, 2.0 * ks, 4.0 * fs);
    let left = (f3 / k3 + f2 / k2) / (1.0 / k3 + 1.0 / k2);
    close(num(&v["wfff"][0]["max_force"]), left);
    close(num(&v["critical_cell_loss"]), 1.0 - left / (6.0 * fs));
    assert_eq!(v["wfff"][0]["exact"], true);
}
