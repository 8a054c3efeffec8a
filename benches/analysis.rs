//! Time of the static analysis (issue 7) of a 1,000-cell array: the force function by sparse
//! LU (`analysis::force_function`), the properties, the broadcast table, the exact PMF at
//! p = 0.5 and the MCLU; then, separately, the critical-cell search (every single break
//! re-stamped by the compiler and re-solved), which dominates.
//!
//! `cargo bench -p cellarray --bench analysis`

#[path = "common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Instant;

use cellarray::analysis::{self, Layout, SubArray};
use cellarray::StateSpace;

/// 100 layers of ten cells in parallel, one control per layer.
fn model(n: usize) -> cellc::ir::Model {
    let groups: String = (0..n / 10)
        .map(|l| format!("group g{l} = [{}..{}] gain 0.5;\n", 10 * l + 1, 10 * l + 10))
        .collect();
    let src = common::source(n, &groups);
    let c = cellc::compile_str("big.cell", &src);
    c.model.expect("compiles")
}

fn layout(a: &cellc::ir::Array) -> Layout {
    Layout {
        masses: a.topology.masses,
        left: a.topology.left.clone(),
        right: a.topology.right.clone(),
        control_cells: a
            .controls
            .iter()
            .map(|c| c.targets.iter().map(|t| t.0).collect())
            .collect(),
        cell_kind: a.cell_variant.clone(),
    }
}

fn restamp(
    work: &mut cellc::ir::Model,
    orig: &cellc::ir::Array,
    sub: &SubArray,
) -> Result<StateSpace, String> {
    let mut new_cell = vec![usize::MAX; orig.topology.cells()];
    for (i, &c) in sub.cells.iter().enumerate() {
        new_cell[c] = i;
    }
    let b = &mut work.arrays[0];
    b.topology = cellc::topology::Topology {
        masses: sub.layout.masses,
        left: sub.layout.left.clone(),
        right: sub.layout.right.clone(),
    };
    b.fingerprint = None;
    b.cell_variant = sub.cells.iter().map(|&c| orig.cell_variant[c]).collect();
    b.mass = sub.masses.iter().map(|&k| orig.mass[k]).collect();
    for (c, o) in b.controls.iter_mut().zip(&orig.controls) {
        c.targets = o
            .targets
            .iter()
            .filter(|t| new_cell[t.0] != usize::MAX)
            .map(|t| (new_cell[t.0], t.1))
            .collect();
    }
    cellc::stamp::stamp(work, "Big").map_err(|e| e.to_string())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n = 1000;
    let m = model(n);
    let ss = cellc::stamp::stamp(&m, "Big").expect("stamps");
    let lay = layout(&m.arrays[0]);
    println!(
        "{n} cells: {} states, {} nonzeros in A, {} controls",
        ss.states.len(),
        ss.a.nnz(),
        ss.n_controls
    );
    let mut core = Vec::new();
    let mut ff_only = Vec::new();
    let mut props = None;
    for _ in 0..21 {
        let t = Instant::now();
        let ff = analysis::force_function(black_box(&ss), &lay).unwrap();
        ff_only.push(t.elapsed().as_secs_f64());
        let p = analysis::properties(&ff).unwrap();
        let rows = analysis::broadcast_rows(&p.sensitivity, 0.0, p.max_force);
        let pmf = analysis::pmf(&p.sensitivity, 0.0, 0.5, 1_000_000).unwrap();
        let cut = analysis::mclu(&lay);
        black_box((&rows, &pmf, cut));
        core.push(t.elapsed().as_secs_f64());
        props = Some((p, pmf.len(), cut));
    }
    let (p, support, cut) = props.unwrap();
    println!(
        "max force {:.4}, stiffness {:.4}, free displacement {:.6}, PMF support {support}, MCLU {cut}",
        p.max_force, p.stiffness, p.free_displacement
    );
    println!(
        "force function (LU of Aᵀ + 2 solves): {:.3} ms (median of 21)",
        median(ff_only) * 1e3
    );
    println!(
        "core analysis (force function, properties, broadcast, PMF, MCLU): {:.3} ms (median of 21)",
        median(core) * 1e3
    );
    let mut work = m.clone();
    let orig = m.arrays[0].clone();
    let t = Instant::now();
    let r = analysis::robustness(&lay, p.max_force, 1, 5000, |sub| {
        restamp(&mut work, &orig, sub)
    })
    .unwrap();
    let single = t.elapsed().as_secs_f64();
    println!(
        "critical cell (1,000 breaks, each re-stamped and re-solved): {:.1} ms, {:.1} µs per break; cell {} loses {:.2}%",
        single * 1e3,
        single / n as f64 * 1e6,
        r.critical_cell + 1,
        100.0 * r.critical_cell_loss
    );
    let t = Instant::now();
    let r = analysis::robustness(&lay, p.max_force, 3, 5000, |sub| {
        restamp(&mut work, &orig, sub)
    })
    .unwrap();
    println!(
        "WFFF k = 1…3 (k = 2, 3 greedy: {}): {:.1} ms",
        !r.wfff[2].exact,
        t.elapsed().as_secs_f64() * 1e3
    );
}
