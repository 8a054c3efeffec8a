//! Topology round trips: fingerprint → G/H → fingerprint over every layered topology of up to
//! 7 cells (generated independently of the library in `compiler/tests/common`, by the rule of
//! thesis §2.4.3 (docs/method.md §5), which also reproduces the thesis's counts), random larger ones, and random
//! renumberings.

mod common;

use cellc::topology::{Fingerprint, FpMass, Topology};
use common::all_fingerprints;
use proptest::prelude::*;

fn parse(text: &str) -> Fingerprint {
    let (sources, r) = cellc::fingerprint_str("fp", text);
    r.unwrap_or_else(|d| panic!("{text} does not parse:\n{}", sources.render(&d, false)))
}

#[test]
fn generation_rule_reproduces_the_thesis_counts() {
    let counts: Vec<usize> = (2..=7).map(|n| all_fingerprints(n).len()).collect();
    assert_eq!(counts, vec![2, 4, 9, 23, 65, 199]);
}

#[test]
fn every_topology_up_to_7_cells_round_trips() {
    let mut seen = std::collections::HashSet::new();
    for n in 1..=7 {
        for text in all_fingerprints(n) {
            let fp = parse(&text);
            assert_eq!(fp.to_string(), text);
            let t = fp.to_topology();
            assert_eq!(t.cells(), n);
            assert!(t.validate().is_empty(), "{text}: {:?}", t.validate());
            let back = Fingerprint::from_topology(&t).expect("layered");
            assert_eq!(back.fingerprint.to_string(), text, "G/H: {:?}", t);
            assert!(back.cell_order.iter().enumerate().all(|(i, &c)| i == c));
            assert!(
                seen.insert((t.left.clone(), t.right.clone(), t.masses)),
                "duplicate {text}"
            );
        }
    }
}

#[test]
fn thesis_eq58() {
    let t = parse("[# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]").to_topology();
    let g = vec![
        vec![1, 1, 0, 0, 0, 0],
        vec![0, 0, 1, 0, 0, 0],
        vec![0, 0, 0, 1, 1, 0],
        vec![0, 0, 0, 0, 0, 1],
        vec![0, 0, 0, 0, 0, 0],
    ];
    let h = vec![
        vec![0, 1, 0, 0, 0],
        vec![0, 1, 0, 0, 0],
        vec![0, 0, 1, 0, 0],
        vec![0, 0, 0, 1, 0],
        vec![0, 0, 0, 1, 0],
        vec![0, 0, 0, 0, 1],
    ];
    assert_eq!(t.g(), g);
    assert_eq!(t.h(), h);
}

/// A random layered fingerprint: layer sizes and random set partitions of each layer's cells.
fn random_fingerprint() -> impl Strategy<Value = Fingerprint> {
    proptest::collection::vec(
        (1usize..5, proptest::collection::vec(0usize..4, 1..12)),
        1..6,
    )
    .prop_map(|spec| {
        let mut layers = vec![vec![FpMass {
            front: None,
            back: Some(spec[0].1.len().min(6)),
        }]];
        let mut prev = spec[0].1.len().min(6);
        for (masses, picks) in spec.iter().skip(1) {
            let k = (*masses).min(prev);
            // assign each previous cell to one of k masses, every mass getting at least one
            let mut blocks: Vec<Vec<usize>> = (0..k).map(|i| vec![i]).collect();
            for c in k..prev {
                blocks[picks[c % picks.len()] % k].push(c);
            }
            let layer: Vec<FpMass> = blocks
                .into_iter()
                .enumerate()
                .map(|(i, b)| FpMass {
                    front: Some(b),
                    back: Some(1 + picks[i % picks.len()] % 3),
                })
                .collect();
            prev = layer.iter().map(|m| m.back.unwrap_or(0)).sum();
            layers.push(layer);
        }
        layers.push(vec![FpMass {
            front: Some((0..prev).collect()),
            back: None,
        }]);
        for m in layers.iter_mut().flatten() {
            if let Some(f) = &mut m.front {
                f.sort_unstable();
            }
        }
        Fingerprint { layers }
    })
}

/// Renumber masses (keeping the ends) and cells with the given permutation seeds.
fn renumber(
    t: &Topology,
    mass_keys: &[u32],
    cell_keys: &[u32],
) -> (Topology, Vec<usize>, Vec<usize>) {
    let m = t.masses;
    let mut inner: Vec<usize> = (1..m - 1).collect();
    inner.sort_by_key(|&i| mass_keys[i % mass_keys.len()].wrapping_mul(i as u32 + 7));
    let mut new_of_mass = vec![0; m];
    new_of_mass[m - 1] = m - 1;
    for (k, &old) in inner.iter().enumerate() {
        new_of_mass[old] = k + 1;
    }
    let mut cells: Vec<usize> = (0..t.cells()).collect();
    cells.sort_by_key(|&i| cell_keys[i % cell_keys.len()].wrapping_mul(i as u32 + 3));
    let r = Topology {
        masses: m,
        left: cells.iter().map(|&c| new_of_mass[t.left[c]]).collect(),
        right: cells.iter().map(|&c| new_of_mass[t.right[c]]).collect(),
    };
    (r, new_of_mass, cells)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_fingerprints_round_trip(fp in random_fingerprint()) {
        let text = fp.to_string();
        let parsed = parse(&text);
        prop_assert_eq!(&parsed, &fp);
        let t = fp.to_topology();
        let back = Fingerprint::from_topology(&t).expect("layered");
        prop_assert_eq!(back.fingerprint.to_string(), text);
    }

    /// A renumbered layered array is still recognised, and the fingerprint found describes
    /// exactly the renumbered array under the reported cell and mass orders.
    #[test]
    fn renumbered_arrays_are_recognised(fp in random_fingerprint(),
                                        mk in proptest::collection::vec(any::<u32>(), 1..8),
                                        ck in proptest::collection::vec(any::<u32>(), 1..8)) {
        let (r, _, _) = renumber(&fp.to_topology(), &mk, &ck);
        let l = Fingerprint::from_topology(&r).expect("still layered");
        let f = l.fingerprint.to_topology();
        prop_assert_eq!(f.masses, r.masses);
        for (i, &c) in l.cell_order.iter().enumerate() {
            prop_assert_eq!(l.mass_order[f.left[i]], r.left[c]);
            prop_assert_eq!(l.mass_order[f.right[i]], r.right[c]);
        }
    }
}

#[test]
fn non_layered_arrays_are_not_fingerprinted() {
    // The README tour's `Explicit` array: cell 3 skips mass 2.
    let t = Topology {
        masses: 3,
        left: vec![0, 1, 0],
        right: vec![1, 2, 2],
    };
    assert!(Fingerprint::from_topology(&t).is_none());
    // A bridge (Wheatstone) is not layered either.
    let t = Topology {
        masses: 4,
        left: vec![0, 1, 0, 2, 1],
        right: vec![1, 3, 2, 3, 2],
    };
    assert!(Fingerprint::from_topology(&t).is_none());
}
