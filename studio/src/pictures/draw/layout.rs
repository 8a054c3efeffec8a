//! The layered layout behind every drawing: nodes (masses, system nodes) in columns by
//! layer, left to right, and edges (cells, elements) between them, each through one slot of
//! every gap it crosses, ordered within each layer to have as few crossings as we can find.
//!
//! Steps (the Sugiyama scheme): orient the edges so that they form no cycle (a depth-first
//! search from the first node reverses its back edges), put each node in the layer of its
//! longest path from a source, add a dummy point in every layer an edge passes through, then
//! order each layer. The order is exact (dynamic programming over the layers, every
//! permutation of each layer) when the layers are small enough, else barycenter sweeps with
//! adjacent swaps. In a gap, the slots are sorted by the positions of the edge pieces' two
//! ends, so two pieces cross exactly when their ends are in opposite orders: the drawing has
//! exactly [`Layout::crossings`] crossings.

/// A directed multigraph to lay out: `edges[e] = (from, to)`.
#[derive(Clone, Debug)]
pub struct Graph {
    pub nodes: usize,
    pub edges: Vec<(usize, usize)>,
    /// A node to be alone in the last layer (an array's right end).
    pub last: Option<usize>,
}

/// One position in a layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Item {
    Node(usize),
    /// Edge `e` passing through this layer.
    Dummy(usize),
}

/// One piece of an edge between adjacent layers `gap` and `gap + 1`: the positions of its
/// ends in those layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Piece {
    pub edge: usize,
    pub top: usize,
    pub bottom: usize,
}

#[derive(Clone, Debug)]
pub struct Layout {
    pub layer: Vec<usize>,
    /// Per layer, its items top to bottom.
    pub order: Vec<Vec<Item>>,
    /// Per edge: was it reversed (drawn from its `to` node), and the layers it spans.
    pub reversed: Vec<bool>,
    pub span: Vec<(usize, usize)>,
    /// Per edge, its ends as oriented (lower layer first).
    pub ends: Vec<(usize, usize)>,
    /// Per gap, its pieces in slot order (top to bottom).
    pub gaps: Vec<Vec<Piece>>,
}

/// Exact ordering while every gap has at most this many pairs of layer permutations.
const EXACT_PAIRS: usize = 20_000;
/// Exact ordering while a layer has at most this many items (8! = 40,320 permutations).
const EXACT_ITEMS: usize = 7;

impl Layout {
    pub fn new(g: &Graph) -> Layout {
        let n = g.nodes;
        let reversed = back_edges(g);
        let oriented: Vec<(usize, usize)> = g
            .edges
            .iter()
            .zip(&reversed)
            .map(|(&(a, b), &r)| if r { (b, a) } else { (a, b) })
            .collect();
        let mut layer = longest_path(n, &oriented);
        if let Some(l) = g.last {
            let top = (0..n).filter(|&v| v != l).map(|v| layer[v]).max();
            if let Some(top) = top {
                if layer[l] <= top {
                    layer[l] = top + 1;
                }
            }
        }
        let layers = layer.iter().copied().max().map_or(0, |m| m + 1);
        let mut order: Vec<Vec<Item>> = vec![Vec::new(); layers];
        for v in 0..n {
            order[layer[v]].push(Item::Node(v));
        }
        let mut span = Vec::with_capacity(oriented.len());
        for (e, &(a, b)) in oriented.iter().enumerate() {
            let (la, lb) = (layer[a], layer[b]);
            span.push((la, lb));
            for layer in order.iter_mut().take(lb).skip(la + 1) {
                layer.push(Item::Dummy(e));
            }
        }
        let mut lay = Layout {
            layer,
            order,
            reversed,
            span,
            ends: oriented.clone(),
            gaps: Vec::new(),
        };
        let ends: Vec<(usize, usize)> = oriented;
        lay.minimise(&ends);
        lay.gaps = lay.pieces(&ends);
        for gap in &mut lay.gaps {
            gap.sort_by_key(|p| (p.top, p.bottom, p.edge));
        }
        lay
    }

    /// The item of edge `e` (oriented ends `ends[e]`) in layer `l`.
    fn item_of(&self, ends: &[(usize, usize)], e: usize, l: usize) -> Item {
        let (a, b) = ends[e];
        if self.layer[a] == l {
            Item::Node(a)
        } else if self.layer[b] == l {
            Item::Node(b)
        } else {
            Item::Dummy(e)
        }
    }

    /// Per gap, the pieces with the current order (unsorted).
    fn pieces(&self, ends: &[(usize, usize)]) -> Vec<Vec<Piece>> {
        let pos = self.positions();
        let layers = self.order.len();
        let mut gaps = vec![Vec::new(); layers.saturating_sub(1)];
        for (e, &(la, lb)) in self.span.iter().enumerate() {
            for (l, gap) in gaps.iter_mut().enumerate().take(lb).skip(la) {
                let top = pos[&self.item_of(ends, e, l)];
                let bottom = pos[&self.item_of(ends, e, l + 1)];
                gap.push(Piece {
                    edge: e,
                    top,
                    bottom,
                });
            }
        }
        gaps
    }

    fn positions(&self) -> std::collections::HashMap<Item, usize> {
        let mut pos = std::collections::HashMap::new();
        for layer in &self.order {
            for (i, &it) in layer.iter().enumerate() {
                pos.insert(it, i);
            }
        }
        pos
    }

    /// Crossings of the drawing: pairs of pieces in one gap whose ends are in opposite
    /// orders.
    pub fn crossings(&self) -> usize {
        self.gaps.iter().map(|g| gap_crossings(g)).sum()
    }

    fn minimise(&mut self, ends: &[(usize, usize)]) {
        let layers = self.order.len();
        if layers < 2 {
            return;
        }
        let exact = self.order.iter().all(|l| l.len() <= EXACT_ITEMS)
            && self.order.windows(2).all(|w| {
                factorial(w[0].len()).saturating_mul(factorial(w[1].len())) <= EXACT_PAIRS
            });
        if exact {
            self.exact(ends);
        } else {
            self.heuristic(ends);
        }
    }

    /// For each gap, the pieces as (item in layer l, item in layer l + 1).
    fn gap_items(&self, ends: &[(usize, usize)]) -> Vec<Vec<(Item, Item)>> {
        let mut gaps = vec![Vec::new(); self.order.len() - 1];
        for (e, &(la, lb)) in self.span.iter().enumerate() {
            for (l, gap) in gaps.iter_mut().enumerate().take(lb).skip(la) {
                gap.push((self.item_of(ends, e, l), self.item_of(ends, e, l + 1)));
            }
        }
        gaps
    }

    /// Dynamic programming over the layers: the best permutation of each layer given the
    /// previous one; ties go to the permutation found first (the identity first).
    fn exact(&mut self, ends: &[(usize, usize)]) {
        let gaps = self.gap_items(ends);
        let perms: Vec<Vec<Vec<usize>>> =
            self.order.iter().map(|l| permutations(l.len())).collect();
        // cost[l][p]: fewest crossings in gaps before layer l with layer l in permutation p
        let mut cost: Vec<Vec<usize>> = vec![vec![0; perms[0].len()]];
        let mut from: Vec<Vec<usize>> = vec![vec![0; perms[0].len()]];
        for l in 1..self.order.len() {
            let mut c = vec![usize::MAX; perms[l].len()];
            let mut f = vec![0; perms[l].len()];
            let idx = |layer: usize, it: Item| {
                self.order[layer].iter().position(|&x| x == it).unwrap_or(0)
            };
            let pieces: Vec<(usize, usize)> = gaps[l - 1]
                .iter()
                .map(|&(a, b)| (idx(l - 1, a), idx(l, b)))
                .collect();
            for (q, pq) in perms[l].iter().enumerate() {
                for (p, pp) in perms[l - 1].iter().enumerate() {
                    if cost[l - 1][p] >= c[q] {
                        continue;
                    }
                    let mapped: Vec<Piece> = pieces
                        .iter()
                        .map(|&(a, b)| Piece {
                            edge: 0,
                            top: pp[a],
                            bottom: pq[b],
                        })
                        .collect();
                    let total = cost[l - 1][p] + gap_crossings(&mapped);
                    if total < c[q] {
                        c[q] = total;
                        f[q] = p;
                    }
                }
            }
            cost.push(c);
            from.push(f);
        }
        let last = self.order.len() - 1;
        let mut best = 0;
        for (q, &v) in cost[last].iter().enumerate() {
            if v < cost[last][best] {
                best = q;
            }
        }
        let mut choice = vec![0; self.order.len()];
        choice[last] = best;
        for l in (1..=last).rev() {
            choice[l - 1] = from[l][choice[l]];
        }
        for (l, layer) in self.order.iter_mut().enumerate() {
            // perm[i] = new position of item i
            let perm = &perms[l][choice[l]];
            let mut next = layer.clone();
            for (i, &it) in layer.iter().enumerate() {
                next[perm[i]] = it;
            }
            *layer = next;
        }
    }

    /// Barycenter sweeps down and up, then adjacent swaps while they help; the best order
    /// seen is kept.
    fn heuristic(&mut self, ends: &[(usize, usize)]) {
        let total = |s: &Layout| {
            let gaps = s.pieces(ends);
            gaps.iter().map(|g| gap_crossings(g)).sum::<usize>()
        };
        let mut best = self.order.clone();
        let mut best_cost = total(self);
        for round in 0..8 {
            let down = round % 2 == 0;
            let layers = self.order.len();
            let seq: Vec<usize> = if down {
                (1..layers).collect()
            } else {
                (0..layers - 1).rev().collect()
            };
            for l in seq {
                let pos = self.positions();
                let gi = self.gap_items(ends);
                let gap = if down { &gi[l - 1] } else { &gi[l] };
                let mut sum: std::collections::HashMap<Item, (f64, usize)> = Default::default();
                for &(a, b) in gap {
                    let (mine, other) = if down { (b, a) } else { (a, b) };
                    let e = sum.entry(mine).or_insert((0.0, 0));
                    e.0 += pos[&other] as f64;
                    e.1 += 1;
                }
                let mut keyed: Vec<(f64, usize, Item)> = self.order[l]
                    .iter()
                    .enumerate()
                    .map(|(i, &it)| {
                        let bc = sum.get(&it).map_or(i as f64, |&(s, c)| s / c as f64);
                        (bc, i, it)
                    })
                    .collect();
                keyed.sort_by(|x, y| {
                    x.0.partial_cmp(&y.0)
                        .unwrap_or(std::cmp::Ordering::Equal)
                        .then(x.1.cmp(&y.1))
                });
                self.order[l] = keyed.into_iter().map(|k| k.2).collect();
            }
            let c = total(self);
            if c < best_cost {
                best_cost = c;
                best = self.order.clone();
            }
        }
        self.order = best;
        if self.order.iter().map(Vec::len).sum::<usize>() > 200 {
            return;
        }
        // adjacent swaps (transpose), a bounded number of passes
        for _ in 0..4 {
            let mut improved = false;
            for l in 0..self.order.len() {
                for i in 0..self.order[l].len().saturating_sub(1) {
                    self.order[l].swap(i, i + 1);
                    let c = total(self);
                    if c < best_cost {
                        best_cost = c;
                        improved = true;
                    } else {
                        self.order[l].swap(i, i + 1);
                    }
                }
            }
            if !improved {
                break;
            }
        }
    }
}

/// Pairs of pieces whose ends are in opposite orders.
pub fn gap_crossings(pieces: &[Piece]) -> usize {
    let mut n = 0;
    for (i, p) in pieces.iter().enumerate() {
        for q in &pieces[i + 1..] {
            if (p.top < q.top && p.bottom > q.bottom) || (p.top > q.top && p.bottom < q.bottom) {
                n += 1;
            }
        }
    }
    n
}

fn factorial(n: usize) -> usize {
    (1..=n).fold(1usize, |a, b| a.saturating_mul(b))
}

/// Every permutation of 0..n as "new position of item i", the identity first
/// (lexicographic).
fn permutations(n: usize) -> Vec<Vec<usize>> {
    let mut p: Vec<usize> = (0..n).collect();
    let mut out = vec![p.clone()];
    loop {
        let Some(i) = (1..n).rev().find(|&i| p[i - 1] < p[i]) else {
            return out;
        };
        let j = (i..n).rev().find(|&j| p[j] > p[i - 1]).unwrap_or(i);
        p.swap(i - 1, j);
        p[i..].reverse();
        out.push(p.clone());
    }
}

/// Edges to reverse so that the graph has no cycle: the back edges of an iterative
/// depth-first search from node 0, then from each node not yet reached.
pub fn back_edges(g: &Graph) -> Vec<bool> {
    let n = g.nodes;
    let mut out: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (e, &(a, b)) in g.edges.iter().enumerate() {
        out[a].push((b, e));
    }
    // 0 = new, 1 = on the stack, 2 = done
    let mut state = vec![0u8; n];
    let mut rev = vec![false; g.edges.len()];
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            if *i < out[v].len() {
                let (w, e) = out[v][*i];
                *i += 1;
                match state[w] {
                    0 => {
                        state[w] = 1;
                        stack.push((w, 0));
                    }
                    1 => rev[e] = true,
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    // a self-loop stays as it is (it spans no layer)
    for (e, &(a, b)) in g.edges.iter().enumerate() {
        if a == b {
            rev[e] = false;
        }
    }
    rev
}

/// The layer of each node: its longest path from a source (Kahn's order).
pub fn longest_path(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut indeg = vec![0usize; n];
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(a, b) in edges {
        if a != b {
            out[a].push(b);
            indeg[b] += 1;
        }
    }
    let mut layer = vec![0usize; n];
    let mut queue: std::collections::VecDeque<usize> = (0..n).filter(|&v| indeg[v] == 0).collect();
    while let Some(v) = queue.pop_front() {
        for &w in &out[v] {
            layer[w] = layer[w].max(layer[v] + 1);
            indeg[w] -= 1;
            if indeg[w] == 0 {
                queue.push_back(w);
            }
        }
    }
    layer
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_all_distinct_identity_first() {
        let p = permutations(4);
        assert_eq!(p.len(), 24);
        assert_eq!(p[0], vec![0, 1, 2, 3]);
        let set: std::collections::HashSet<_> = p.iter().collect();
        assert_eq!(set.len(), 24);
    }

    #[test]
    fn a_cycle_is_broken_and_every_edge_goes_forward() {
        // 0 -> 1 -> 2 -> 1 -> 3
        let g = Graph {
            nodes: 4,
            edges: vec![(0, 1), (1, 2), (2, 1), (1, 3)],
            last: Some(3),
        };
        let l = Layout::new(&g);
        for &(a, b) in &l.span {
            assert!(a < b, "{:?}", l.span);
        }
        assert_eq!(l.layer[3], 3);
    }
}
