//! The thesis's open question (§2.5): does topological similarity show similarity of the
//! properties? For pairs of topologies of N cells (one per class of identical ones: every
//! pair, or every pair of a seeded sample), the similarity distance
//! (`cellc::topology::similarity`) against the absolute differences of the static properties
//! the sweep computes (max force, travel, stiffness, MCLU; forced unit springs), summarised
//! per distance and by Spearman's rank correlation per property.

use cellc::topology::similarity::{self, Roots};
use cellc::topology::{canon, enumerate, Topology};

use super::sweep::{Analyser, SweepCell, SweepError};

/// The properties compared, in [`Study`] column order.
pub const PROPERTIES: [&str; 4] = ["max_force", "travel", "stiffness", "mclu"];
/// Their columns in a sweep row (`sweep::COLUMNS`).
const SWEEP_COLUMN: [usize; 4] = [1, 3, 0, 4];

/// The pairs at one distance.
#[derive(Clone, Debug, PartialEq)]
pub struct AtDistance {
    pub distance: u32,
    pub pairs: usize,
    /// The mean absolute difference of each property over these pairs.
    pub mean_difference: [f64; 4],
    /// The share of these pairs whose property values are equal (to 1e-9, relative).
    pub equal: [f64; 4],
}

/// What one run found.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    pub cells: usize,
    /// The arrays compared (classes of identical topologies, or a sample of them).
    pub arrays: usize,
    pub pairs: usize,
    pub by_distance: Vec<AtDistance>,
    /// Spearman's rank correlation of the distance with each property's difference.
    pub spearman: [f64; 4],
    /// Each property's mean over the arrays (to read the differences against).
    pub mean_value: [f64; 4],
}

/// How many arrays of a run and which: all classes, or a seeded sample of them.
#[derive(Clone, Copy, Debug)]
pub enum Arrays {
    All,
    Sample { arrays: usize, seed: u64 },
}

/// One topology per class of identical ones with `n` cells, in list order.
fn classes(n: usize) -> Vec<Topology> {
    let mut out = Vec::new();
    enumerate::for_each(n, |fp| {
        let t = fp.to_topology();
        if canon::representative(&t).as_ref() == Some(fp) {
            out.push(t);
        }
    });
    out
}

/// A seeded shuffle's first `k` (splitmix64 and Fisher–Yates), in list order again.
fn sample<T>(mut v: Vec<T>, k: usize, seed: u64) -> Vec<T> {
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut idx: Vec<usize> = (0..v.len()).collect();
    for i in (1..idx.len()).rev() {
        let j = (next() % (i as u64 + 1)) as usize;
        idx.swap(i, j);
    }
    let mut keep: Vec<usize> = idx.into_iter().take(k).collect();
    keep.sort_unstable();
    let mut out = Vec::with_capacity(keep.len());
    for (i, x) in v.drain(..).enumerate() {
        if keep.binary_search(&i).is_ok() {
            out.push(x);
        }
    }
    out
}

/// Ranks from 1, ties given their mean rank.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: Pearson's correlation of the ranks (ties at their mean
/// rank). NaN when either side is constant.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    sxy / (sxx * syy).sqrt()
}

/// Every pair of the arrays of `n` cells chosen by `which`: distance against property
/// differences.
pub fn study(n: usize, which: Arrays) -> Result<Study, SweepError> {
    let all = classes(n);
    let arrays = match which {
        Arrays::All => all,
        Arrays::Sample { arrays, seed } => sample(all, arrays, seed),
    };
    let mut an = Analyser::new(&SweepCell::default())?;
    let mut props: Vec<[f64; 4]> = Vec::new();
    let mut roots = Vec::new();
    for t in &arrays {
        let (Some(row), Ok(r)) = (an.analyse_topology(t), Roots::new(t)) else {
            continue;
        };
        props.push(SWEEP_COLUMN.map(|c| row[c]));
        roots.push(r);
    }
    let mut distance = Vec::new();
    let mut diff: [Vec<f64>; 4] = Default::default();
    for i in 0..roots.len() {
        for j in i + 1..roots.len() {
            distance.push(similarity::distance_between(&roots[i], &roots[j]) as f64);
            for (k, d) in diff.iter_mut().enumerate() {
                d.push((props[i][k] - props[j][k]).abs());
            }
        }
    }
    let mean_value =
        std::array::from_fn(|k| props.iter().map(|p| p[k]).sum::<f64>() / props.len() as f64);
    Ok(Study {
        cells: n,
        arrays: roots.len(),
        pairs: distance.len(),
        by_distance: by_distance(&distance, &diff, &mean_value),
        spearman: std::array::from_fn(|k| spearman(&distance, &diff[k])),
        mean_value,
    })
}

/// The pairs grouped by distance, ascending.
fn by_distance(distance: &[f64], diff: &[Vec<f64>; 4], mean: &[f64; 4]) -> Vec<AtDistance> {
    let mut ds: Vec<u32> = distance.iter().map(|&d| d as u32).collect();
    ds.sort_unstable();
    ds.dedup();
    ds.into_iter()
        .map(|d| {
            let at: Vec<usize> = (0..distance.len())
                .filter(|&i| distance[i] as u32 == d)
                .collect();
            let n = at.len() as f64;
            AtDistance {
                distance: d,
                pairs: at.len(),
                mean_difference: std::array::from_fn(|k| {
                    at.iter().map(|&i| diff[k][i]).sum::<f64>() / n
                }),
                equal: std::array::from_fn(|k| {
                    let tol = 1e-9 * mean[k].abs().max(1.0);
                    at.iter().filter(|&&i| diff[k][i] <= tol).count() as f64 / n
                }),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_known_orders() {
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]), 1.0);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), -1.0);
        // ties at their mean rank: x ranks 1, 2.5, 2.5, 4
        let r = spearman(&[1.0, 2.0, 2.0, 3.0], &[1.0, 2.0, 3.0, 4.0]);
        assert!((r - 0.9486832980505138).abs() < 1e-12, "{r}");
    }

    #[test]
    fn a_sample_is_seeded_and_in_order() {
        let v: Vec<usize> = (0..50).collect();
        let a = sample(v.clone(), 10, 7);
        assert_eq!(a, sample(v.clone(), 10, 7));
        assert_ne!(a, sample(v, 10, 8));
        assert!(a.windows(2).all(|w| w[0] < w[1]) && a.len() == 10);
    }
}
