//! Identity and mirror images of arrays (thesis §2.5.1, §2.5.2.1; docs/method.md §6).
//!
//! Two arrays are *identical* when one becomes the other by renumbering its inner masses
//! (rows of G and columns of H) and its cells (columns of G and rows of H); the two ends stay
//! the ends. An array is a directed multigraph on its masses (a cell is an edge from its left
//! mass to its right mass; cells in parallel are parallel edges), so identity is isomorphism
//! with the ends fixed, and [`canonical`] computes a certificate: equal certificates ⇔
//! identical arrays, for any topology (layered or written with `connect`).
//!
//! The labelling is individualisation–refinement, as in nauty: colour refinement of the
//! masses (the left end, the inner masses and the right end start as three colours; a colour
//! class splits by how many cells each mass sends into and receives from every other class,
//! with a splitter queue so a long chain costs O(E log M), not one round per layer), then a
//! depth-first search that individualises one mass of the first non-singleton class at a time
//! and keeps the leaf whose relabelled, sorted cell list is lexicographically smallest. The
//! search is pruned by automorphisms: masses with the same neighbours (twins) are tried once,
//! automorphisms found at equal leaves prune whole orbits, and the search jumps back to where
//! an equal leaf's path diverged (so ten parallel chains cost O(10²) leaves, not 10!).
//!
//! The *mirror image* (§2.5.2.1: exchange G and H, reverse the mass order) turns the array end
//! for end: mass m becomes mass M−1−m and each cell's left and right masses swap. It has the
//! same static properties and in general different end-force dynamics, so it is *not*
//! identical; [`same`] tells the three cases apart and gives the renumbering.
//! [`representative`] picks, for a layered array, the one fingerprint of its class that
//! [`super::enumerate`] lists, which makes `enumerate --unique` a streaming filter.

use std::cmp::Ordering;
use std::collections::VecDeque;
use std::fmt;

use cellarray_kernel::UnionFind;

use super::{Fingerprint, FpMass, Topology};

/// The canonical form of an array up to renumbering: its mass count and its cells as
/// `(left, right)` pairs under the canonical mass numbering, sorted. The left end is mass 0
/// and the right end mass M − 1 in every labelling.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Certificate {
    masses: u32,
    cells: Vec<(u32, u32)>,
}

impl Certificate {
    pub fn masses(&self) -> usize {
        self.masses as usize
    }
    pub fn cells(&self) -> usize {
        self.cells.len()
    }
    /// The `(left, right)` masses of each cell, canonical numbering, sorted.
    pub fn cell_list(&self) -> &[(u32, u32)] {
        &self.cells
    }
    /// The array in its canonical numbering.
    pub fn topology(&self) -> Topology {
        Topology {
            masses: self.masses as usize,
            left: self.cells.iter().map(|c| c.0 as usize).collect(),
            right: self.cells.iter().map(|c| c.1 as usize).collect(),
        }
    }
}

impl fmt::Display for Certificate {
    /// `M:l>r,l>r,…` (0-based canonical masses), e.g. `3:0>1,0>1,1>2`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.masses)?;
        for (i, (l, r)) in self.cells.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{l}>{r}")?;
        }
        Ok(())
    }
}

/// A canonical labelling: the certificate and where each original mass and cell went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Canonical {
    pub certificate: Certificate,
    /// `masses[m]`: the canonical number of original mass m.
    pub masses: Vec<usize>,
    /// `cells[n]`: the canonical position of original cell n in the certificate's cell list.
    pub cells: Vec<usize>,
}

/// A renumbering from array A to array B: A's mass m is B's mass `masses[m]`, A's cell n is
/// B's cell `cells[n]` (0-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Relabelling {
    pub masses: Vec<usize>,
    pub cells: Vec<usize>,
}

impl Relabelling {
    /// A renumbered: cell `cells[n]` joins `masses[left[n]]` to `masses[right[n]]`.
    pub fn apply(&self, t: &Topology) -> Topology {
        self.map(t, false)
    }

    /// A renumbered and turned end for end: cell `cells[n]` joins `masses[right[n]]` (now on
    /// its left) to `masses[left[n]]`. For [`Same::Mirror`], this gives B.
    pub fn apply_reversed(&self, t: &Topology) -> Topology {
        self.map(t, true)
    }

    fn map(&self, t: &Topology, reversed: bool) -> Topology {
        let mut left = vec![0; t.cells()];
        let mut right = vec![0; t.cells()];
        for n in 0..t.cells() {
            let (a, b) = (self.masses[t.left[n]], self.masses[t.right[n]]);
            let c = self.cells[n];
            if reversed {
                (left[c], right[c]) = (b, a);
            } else {
                (left[c], right[c]) = (a, b);
            }
        }
        Topology {
            masses: t.masses,
            left,
            right,
        }
    }
}

/// How two arrays relate.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Same {
    /// B is A renumbered: `relabelling.apply(A) == B`.
    Identical(Relabelling),
    /// B is A's mirror image renumbered (and not A renumbered):
    /// `relabelling.apply_reversed(A) == B`; A's left end is B's right end.
    Mirror(Relabelling),
    Neither,
}

/// The mirror image (thesis §2.5.2.1): mass m becomes M−1−m and every cell's ends swap, so
/// the new G is the old H mirrored and transposed and vice versa. Cells keep their numbers.
pub fn mirror(t: &Topology) -> Topology {
    let last = t.masses.saturating_sub(1);
    Topology {
        masses: t.masses,
        left: t.right.iter().map(|&r| last - r).collect(),
        right: t.left.iter().map(|&l| last - l).collect(),
    }
}

/// The same array with each layer's masses ordered by their lowest incoming cell (the form
/// `enumerate` lists), renumbering the cells that leave them to match.
pub fn tidy(fp: &Fingerprint) -> Fingerprint {
    let mut layers = fp.layers.clone();
    for k in 1..layers.len() {
        let lowest = |m: &FpMass| m.front.as_ref().and_then(|f| f.first().copied());
        let mut order: Vec<usize> = (0..layers[k].len()).collect();
        order.sort_by_key(|&i| lowest(&layers[k][i]));
        let sends: Vec<usize> = layers[k].iter().map(|m| m.back.unwrap_or(0)).collect();
        let mut first = vec![0; sends.len()];
        for i in 1..sends.len() {
            first[i] = first[i - 1] + sends[i - 1];
        }
        let mut moved = vec![0; sends.iter().sum()];
        let mut at = 0;
        for &i in &order {
            for j in 0..sends[i] {
                moved[first[i] + j] = at;
                at += 1;
            }
        }
        layers[k] = order.iter().map(|&i| layers[k][i].clone()).collect();
        if let Some(next) = layers.get_mut(k + 1) {
            for m in next.iter_mut() {
                if let Some(f) = m.front.as_mut() {
                    for b in f.iter_mut() {
                        *b = moved[*b];
                    }
                    f.sort_unstable();
                }
            }
        }
    }
    Fingerprint { layers }
}

/// The certificate alone.
pub fn certificate(t: &Topology) -> Certificate {
    canonical(t).certificate
}

/// The canonical labelling of an array (see the module doc).
pub fn canonical(t: &Topology) -> Canonical {
    let g = Graph::new(t);
    let labels = Search::run(&g);
    let mut order: Vec<usize> = (0..t.cells()).collect();
    order.sort_by_key(|&n| (labels[t.left[n]], labels[t.right[n]], n));
    let mut cells = vec![0; t.cells()];
    for (pos, &n) in order.iter().enumerate() {
        cells[n] = pos;
    }
    let list = order
        .iter()
        .map(|&n| (labels[t.left[n]], labels[t.right[n]]))
        .collect();
    Canonical {
        certificate: Certificate {
            masses: t.masses as u32,
            cells: list,
        },
        masses: labels.iter().map(|&l| l as usize).collect(),
        cells,
    }
}

/// Whether B is A renumbered, A's mirror image renumbered, or neither. An array that is its
/// own mirror image ([`is_symmetric`]) compared with itself is `Identical`.
pub fn same(a: &Topology, b: &Topology) -> Same {
    if a.masses != b.masses || a.cells() != b.cells() {
        return Same::Neither;
    }
    let cb = canonical(b);
    let ca = canonical(a);
    if let Some(r) = relabelling(&ca, &cb) {
        return Same::Identical(r);
    }
    let cm = canonical(&mirror(a));
    if let Some(r) = relabelling(&cm, &cb) {
        // r maps mirror(A) to B; mirror(A)'s mass M−1−m is A's mass m, cells are shared.
        let last = a.masses.saturating_sub(1);
        let masses = (0..a.masses).map(|m| r.masses[last - m]).collect();
        return Same::Mirror(Relabelling {
            masses,
            cells: r.cells,
        });
    }
    Same::Neither
}

/// Whether an array is identical to its own mirror image.
pub fn is_symmetric(t: &Topology) -> bool {
    certificate(t) == certificate(&mirror(t))
}

/// The renumbering from A to B given their canonical labellings, if the certificates agree.
fn relabelling(a: &Canonical, b: &Canonical) -> Option<Relabelling> {
    if a.certificate != b.certificate {
        return None;
    }
    let mut b_mass = vec![0; b.masses.len()];
    for (m, &l) in b.masses.iter().enumerate() {
        b_mass[l] = m;
    }
    let mut b_cell = vec![0; b.cells.len()];
    for (n, &p) in b.cells.iter().enumerate() {
        b_cell[p] = n;
    }
    Some(Relabelling {
        masses: a.masses.iter().map(|&l| b_mass[l]).collect(),
        cells: a.cells.iter().map(|&p| b_cell[p]).collect(),
    })
}

/// The one fingerprint of the array's identity class that [`super::enumerate`] lists (`None`
/// when the array is not layered): the canonical numbering, read layer by layer with each
/// layer's masses ordered by their lowest incoming cell and each mass's cells by the
/// canonical number of the mass they reach. Two arrays are identical iff their
/// representatives are equal.
pub fn representative(t: &Topology) -> Option<Fingerprint> {
    if t.masses < 2 || t.cells() == 0 {
        return None;
    }
    let tc = canonical(t).certificate.topology();
    let m = tc.masses;
    // cells leaving each mass, by the canonical number of their right mass (already sorted)
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); m];
    for n in 0..tc.cells() {
        out[tc.left[n]].push(tc.right[n]);
    }
    let mut layers = vec![vec![FpMass {
        front: None,
        back: Some(out[0].len()),
    }]];
    let mut reach: Vec<usize> = out[0].clone(); // right mass of each cell of the last layer
    let mut layer_of = vec![usize::MAX; m];
    layer_of[0] = 0;
    let mut slot = vec![0usize; m];
    let mut seen = 1;
    loop {
        let k = layers.len();
        let mut masses: Vec<usize> = Vec::new();
        let mut fronts: Vec<Vec<usize>> = Vec::new();
        for (i, &r) in reach.iter().enumerate() {
            if layer_of[r] == usize::MAX {
                layer_of[r] = k;
                slot[r] = masses.len();
                masses.push(r);
                fronts.push(Vec::new());
            } else if layer_of[r] != k {
                return None; // reached from two layers: not layered
            }
            fronts[slot[r]].push(i);
        }
        seen += masses.len();
        let end = masses.contains(&(m - 1));
        if masses.is_empty()
            || (end && masses.len() != 1)
            || masses.iter().any(|&x| out[x].is_empty() != end)
        {
            return None;
        }
        let layer = masses
            .iter()
            .zip(fronts)
            .map(|(&x, f)| FpMass {
                front: Some(f),
                back: (!end).then_some(out[x].len()),
            })
            .collect();
        layers.push(layer);
        if end {
            break;
        }
        reach = masses
            .iter()
            .flat_map(|&x| out[x].iter().copied())
            .collect();
    }
    (seen == m).then_some(Fingerprint { layers })
}

/// The array as adjacency lists with multiplicities, sorted by neighbour (compressed rows).
struct Graph {
    m: usize,
    /// `(w, cells from v to w)` for v's outgoing cells, at `out_adj[out_at[v]..out_at[v + 1]]`;
    /// `(u, cells from u to v)` likewise for the incoming ones.
    out_at: Vec<u32>,
    out_adj: Vec<(u32, u32)>,
    inc_at: Vec<u32>,
    inc_adj: Vec<(u32, u32)>,
    edges: Vec<(u32, u32)>,
}

impl Graph {
    fn new(t: &Topology) -> Graph {
        let m = t.masses;
        let mut edges: Vec<(u32, u32)> = (0..t.cells())
            .map(|n| (t.left[n] as u32, t.right[n] as u32))
            .collect();
        edges.sort_unstable();
        let mut out_at = vec![0u32; m + 1];
        let mut inc_at = vec![0u32; m + 1];
        let mut runs: Vec<(u32, u32, u32)> = Vec::with_capacity(edges.len());
        for &(l, r) in &edges {
            match runs.last_mut() {
                Some(last) if (last.0, last.1) == (l, r) => last.2 += 1,
                _ => {
                    runs.push((l, r, 1));
                    out_at[l as usize + 1] += 1;
                    inc_at[r as usize + 1] += 1;
                }
            }
        }
        for v in 0..m {
            out_at[v + 1] += out_at[v];
            inc_at[v + 1] += inc_at[v];
        }
        let out_adj = runs.iter().map(|&(_, r, k)| (r, k)).collect();
        let mut inc_adj = vec![(0u32, 0u32); runs.len()];
        let mut fill: Vec<u32> = inc_at[..m].to_vec();
        for &(l, r, k) in &runs {
            inc_adj[fill[r as usize] as usize] = (l, k);
            fill[r as usize] += 1;
        }
        Graph {
            m,
            out_at,
            out_adj,
            inc_at,
            inc_adj,
            edges,
        }
    }

    fn out(&self, v: usize) -> &[(u32, u32)] {
        &self.out_adj[self.out_at[v] as usize..self.out_at[v + 1] as usize]
    }

    fn inc(&self, v: usize) -> &[(u32, u32)] {
        &self.inc_adj[self.inc_at[v] as usize..self.inc_at[v + 1] as usize]
    }
}

/// An ordered partition of the masses: `lab` lists them cell by cell; a cell is named by its
/// first position (`start`), so colours are ordered and independent of the mass numbers.
#[derive(Clone)]
struct Partition {
    lab: Vec<u32>,
    pos: Vec<u32>,
    /// The start of each mass's cell.
    cell: Vec<u32>,
    /// `end[s]`: one past the last position of the cell starting at s.
    end: Vec<u32>,
    cells: usize,
}

impl Partition {
    /// Left end, inner masses, right end.
    fn initial(m: usize) -> Partition {
        let lab: Vec<u32> = (0..m as u32).collect();
        let mut p = Partition {
            pos: lab.clone(),
            lab,
            cell: vec![0; m],
            end: vec![0; m],
            cells: 0,
        };
        let mut bounds = vec![0usize];
        if m > 1 {
            if m > 2 {
                bounds.push(1);
            }
            bounds.push(m - 1);
        }
        bounds.push(m);
        bounds.dedup();
        for w in bounds.windows(2) {
            if w[0] < w[1] {
                for v in w[0]..w[1] {
                    p.cell[v] = w[0] as u32;
                }
                p.end[w[0]] = w[1] as u32;
                p.cells += 1;
            }
        }
        p
    }

    fn discrete(&self) -> bool {
        self.cells == self.lab.len()
    }

    fn swap(&mut self, a: usize, b: usize) {
        self.lab.swap(a, b);
        self.pos[self.lab[a] as usize] = a as u32;
        self.pos[self.lab[b] as usize] = b as u32;
    }

    /// Split `v` off the front of its cell; gives the new singleton's start.
    fn individualise(&mut self, v: u32) -> u32 {
        let s = self.cell[v as usize];
        let e = self.end[s as usize];
        self.swap(s as usize, self.pos[v as usize] as usize);
        self.end[s as usize] = s + 1;
        self.end[s as usize + 1] = e;
        for p in s + 1..e {
            self.cell[self.lab[p as usize] as usize] = s + 1;
        }
        self.cells += 1;
        s
    }
}

/// Scratch space of the refinement.
struct Refiner {
    cnt_out: Vec<u32>,
    cnt_in: Vec<u32>,
    touched: Vec<u32>,
    is_touched: Vec<bool>,
    queue: VecDeque<u32>,
    queued: Vec<bool>,
}

impl Refiner {
    fn new(m: usize) -> Refiner {
        Refiner {
            cnt_out: vec![0; m],
            cnt_in: vec![0; m],
            touched: Vec::new(),
            is_touched: vec![false; m],
            queue: VecDeque::new(),
            queued: vec![false; m],
        }
    }

    fn push(&mut self, s: u32) {
        if !self.queued[s as usize] {
            self.queued[s as usize] = true;
            self.queue.push_back(s);
        }
    }

    /// Refine until equitable: every mass of a cell sends the same number of cells into, and
    /// receives the same number from, every cell. Splits are ordered by those counts, so the
    /// result depends only on the graph and the starting partition, not on mass numbers.
    fn refine(&mut self, g: &Graph, p: &mut Partition) {
        while let Some(s) = self.queue.pop_front() {
            self.queued[s as usize] = false;
            if p.discrete() {
                continue;
            }
            let e = p.end[s as usize];
            for i in s..e {
                let w = p.lab[i as usize] as usize;
                for &(v, k) in g.inc(w) {
                    self.cnt_out[v as usize] += k;
                    self.touch(v);
                }
                for &(v, k) in g.out(w) {
                    self.cnt_in[v as usize] += k;
                    self.touch(v);
                }
            }
            let mut touched = std::mem::take(&mut self.touched);
            let key = |r: &Refiner, v: u32| (r.cnt_out[v as usize], r.cnt_in[v as usize]);
            touched.sort_unstable_by_key(|&v| (p.cell[v as usize], key(self, v)));
            let mut i = 0;
            while i < touched.len() {
                let xs = p.cell[touched[i] as usize];
                let mut j = i;
                while j < touched.len() && p.cell[touched[j] as usize] == xs {
                    j += 1;
                }
                self.split(p, xs, &touched[i..j]);
                i = j;
            }
            for &v in &touched {
                self.cnt_out[v as usize] = 0;
                self.cnt_in[v as usize] = 0;
                self.is_touched[v as usize] = false;
            }
            touched.clear();
            self.touched = touched;
        }
    }

    fn touch(&mut self, v: u32) {
        if !self.is_touched[v as usize] {
            self.is_touched[v as usize] = true;
            self.touched.push(v);
        }
    }

    /// Split cell `xs` by the counts of its touched masses `tv` (sorted by count).
    fn split(&mut self, p: &mut Partition, xs: u32, tv: &[u32]) {
        let xe = p.end[xs as usize];
        let size = (xe - xs) as usize;
        let key = |v: u32| (self.cnt_out[v as usize], self.cnt_in[v as usize]);
        if tv.len() == size && key(tv[0]) == key(tv[tv.len() - 1]) {
            return;
        }
        // touched masses to the back of the cell, in count order
        let t0 = xe as usize - tv.len();
        for (k, &v) in tv.iter().enumerate() {
            p.swap(p.pos[v as usize] as usize, t0 + k);
        }
        // fragment boundaries
        let mut starts: Vec<usize> = Vec::new();
        if t0 > xs as usize {
            starts.push(xs as usize);
        }
        for k in 0..tv.len() {
            if k == 0 || key(tv[k]) != key(tv[k - 1]) {
                starts.push(t0 + k);
            }
        }
        let was_queued = self.queued[xs as usize];
        let mut largest = 0;
        for (f, &a) in starts.iter().enumerate() {
            let b = starts.get(f + 1).map_or(xe as usize, |&x| x);
            p.end[a] = b as u32;
            if a != xs as usize {
                // the fragment at the cell's start keeps its name: no cost for the big rest
                for q in a..b {
                    p.cell[p.lab[q] as usize] = a as u32;
                }
            }
            let lsize = p.end[starts[largest]] as usize - starts[largest];
            if b - a > lsize {
                largest = f;
            }
        }
        p.cells += starts.len() - 1;
        for (f, &a) in starts.iter().enumerate() {
            if was_queued || f != largest {
                self.push(a as u32);
            }
        }
    }
}

/// The search tree of individualisations.
struct Search<'g> {
    g: &'g Graph,
    refiner: Refiner,
    /// The first leaf: its labelling (mass → label), inverse, certificate, path.
    first: Option<Leaf>,
    best: Option<Leaf>,
    autos: Vec<Vec<u32>>,
}

struct Leaf {
    label: Vec<u32>,
    inv: Vec<u32>,
    cert: Vec<(u32, u32)>,
    path: Vec<u32>,
}

impl<'g> Search<'g> {
    /// Canonical labels: mass → position, ends fixed at 0 and M − 1.
    fn run(g: &'g Graph) -> Vec<u32> {
        let m = g.m;
        let mut p = Partition::initial(m);
        let mut s = Search {
            g,
            refiner: Refiner::new(m),
            first: None,
            best: None,
            autos: Vec::new(),
        };
        let mut start = 0;
        while (start as usize) < m {
            s.refiner.push(start);
            start = p.end[start as usize];
        }
        s.refiner.refine(g, &mut p);
        s.dfs(p, &mut Vec::new());
        s.best.map(|b| b.label).unwrap_or_default()
    }

    /// Explore a node; `Some(k)` asks the caller to resume at the node of depth k.
    fn dfs(&mut self, p: Partition, path: &mut Vec<u32>) -> Option<usize> {
        if p.discrete() {
            return self.leaf(&p, path);
        }
        let level = path.len();
        let mut xs = 0;
        while p.end[xs] as usize - xs == 1 {
            xs = p.end[xs] as usize;
        }
        let xe = p.end[xs] as usize;
        let mut candidates: Vec<u32> = p.lab[xs..xe].to_vec();
        candidates.sort_unstable();
        // orbits of the automorphisms found so far that fix this node's path pointwise,
        // built only once a second candidate is due (descents never get that far)
        let mut orbit = UnionFind::default();
        let mut autos_seen = 0;
        let mut explored: Vec<u32> = Vec::new();
        for &v in &candidates {
            if !explored.is_empty() && orbit.is_empty() {
                orbit = UnionFind::new(self.g.m);
            }
            while !explored.is_empty() && autos_seen < self.autos.len() {
                let a = &self.autos[autos_seen];
                autos_seen += 1;
                if path.iter().all(|&u| a[u as usize] == u) {
                    for (x, &y) in a.iter().enumerate() {
                        orbit.union(x, y as usize);
                    }
                }
            }
            if !explored.is_empty() {
                if explored.iter().any(|&u| self.twins(u, v)) {
                    continue;
                }
                let rv = orbit.find(v as usize);
                if explored.iter().any(|&u| orbit.find(u as usize) == rv) {
                    continue;
                }
            }
            let mut child = p.clone();
            let s = child.individualise(v);
            self.refiner.push(s);
            self.refiner.refine(self.g, &mut child);
            path.push(v);
            let r = self.dfs(child, path);
            path.pop();
            explored.push(v);
            if let Some(k) = r {
                if k < level {
                    return Some(k);
                }
            }
        }
        None
    }

    /// Whether u and v are twins: the same cells in and out, none between them or to
    /// themselves. Exchanging twins is an automorphism, so their subtrees are equivalent.
    fn twins(&self, u: u32, v: u32) -> bool {
        let g = self.g;
        let (u, v) = (u as usize, v as usize);
        let touches = |x: usize, y: u32| {
            g.out(x).iter().any(|&(w, _)| w == y) || g.inc(x).iter().any(|&(w, _)| w == y)
        };
        g.out(u) == g.out(v)
            && g.inc(u) == g.inc(v)
            && !touches(u, u as u32)
            && !touches(u, v as u32)
            && !touches(v, v as u32)
    }

    fn leaf(&mut self, p: &Partition, path: &[u32]) -> Option<usize> {
        let label: Vec<u32> = p.pos.clone();
        let mut cert: Vec<(u32, u32)> = self
            .g
            .edges
            .iter()
            .map(|&(l, r)| (label[l as usize], label[r as usize]))
            .collect();
        cert.sort_unstable();
        let leaf = Leaf {
            inv: p.lab.clone(),
            label,
            cert,
            path: path.to_vec(),
        };
        let Some(first) = &self.first else {
            self.best = Some(Leaf {
                label: leaf.label.clone(),
                inv: leaf.inv.clone(),
                cert: leaf.cert.clone(),
                path: leaf.path.clone(),
            });
            self.first = Some(leaf);
            return None;
        };
        for known in [Some(first), self.best.as_ref()].into_iter().flatten() {
            if known.cert == leaf.cert {
                // γ maps this leaf onto the known one: v ↦ the known leaf's mass of v's label
                let gamma: Vec<u32> = leaf.label.iter().map(|&l| known.inv[l as usize]).collect();
                let k = common_prefix(&leaf.path, &known.path);
                self.autos.push(gamma);
                return Some(k);
            }
        }
        let better = match &self.best {
            Some(b) => leaf.cert.cmp(&b.cert) == Ordering::Less,
            None => true,
        };
        if better {
            self.best = Some(leaf);
        }
        None
    }
}

fn common_prefix(a: &[u32], b: &[u32]) -> usize {
    a.iter().zip(b).take_while(|(x, y)| x == y).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(masses: usize, cells: &[(usize, usize)]) -> Topology {
        Topology {
            masses,
            left: cells.iter().map(|c| c.0).collect(),
            right: cells.iter().map(|c| c.1).collect(),
        }
    }

    #[test]
    fn parallel_pairs_in_either_order_are_identical() {
        // [# | 3 | 1 ; 2 | 1 | #] and its mirror [# | 1 | 3 ; 1 | 2 | #]
        let a = t(3, &[(0, 1), (0, 1), (1, 2)]);
        let b = t(3, &[(0, 1), (1, 2), (1, 2)]);
        assert_eq!(mirror(&a), t(3, &[(1, 2), (1, 2), (0, 1)]));
        assert!(matches!(same(&a, &b), Same::Mirror(_)));
        assert!(matches!(same(&a, &a), Same::Identical(_)));
        assert!(!is_symmetric(&a));
    }

    #[test]
    fn renumbered_bridge() {
        let a = t(4, &[(0, 1), (1, 3), (0, 2), (2, 3), (1, 2)]);
        let b = t(4, &[(2, 1), (0, 2), (1, 3), (0, 1), (2, 3)]);
        match same(&a, &b) {
            Same::Identical(r) => assert_eq!(r.apply(&a), b),
            other => panic!("{other:?}"),
        }
        assert!(is_symmetric(&a));
    }

    #[test]
    fn many_parallel_chains_are_fast() {
        // 12 chains of 20 cells from end to end: 12! leaves without automorphism pruning
        let (chains, len) = (12, 20);
        let mut cells = Vec::new();
        let masses = chains * (len - 1) + 2;
        for c in 0..chains {
            let mass = |i: usize| {
                if i == 0 {
                    0
                } else if i == len {
                    masses - 1
                } else {
                    1 + c * (len - 1) + (i - 1)
                }
            };
            for i in 0..len {
                cells.push((mass(i), mass(i + 1)));
            }
        }
        let a = t(masses, &cells);
        let c = canonical(&a);
        assert_eq!(c.certificate.cells(), chains * len);
        assert!(is_symmetric(&a));
    }
}
