//! The per-topology analysis path of `cellc enumerate --analyze` allocates nothing: one
//! [`analysis::Sweep`] (network, sparse LU and graph buffers) analyses topology after
//! topology — building each topology's static network from the stamped cell, checking it,
//! its MCLU by max-flow, its force function by sparse LU, its properties — and after a
//! warm-up pass no topology allocates. Checked for a forced spring, a damped Hill cell (an
//! internal state per cell) and a macro-cell (internal nodes and several primitive cells).
//!
//! A counting global allocator (testkit/src/alloc.rs) counts the allocations made
//! on the measuring thread while it measures. One test function measures everything, so
//! nothing else runs on its thread meanwhile.

use cellarray::analysis::{Sweep, SweepRow};
use cellc::topology::enumerate::Enumerator;
use cellc::topology::Fingerprint;

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;
use counting_alloc::allocations;
use testkit::alloc as counting_alloc;

fn fingerprints(n: usize) -> Vec<Fingerprint> {
    let mut e = Enumerator::range(n, 0, u128::MAX);
    let mut v = Vec::new();
    while let Some(fp) = e.advance() {
        v.push(fp.clone());
    }
    v
}

fn analyse(sweep: &mut Sweep, fp: &Fingerprint) -> SweepRow {
    let layers = fp
        .layers
        .iter()
        .map(|l| l.iter().map(|m| (m.front.as_deref(), m.back)));
    sweep
        .analyse_layers(layers)
        .expect("every layered topology can be analysed")
}

/// The sweep of the one cell of array `One` in `source`.
fn sweep(source: &str) -> Sweep {
    let c = cellc::compile_str("<test>", source);
    assert!(!c.has_errors(), "{}", c.render(false));
    let m = c.module.unwrap();
    let ss = cellc::stamp::stamp(&m, "One").unwrap();
    Sweep::new(&ss).unwrap()
}

const SPRING: &str = "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
array One { cell = Spring; mass = 1; fingerprint = [# | 1 ; 1 | #]; }";

const HILL: &str = "cell H { param kpe = 20; param kse = 386.52; param kae = 1000; param bde = 500;
    input theta; state w = 0; let ext = xR - xL; force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL); }
array One { cell = H; mass = 0.02; fingerprint = [# | 1 ; 1 | #]; }";

const MACRO: &str = "cell Fs { param k = 6; input theta; force = k*(xR - xL) + theta; }
array Inner { cell = Fs; mass = 0.01; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; group all = [1..2]; }
system Frame { node left port; node right port; node j mass 0.02;
    element arr = Inner between left j; element ks = Spring(k = 4) between j right;
    element kp = Spring(k = 1.5) between left right; }
cell Stage = system Frame;
array One { cell = Stage; mass = 0.05; fingerprint = [# | 1 ; 1 | #]; }";

#[test]
fn the_sweep_path_allocates_nothing_per_topology() {
    counting_alloc::assert_counting();
    // every topology of 1…9 cells (3,239), then all 8,467 of 10
    let mut small: Vec<Fingerprint> = (1..=9).flat_map(fingerprints).collect();
    let ten = fingerprints(10);
    assert_eq!(ten.len(), 8467);
    small.reverse(); // largest first
    let mut report = Vec::new();
    for (name, source) in [
        ("spring", SPRING),
        ("damped Hill", HILL),
        ("macro-cell", MACRO),
    ] {
        let mut s = sweep(source);
        // warm-up: one topology of ten cells, then count over all of them
        let first = analyse(&mut s, &ten[0]);
        let mut sum = 0.0;
        let growth = allocations(|| {
            for fp in &ten {
                sum += analyse(&mut s, fp).max_force;
            }
        });
        // growth of buffers, at most a few times each, never once per topology
        assert!(
            growth < 200,
            "{name}: {growth} allocations in 8,467 topologies"
        );
        // after that pass: not one allocation, over the small and the ten-cell topologies
        let mut rows = Vec::with_capacity(small.len() + ten.len());
        let steady = allocations(|| {
            for fp in small.iter().chain(&ten) {
                rows.push(analyse(&mut s, fp));
            }
        });
        assert_eq!(steady, 0, "{name}: allocations after warm-up");
        assert!(sum.is_finite() && first.max_force > 0.0);
        // and the rows are right: the chain of ten (the first topology) has the forces of
        // one cell, the stiffness of one over ten; rows are the same on a second pass
        let again: Vec<SweepRow> = ten.iter().map(|fp| analyse(&mut s, fp)).collect();
        assert_eq!(&rows[small.len()..], &again[..]);
        report.push((name, growth));
    }
    // the chain of ten spring cells, from the sweep, against the closed form
    let mut s = sweep(SPRING);
    let chain = ten
        .iter()
        .find(|fp| fp.layers.len() == 11)
        .expect("the chain");
    let r = analyse(&mut s, chain);
    assert!((r.stiffness - 0.1).abs() < 1e-12 && (r.max_force - 1.0).abs() < 1e-12);
    assert_eq!((r.mclu, r.masses), (1, 11));
    // the enumerator itself (compiler code, not the analysis) for the record
    let mut e = Enumerator::range(10, 0, u128::MAX);
    let mut count = 0usize;
    let enumerate = allocations(|| {
        while e.advance().is_some() {
            count += 1;
        }
    });
    eprintln!("buffer growth in the first pass: {report:?}; Enumerator::advance over {count} topologies: {enumerate} allocations");
}
