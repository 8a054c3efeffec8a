//! Long fingerprint masks: checking a model whose mask is far wider than the layer before it
//! (refused at once, one located error, however long the mask), and a valid fingerprint of
//! one wide layer (parsed, turned into G/H, recognised as layered and its class
//! representative picked, as `cellc topology`/`mirror`/`same` do). Time must grow linearly
//! with the text: the summary prints the time per hex digit at each size and their ratio.
//!
//! `cargo bench -p cellc --bench fingerprint` (sizes 2,000 and 20,000 digits; set
//! `CELLARRAY_BENCH_FULL=1` to add 200,000).

use std::time::{Duration, Instant};

use cellc::topology::{canon, Fingerprint};
use criterion::{criterion_group, BenchmarkId, Criterion};

fn sizes() -> Vec<usize> {
    let mut s = vec![2_000, 20_000];
    if std::env::var_os("CELLARRAY_BENCH_FULL").is_some() {
        s.push(200_000);
    }
    s
}

/// A model whose third layer's mask has `digits` hex digits over a one-cell layer.
fn wide_mask_model(digits: usize) -> String {
    format!(
        "cell S {{ param k = 1.0; input theta; force = k*(xR - xL) + theta; }}\n\
         array A {{ cell = S; mass = 1.0; fingerprint = [# | 3 | {} ; 2 | 1 | #]; }}\n",
        "1".repeat(digits)
    )
}

/// Check the model and render its errors (the text a user would see); returns its length.
fn check_wide(text: &str) -> usize {
    let c = cellc::compile_str("wide.cell", text);
    c.sources.render(&c.diagnostics, false).len()
}

/// `[# | F…F ; 4·digits | #]`: parse, G/H, layered recognition, class representative.
fn valid_wide(text: &str) -> usize {
    let (_, r) = cellc::fingerprint_str("<fingerprint>", text);
    let fp = r.expect("a valid fingerprint");
    let t = fp.to_topology();
    let layered = Fingerprint::from_topology(&t).map_or(0, |l| l.cell_order.len());
    let rep = canon::representative(&t).map_or(0, |f| f.cells());
    t.cells() + layered + rep
}

fn valid_text(digits: usize) -> String {
    format!("[# | {} ; {} | #]", "F".repeat(digits), 4 * digits)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fingerprint");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    for n in sizes() {
        let bad = wide_mask_model(n);
        g.bench_with_input(BenchmarkId::new("check-wide-mask", n), &bad, |b, t| {
            b.iter(|| check_wide(t))
        });
        let good = valid_text(n);
        g.bench_with_input(BenchmarkId::new("valid-wide-layer", n), &good, |b, t| {
            b.iter(|| valid_wide(t))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

/// Best of five, for the summary.
fn best(f: impl Fn() -> usize) -> Duration {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    let sizes = sizes();
    for (what, make, run) in [
        (
            "check, wide mask",
            wide_mask_model as fn(usize) -> String,
            check_wide as fn(&str) -> usize,
        ),
        ("valid wide layer", valid_text, valid_wide),
    ] {
        let per_digit: Vec<f64> = sizes
            .iter()
            .map(|&n| {
                let text = make(n);
                best(|| run(&text)).as_secs_f64() * 1e9 / n as f64
            })
            .collect();
        let cells: Vec<String> = sizes
            .iter()
            .zip(&per_digit)
            .map(|(n, t)| format!("{n} digits: {t:.1} ns/digit"))
            .collect();
        println!(
            "{what}: {}; ratio largest/smallest per digit {:.2}",
            cells.join(", "),
            per_digit.last().unwrap_or(&0.0) / per_digit.first().unwrap_or(&1.0)
        );
    }
}
