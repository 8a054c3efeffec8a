//! Golden tests of the code generators: for small models the generated Rust module, C
//! header and source, and FMU `modelDescription.xml` equal the files checked in under
//! `compiler/tests/golden/codegen/` (compared by `testkit::golden`: a plain run fails on any
//! difference and shows it; `UPDATE_GOLDEN=1 cargo test -p cellc --test codegen_golden`
//! rewrites them).
//!
//! Also: the output is deterministic (compiling, stamping and emitting again, in the same
//! process with fresh hash seeds, gives the same bytes, the zipped FMU included), and the
//! strategies (`Inline`, `Csr`, `Cells`) are all covered for one model.

mod codegen_support;

use std::io::Read;
use std::path::{Path, PathBuf};

use cellc::codegen::{self, Options, Strategy};
use cellc::stamp::StateSpace;
use codegen_support as sup;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/codegen")
}

fn opts(source: &str, strategy: Option<Strategy>) -> Options {
    Options {
        source: source.into(),
        strategy,
        cs_step: 1e-4,
    }
}

/// Every generated text of one model under its golden names `<stem>.rs`, `<stem>.h`,
/// `<stem>.c`, `<stem>.modelDescription.xml`.
fn texts(ss: &StateSpace, o: &Options, stem: &str) -> Vec<(String, String)> {
    let strategy = o.strategy_for(ss);
    let mut v = vec![(format!("{stem}.rs"), codegen::rust::emit(ss, o, strategy))];
    for (file, text) in codegen::c::emit(ss, o, strategy) {
        let ext = file.rsplit('.').next().unwrap();
        v.push((format!("{stem}.{ext}"), text));
    }
    v.push((
        format!("{stem}.modelDescription.xml"),
        codegen::fmu::model_description(ss, o),
    ));
    v
}

fn check(ss: &StateSpace, o: &Options, stem: &str) {
    let problems: Vec<String> = texts(ss, o, stem)
        .iter()
        .filter_map(|(name, text)| testkit::golden::check(&dir().join(name), text).err())
        .collect();
    testkit::golden::assert_all(&problems);
}

#[test]
fn thesis6_linear_inline() {
    let ss = sup::thesis6();
    let o = opts("thesis6.cell", None);
    assert_eq!(o.strategy_for(&ss), Strategy::Inline, "small models inline");
    check(&ss, &o, "thesis6");
}

#[test]
fn thesis6_linear_csr() {
    let ss = sup::thesis6();
    check(
        &ss,
        &opts("thesis6.cell", Some(Strategy::Csr)),
        "thesis6_csr",
    );
}

#[test]
fn thesis6_linear_cells() {
    let ss = sup::thesis6();
    check(
        &ss,
        &opts("thesis6.cell", Some(Strategy::Cells)),
        "thesis6_cells",
    );
}

/// A layered array in `cells`: one row per layer (a run of ten cells), the layer's shared
/// end reads made once and its forces summed in locals.
#[test]
fn layered_cells_in_runs() {
    let ss = sup::stamp_text("<big20>", &sup::big_array_text(2), "Big20");
    let o = opts("big20.cell", None);
    assert_eq!(
        o.strategy_for(&ss),
        Strategy::Inline,
        "small linear models inline"
    );
    check(
        &ss,
        &opts("big20.cell", Some(Strategy::Cells)),
        "big20_cells",
    );
}

#[test]
fn nonlinear_cell_model() {
    // if, abs, max, min, exp, tanh, sqrt, sin(t), integer, fractional and variable powers
    let ss = sup::soft6();
    assert!(!ss.nonlinear.is_empty());
    check(&ss, &opts("codegen_nonlinear.cell", None), "soft6");
}

#[test]
fn nonlinear_bridge_of_the_tour() {
    let ss = sup::bridge();
    assert!(!ss.nonlinear.is_empty());
    check(&ss, &opts("tour.cell", None), "bridge");
}

#[test]
fn delay_lines() {
    let ss = sup::stamp_file("compiler/tests/models/delay.cell", "Delayed");
    assert_eq!(ss.delays, vec![0.02, 0.05]);
    check(&ss, &opts("delay.cell", None), "delayed");
}

#[test]
fn delay_line_with_a_tunable_time() {
    let ss = sup::stamp_file("compiler/tests/models/delay.cell", "DelayedTunable");
    assert_eq!(ss.delays, vec![0.02, 0.05]);
    assert_eq!(
        ss.delay_times.rows,
        vec![0],
        "line 0 follows `d`, line 1 is constant"
    );
    check(&ss, &opts("delay.cell", None), "delayed_tunable");
}

#[test]
fn system_with_outputs() {
    let ss = sup::bench();
    assert_eq!(ss.outputs, ["force", "x"]);
    check(&ss, &opts("loads.cell", None), "bench");
}

/// A mechanism (`testkit::arm`: a two-link arm, elements along a path and on the
/// coordinates): the mechanism's function, the dispatcher's kinematic-node reads and forces,
/// the finish and the outputs it adds.
#[test]
fn mechanism_arm() {
    let ss = testkit::arm::arm();
    assert!(!ss.mechanism.is_empty());
    check(&ss, &opts("arm.cell", None), "arm");
}

/// Compile, stamp and emit every target; `(name, bytes)`.
fn everything(strategy: Option<Strategy>) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (stem, ss) in [
        ("thesis6", sup::thesis6()),
        ("soft6", sup::soft6()),
        ("bench", sup::bench()),
        ("bridge", sup::bridge()),
        ("arm", testkit::arm::arm()),
    ] {
        let o = opts("x.cell", strategy);
        for (name, text) in texts(&ss, &o, stem) {
            out.push((name, text.into_bytes()));
        }
        let s = o.strategy_for(&ss);
        out.push((format!("{stem}.fmu"), codegen::fmu::emit(&ss, &o, s)));
        out.push((
            format!("{stem}.fmu.c"),
            codegen::fmu::source(&ss, &o, s).into_bytes(),
        ));
    }
    out
}

#[test]
fn output_is_deterministic() {
    let strategies = std::iter::once(None).chain(sup::STRATEGIES.map(Some));
    for strategy in strategies {
        let first = everything(strategy);
        for _ in 0..3 {
            let again = everything(strategy);
            for ((name, a), (_, b)) in first.iter().zip(&again) {
                assert!(
                    a == b,
                    "{name} ({strategy:?}) differs between two emits:\n{}",
                    testkit::golden::diff(&String::from_utf8_lossy(a), &String::from_utf8_lossy(b))
                );
            }
        }
    }
}

#[test]
fn fmu_archive_holds_the_description_and_the_source() {
    let ss = sup::bench();
    let o = opts("loads.cell", None);
    let s = o.strategy_for(&ss);
    let bytes = codegen::fmu::emit(&ss, &o, s);
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let names: Vec<String> = zip.file_names().map(str::to_string).collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml",
            "sources/bench.c",
            "documentation/index.html"
        ]
    );
    let mut read = |name: &str| {
        let mut s = String::new();
        zip.by_name(name).unwrap().read_to_string(&mut s).unwrap();
        s
    };
    assert_eq!(
        read("modelDescription.xml"),
        codegen::fmu::model_description(&ss, &o)
    );
    assert_eq!(read("sources/bench.c"), codegen::fmu::source(&ss, &o, s));
}

#[test]
fn strategies_differ_where_they_should() {
    // the CSR form has static tables and loops, the inline form one statement per row
    let ss = sup::thesis6();
    let inline = codegen::c::emit(&ss, &opts("t", Some(Strategy::Inline)), Strategy::Inline);
    let csr = codegen::c::emit(&ss, &opts("t", Some(Strategy::Csr)), Strategy::Csr);
    assert!(!inline[1].1.contains("THESIS6_A_PTR"));
    assert!(csr[1].1.contains("static const int THESIS6_A_PTR[13]"));
    assert!(csr[1].1.contains("static const double THESIS6_A_VAL["));
    // headers (the interface) do not depend on the strategy
    assert_eq!(inline[0], csr[0]);
    // the large array does not inline by itself, and its sources stay small
    let big = sup::big1000();
    let o = opts("big.cell", None);
    assert_ne!(o.strategy_for(&big), Strategy::Inline);
    for s in sup::STRATEGIES {
        let c = codegen::c::emit(&big, &o, s);
        let rs = codegen::rust::emit(&big, &o, s);
        let sizes = (c[1].1.len(), rs.len());
        eprintln!(
            "1,000-cell array, {s:?}: C source {} bytes, Rust {} bytes",
            sizes.0, sizes.1
        );
        if s != Strategy::Inline {
            assert!(sizes.0 < 400_000 && sizes.1 < 1_500_000, "{s:?}: {sizes:?}");
        }
    }
}

/// Tunable params (examples/tunable.cell): params in the instance with setters, remainders
/// that read them, the tunable mass's row scale, and tunable FMU parameters after the
/// outputs.
#[test]
fn tunable_params() {
    let ss = sup::stamp_file(sup::TUNABLE, "Tuned");
    assert_eq!(
        ss.params,
        vec![("k".to_string(), 50.0), ("m".to_string(), 0.02)]
    );
    check(&ss, &opts("tunable.cell", None), "tuned");
    let o = opts("tunable.cell", None);
    let c = cellc::codegen::c::emit(&ss, &o, o.strategy_for(&ss));
    assert!(c[1].1.contains("int tuned_set_param(tuned_model *m"));
    let md = cellc::codegen::fmu::model_description(&ss, &o);
    assert!(md.contains("name=\"k\" valueReference=\"23\""), "{md}");
}
