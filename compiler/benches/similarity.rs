//! The exact similarity distance (`cellc::topology::similarity`): two arrays of N cells,
//! their mirror orbits, every root of each (all 2^N cell sets) and the best common one,
//! against the identity/mirror test of A and its mirror image (`canon::same`: three
//! canonical forms; a pair of different sizes would return at once) as the same-run
//! baseline. The pairs are fixed: the fingerprints a third and two thirds of the way down
//! `enumerate N`'s list.
//!
//! `cargo bench -p cellc --bench similarity`

use cellc::topology::enumerate::Enumerator;
use cellc::topology::similarity::{self, Roots};
use cellc::topology::{canon, Topology};
use criterion::{criterion_group, BenchmarkId, Criterion};

/// The topology at position `k` of the list of `n`-cell fingerprints.
fn at(n: usize, k: u128) -> Topology {
    let mut e = Enumerator::range(n, k, k + 1);
    e.advance().expect("a fingerprint").to_topology()
}

fn pair(n: usize) -> (Topology, Topology) {
    let total = cellc::topology::enumerate::count(n);
    (at(n, total / 3), at(n, 2 * total / 3))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("similarity");
    g.sample_size(10);
    for n in [6usize, 8, 10, 12] {
        let (a, b) = pair(n);
        let ma = canon::mirror(&a);
        g.bench_with_input(
            BenchmarkId::new("same A, mirror A (baseline)", n),
            &n,
            |bn, _| bn.iter(|| canon::same(&a, &ma)),
        );
        g.bench_with_input(BenchmarkId::new("distance", n), &n, |bn, _| {
            bn.iter(|| similarity::similarity(&a, &b).map(|s| s.distance))
        });
        let ra = Roots::new(&a).unwrap();
        let rb = Roots::new(&b).unwrap();
        eprintln!(
            "N = {n}: d = {}, orbits of {} and {} arrays",
            similarity::distance_between(&ra, &rb),
            ra.orbit().count(),
            rb.orbit().count()
        );
        g.bench_with_input(BenchmarkId::new("distance, roots known", n), &n, |bn, _| {
            bn.iter(|| similarity::distance_between(&ra, &rb))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
