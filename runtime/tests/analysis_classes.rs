//! The break search tries one cell per class of interchangeable cells (same masses, same
//! kind — the variant and how its private controls reach it — and the same shared
//! controls). Its answers equal the search over every cell (a layout without kinds), for
//! arrays with a control per cell, private controls of different gains, several inputs per
//! cell, different params, groups shared by several cells, in parallel, in series and in
//! grids; the greedy search (k ≥ 2 beyond the exact limit) as well as the exhaustive one.
//! And the MCLU (max-flow by Dinic's algorithm) against the smallest cut found by trying
//! every set of cells, on random arrays, and on 100,000 cells in parallel and in series.

use cellarray::analysis::{self, Layout, Robustness};

const CELLS: &str = "\
cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }
cell Two { param k = 1.0; input a; input b; force = k*(xR - xL) + a + 2*b; }
";

fn compile(text: &str) -> cellc::ir::Module {
    let c = cellc::compile_str("<test>", &format!("{CELLS}{text}"));
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

/// The robustness of array `A` with the layout's kinds (as `cellc analyze`), and with every
/// cell its own class.
fn both(model: &cellc::ir::Module, exact_limit: usize) -> (Robustness, Robustness) {
    let ss = cellc::stamp::stamp(model, "A").unwrap();
    let layout = cellc::transform::layout(model.array("A").unwrap());
    let no_kinds = Layout {
        cell_kind: vec![],
        ..layout.clone()
    };
    let n = layout.cells();
    let counts = vec![ss.structure.cells.len() / n; n];
    let ff = analysis::force_function(&ss, &layout).unwrap();
    let props = analysis::properties(&ff).unwrap();
    let run = |lay: &Layout| {
        let mut statics = analysis::StaticArray::new(&ss, lay, &counts).unwrap();
        analysis::robustness(lay, props.max_force, 3, exact_limit, |sub| {
            statics.sub_force_function(sub)
        })
        .unwrap()
    };
    (run(&layout), run(&no_kinds))
}

fn same(what: &str, a: &Robustness, b: &Robustness) {
    assert_eq!(a.mclu, b.mclu, "{what}");
    assert_eq!(a.critical_cell, b.critical_cell, "{what}");
    assert!(
        (a.critical_cell_loss - b.critical_cell_loss).abs() <= 1e-12,
        "{what}"
    );
    assert_eq!(a.wfff.len(), b.wfff.len(), "{what}");
    for (x, y) in a.wfff.iter().zip(&b.wfff) {
        assert_eq!(x.broken, y.broken, "{what}: k = {}", x.k);
        let tol = 1e-12 * (1.0 + y.max_force.abs());
        assert!(
            (x.max_force - y.max_force).abs() <= tol,
            "{what}: k = {}",
            x.k
        );
        assert!(
            (x.stiffness - y.stiffness).abs() <= 1e-12 * (1.0 + y.stiffness.abs()),
            "{what}"
        );
        assert_eq!(x.sensitivity.len(), y.sensitivity.len(), "{what}");
        for (s, t) in x.sensitivity.iter().zip(&y.sensitivity) {
            assert!(
                (s - t).abs() <= 1e-12 * (1.0 + t.abs()),
                "{what}: k = {}",
                x.k
            );
        }
    }
}

fn mask(n: usize) -> String {
    format!("{:X}", (1u128 << n) - 1)
}

#[test]
fn the_class_search_finds_what_the_search_over_every_cell_finds() {
    let p = mask(8);
    let cases = [
        (
            "8 in parallel, a control each",
            format!("array A {{ cell = Spring; mass = 1; fingerprint = [# | {p} ; 8 | #]; }}"),
        ),
        (
            "8 in parallel, private controls of different gains",
            format!(
                "array A {{ cell = Spring; mass = 1; fingerprint = [# | {p} ; 8 | #]; \
                 group a = [1..3]; group b = [4] gain 3; group c = [5] gain 0.5; group d = [6]; \
                 group e = [7] gain 3; group f = [8] gain 0.5; }}"
            ),
        ),
        (
            "8 in parallel, different params",
            format!(
                "array A {{ cell = Spring; cell 2 = Spring(k = 5); cell 7 = Spring(k = 5); \
                 cell 4 = Spring(k = 0.2); mass = 1; fingerprint = [# | {p} ; 8 | #]; }}"
            ),
        ),
        (
            "two inputs per cell",
            format!("array A {{ cell = Two; mass = 1; fingerprint = [# | {p} ; 8 | #]; }}"),
        ),
        (
            "two inputs per cell, one of them grouped",
            format!(
                "array A {{ cell = Two; mass = 1; fingerprint = [# | {p} ; 8 | #]; \
                 group all = [1..8] drives a; group b1 = [1] drives b; group b2 = [2] drives b gain 2; \
                 group b3 = [3] drives b; group b4 = [4] drives b; group b5 = [5] drives b; group b6 = [6] drives b; \
                 group b7 = [7] drives b; group b8 = [8] drives b; }}"
            ),
        ),
        (
            "series of parallel layers",
            "array A { cell = Spring; cell 3 = Spring(k = 2); mass = 1; \
             fingerprint = [# | 7 | 3 | 7 ; 3 | 2 | 3 | #]; }"
                .to_string(),
        ),
        (
            "thesis 6 without groups",
            "array A { cell = Spring; mass = 1; fingerprint = [# | 3 | 1 | 3 | 1 ; 2 | 1 | 2 | 1 | #]; }"
                .to_string(),
        ),
    ];
    for (what, text) in &cases {
        let model = compile(text);
        for exact_limit in [1, 5000] {
            let (classes, every) = both(&model, exact_limit);
            same(
                &format!("{what} (exact limit {exact_limit})"),
                &classes,
                &every,
            );
        }
    }
}

/// Whether the ends stay joined (through cells, either way) without the cells in `cut`.
fn joined(layout: &Layout, cut: u32) -> bool {
    let mut seen = vec![false; layout.masses];
    seen[0] = true;
    let mut changed = true;
    while changed {
        changed = false;
        for c in (0..layout.cells()).filter(|&c| cut & (1 << c) == 0) {
            let (a, b) = (layout.left[c], layout.right[c]);
            if seen[a] != seen[b] {
                seen[a] = true;
                seen[b] = true;
                changed = true;
            }
        }
    }
    seen[layout.masses - 1]
}

#[test]
fn mclu_is_the_smallest_cut_on_random_arrays() {
    // the fewest cells whose removal separates the ends, by trying every set of cells
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    for _ in 0..300 {
        let masses = 2 + next(5);
        let cells = 1 + next(11);
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for _ in 0..cells {
            let a = next(masses);
            let mut b = next(masses);
            if a == b {
                b = (a + 1) % masses;
            }
            left.push(a.min(b));
            right.push(a.max(b));
        }
        let layout = Layout {
            masses,
            left,
            right,
            control_cells: vec![],
            cell_kind: vec![],
        };
        let smallest = (0..1u32 << cells)
            .filter(|&cut| !joined(&layout, cut))
            .map(|cut| cut.count_ones() as usize)
            .min()
            .unwrap_or(0);
        assert_eq!(analysis::graph::mclu(&layout), smallest, "{layout:?}");
    }
    // 100,000 cells in parallel, and as many in series
    let n = 100_000;
    let parallel = Layout {
        masses: 2,
        left: vec![0; n],
        right: vec![1; n],
        control_cells: vec![],
        cell_kind: vec![],
    };
    assert_eq!(analysis::graph::mclu(&parallel), n);
    let series = Layout {
        masses: n + 1,
        left: (0..n).collect(),
        right: (1..=n).collect(),
        control_cells: vec![],
        cell_kind: vec![],
    };
    assert_eq!(analysis::graph::mclu(&series), 1);
}
