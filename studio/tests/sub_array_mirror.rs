//! The thesis (§2.5.2.1): a sub-array mirror with one mass on each side of the sub-array
//! keeps the static properties. Checked on every such sub-array of every topology of 1 to 7
//! cells (one per class of identical ones), with the sweep's forced spring: max force,
//! travel and stiffness unchanged (to 1e-9, relative), against the analysis of the array
//! before the mirror.

use cellarray_studio::studies::sweep::{Analyser, SweepCell};
use cellc::topology::{canon, enumerate, subarray};

#[test]
fn a_sub_array_mirror_keeps_max_force_travel_and_stiffness() {
    let mut an = Analyser::new(&SweepCell::default()).unwrap();
    let (mut arrays, mut mirrors) = (0, 0);
    for n in 1..=7 {
        enumerate::for_each(n, |fp| {
            let t = fp.to_topology();
            if canon::representative(&t).as_ref() != Some(fp) {
                return;
            }
            arrays += 1;
            let before = an
                .analyse_topology(&t)
                .expect("a topology the sweep analyses");
            for s in subarray::sub_arrays(&t) {
                let m = subarray::mirror_sub(&t, &s);
                let after = an
                    .analyse_topology(&m)
                    .expect("the mirrored array analyses");
                // stiffness, max_force, travel (sweep::COLUMNS 0, 1, 3)
                for k in [0, 1, 3] {
                    let (x, y) = (before[k], after[k]);
                    assert!(
                        (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                        "{fp}, cells {:?}: column {k} {x} became {y}",
                        s.cells
                    );
                }
                mirrors += 1;
            }
        });
    }
    assert_eq!(
        arrays,
        1 + 2 + 4 + 9 + 20 + 49 + 118,
        "classes of 1 to 7 cells"
    );
    assert!(mirrors > 1000, "{mirrors} sub-array mirrors");
}
