//! The binning estimator (the Haeufle et al. supplement, eq 7): uniform bins per column, dense labels for
//! joint states, plug-in entropies `H = −Σ c_i/N log2 c_i/N`, and the conditional mutual
//! information `I(X; Y | Z) = H(X,Z) + H(Y,Z) − H(X,Y,Z) − H(Z)`.

use std::collections::HashMap;

use super::{Occupancy, Samples};

/// The bin of each value: `bins` equal bins over `[lo, hi]` (the top edge in the last
/// bin); everything in bin 0 when `hi == lo`.
pub fn discretise(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<u32> {
    let width = hi - lo;
    values
        .iter()
        .map(|&v| {
            if width > 0.0 {
                (((v - lo) / width * bins as f64).floor().max(0.0) as usize).min(bins - 1) as u32
            } else {
                0
            }
        })
        .collect()
}

/// Dense labels (0, 1, … in order of first appearance) of the pairs `(a[i], b[i])`.
pub fn pair_labels(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut ids: HashMap<(u32, u32), u32> = HashMap::new();
    a.iter()
        .zip(b)
        .map(|(&x, &y)| {
            let next = ids.len() as u32;
            *ids.entry((x, y)).or_insert(next)
        })
        .collect()
}

/// Dense labels of the rows of several label columns (one label per distinct row).
pub fn joint_labels(cols: &[&[u32]]) -> Vec<u32> {
    let Some((first, rest)) = cols.split_first() else {
        return Vec::new();
    };
    let zeros = vec![0; first.len()];
    let mut acc = pair_labels(first, &zeros);
    for c in rest {
        acc = pair_labels(&acc, c);
    }
    acc
}

/// Plug-in entropy in bits of dense labels.
pub fn entropy(labels: &[u32]) -> f64 {
    let n = labels.len();
    if n == 0 {
        return 0.0;
    }
    let m = labels.iter().copied().max().unwrap_or(0) as usize + 1;
    let mut counts = vec![0usize; m];
    for &l in labels {
        counts[l as usize] += 1;
    }
    let nf = n as f64;
    -counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = c as f64 / nf;
            p * p.log2()
        })
        .sum::<f64>()
}

/// Number of distinct labels.
pub fn distinct(labels: &[u32]) -> usize {
    let mut seen: Vec<bool> = Vec::new();
    let mut n = 0;
    for &l in labels {
        let l = l as usize;
        if l >= seen.len() {
            seen.resize(l + 1, false);
        }
        if !seen[l] {
            seen[l] = true;
            n += 1;
        }
    }
    n
}

/// `I(X; Y | Z)` in bits from the labels of each sample (any labels: only equality counts).
pub fn cmi(x: &[u32], y: &[u32], z: &[u32]) -> f64 {
    let xz = pair_labels(x, z);
    let yz = pair_labels(y, z);
    let xyz = pair_labels(&xz, y);
    let z = joint_labels(&[z]);
    entropy(&xz) + entropy(&yz) - entropy(&xyz) - entropy(&z)
}

/// `(I(W'; W | A), I(W'; A | W), occupancy)`: world columns share their bin edges between
/// W and W' (the range of the column over both).
pub fn mc(s: &Samples, bins: usize) -> (f64, f64, Occupancy) {
    let mut next_bins = Vec::new();
    let mut world_bins = Vec::new();
    for (wn, w) in s.next.iter().zip(&s.world) {
        let (lo, hi) = range(wn.iter().chain(w));
        next_bins.push(discretise(wn, lo, hi, bins));
        world_bins.push(discretise(w, lo, hi, bins));
    }
    let action_bins: Vec<Vec<u32>> = s
        .action
        .iter()
        .map(|a| {
            let (lo, hi) = range(a.iter());
            discretise(a, lo, hi, bins)
        })
        .collect();
    let refs = |v: &[Vec<u32>]| -> Vec<u32> {
        let r: Vec<&[u32]> = v.iter().map(|c| c.as_slice()).collect();
        joint_labels(&r)
    };
    let wn = refs(&next_bins);
    let w = refs(&world_bins);
    let a = refs(&action_bins);
    let joint = pair_labels(&pair_labels(&wn, &w), &a);
    let occ = Occupancy {
        world: distinct(&w),
        action: distinct(&a),
        joint: distinct(&joint),
    };
    (cmi(&wn, &w, &a), cmi(&wn, &a, &w), occ)
}

fn range<'a>(v: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    })
}
