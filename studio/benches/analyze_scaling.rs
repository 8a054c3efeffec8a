//! How `cellc analyze` (and `report`, which runs it) scales: the whole analysis of n cells
//! in parallel, each with its own control (the case that was quadratic: every cell was its
//! own class of the break search, and the MCLU took one augmenting path per cell), and of
//! the benchmarks' array (layers of ten in parallel, in series, a control per cell: n/10
//! classes), for n = 1,000, 10,000 and 100,000 (the layers to 10,000); against, in the same
//! run, what any analysis must do once:
//! stamp the array and solve its static force function. Their ratio staying flat over n is
//! the near-linear scaling.
//!
//! `cargo bench -p cellarray-studio --bench analyze_scaling`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

use cellarray::analysis;
use cellarray_studio::studies::analysis::analyze;

/// `n` springs in parallel between the ends, a control each (no groups).
fn parallel(n: usize) -> String {
    let mask = "F".repeat(n / 4);
    format!(
        "cell H {{ param k = 1.0; input u; force = k*(xR - xL) + u; }}\n\
         array Big {{ cell = H; mass = 1.0; fingerprint = [# | {mask} ; {n} | #]; }}\n"
    )
}

fn module(src: &str) -> cellc::ir::Module {
    let c = cellc::compile_str("big.cell", src);
    c.module.expect("compiles")
}

/// Stamp and solve the static force function: the baseline.
fn force_function(m: &cellc::ir::Module) -> f64 {
    let ss = cellc::stamp::stamp(m, "Big").expect("stamps");
    let lay = cellc::transform::layout(m.array("Big").expect("array"));
    let ff = analysis::force_function(&ss, &lay).expect("solves");
    ff.max_force()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("analyze_scaling");
    g.sample_size(10);
    // the layered array's break search tries one cell per layer (a class each), each try
    // a static solve of the rest: n/10 · O(n); 100,000 cells would take minutes a run
    for (shape, source, sizes) in [
        (
            "parallel",
            parallel as fn(usize) -> String,
            &[1_000usize, 10_000, 100_000][..],
        ),
        (
            "layers",
            |n| testkit::bench_model::source(n, ""),
            &[1_000, 3_000, 10_000][..],
        ),
    ] {
        for &n in sizes {
            let m = module(&source(n));
            g.bench_with_input(
                BenchmarkId::new(format!("{shape}/stamp_and_solve"), n),
                &m,
                |b, m| b.iter(|| black_box(force_function(m))),
            );
            g.bench_with_input(
                BenchmarkId::new(format!("{shape}/analyze"), n),
                &m,
                |b, m| {
                    b.iter(|| {
                        let a = analyze(m.clone(), "Big", None).expect("analyses");
                        black_box(a.report.robustness.mclu)
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
