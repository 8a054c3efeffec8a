//! The k-nearest-neighbour estimator: Kraskov–Stögbauer–Grassberger conditional mutual
//! information in the Frenzel–Pompe form (KSG-1, max-norm),
//!
//! `I(X; Y | Z) = ψ(k) − ⟨ψ(n_xz + 1) + ψ(n_yz + 1) − ψ(n_z + 1)⟩`,
//!
//! where ε_i is the max-norm distance from sample i to its k-th neighbour in the joint
//! space (X, Y, Z) and `n_s` counts the other samples closer than ε_i in subspace s. Both
//! MC_W = I(W'; W | A) and MC_A = I(W'; A | W) live in the same joint space, so one
//! neighbour search serves both. Every column is standardised first (mean 0, standard
//! deviation 1), which makes the estimate invariant to affine rescaling of any column.
//! Samples whose k-th neighbour is at distance 0 (ties, e.g. discrete actions) use the
//! number of samples at distance 0 for k and count ties with `≤` (Gao et al. 2017).
//!
//! Neighbours come from [`KdTree`]: a KD-tree with bounding boxes that answers the k-th
//! neighbour distance and counts points inside a max-norm ball (whole subtrees inside the
//! ball are counted without visiting them). [`mc_brute`] is the O(n²) reference.

use rayon::prelude::*;

use super::Samples;

const LEAF: usize = 12;
const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
struct Node {
    start: u32,
    end: u32,
    left: u32,
    right: u32,
}

/// A KD-tree over points of `d` coordinates, max-norm distances.
pub struct KdTree {
    d: usize,
    /// Points in tree order, `d` values each.
    pts: Vec<f64>,
    nodes: Vec<Node>,
    /// Per node: `d` lower then `d` upper bounds.
    bbox: Vec<f64>,
}

impl KdTree {
    /// Build from `points` (row after row, `d` values each).
    pub fn new(points: &[f64], d: usize) -> KdTree {
        assert!(
            d > 0 && points.chunks_exact(d).remainder().is_empty(),
            "points must be n rows of d values"
        );
        let n = points.len() / d;
        let mut idx: Vec<usize> = (0..n).collect();
        let mut t = KdTree {
            d,
            pts: Vec::new(),
            nodes: Vec::new(),
            bbox: Vec::new(),
        };
        if n > 0 {
            t.build(points, &mut idx, 0);
        }
        t.pts = idx
            .iter()
            .flat_map(|&i| points[i * d..(i + 1) * d].iter().copied())
            .collect();
        t
    }

    pub fn len(&self) -> usize {
        self.pts.len() / self.d
    }

    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    fn build(&mut self, points: &[f64], idx: &mut [usize], start: usize) -> u32 {
        let d = self.d;
        let id = self.nodes.len();
        self.nodes.push(Node {
            start: start as u32,
            end: (start + idx.len()) as u32,
            left: NONE,
            right: NONE,
        });
        let mut lo = vec![f64::INFINITY; d];
        let mut hi = vec![f64::NEG_INFINITY; d];
        for &i in idx.iter() {
            for j in 0..d {
                let v = points[i * d + j];
                lo[j] = lo[j].min(v);
                hi[j] = hi[j].max(v);
            }
        }
        self.bbox.extend_from_slice(&lo);
        self.bbox.extend_from_slice(&hi);
        if idx.len() > LEAF {
            let (dim, spread) =
                (0..d)
                    .map(|j| (j, hi[j] - lo[j]))
                    .fold((0, -1.0), |b, c| if c.1 > b.1 { c } else { b });
            if spread > 0.0 {
                let mid = idx.len() / 2;
                idx.select_nth_unstable_by(mid, |&a, &b| {
                    points[a * d + dim].total_cmp(&points[b * d + dim])
                });
                let (l, r) = idx.split_at_mut(mid);
                let left = self.build(points, l, start);
                let right = self.build(points, r, start + mid);
                self.nodes[id].left = left;
                self.nodes[id].right = right;
            }
        }
        id as u32
    }

    /// Max-norm distance from `q` to the box of node `n` (0 inside).
    fn near(&self, n: usize, q: &[f64]) -> f64 {
        let b = &self.bbox[2 * self.d * n..2 * self.d * (n + 1)];
        let (lo, hi) = b.split_at(self.d);
        let mut m: f64 = 0.0;
        for j in 0..self.d {
            m = m.max(lo[j] - q[j]).max(q[j] - hi[j]);
        }
        m
    }

    /// Max-norm distance from `q` to the farthest corner of the box of node `n`.
    fn far(&self, n: usize, q: &[f64]) -> f64 {
        let b = &self.bbox[2 * self.d * n..2 * self.d * (n + 1)];
        let (lo, hi) = b.split_at(self.d);
        let mut m: f64 = 0.0;
        for j in 0..self.d {
            m = m.max(q[j] - lo[j]).max(hi[j] - q[j]);
        }
        m
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.pts[i * self.d..(i + 1) * self.d]
    }

    /// The `m`-th smallest max-norm distance from `q` to the points (counting a point equal
    /// to `q` itself); `best` is scratch space.
    pub fn mth_distance(&self, q: &[f64], m: usize, best: &mut Vec<f64>) -> f64 {
        best.clear();
        if m == 0 || self.is_empty() {
            return 0.0;
        }
        self.search(0, q, m, best);
        best.last().copied().unwrap_or(f64::INFINITY)
    }

    fn search(&self, n: usize, q: &[f64], m: usize, best: &mut Vec<f64>) {
        if best.len() == m && self.near(n, q) >= best[m - 1] {
            return;
        }
        let node = self.nodes[n];
        if node.left == NONE {
            for i in node.start as usize..node.end as usize {
                let d = dist(self.point(i), q);
                if best.len() < m {
                    let at = best.partition_point(|&b| b <= d);
                    best.insert(at, d);
                } else if d < best[m - 1] {
                    best.pop();
                    let at = best.partition_point(|&b| b <= d);
                    best.insert(at, d);
                }
            }
            return;
        }
        let (l, r) = (node.left as usize, node.right as usize);
        if self.near(l, q) <= self.near(r, q) {
            self.search(l, q, m, best);
            self.search(r, q, m, best);
        } else {
            self.search(r, q, m, best);
            self.search(l, q, m, best);
        }
    }

    /// How many points lie within max-norm distance `r` of `q`: `< r` when `strict`,
    /// else `≤ r` (counting a point equal to `q`).
    pub fn count_within(&self, q: &[f64], r: f64, strict: bool) -> usize {
        if self.is_empty() {
            return 0;
        }
        self.count(0, q, r, strict)
    }

    fn count(&self, n: usize, q: &[f64], r: f64, strict: bool) -> usize {
        let inside = |d: f64| if strict { d < r } else { d <= r };
        if !inside(self.near(n, q)) {
            return 0;
        }
        let node = self.nodes[n];
        if inside(self.far(n, q)) {
            return (node.end - node.start) as usize;
        }
        if node.left == NONE {
            return (node.start as usize..node.end as usize)
                .filter(|&i| inside(dist(self.point(i), q)))
                .count();
        }
        self.count(node.left as usize, q, r, strict) + self.count(node.right as usize, q, r, strict)
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()))
}

/// `ψ(1) … ψ(n)` at index 1 … n: `ψ(1) = −γ`, `ψ(m + 1) = ψ(m) + 1/m`.
pub fn digamma_table(n: usize) -> Vec<f64> {
    let mut t = vec![0.0; n + 1];
    if n >= 1 {
        t[1] = -0.577_215_664_901_532_9;
    }
    for m in 1..n {
        t[m + 1] = t[m] + 1.0 / m as f64;
    }
    t
}

/// Columns standardised to mean 0 and standard deviation 1 (a constant column to 0).
fn standardise(c: &[f64]) -> Vec<f64> {
    let n = c.len() as f64;
    let mean = c.iter().sum::<f64>() / n;
    let var = c.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let sd = var.sqrt();
    let s = if sd > 0.0 { sd } else { 1.0 };
    c.iter().map(|v| (v - mean) / s).collect()
}

/// Row-major points of the given columns.
fn rows(cols: &[&Vec<f64>], n: usize) -> Vec<f64> {
    let mut p = Vec::with_capacity(n * cols.len());
    for i in 0..n {
        for c in cols {
            p.push(c[i]);
        }
    }
    p
}

/// The standardised columns of the joint space and its five subspaces, as column indices
/// into (W', W, A): joint, (W',A), (W,A), (A), (W',W), (W).
struct Spaces {
    cols: Vec<Vec<f64>>,
    dw: usize,
    da: usize,
}

impl Spaces {
    fn new(s: &Samples) -> Spaces {
        let cols: Vec<Vec<f64>> = s
            .next
            .iter()
            .chain(&s.world)
            .chain(&s.action)
            .map(|c| standardise(c))
            .collect();
        Spaces {
            cols,
            dw: s.world.len(),
            da: s.action.len(),
        }
    }

    /// The joint spaces the estimate counts in, in [`combine`]'s order: (W', W, A),
    /// (W', A), (W, A), (A), (W', W), (W).
    fn subspaces(&self) -> [Vec<&Vec<f64>>; 6] {
        [
            self.pick(true, true, true),
            self.pick(true, false, true),
            self.pick(false, true, true),
            self.pick(false, false, true),
            self.pick(true, true, false),
            self.pick(false, true, false),
        ]
    }

    fn pick(&self, next: bool, world: bool, action: bool) -> Vec<&Vec<f64>> {
        let (dw, da) = (self.dw, self.da);
        let mut v = Vec::new();
        if next {
            v.extend(&self.cols[..dw]);
        }
        if world {
            v.extend(&self.cols[dw..2 * dw]);
        }
        if action {
            v.extend(&self.cols[2 * dw..2 * dw + da]);
        }
        v
    }
}

/// Per-sample (k_i, n_{W'A}, n_{WA}, n_A, n_{W'W}, n_W), all excluding the sample itself.
type Counts = [usize; 6];

fn combine(counts: impl Iterator<Item = Counts>, n: usize) -> (f64, f64) {
    let psi = digamma_table(n + 1);
    let (mut w, mut a) = (0.0, 0.0);
    for [k, na, wa, aa, nw, ww] in counts {
        w += psi[k] - psi[na + 1] - psi[wa + 1] + psi[aa + 1];
        a += psi[k] - psi[nw + 1] - psi[wa + 1] + psi[ww + 1];
    }
    let ln2 = std::f64::consts::LN_2;
    (w / n as f64 / ln2, a / n as f64 / ln2)
}

/// `(I(W'; W | A), I(W'; A | W))` in bits, neighbours from KD-trees (in parallel).
pub fn mc(s: &Samples, k: usize) -> (f64, f64) {
    let n = s.len();
    let sp = Spaces::new(s);
    let sub = sp.subspaces();
    let pts: Vec<(usize, Vec<f64>)> = sub.iter().map(|c| (c.len(), rows(c, n))).collect();
    let trees: Vec<KdTree> = pts.par_iter().map(|(d, p)| KdTree::new(p, *d)).collect();
    let counts: Vec<Counts> = (0..n)
        .into_par_iter()
        .map_init(
            || Vec::with_capacity(k + 1),
            |best, i| {
                let q = |t: usize| &pts[t].1[i * pts[t].0..(i + 1) * pts[t].0];
                let eps = trees[0].mth_distance(q(0), k + 1, best);
                let (ki, strict) = if eps > 0.0 {
                    (k, true)
                } else {
                    (trees[0].count_within(q(0), 0.0, false) - 1, false)
                };
                let mut c = [ki, 0, 0, 0, 0, 0];
                for (t, slot) in c.iter_mut().enumerate().skip(1) {
                    *slot = trees[t].count_within(q(t), eps, strict) - 1;
                }
                c
            },
        )
        .collect();
    combine(counts.into_iter(), n)
}

/// The same estimate by brute force, O(n²): the reference for tests and benchmarks.
pub fn mc_brute(s: &Samples, k: usize) -> (f64, f64) {
    let n = s.len();
    let sp = Spaces::new(s);
    let sub = sp.subspaces();
    let d = |t: usize, i: usize, j: usize| -> f64 {
        sub[t]
            .iter()
            .fold(0.0, |m: f64, c| m.max((c[i] - c[j]).abs()))
    };
    let counts = (0..n).map(|i| {
        let mut joint: Vec<f64> = (0..n).filter(|&j| j != i).map(|j| d(0, i, j)).collect();
        joint.sort_by(f64::total_cmp);
        let eps = joint[k - 1];
        let (ki, strict) = if eps > 0.0 {
            (k, true)
        } else {
            (joint.iter().filter(|&&x| x == 0.0).count(), false)
        };
        let mut c = [ki, 0, 0, 0, 0, 0];
        for (t, slot) in c.iter_mut().enumerate().skip(1) {
            *slot = (0..n)
                .filter(|&j| j != i)
                .filter(|&j| {
                    let x = d(t, i, j);
                    if strict {
                        x < eps
                    } else {
                        x <= eps
                    }
                })
                .count();
        }
        c
    });
    combine(counts, n)
}
