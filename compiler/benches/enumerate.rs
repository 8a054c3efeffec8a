//! Topology enumeration: listing every layered fingerprint with N cells (walking
//! the list, and walking it while writing each fingerprint's text form, as
//! `cellc enumerate N` does), the combinatorial count, and one representative per class of
//! identical topologies (`--unique`: a canonical form per fingerprint). The thesis needed
//! 324 s in MATLAB to generate the 8,467 ten-cell topologies; the ratio is printed at the end.
//!
//! `cargo bench -p cellc --bench enumerate`

use std::time::{Duration, Instant};

use cellc::topology::canon;
use cellc::topology::enumerate::{self, Enumerator};
use criterion::{criterion_group, BenchmarkId, Criterion};

/// Walk the list; gives the number of cells seen (so nothing is optimised away).
fn walk(n: usize) -> usize {
    let mut e = Enumerator::new(n);
    let mut cells = 0;
    while let Some(fp) = e.advance() {
        cells += fp.layers.len();
    }
    cells
}

/// Walk the list and write every fingerprint's text, one per line, into a reused buffer.
fn list_text(n: usize) -> usize {
    let mut e = Enumerator::new(n);
    let mut buf = Vec::with_capacity(1 << 16);
    let mut bytes = 0;
    while let Some(fp) = e.advance() {
        enumerate::write_text(fp, &mut buf);
        buf.push(b'\n');
        if buf.len() > 1 << 15 {
            bytes += buf.len();
            buf.clear();
        }
    }
    bytes + buf.len()
}

/// `--unique`: the fingerprints that are their class's representative.
fn unique(n: usize) -> usize {
    let mut e = Enumerator::new(n);
    let mut k = 0;
    while let Some(fp) = e.advance() {
        if canon::representative(&fp.to_topology()).as_ref() == Some(fp) {
            k += 1;
        }
    }
    k
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("enumerate");
    g.sample_size(10);
    for n in [10usize, 11, 12] {
        g.bench_with_input(BenchmarkId::new("walk", n), &n, |b, &n| b.iter(|| walk(n)));
        g.bench_with_input(BenchmarkId::new("list-text", n), &n, |b, &n| {
            b.iter(|| list_text(n))
        });
    }
    g.bench_function("count-30", |b| b.iter(|| enumerate::count(30)));
    for n in [7usize, 8, 9] {
        g.bench_with_input(BenchmarkId::new("unique", n), &n, |b, &n| {
            b.iter(|| unique(n))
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
    let thesis = 324.0;
    let t10 = best(|| list_text(10)).as_secs_f64();
    println!(
        "\nlisting N = 10 ({} fingerprints, text): {:.2} ms; the thesis's MATLAB: {thesis} s \
         -> {:.0}x faster",
        enumerate::count(10),
        t10 * 1e3,
        thesis / t10
    );
    for n in 11..=12 {
        let t = best(|| list_text(n)).as_secs_f64();
        println!(
            "listing N = {n} ({} fingerprints): {:.1} ms, {:.0} ns per fingerprint",
            enumerate::count(n),
            t * 1e3,
            t * 1e9 / enumerate::count(n) as f64
        );
    }
    for n in 7..=9 {
        let t = best(|| unique(n)).as_secs_f64();
        println!(
            "--unique N = {n}: {} classes of {} in {:.1} ms, {:.2} µs per fingerprint",
            unique(n),
            enumerate::count(n),
            t * 1e3,
            t * 1e6 / enumerate::count(n) as f64
        );
    }
}
