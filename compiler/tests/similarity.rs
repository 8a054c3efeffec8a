//! The similarity distance (`cellc::topology::similarity`) against brute force: a breadth-first
//! search over the thesis's transforms written here from scratch (its own canonical form by
//! permutation, its own sub-array test and mirror, its own additions run backwards as
//! removals), for every pair of topologies up to 5 cells and a seeded sample at 6; and the
//! distance's properties: d(A, A) = 0, symmetry, d(A, mirror A) ≤ 1, the triangle inequality.

use std::collections::{HashMap, HashSet, VecDeque};

use cellc::topology::canon;
use cellc::topology::enumerate;
use cellc::topology::similarity::{self, Roots, Step};
use cellc::topology::subarray;
use cellc::topology::Topology;

// ------------------------------------------------------------------ the brute force

/// A partial array: its number of masses and its cells as (left, right), sorted. Masses may
/// be unconnected (an added mass not yet joined); nothing marks the ends.
type Graph = (usize, Vec<(usize, usize)>);

fn graph(t: &Topology) -> Graph {
    let mut cells: Vec<(usize, usize)> = t
        .left
        .iter()
        .copied()
        .zip(t.right.iter().copied())
        .collect();
    cells.sort_unstable();
    (t.masses, cells)
}

/// All permutations of `v` (Heap's algorithm would do; recursion is plainer).
fn permutations(v: &[usize]) -> Vec<Vec<usize>> {
    if v.len() <= 1 {
        return vec![v.to_vec()];
    }
    let mut out = Vec::new();
    for i in 0..v.len() {
        let mut rest = v.to_vec();
        let x = rest.remove(i);
        for mut p in permutations(&rest) {
            p.insert(0, x);
            out.push(p);
        }
    }
    out
}

/// The canonical form: the least sorted cell list over every renumbering of the masses that
/// keeps them ordered by (cells in, cells out) — only masses of equal degrees are permuted.
fn canonical(g: &Graph) -> Graph {
    let (m, cells) = g;
    let mut deg = vec![(0usize, 0usize); *m];
    for &(l, r) in cells {
        deg[l].1 += 1;
        deg[r].0 += 1;
    }
    let mut order: Vec<usize> = (0..*m).collect();
    order.sort_by_key(|&v| deg[v]);
    // groups of equal degrees, each permuted independently
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &v in &order {
        match groups.last_mut() {
            Some(g) if deg[g[0]] == deg[v] => g.push(v),
            _ => groups.push(vec![v]),
        }
    }
    let mut best: Option<Vec<(usize, usize)>> = None;
    let choices: Vec<Vec<Vec<usize>>> = groups.iter().map(|g| permutations(g)).collect();
    let mut idx = vec![0usize; groups.len()];
    loop {
        let mut label = vec![0usize; *m];
        let mut next = 0;
        for (gi, &k) in idx.iter().enumerate() {
            for &v in &choices[gi][k] {
                label[v] = next;
                next += 1;
            }
        }
        let mut c: Vec<(usize, usize)> = cells.iter().map(|&(l, r)| (label[l], label[r])).collect();
        c.sort_unstable();
        if best.as_ref().is_none_or(|b| c < *b) {
            best = Some(c);
        }
        // the next combination
        let mut i = 0;
        while i < idx.len() {
            idx[i] += 1;
            if idx[i] < choices[i].len() {
                break;
            }
            idx[i] = 0;
            i += 1;
        }
        if i == idx.len() {
            break;
        }
    }
    (*m, best.unwrap_or_default())
}

/// Degrees (in, out) of every mass.
fn degrees(g: &Graph) -> Vec<(usize, usize)> {
    let mut deg = vec![(0, 0); g.0];
    for &(l, r) in &g.1 {
        deg[l].1 += 1;
        deg[r].0 += 1;
    }
    deg
}

/// Whether `g` is an array: at least one cell, every mass touched, exactly one mass no cell
/// enters and one no cell leaves, every mass reached from the first and reaching the last.
fn is_array(g: &Graph) -> bool {
    let deg = degrees(g);
    if g.1.is_empty() || deg.iter().any(|&(i, o)| i + o == 0) {
        return false;
    }
    let sources: Vec<usize> = (0..g.0).filter(|&v| deg[v].0 == 0).collect();
    let sinks: Vec<usize> = (0..g.0).filter(|&v| deg[v].1 == 0).collect();
    if sources.len() != 1 || sinks.len() != 1 {
        return false;
    }
    let reach = |from: usize, forward: bool| {
        let mut seen = vec![false; g.0];
        let mut stack = vec![from];
        seen[from] = true;
        while let Some(v) = stack.pop() {
            for &(l, r) in &g.1 {
                let (a, b) = if forward { (l, r) } else { (r, l) };
                if a == v && !seen[b] {
                    seen[b] = true;
                    stack.push(b);
                }
            }
        }
        seen
    };
    let (f, b) = (reach(sources[0], true), reach(sinks[0], false));
    (0..g.0).all(|v| f[v] && b[v])
}

/// Every sub-array mirror of the array `g`, written independently of the library: the cells
/// of S reversed and their one left mass and one right mass exchanged.
fn mirrors(g: &Graph) -> Vec<Graph> {
    let n = g.1.len();
    let deg = degrees(g);
    let is_end = |v: usize| deg[v].0 == 0 || deg[v].1 == 0;
    let mut out = Vec::new();
    for mask in 1u32..(1 << n) {
        let inside = |c: usize| mask >> c & 1 == 1;
        let mut sin = vec![0; g.0];
        let mut sout = vec![0; g.0];
        let mut other = vec![false; g.0];
        for (c, &(l, r)) in g.1.iter().enumerate() {
            if inside(c) {
                sout[l] += 1;
                sin[r] += 1;
            } else {
                other[l] = true;
                other[r] = true;
            }
        }
        let touched: Vec<usize> = (0..g.0).filter(|&v| sin[v] + sout[v] > 0).collect();
        let boundary: Vec<usize> = touched
            .iter()
            .copied()
            .filter(|&v| other[v] || is_end(v))
            .collect();
        let p: Vec<usize> = boundary.iter().copied().filter(|&v| sin[v] == 0).collect();
        let q: Vec<usize> = boundary.iter().copied().filter(|&v| sout[v] == 0).collect();
        if p.len() != 1 || q.len() != 1 || p.len() + q.len() != boundary.len() {
            continue;
        }
        // S alone must be an array from p to q
        let s_cells: Vec<(usize, usize)> =
            g.1.iter()
                .enumerate()
                .filter(|(c, _)| inside(*c))
                .map(|(_, &e)| e)
                .collect();
        let mut local = vec![usize::MAX; g.0];
        for (i, &v) in touched.iter().enumerate() {
            local[v] = i;
        }
        let sub: Graph = (
            touched.len(),
            s_cells.iter().map(|&(l, r)| (local[l], local[r])).collect(),
        );
        if !is_array(&sub) || degrees(&sub)[local[p[0]]].0 != 0 || degrees(&sub)[local[q[0]]].1 != 0
        {
            continue;
        }
        let swap = |v: usize| {
            if v == p[0] {
                q[0]
            } else if v == q[0] {
                p[0]
            } else {
                v
            }
        };
        let mut cells = g.1.clone();
        for (c, e) in cells.iter_mut().enumerate() {
            if inside(c) {
                *e = (swap(e.1), swap(e.0));
            }
        }
        cells.sort_unstable();
        out.push((g.0, cells));
    }
    out
}

/// The removals from `g`: one cell, or one mass no cell touches.
fn removals(g: &Graph) -> Vec<Graph> {
    let mut out = Vec::new();
    for c in 0..g.1.len() {
        let mut cells = g.1.clone();
        cells.remove(c);
        out.push((g.0, cells));
    }
    let deg = degrees(g);
    for v in (0..g.0).filter(|&v| deg[v].0 + deg[v].1 == 0) {
        let cells =
            g.1.iter()
                .map(|&(l, r)| (l - usize::from(l > v), r - usize::from(r > v)))
                .collect();
        out.push((g.0 - 1, cells));
    }
    out
}

/// Breadth first from an array: mirrors first, then removals (the steps from a root to the
/// array, run backwards: additions, then mirrors). The least number of steps to every
/// partial array that is an array (a root).
fn roots_by_bfs(t: &Topology) -> HashMap<Graph, usize> {
    let start = canonical(&graph(t));
    // phase 0: mirrors only; phase 1: removals only
    let mut dist: HashMap<(Graph, u8), usize> = HashMap::new();
    let mut queue = VecDeque::new();
    dist.insert((start.clone(), 0), 0);
    queue.push_back((start, 0u8));
    while let Some((g, phase)) = queue.pop_front() {
        let d = dist[&(g.clone(), phase)];
        let mut next: Vec<(Graph, u8)> = removals(&g).into_iter().map(|h| (h, 1)).collect();
        if phase == 0 {
            next.extend(mirrors(&g).into_iter().map(|h| (h, 0)));
        }
        for (h, ph) in next {
            let key = (canonical(&h), ph);
            if !dist.contains_key(&key) {
                dist.insert(key.clone(), d + 1);
                queue.push_back(key);
            }
        }
    }
    let mut roots: HashMap<Graph, usize> = HashMap::new();
    for ((g, _), d) in dist {
        if is_array(&g) {
            let e = roots.entry(g).or_insert(d);
            *e = (*e).min(d);
        }
    }
    roots
}

fn bfs_distance(a: &HashMap<Graph, usize>, b: &HashMap<Graph, usize>) -> usize {
    a.iter()
        .filter_map(|(g, da)| b.get(g).map(|db| da + db))
        .min()
        .expect("one cell is a common root")
}

// ------------------------------------------------------------------ the arrays

/// One topology per class of identical ones with `n` cells.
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

/// A small seeded generator (splitmix64), so the sample is the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

// ------------------------------------------------------------------ the tests

#[test]
fn the_distance_equals_a_breadth_first_search_over_the_transforms() {
    let small: Vec<Topology> = (1..=5).flat_map(classes).collect();
    let lib: Vec<Roots> = small.iter().map(|t| Roots::new(t).unwrap()).collect();
    let bfs: Vec<HashMap<Graph, usize>> = small.iter().map(roots_by_bfs).collect();
    let mut pairs = 0;
    for i in 0..small.len() {
        for j in 0..small.len() {
            let d = similarity::distance_between(&lib[i], &lib[j]);
            assert_eq!(
                d,
                bfs_distance(&bfs[i], &bfs[j]),
                "{} vs {}",
                similarity::array_text(&small[i]),
                similarity::array_text(&small[j])
            );
            pairs += 1;
        }
    }
    assert!(pairs > 1000, "{pairs} pairs");
    // a seeded sample at 6 cells, against each other and against the smaller ones
    let six = classes(6);
    let mut rng = Rng(31);
    for _ in 0..12 {
        let a = &six[rng.below(six.len())];
        let b = if rng.below(2) == 0 {
            &six[rng.below(six.len())]
        } else {
            &small[rng.below(small.len())]
        };
        let d = similarity::similarity(a, b).unwrap().distance;
        assert_eq!(
            d,
            bfs_distance(&roots_by_bfs(a), &roots_by_bfs(b)),
            "{} vs {}",
            similarity::array_text(a),
            similarity::array_text(b)
        );
    }
}

#[test]
fn every_route_leads_from_the_root_to_its_array_in_as_many_steps_as_the_distance() {
    for n in 1..=5 {
        let cs = classes(n);
        for a in &cs {
            for b in cs.iter().chain(classes(n.saturating_sub(1).max(1)).iter()) {
                let s = similarity::similarity(a, b).unwrap();
                assert_eq!(s.distance, s.a.steps.len() + s.b.steps.len());
                for (route, t) in [(&s.a, a), (&s.b, b)] {
                    // the route's additions grow the root into `grown`, whose mirrors give t
                    let adds = route
                        .steps
                        .iter()
                        .filter(|s| !matches!(s, Step::Mirror { .. }))
                        .count();
                    let root_size = route.root_cells.len()
                        + route
                            .root_cells
                            .iter()
                            .flat_map(|&c| [route.grown.left[c], route.grown.right[c]])
                            .collect::<HashSet<_>>()
                            .len();
                    assert_eq!(adds, route.grown.cells() + route.grown.masses - root_size);
                    assert!(matches!(
                        canon::same(&similarity::replay(route), t),
                        canon::Same::Identical(_)
                    ));
                }
            }
        }
    }
}

#[test]
fn identical_is_zero_symmetric_and_a_mirror_image_at_most_one() {
    // every fingerprint, not only the classes the other tests take: at 0 from its class's
    // representative (the distance depends on the class alone)
    for n in 1..=5 {
        enumerate::for_each(n, |fp| {
            let t = fp.to_topology();
            let rep = canon::representative(&t).unwrap().to_topology();
            assert_eq!(
                similarity::similarity(&t, &rep).unwrap().distance,
                0,
                "{fp}"
            );
        });
    }
    let all: Vec<Topology> = (1..=6).flat_map(classes).collect();
    for a in &all {
        let ra = Roots::new(a).unwrap();
        assert_eq!(similarity::distance_between(&ra, &ra), 0);
        let rm = Roots::new(&canon::mirror(a)).unwrap();
        let dm = similarity::distance_between(&ra, &rm);
        assert_eq!(
            dm,
            usize::from(!canon::is_symmetric(a)),
            "{}",
            similarity::array_text(a)
        );
    }
    let five: Vec<Roots> = classes(5).iter().map(|t| Roots::new(t).unwrap()).collect();
    for x in &five {
        for y in &five {
            assert_eq!(
                similarity::distance_between(x, y),
                similarity::distance_between(y, x)
            );
        }
    }
}

/// The triangle inequality d(A, C) ≤ d(A, B) + d(B, C), over every triple of the 85 classes
/// of 1 to 6 cells (614,125 triples): it holds. It is not obvious — the distance is a minimum
/// over roots, and a root of A and B and one of B and C need not share anything — and it is
/// not proven here beyond these sizes.
#[test]
fn the_triangle_inequality_over_every_triple_up_to_six_cells() {
    let all: Vec<Topology> = (1..=6).flat_map(classes).collect();
    assert_eq!(all.len(), 85);
    let roots: Vec<Roots> = all.iter().map(|t| Roots::new(t).unwrap()).collect();
    let n = all.len();
    let mut d = vec![vec![0; n]; n];
    for i in 0..n {
        for j in 0..n {
            d[i][j] = similarity::distance_between(&roots[i], &roots[j]);
        }
    }
    let mut broken = Vec::new();
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                if d[a][c] > d[a][b] + d[b][c] {
                    broken.push((a, b, c));
                }
            }
        }
    }
    let shown: Vec<String> = broken
        .iter()
        .take(3)
        .map(|&(a, b, c)| {
            format!(
                "d({}, {}) = {} > {} + {}",
                similarity::array_text(&all[a]),
                similarity::array_text(&all[c]),
                d[a][c],
                d[a][b],
                d[b][c]
            )
        })
        .collect();
    assert!(
        broken.is_empty(),
        "{} triples break it, e.g. {shown:?}",
        broken.len()
    );
}

#[test]
fn sub_array_mirrors_are_their_own_inverse_and_keep_arrays_valid() {
    for n in 1..=6 {
        for t in classes(n) {
            for s in subarray::sub_arrays(&t) {
                let m = subarray::mirror_sub(&t, &s);
                assert!(m.validate().is_empty());
                assert_eq!(
                    subarray::mirror_sub(&m, &subarray::sub_array(&m, &s.cells).unwrap()),
                    t
                );
            }
            // the library's sub-arrays are the brute force's mirrors, up to renumbering
            let lib: HashSet<Graph> = subarray::sub_arrays(&t)
                .iter()
                .map(|s| canonical(&graph(&subarray::mirror_sub(&t, s))))
                .collect();
            let bfs: HashSet<Graph> = mirrors(&graph(&t)).iter().map(canonical).collect();
            assert_eq!(lib, bfs, "{}", similarity::array_text(&t));
        }
    }
}

#[test]
fn arrays_that_cannot_be_compared_say_why() {
    let big = Topology {
        masses: 2,
        left: vec![0; 17],
        right: vec![1; 17],
    };
    let err = Roots::new(&big).unwrap_err();
    assert!(err.to_string().contains("at most 16 cells"), "{err}");
    assert_eq!(
        similarity::same_cell_type(&["Spring", "Spring"], &["Hill"])
            .unwrap_err()
            .to_string(),
        "the arrays have different cell types: A's cells are `Spring`, B's are `Hill`; the \
         distance counts cells and masses, so it compares arrays of one cell type"
    );
    assert!(similarity::same_cell_type(&["Spring", "Hill"], &["Spring"])
        .unwrap_err()
        .to_string()
        .contains("array A mixes cell types: cell 1 is `Spring` but cell 2 is `Hill`"));
    assert!(similarity::same_cell_type(&["Hill"], &["Hill", "Hill"]).is_ok());
}
