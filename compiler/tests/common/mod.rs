//! Shared helpers of the integration tests: an enumerator of every layered fingerprint,
//! written independently of the library by the rule of thesis §2.4.3 (docs/method.md §5) (which reproduces the
//! thesis's counts).

use cellc::topology::{Fingerprint, FpMass};

/// Restricted-growth strings: every set partition of `n` items, blocks ordered by lowest item.
pub fn set_partitions(n: usize) -> Vec<Vec<Vec<usize>>> {
    fn go(i: usize, n: usize, blocks: &mut Vec<Vec<usize>>, out: &mut Vec<Vec<Vec<usize>>>) {
        if i == n {
            out.push(blocks.clone());
            return;
        }
        for b in 0..blocks.len() {
            blocks[b].push(i);
            go(i + 1, n, blocks, out);
            blocks[b].pop();
        }
        blocks.push(vec![i]);
        go(i + 1, n, blocks, out);
        blocks.pop();
    }
    let mut out = Vec::new();
    go(0, n, &mut Vec::new(), &mut out);
    out
}

/// Ordered compositions of `total` into `k` parts, each ≥ 1.
pub fn compositions(total: usize, k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return if total == 0 { vec![vec![]] } else { vec![] };
    }
    let mut out = Vec::new();
    for first in 1..=total.saturating_sub(k - 1) {
        for mut rest in compositions(total - first, k - 1) {
            rest.insert(0, first);
            out.push(rest);
        }
    }
    out
}

/// Every layered fingerprint with `n` cells, by the thesis's generation rule.
pub fn all_fingerprint_layers(n: usize) -> Vec<Fingerprint> {
    fn go(
        layers: &mut Vec<Vec<FpMass>>,
        prev: usize,
        remaining: usize,
        out: &mut Vec<Fingerprint>,
    ) {
        if remaining == 0 {
            layers.push(vec![FpMass {
                front: Some((0..prev).collect()),
                back: None,
            }]);
            out.push(Fingerprint {
                layers: layers.clone(),
            });
            layers.pop();
            return;
        }
        for blocks in set_partitions(prev) {
            let k = blocks.len();
            for sent in k..=remaining {
                for comp in compositions(sent, k) {
                    let layer = blocks
                        .iter()
                        .zip(&comp)
                        .map(|(b, &c)| FpMass {
                            front: Some(b.clone()),
                            back: Some(c),
                        })
                        .collect();
                    layers.push(layer);
                    go(layers, sent, remaining - sent, out);
                    layers.pop();
                }
            }
        }
    }
    let mut out = Vec::new();
    for b in 1..=n {
        let mut layers = vec![vec![FpMass {
            front: None,
            back: Some(b),
        }]];
        go(&mut layers, b, n - b, &mut out);
    }
    out
}

/// Every layered fingerprint with `n` cells, as text.
pub fn all_fingerprints(n: usize) -> Vec<String> {
    all_fingerprint_layers(n)
        .iter()
        .map(|f| f.to_string())
        .collect()
}
