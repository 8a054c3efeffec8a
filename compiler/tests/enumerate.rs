//! Topology exploration: the enumerator of every layered fingerprint with N cells
//! (`cellc::topology::enumerate`), the canonical form, identity and mirror images
//! (`cellc::topology::canon`).
//!
//! - Counts: 2…10 by listing, 2…14 by the combinatorial `count` (the table of docs/method.md §5);
//!   listing 11…14 is `#[ignore]`d (seconds in release: `cargo test --release -p cellc --test
//!   enumerate -- --ignored`).
//! - Every listed fingerprint is valid, distinct, and the list equals the independent
//!   generator of `compiler/tests/common` for N ≤ 7 (same order, too); shards partition the list.
//! - The certificate is invariant under random mass and cell renumberings (proptest, layered
//!   and `connect` topologies) and separates exactly what a brute-force isomorphism over all
//!   permutations of the inner masses separates (every pair for N ≤ 6, random multigraphs).
//! - Mirror twice is the identity; an array and its mirror have the same static force but
//!   different end-force dynamics (stamped from `.cell` text).

mod common;

use std::collections::{HashMap, HashSet};

use cellc::topology::canon::{self, Same};
use cellc::topology::enumerate::{self, Enumerator, Shard};
use cellc::topology::{Fingerprint, Topology};
use proptest::prelude::*;

/// Thesis §2.4.3 for 2–10, docs/method.md §5 for all: N = 2 … 14.
const COUNTS: [u128; 13] = [
    2, 4, 9, 23, 65, 199, 653, 2283, 8467, 33180, 136879, 592423, 2681903,
];

fn list(n: usize) -> Vec<Fingerprint> {
    Enumerator::new(n).collect()
}

fn text(fp: &Fingerprint) -> String {
    let mut v = Vec::new();
    enumerate::write_text(fp, &mut v);
    String::from_utf8(v).unwrap()
}

fn parse(text: &str) -> Fingerprint {
    let (sources, r) = cellc::fingerprint_str("fp", text);
    r.unwrap_or_else(|d| panic!("{text} does not parse:\n{}", sources.render(&d, false)))
}

#[test]
fn counts_2_to_10_by_listing() {
    for n in 2..=10 {
        let mut k = 0u128;
        enumerate::for_each(n, |_| k += 1);
        assert_eq!(k, COUNTS[n - 2], "N = {n}");
    }
    assert_eq!(list(1).len(), 1);
    assert_eq!(list(0).len(), 0);
}

#[test]
fn counts_2_to_14_combinatorially_and_30_instantly() {
    for n in 2..=14 {
        assert_eq!(enumerate::count(n), COUNTS[n - 2], "N = {n}");
    }
    let t = std::time::Instant::now();
    assert_eq!(enumerate::count(30), 8_182_772_147_662_505_182);
    assert!(t.elapsed().as_millis() < 100, "{:?}", t.elapsed());
    assert!(enumerate::checked_count(enumerate::MAX_N).is_some());
    assert_eq!(enumerate::checked_count(enumerate::MAX_N + 1), None);
}

/// Seconds in release; run with `cargo test --release -p cellc --test enumerate -- --ignored`.
#[test]
#[ignore]
fn counts_11_to_14_by_listing() {
    for n in 11..=14 {
        let mut k = 0u128;
        enumerate::for_each(n, |_| k += 1);
        assert_eq!(k, COUNTS[n - 2], "N = {n}");
    }
}

#[test]
fn every_listed_fingerprint_is_valid_and_distinct() {
    for n in 1..=9 {
        let mut seen = HashSet::new();
        let mut e = Enumerator::new(n);
        while let Some(fp) = e.advance() {
            let s = text(fp);
            assert_eq!(s, fp.to_string(), "fast text form = Display");
            assert!(seen.insert(s.clone()), "duplicate {s}");
            if n <= 8 {
                assert_eq!(&parse(&s), fp, "{s} parses back");
            }
            let t = fp.to_topology();
            assert_eq!(t.cells(), n);
            assert!(t.validate().is_empty(), "{s}: {:?}", t.validate());
            let back = Fingerprint::from_topology(&t).expect("layered");
            assert_eq!(&back.fingerprint, fp);
        }
        assert_eq!(seen.len() as u128, enumerate::count(n));
    }
}

#[test]
fn the_list_equals_the_independent_generator() {
    for n in 1..=7 {
        let ours: Vec<String> = list(n).iter().map(|f| f.to_string()).collect();
        let theirs = common::all_fingerprints(n);
        assert_eq!(ours, theirs, "N = {n}: same fingerprints in the same order");
    }
}

#[test]
fn shards_partition_the_list() {
    for n in 1..=9 {
        let all: Vec<String> = list(n).iter().map(|f| f.to_string()).collect();
        for of in [1u64, 2, 3, 5, 8, 13, 1000] {
            let mut joined = Vec::new();
            let mut sizes = Vec::new();
            for k in 1..=of {
                let part: Vec<String> = Enumerator::shard(n, Shard::new(k, of).unwrap())
                    .map(|f| f.to_string())
                    .collect();
                sizes.push(part.len());
                joined.extend(part);
            }
            assert_eq!(joined, all, "N = {n}, {of} shards concatenate to the list");
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "balanced: {sizes:?}");
        }
    }
}

#[test]
fn any_range_starts_without_listing_the_prefix() {
    for n in 1..=8 {
        let all = list(n);
        for start in 0..all.len() {
            let got: Vec<Fingerprint> =
                Enumerator::range(n, start as u128, start as u128 + 3).collect();
            let end = (start + 3).min(all.len());
            assert_eq!(got, all[start..end], "N = {n}, from {start}");
        }
    }
    // the last of 14 cells, and a shard deep inside N = 30
    let total = enumerate::count(14);
    let last: Vec<String> = Enumerator::range(14, total - 1, total + 5)
        .map(|f| f.to_string())
        .collect();
    assert_eq!(last, vec!["[# | 3FFF ; 14 | #]"]);
    let shard = Shard::new(123_456_789_012_345_678, 1_000_000_000_000_000_000).unwrap();
    let mut e = Enumerator::shard(30, shard);
    assert!((8..=9).contains(&e.remaining()), "{}", e.remaining());
    let expect = e.remaining();
    let mut k = 0;
    while let Some(fp) = e.advance() {
        assert!(fp.to_topology().validate().is_empty());
        assert_eq!(fp.cells(), 30);
        k += 1;
    }
    assert_eq!(k, expect);
}

/// Brute force: is some permutation of the inner masses (ends fixed) a map from a to b?
fn brute_identical(a: &Topology, b: &Topology) -> bool {
    if a.masses != b.masses || a.cells() != b.cells() {
        return false;
    }
    let m = a.masses;
    let mut target: Vec<(usize, usize)> = b.left.iter().copied().zip(b.right.clone()).collect();
    target.sort_unstable();
    let mut inner: Vec<usize> = (1..m.saturating_sub(1)).collect();
    let mut found = false;
    permutations(&mut inner, 0, &mut |perm| {
        let map = |x: usize| {
            if x == 0 || x == m - 1 {
                x
            } else {
                perm[x - 1]
            }
        };
        let mut e: Vec<(usize, usize)> = (0..a.cells())
            .map(|n| (map(a.left[n]), map(a.right[n])))
            .collect();
        e.sort_unstable();
        if e == target {
            found = true;
        }
        found
    });
    found
}

/// Calls `f` on every permutation of `v` until it returns true.
fn permutations(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize]) -> bool) -> bool {
    if k == v.len() {
        return f(v);
    }
    for i in k..v.len() {
        v.swap(k, i);
        if permutations(v, k + 1, f) {
            v.swap(k, i);
            return true;
        }
        v.swap(k, i);
    }
    false
}

#[test]
fn the_certificate_separates_exactly_what_brute_force_separates() {
    for n in 1..=6 {
        let ts: Vec<Topology> = list(n).iter().map(Fingerprint::to_topology).collect();
        let certs: Vec<_> = ts.iter().map(canon::certificate).collect();
        for i in 0..ts.len() {
            for j in 0..ts.len() {
                let brute = brute_identical(&ts[i], &ts[j]);
                assert_eq!(
                    certs[i] == certs[j],
                    brute,
                    "N = {n}: {} vs {}",
                    list(n)[i],
                    list(n)[j]
                );
                let mirror = brute_identical(&canon::mirror(&ts[i]), &ts[j]);
                let expect = if brute {
                    "identical"
                } else if mirror {
                    "mirror"
                } else {
                    "neither"
                };
                let got = match canon::same(&ts[i], &ts[j]) {
                    Same::Identical(r) => {
                        assert_eq!(r.apply(&ts[i]), ts[j]);
                        "identical"
                    }
                    Same::Mirror(r) => {
                        assert_eq!(r.apply_reversed(&ts[i]), ts[j]);
                        "mirror"
                    }
                    Same::Neither => "neither",
                };
                assert_eq!(got, expect, "N = {n}: pair {i}, {j}");
            }
        }
    }
}

/// A tiny deterministic generator for the loops below.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// A random multigraph on `m` masses with `n` cells, no cell from a mass to itself (not
/// necessarily a valid array: the canonical form must not care).
fn random_connect(rng: &mut Rng, m: usize, n: usize) -> Topology {
    let mut t = Topology {
        masses: m,
        left: Vec::new(),
        right: Vec::new(),
    };
    for _ in 0..n {
        let l = rng.below(m);
        let mut r = rng.below(m - 1);
        if r >= l {
            r += 1;
        }
        t.left.push(l);
        t.right.push(r);
    }
    t
}

#[test]
fn non_layered_multigraphs_against_brute_force() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..400 {
        let m = 2 + rng.below(5);
        let n = 1 + rng.below(8);
        let a = random_connect(&mut rng, m, n);
        // b: a renumbered, a with one cell moved, a's mirror, or unrelated
        let b = match rng.below(4) {
            0 => renumber_with(&a, &mut rng),
            1 => {
                let mut b = renumber_with(&a, &mut rng);
                let c = rng.below(n);
                b.right[c] = (b.right[c] + 1) % m;
                if b.right[c] == b.left[c] {
                    b.right[c] = (b.right[c] + 1) % m;
                }
                b
            }
            2 => renumber_with(&canon::mirror(&a), &mut rng),
            _ => random_connect(&mut rng, m, n),
        };
        for t in [&a, &b] {
            assert_eq!(
                canon::representative(t).is_some(),
                Fingerprint::from_topology(t).is_some(),
                "{t:?}"
            );
        }
        let brute = brute_identical(&a, &b);
        assert_eq!(
            canon::certificate(&a) == canon::certificate(&b),
            brute,
            "{a:?} vs {b:?}"
        );
        match canon::same(&a, &b) {
            Same::Identical(r) => assert_eq!(r.apply(&a), b),
            Same::Mirror(r) => {
                assert!(!brute && brute_identical(&canon::mirror(&a), &b));
                assert_eq!(r.apply_reversed(&a), b);
            }
            Same::Neither => {
                assert!(!brute && !brute_identical(&canon::mirror(&a), &b));
            }
        }
    }
}

/// Renumber the inner masses and the cells at random; the ends stay.
fn renumber_with(t: &Topology, rng: &mut Rng) -> Topology {
    let m = t.masses;
    let mut inner: Vec<usize> = (1..m.saturating_sub(1)).collect();
    for i in (1..inner.len()).rev() {
        inner.swap(i, rng.below(i + 1));
    }
    let mut cells: Vec<usize> = (0..t.cells()).collect();
    for i in (1..cells.len()).rev() {
        cells.swap(i, rng.below(i + 1));
    }
    permute(t, &inner, &cells)
}

/// Inner mass `1 + i` becomes `inner[i]`; cell `c` becomes cell `cells[c]`.
fn permute(t: &Topology, inner: &[usize], cells: &[usize]) -> Topology {
    let m = t.masses;
    let map = |x: usize| {
        if x == 0 || x + 1 == m {
            x
        } else {
            inner[x - 1]
        }
    };
    let mut left = vec![0; t.cells()];
    let mut right = vec![0; t.cells()];
    for c in 0..t.cells() {
        left[cells[c]] = map(t.left[c]);
        right[cells[c]] = map(t.right[c]);
    }
    Topology {
        masses: m,
        left,
        right,
    }
}

/// A random topology: a listed layered one (N ≤ 9) or a `connect` multigraph (up to 12
/// masses, 20 cells), with a seed for its renumbering.
fn any_topology() -> impl Strategy<Value = (Topology, u64)> {
    let layered = (1usize..=9, any::<u64>(), any::<u64>()).prop_map(|(n, i, seed)| {
        let k = i as u128 % enumerate::count(n);
        let fp = Enumerator::range(n, k, k + 1).next().unwrap();
        (fp.to_topology(), seed)
    });
    let connect = (2usize..=12, 1usize..=20, any::<u64>(), any::<u64>())
        .prop_map(|(m, n, s, seed)| (random_connect(&mut Rng(s | 1), m, n), seed));
    prop_oneof![layered, connect]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_certificate_is_invariant_under_renumbering((t, seed) in any_topology()) {
        let r = renumber_with(&t, &mut Rng(seed | 1));
        prop_assert_eq!(canon::certificate(&t), canon::certificate(&r));
        match canon::same(&t, &r) {
            Same::Identical(map) => prop_assert_eq!(map.apply(&t), r),
            other => prop_assert!(false, "{:?}", other),
        }
        // the canonical labelling relabels the array into the certificate's own topology
        let c = canon::canonical(&t);
        let back = canon::Relabelling { masses: c.masses.clone(), cells: c.cells.clone() };
        prop_assert_eq!(back.apply(&t), c.certificate.topology());
        prop_assert_eq!(canon::mirror(&canon::mirror(&t)), t);
    }
}

#[test]
fn mirror_twice_is_the_identity() {
    for n in 1..=8 {
        for fp in list(n) {
            let t = fp.to_topology();
            let m = canon::mirror(&t);
            assert_eq!(canon::mirror(&m), t);
            let mf =
                Fingerprint::from_topology(&m).expect("the mirror of a layered array is layered");
            assert_eq!(mf.fingerprint.cells(), n);
            let back =
                Fingerprint::from_topology(&canon::mirror(&mf.fingerprint.to_topology())).unwrap();
            assert_eq!(
                canon::certificate(&back.fingerprint.to_topology()),
                canon::certificate(&t)
            );
        }
    }
}

#[test]
fn the_thesis_mirror_example() {
    let a = parse("[# | 3 | 1 ; 2 | 1 | #]").to_topology();
    let b = parse("[# | 1 | 3 ; 1 | 2 | #]").to_topology();
    let Same::Mirror(r) = canon::same(&a, &b) else {
        panic!("mirror images")
    };
    assert_eq!(r.masses, vec![2, 1, 0]);
    assert_eq!(r.apply_reversed(&a), b);
    let m = Fingerprint::from_topology(&canon::mirror(&a)).unwrap();
    assert_eq!(m.fingerprint.to_string(), "[# | 1 | 3 ; 1 | 2 | #]");
    // two parallel chains are their own mirror image
    let s = parse("[# | 1, 2 | 3 ; 2 | 1, 1 | #]").to_topology();
    assert!(canon::is_symmetric(&s));
    assert!(matches!(
        canon::same(&s, &canon::mirror(&s)),
        Same::Identical(_)
    ));
}

/// Classes of identical topologies among the listed ones, counted with a hash set of
/// certificates (checked against brute force for N ≤ 6 above).
const CLASSES: [usize; 9] = [1, 2, 4, 9, 20, 49, 118, 302, 783];

#[test]
fn one_representative_per_class() {
    for n in 1..=9 {
        let mut classes: HashMap<canon::Certificate, usize> = HashMap::new();
        let mut reps = 0;
        for fp in list(n) {
            let t = fp.to_topology();
            classes.entry(canon::certificate(&t)).or_insert(0);
            let rep = canon::representative(&t).expect("layered");
            assert_eq!(
                canon::certificate(&rep.to_topology()),
                canon::certificate(&t)
            );
            if rep == fp {
                reps += 1;
                *classes.get_mut(&canon::certificate(&t)).unwrap() += 1;
            }
        }
        assert!(classes.values().all(|&k| k == 1), "N = {n}: one per class");
        assert_eq!(reps, classes.len());
        assert_eq!(reps, CLASSES[n - 1], "N = {n}");
    }
}

const HILL: &str = "
cell DampedHill {
    param kpe = 20.0; param kse = 386.52; param kae = 1000.0; param bde = 500.0;
    input theta; state w = 0.0; let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL);
}
";

/// Dense A, B, C, D of an array of the file.
fn dense(model: &cellc::ir::Module, name: &str) -> [nalgebra::DMatrix<f64>; 4] {
    let ss = cellc::stamp::stamp(model, name).unwrap();
    assert_eq!(ss.inputs, ["zL", "zR", "vL", "vR", "all"]);
    assert_eq!(ss.outputs, ["F_L", "F_R"]);
    [&ss.a, &ss.b, &ss.c, &ss.d].map(|m| {
        let d = m.to_dense();
        nalgebra::DMatrix::from_fn(m.rows, m.cols, |i, j| d[i][j])
    })
}

/// `[# | 3 | 1 ; 2 | 1 | #]` (two cells in parallel, then one) and its mirror image: the same
/// static force, the same eigenvalues (the mirror is the same machine turned end for end),
/// but different forces at the ends in motion — the right end feels one cell in one array
/// and two in the other (thesis §2.5: mirrors are not identical).
#[test]
fn a_mirror_has_the_same_static_force_but_different_dynamics() {
    let a = parse("[# | 3 | 1 ; 2 | 1 | #]");
    let m = Fingerprint::from_topology(&canon::mirror(&a.to_topology()))
        .unwrap()
        .fingerprint;
    let src = format!(
        "{HILL}array A {{ cell = DampedHill; mass = 0.01583; fingerprint = {a}; group all = [1..3]; }}\n\
         array M {{ cell = DampedHill; mass = 0.01583; fingerprint = {m}; group all = [1..3]; }}\n"
    );
    let c = cellc::compile_str("mirror.cell", &src);
    assert!(!c.has_errors(), "{}", c.render(false));
    let model = c.module.unwrap();
    let [aa, ab, ac, ad] = dense(&model, "A");
    let [ma, mb, mc, md] = dense(&model, "M");
    let static_gain = |a: &nalgebra::DMatrix<f64>, b, c: &nalgebra::DMatrix<f64>, d| {
        let x = a.clone().lu().solve(b).expect("A invertible");
        d - c * x
    };
    let ga = static_gain(&aa, &ab, &ac, &ad);
    let gm = static_gain(&ma, &mb, &mc, &md);
    // columns zL, zR and the control group (velocities are zero at rest)
    for col in [0, 1, 4] {
        for row in 0..2 {
            assert!(
                (ga[(row, col)] - gm[(row, col)]).abs() < 1e-9 * ga[(row, col)].abs().max(1.0),
                "static gain ({row}, {col}): {} vs {}",
                ga[(row, col)],
                gm[(row, col)]
            );
        }
    }
    assert!(
        ga[(1, 4)].abs() > 0.1,
        "the group makes a force: {}",
        ga[(1, 4)]
    );
    let eig = |a: &nalgebra::DMatrix<f64>| {
        let mut e: Vec<(f64, f64)> = a
            .complex_eigenvalues()
            .iter()
            .map(|z| (z.re, z.im.abs()))
            .collect();
        e.sort_by(|x, y| x.partial_cmp(y).unwrap());
        e
    };
    for (x, y) in eig(&aa).iter().zip(eig(&ma)) {
        assert!((x.0 - y.0).abs() < 1e-6 * x.0.abs().max(1.0), "{x:?} {y:?}");
        assert!((x.1 - y.1).abs() < 1e-6 * x.1.abs().max(1.0), "{x:?} {y:?}");
    }
    // the force at the right end jumps by −1 N per unit command on each cell it touches
    assert_eq!(ad[(1, 4)], -1.0);
    assert_eq!(md[(1, 4)], -2.0);
    // and the frequency responses from the command to F_R differ (ω = 10⁴ rad/s, above the masses' resonance)
    let response =
        |a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>, c, d: &nalgebra::DMatrix<f64>| {
            let n = a.nrows();
            let w = 1e4;
            // (jωI − A) x = B u, split into real and imaginary parts
            let mut big = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
            big.view_mut((0, 0), (n, n)).copy_from(&(-a));
            big.view_mut((n, n), (n, n)).copy_from(&(-a));
            for i in 0..n {
                big[(i, n + i)] = -w;
                big[(n + i, i)] = w;
            }
            let mut rhs = nalgebra::DVector::<f64>::zeros(2 * n);
            rhs.rows_mut(0, n).copy_from(&b.column(4));
            let x = big.lu().solve(&rhs).unwrap();
            let c: &nalgebra::DMatrix<f64> = c;
            let re = (c.row(1) * x.rows(0, n))[0] + d[(1, 4)];
            let im = (c.row(1) * x.rows(n, n))[0];
            (re, im)
        };
    let (ra, rm) = (response(&aa, &ab, &ac, &ad), response(&ma, &mb, &mc, &md));
    let gap = ((ra.0 - rm.0).powi(2) + (ra.1 - rm.1).powi(2)).sqrt();
    assert!(gap > 0.5, "F_R responses {ra:?} vs {rm:?}");
}
