//! The Newton implicit trapezoid against RK4 at equal accuracy on a stiff nonlinear array:
//! examples/stiffening.cell (the thesis's §5.4.2 strain-stiffening array, four cells in
//! series, isometric) with its inner masses made light, so that the masses' modes are far
//! faster than the cells' own dynamics (b/k ≈ 12 ms); see CASES. Input `sma(1, 0, 2)` on
//! every cell, 4 s.
//!
//! Setup: a dopri5 reference (rtol 1e-12); for each method the largest step t_end/n,
//! n = 2^j, whose end state is within TOL (max |error| / max |reference state|) — printed.
//! Then criterion times one full simulation of each at its step.
//!
//! `cargo bench -p cellarray --bench implicit`
#![allow(clippy::disallowed_methods)] // a benchmark reads and writes its own files

use std::hint::black_box;

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{SparseModel, StateSpace};
use criterion::{criterion_group, criterion_main, Criterion};

const T_END: f64 = 4.0;
const TOL: f64 = 1e-6;
/// (inner masses in kg, damper across each whole cell in N·s/m): the example's cells with
/// light masses, whose fast modes ring (the masses sit on the stiffening springs, the
/// dampers behind them); and with a damper across each cell, which makes those modes
/// dissipative (λ ≈ -b/m = -5·10⁵ /s) — the stiffness an implicit method is for.
const CASES: [(f64, f64); 2] = [(1e-5, 0.0), (1e-6, 0.5)];

fn stiff_array(mass: f64, bp: f64) -> StateSpace {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/stiffening.cell");
    let text = std::fs::read_to_string(path).unwrap();
    let light = text
        .replace("mass = 0.01;", &format!("mass = {mass:e};"))
        .replace("mass 2 = 0.02;", &format!("mass 2 = {mass:e};"))
        .replace("force = f;", &format!("force = f + {bp:?}*(vR - vL);"));
    assert_ne!(light, text);
    let c = cellc::compile_str("stiffening-light.cell", &light);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), "Stiffening4").unwrap()
}

fn drive(ss: &StateSpace) -> Drive {
    Drive {
        signals: ss
            .inputs
            .iter()
            .map(|n| (n == "all").then(|| Signal::parse("sma(1, 0, 2)").unwrap()))
            .collect(),
    }
}

/// End state of a full run, or None if it blew up.
fn end_state(ss: &StateSpace, method: Method) -> Option<Vec<f64>> {
    let mut model = SparseModel::new(ss);
    let mut last = Vec::new();
    let every = match method {
        Method::Dopri5 { .. } => 1,
        _ => usize::MAX,
    };
    simulate(
        &mut model,
        &mut drive(ss),
        method,
        T_END,
        every,
        &mut |_, x, _| last = x.to_vec(),
        &mut |_| {},
    )
    .ok()?;
    last.iter().all(|v| v.is_finite()).then_some(last)
}

fn error(x: &[f64], reference: &[f64]) -> f64 {
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter()
        .zip(reference)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

/// The largest dt = T_END / 2^j with error ≤ TOL, and that error.
fn step_for(ss: &StateSpace, reference: &[f64], make: impl Fn(f64) -> Method) -> (f64, f64) {
    for j in 4..=30 {
        let dt = T_END / f64::from(1u32 << j);
        if let Some(x) = end_state(ss, make(dt)) {
            let e = error(&x, reference);
            if e <= TOL {
                return (dt, e);
            }
        }
    }
    panic!("no step reaches {TOL}");
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("implicit");
    g.sample_size(10);
    for (mass, bp) in CASES {
        let ss = stiff_array(mass, bp);
        let reference = end_state(
            &ss,
            Method::Dopri5 {
                rtol: 1e-12,
                atol: 1e-18,
                dt_out: T_END,
            },
        )
        .unwrap();
        let (dt_trap, e_trap) = step_for(&ss, &reference, |dt| Method::Trapezoid { dt });
        let (dt_rk4, e_rk4) = step_for(&ss, &reference, |dt| Method::Rk4 { dt });
        println!(
            "stiffening array, masses {mass:e} kg, cell damper {bp} N·s/m, t_end {T_END} s, tolerance {TOL:e}:\n  \
             trapezoid (Newton): dt = {dt_trap:e} s ({} steps), end-state error {e_trap:.2e}\n  \
             rk4:                dt = {dt_rk4:e} s ({} steps), end-state error {e_rk4:.2e}",
            (T_END / dt_trap).round(),
            (T_END / dt_rk4).round()
        );
        g.bench_function(format!("trapezoid-newton/m={mass:e},b={bp}"), |b| {
            b.iter(|| black_box(end_state(&ss, Method::Trapezoid { dt: dt_trap })))
        });
        g.bench_function(format!("rk4/m={mass:e},b={bp}"), |b| {
            b.iter(|| black_box(end_state(&ss, Method::Rk4 { dt: dt_rk4 })))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
