//! The similarity study (`studies::similarity`), reduced to the 20 classes of 5-cell
//! topologies (the README's run at N = 7 and a sample at N = 10 is the
//! `similarity_study` example): its pairs, distances and differences recomputed here pair
//! by pair through the distance and the fingerprint sweep, and Spearman's ρ by ranks counted
//! (not sorted); pairs at distance 1 (a mirror) share their static properties.

use cellarray_studio::studies::similarity::{study, Arrays};
use cellarray_studio::studies::sweep::{Analyser, SweepCell};
use cellc::topology::{canon, enumerate, similarity};

/// Ranks by counting: 1 + how many are smaller + half of how many others are equal.
fn ranks(x: &[f64]) -> Vec<f64> {
    x.iter()
        .map(|&v| {
            let less = x.iter().filter(|&&w| w < v).count() as f64;
            let equal = x.iter().filter(|&&w| w == v).count() as f64 - 1.0;
            1.0 + less + equal / 2.0
        })
        .collect()
}

fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let cov: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let vx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let vy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    cov / (vx * vy).sqrt()
}

#[test]
fn the_study_at_five_cells_recomputed_pair_by_pair() {
    let s = study(5, Arrays::All).unwrap();
    assert_eq!((s.arrays, s.pairs), (20, 190));
    assert_eq!(s.by_distance.iter().map(|a| a.pairs).sum::<usize>(), 190);
    // the same pairs, by hand: fingerprints (the sweep's layered path) and distances
    let mut an = Analyser::new(&SweepCell::default()).unwrap();
    let mut arrays = Vec::new();
    enumerate::for_each(5, |fp| {
        let t = fp.to_topology();
        if canon::representative(&t).as_ref() == Some(fp) {
            arrays.push((t, an.analyse(fp).unwrap()));
        }
    });
    let (mut d, mut dforce, mut dtravel, mut dstiff, mut dmclu) =
        (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..arrays.len() {
        for j in i + 1..arrays.len() {
            let (a, b) = (&arrays[i], &arrays[j]);
            d.push(similarity::similarity(&a.0, &b.0).unwrap().distance as f64);
            dforce.push((a.1[1] - b.1[1]).abs());
            dtravel.push((a.1[3] - b.1[3]).abs());
            dstiff.push((a.1[0] - b.1[0]).abs());
            dmclu.push((a.1[4] - b.1[4]).abs());
        }
    }
    let rd = ranks(&d);
    for (k, diff) in [dforce, dtravel, dstiff, dmclu].iter().enumerate() {
        let rho = pearson(&rd, &ranks(diff));
        assert!(
            (rho - s.spearman[k]).abs() < 1e-12,
            "{k}: {rho} {}",
            s.spearman[k]
        );
        // the mean difference at each distance
        for at in &s.by_distance {
            let sel: Vec<f64> = (0..d.len())
                .filter(|&i| d[i] as u32 == at.distance)
                .map(|i| diff[i])
                .collect();
            let mean = sel.iter().sum::<f64>() / sel.len() as f64;
            assert!((mean - at.mean_difference[k]).abs() < 1e-12);
        }
    }
    // distance 1 is a mirror: the thesis's static properties are shared
    let one = s.by_distance.iter().find(|a| a.distance == 1).unwrap();
    assert!(
        one.mean_difference[..3].iter().all(|m| *m < 1e-12),
        "{one:?}"
    );
    assert_eq!(&one.equal[..3], &[1.0, 1.0, 1.0]);
    assert!(s.spearman.iter().all(|r| r.is_finite() && *r > 0.0));
}
