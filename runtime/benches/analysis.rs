//! Time of the static analysis of a 1,000-cell array: the force function (static
//! problem from the stamped structure, own sparse LU), the properties, the broadcast table,
//! the exact PMF at p = 0.5 and the MCLU, and the whole analysis with the WFFF for
//! k = 1…3 by static solves of the surviving cells; each against a baseline measured in the
//! same run (the previous path: faer LU of the whole `Aᵀ`, every broken-cell variant
//! re-stamped by the compiler). Then the per-topology path of `enumerate --analyze` on all
//! 8,467 ten-cell topologies, against compiling and stamping each.
//!
//! `cargo bench -p cellarray --bench analysis`

use testkit::bench_model as common;
#[path = "../tests/support/force_reference.rs"]
mod force_reference;

use std::hint::black_box;
use std::time::Instant;

use cellarray::analysis::{self, SubArray};
use cellarray::StateSpace;

/// 100 layers of ten cells in parallel, one control per layer.
fn model(n: usize) -> cellc::ir::Module {
    let groups: String = (0..n / 10)
        .map(|l| format!("group g{l} = [{}..{}] gain 0.5;\n", 10 * l + 1, 10 * l + 10))
        .collect();
    let src = common::source(n, &groups);
    let c = cellc::compile_str("big.cell", &src);
    c.module.expect("compiles")
}

fn restamp(
    work: &mut cellc::ir::Module,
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
            .filter(|t| new_cell[t.cell] != usize::MAX)
            .map(|t| cellc::ir::ControlTarget {
                cell: new_cell[t.cell],
                ..*t
            })
            .collect();
    }
    cellc::stamp::stamp(work, "Big").map_err(|e| e.to_string())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median seconds of `runs` runs of `f`.
fn time(runs: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..runs)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

fn main() {
    let n = 1000;
    let m = model(n);
    let ss = cellc::stamp::stamp(&m, "Big").expect("stamps");
    let lay = cellc::transform::layout(&m.arrays[0]);
    println!(
        "{n} cells: {} states, {} nonzeros in A, {} controls",
        ss.states.len(),
        ss.a.nnz(),
        ss.n_controls
    );
    // the core: force function, properties, broadcast, PMF at 0.5, MCLU
    let core = |ff: &analysis::ForceFunction| {
        let p = analysis::properties(ff).unwrap();
        let rows = analysis::broadcast_rows(&p.sensitivity, 0.0, p.max_force);
        let pmf = analysis::pmf(&p.sensitivity, 0.0, 0.5, 1_000_000).unwrap();
        let cut = analysis::mclu(&lay);
        black_box((&rows, &pmf, cut));
        p
    };
    let p = core(&analysis::force_function(&ss, &lay).unwrap());
    println!(
        "max force {:.4}, stiffness {:.4}, free displacement {:.6}, MCLU {}",
        p.max_force,
        p.stiffness,
        p.free_displacement,
        analysis::mclu(&lay)
    );
    let ff_new = time(21, || {
        black_box(analysis::force_function(black_box(&ss), &lay).unwrap());
    });
    let ff_old = time(21, || {
        black_box(force_reference::force_function(black_box(&ss)).unwrap());
    });
    println!(
        "force function: structure + own sparse LU {:.3} ms; baseline (faer LU of the whole Aᵀ) {:.3} ms",
        ff_new * 1e3,
        ff_old * 1e3
    );
    // the whole analysis as `cellc analyze` runs it (after stamping): force function, core,
    // robustness k = 1…3 by static solves of the surviving cells
    let mut last = None;
    let new = time(5, || {
        let mut statics = analysis::StaticArray::new(&ss, &lay, &[]).unwrap();
        let ff = statics.force_function().unwrap();
        let p = core(&ff);
        let r = analysis::robustness(&lay, p.max_force, 3, 5000, |sub| {
            statics.sub_force_function(sub)
        })
        .unwrap();
        last = Some(r);
    });
    let r = last.unwrap();
    // baseline, the previous path: faer LU of the whole A, every variant re-stamped
    let mut work = m.clone();
    let orig = m.arrays[0].clone();
    let mut last_old = None;
    let old = time(3, || {
        let ff = force_reference::force_function(&ss).unwrap();
        let p = core(&ff);
        let r = analysis::robustness(&lay, p.max_force, 3, 5000, |sub| {
            let ss = restamp(&mut work, &orig, sub).map_err(analysis::AnalysisError::Rebuild)?;
            force_reference::force_function(&ss)
        })
        .unwrap();
        last_old = Some(r);
    });
    let r_old = last_old.unwrap();
    assert_eq!(r.wfff.len(), r_old.wfff.len());
    for (a, b) in r.wfff.iter().zip(&r_old.wfff) {
        assert_eq!(a.broken, b.broken, "both paths find the same worst breaks");
        assert!((a.max_force - b.max_force).abs() <= 1e-9 * b.max_force.abs());
    }
    println!(
        "whole analysis incl. WFFF k = 1…3 (k = 2, 3 greedy: {}): {:.1} ms; baseline (re-stamp every variant, faer LU) {:.1} ms; ratio {:.1}×",
        !r.wfff[2].exact,
        new * 1e3,
        old * 1e3,
        old / new
    );

    // the per-topology path of `enumerate --analyze`: every topology of 10 cells
    let cell = cellc::compile_str(
        "cell.cell",
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n\
         array One { cell = Spring; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let cell_model = cell.module.expect("compiles");
    let cell_ss = cellc::stamp::stamp(&cell_model, "One").unwrap();
    let mut sweep = analysis::Sweep::new(&cell_ss).unwrap();
    let fps: Vec<cellc::topology::Fingerprint> = {
        let mut e = cellc::topology::enumerate::Enumerator::range(10, 0, u128::MAX);
        let mut v = Vec::new();
        while let Some(fp) = e.advance() {
            v.push(fp.clone());
        }
        v
    };
    let per = time(5, || {
        for fp in &fps {
            let layers = fp
                .layers
                .iter()
                .map(|l| l.iter().map(|m| (m.front.as_deref(), m.back)));
            black_box(sweep.analyse_layers(layers).unwrap());
        }
    }) / fps.len() as f64;
    // baseline: the previous path, each topology stamped by the compiler and solved (faer)
    let template = cellc::compile_str(
        "t.cell",
        "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n",
    )
    .module
    .expect("compiles");
    let per_old = time(3, || {
        for fp in &fps {
            let src = format!(
                "cell Spring {{ param k = 1.0; input theta; force = k*(xR - xL) + theta; }}\n\
                 array T {{ cell = Spring; mass = 1; fingerprint = {fp}; }}\n"
            );
            black_box(&template);
            let m = cellc::compile_str("t.cell", &src).module.expect("compiles");
            let a = m.array("T").unwrap();
            let ss = cellc::stamp::stamp(&m, "T").unwrap();
            let ff = analysis::force_function(&ss, &cellc::transform::layout(a)).unwrap();
            black_box(analysis::properties(&ff).unwrap());
            black_box(analysis::mclu(&cellc::transform::layout(a)));
        }
    }) / fps.len() as f64;
    println!(
        "enumerate --analyze path, {} topologies of 10 cells: {:.2} µs per topology (one workspace, no allocation); \
         baseline (compile + stamp + solve each) {:.1} µs",
        fps.len(),
        per * 1e6,
        per_old * 1e6
    );
}
