//! Static, stochastic and robustness analysis (thesis ch. 5; docs/method.md §9–10) against closed
//! forms, the thesis's qualitative results (ch. 5, Fig. 33–36), Monte Carlo with the
//! runtime's broadcast signal, the steady state of a simulation, and the example models.

#[path = "support/force_reference.rs"]
mod force_reference;

use cellarray::analysis::{self, AnalysisError, ForceFunction, Layout, Properties, SubArray};
use cellarray::integrate::{Inputs, Trapezoid};
use cellarray::signal::Signal;
use cellarray::simulate::Drive;
use cellarray::{Model, SparseModel, StateSpace};

const SPRING: &str = "cell Spring { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n";
/// The same cell with a damper, so that simulations settle (static gains are the spring's).
const DAMPED: &str = "cell Spring { param k = 1.0; param b = 0.5; input theta; force = k*(xR - xL) + b*(vR - vL) + theta; }\n";

fn compile(text: &str) -> cellc::ir::Module {
    let c = cellc::compile_str("<test>", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

/// Re-stamp the array without the cells `sub` dropped (what `cellc analyze` does).
fn restamp(model: &cellc::ir::Module, name: &str, sub: &SubArray) -> Result<StateSpace, String> {
    let mut m = model.clone();
    let ai = m.arrays.iter().position(|a| a.name == name).unwrap();
    let a = m.arrays[ai].clone();
    let mut new_cell = vec![usize::MAX; a.topology.cells()];
    for (i, &c) in sub.cells.iter().enumerate() {
        new_cell[c] = i;
    }
    let b = &mut m.arrays[ai];
    b.topology = cellc::topology::Topology {
        masses: sub.layout.masses,
        left: sub.layout.left.clone(),
        right: sub.layout.right.clone(),
    };
    b.fingerprint = None;
    b.cell_variant = sub.cells.iter().map(|&c| a.cell_variant[c]).collect();
    b.mass = sub.masses.iter().map(|&k| a.mass[k]).collect();
    for c in &mut b.controls {
        c.targets = c
            .targets
            .iter()
            .filter(|t| new_cell[t.cell] != usize::MAX)
            .map(|t| cellc::ir::ControlTarget {
                cell: new_cell[t.cell],
                ..*t
            })
            .collect();
    }
    cellc::stamp::stamp(&m, name).map_err(|e| e.to_string())
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

macro_rules! assert_close {
    ($a:expr, $b:expr) => {
        assert_close!($a, $b, 1e-9)
    };
    ($a:expr, $b:expr, $tol:expr) => {{
        let (a, b): (f64, f64) = ($a, $b);
        assert!(close(a, b, $tol), "{} = {a}, expected {b}", stringify!($a));
    }};
}

struct Analysed {
    model: cellc::ir::Module,
    name: String,
    ss: StateSpace,
    layout: Layout,
    ff: ForceFunction,
    props: Properties,
}

fn analyse(cell: &str, name: &str, body: &str) -> Analysed {
    let model = compile(&format!(
        "{cell}array {name} {{ cell = Spring; mass = 0.01; {body} }}\n"
    ));
    analyse_model(model, name)
}

fn analyse_model(model: cellc::ir::Module, name: &str) -> Analysed {
    let ss = cellc::stamp::stamp(&model, name).unwrap();
    let layout = cellc::transform::layout(model.array(name).unwrap());
    let ff = analysis::force_function(&ss, &layout).unwrap();
    let props = analysis::properties(&ff).unwrap();
    Analysed {
        name: name.to_string(),
        model,
        ss,
        layout,
        ff,
        props,
    }
}

impl Analysed {
    /// Robustness by static solves of the surviving cells (what `cellc analyze` does),
    /// checked against the reference: every variant re-stamped by the compiler and solved
    /// from its matrices alone.
    fn robustness(&self) -> analysis::Robustness {
        // every cell flattens into the same number of primitive cells in these tests
        let n = self.layout.cells();
        let counts = vec![self.ss.structure.cells.len() / n; n];
        let mut statics = analysis::StaticArray::new(&self.ss, &self.layout, &counts).unwrap();
        let fast = analysis::robustness(&self.layout, self.props.max_force, 3, 5000, |sub| {
            statics.sub_force_function(sub)
        })
        .unwrap();
        let reference = analysis::robustness(&self.layout, self.props.max_force, 3, 5000, |sub| {
            let ss = restamp(&self.model, &self.name, sub).map_err(AnalysisError::Rebuild)?;
            force_reference::force_function(&ss)
        })
        .unwrap();
        assert_eq!(fast.mclu, reference.mclu);
        assert_eq!(fast.critical_cell, reference.critical_cell);
        assert_close!(fast.critical_cell_loss, reference.critical_cell_loss);
        for (a, b) in fast.wfff.iter().zip(&reference.wfff) {
            assert_eq!(a.broken, b.broken);
            assert_close!(a.max_force, b.max_force);
            assert_close!(a.stiffness, b.stiffness);
        }
        fast
    }
    fn var_norm(&self, p: f64) -> f64 {
        let (_, v) = analysis::stochastic::moments(&self.props.sensitivity, 0.0, p);
        v / self.props.max_force.powi(2)
    }
}

/// `[# | mask | … ; c | c | … | #]` for `layers` series layers of `c` cells in parallel.
fn grid(layers: usize, c: usize) -> String {
    let mask = format!("{:X}", (1u64 << c) - 1);
    let front: Vec<String> = std::iter::once("#".to_string())
        .chain((0..layers).map(|_| mask.clone()))
        .collect();
    let back: Vec<String> = (0..layers)
        .map(|_| c.to_string())
        .chain(std::iter::once("#".to_string()))
        .collect();
    format!(
        "fingerprint = [{} ; {}];",
        front.join(" | "),
        back.join(" | ")
    )
}

#[test]
fn identical_springs_in_parallel_series_and_grids_match_closed_forms() {
    // r layers in series of c cells in parallel, stiffness k, force θ (via a group gain):
    // stiffness c k / r, max force c θ, free contraction r θ / k, each cell's gain θ / r.
    let (k, theta) = (2.5, 3.0);
    for (r, c) in [(1, 5), (5, 1), (3, 4), (2, 2), (4, 3)] {
        let cell = SPRING.replace("k = 1.0", &format!("k = {k}"));
        let n = r * c;
        let body = format!("{} group all = [1..{n}] gain {theta};", grid(r, c));
        let mut a = analyse(&cell, "G", &body);
        assert_close!(a.props.stiffness, c as f64 * k / r as f64);
        assert_close!(a.props.max_force, c as f64 * theta);
        assert_close!(a.props.free_displacement, r as f64 * theta / k);
        assert_close!(a.props.travel, r as f64 * theta / k / 2.0);
        assert_close!(a.props.end_sensitivity[1], a.props.stiffness);
        assert_close!(a.props.end_sensitivity[0], -a.props.stiffness);
        // per-cell controls: each cell's gain θ / r
        let body = grid(r, c);
        a = analyse(&cell, "G", &body);
        assert_eq!(a.props.sensitivity.len(), n);
        for s in &a.props.sensitivity {
            assert_close!(*s, 1.0 / r as f64);
        }
        assert_eq!(analysis::mclu(&a.layout), c);
    }
}

#[test]
fn a_layered_array_solved_by_hand() {
    // [# | 3 | 1 ; 2 | 1 | #]: cells 1, 2 (k = 1, 3) in parallel, then cell 3 (k = 2).
    // Inner mass p: (1 + 3) p + 2 p = 2 zR + θ1 + θ2 − θ3 ⇒ with zR = 0 the tension
    // F_L = 1·p + 3·p + θ1 + θ2 = 4 p + θ1 + θ2, p = (θ1 + θ2 − θ3)/6 · … solved:
    // layer stiffnesses 4 and 2 in series: K = 4·2/6 = 4/3; layer 1's force (θ1 + θ2) and
    // layer 2's θ3 reach the ends with weights (1/4)/(1/4 + 1/2) = 1/3 and 2/3.
    let m = compile(&format!(
        "{SPRING}array H {{ cell = Spring; mass = 1; fingerprint = [# | 3 | 1 ; 2 | 1 | #]; cell 2 = Spring(k = 3); cell 3 = Spring(k = 2); }}\n"
    ));
    let a = analyse_model(m, "H");
    assert_close!(a.props.stiffness, 4.0 / 3.0);
    for (s, want) in a
        .props
        .sensitivity
        .iter()
        .zip([1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0])
    {
        assert_close!(*s, want);
    }
    assert_close!(a.props.max_force, 4.0 / 3.0);
    // free: each layer contracts by its force over its stiffness: 2/4 + 1/2 = 1
    assert_close!(a.props.free_displacement, 1.0);
    // the sign convention: positive θ pulls the ends together (F_L > 0, F_R < 0)
    let u = vec![1.0; a.ff.n_controls];
    assert!(a.ff.tension_at(0.0, 0.0, &u) > 0.0);
    let f_r: f64 = a.ff.right_controls().iter().sum();
    assert_close!(f_r, -a.props.max_force);
}

fn fig33() -> Vec<(&'static str, Analysed)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/analysis.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let model = c.module.unwrap();
    [
        "FourParallel",
        "FourSeries",
        "TwoPairs",
        "ThreeThenOne",
        "TenCells",
    ]
    .into_iter()
    .map(|n| (n, analyse_model(model.clone(), n)))
    .collect()
}

#[test]
fn thesis_fig36_variance_curves() {
    let arrays = fig33();
    let [a, b, c, d, e] = [0, 1, 2, 3, 4].map(|i| &arrays[i].1);
    for i in 0..=20 {
        let p = i as f64 / 20.0;
        // A, B and C: the same normalised variance curve, p(1 − p)/4
        assert_close!(a.var_norm(p), p * (1.0 - p) / 4.0);
        assert_close!(b.var_norm(p), a.var_norm(p));
        assert_close!(c.var_norm(p), a.var_norm(p));
        if i > 0 && i < 20 {
            // D (unevenly loaded) higher, E (ten cells) lower
            assert!(d.var_norm(p) > a.var_norm(p) * 1.2, "D at {p}");
            assert!(e.var_norm(p) < a.var_norm(p) * 0.5, "E at {p}");
        }
    }
    assert_close!(d.var_norm(0.5), 1.0 / 12.0);
    assert_close!(e.var_norm(0.5), 1.0 / 36.0);
    // the maximum variance is at p = 0.5 for each array
    for (name, x) in &arrays {
        let rows = analysis::broadcast_rows(&x.props.sensitivity, 0.0, x.props.max_force);
        let best = rows
            .iter()
            .max_by(|p, q| p.variance.total_cmp(&q.variance))
            .unwrap();
        assert_close!(best.p, 0.5);
        assert_eq!(rows[0].variance, 0.0, "{name}");
        assert_close!(rows[10].variance, 0.0);
        assert_close!(rows[10].mean_normalized, 1.0);
        // the mean rises linearly with p
        for r in &rows {
            assert_close!(r.mean_normalized, r.p);
        }
    }
}

#[test]
fn thesis_table8_robustness_and_actuator_requirements() {
    let arrays = fig33();
    // (MCLU, WFFF k = 1 loss, RAF) for A … E; RAD = RAF for unit springs
    let want = [
        (4, 0.25, 0.25),
        (1, 1.0, 1.0),
        (2, 1.0 / 3.0, 0.5),
        (1, 1.0, 2.0 / 3.0),
        (2, 1.0 / 3.0, 1.0 / 3.0),
    ];
    for ((name, x), (mclu, loss, raf)) in arrays.iter().zip(want) {
        let r = x.robustness();
        assert_eq!(r.mclu, mclu, "{name}");
        assert_close!(r.critical_cell_loss, loss);
        assert_eq!(r.wfff.len(), mclu.min(3), "{name}");
        assert!(r.wfff.iter().all(|w| w.exact), "{name}");
        // breaking MCLU cells (when ≤ 3) leaves no force
        if mclu <= 3 {
            assert_eq!(r.wfff[mclu - 1].max_force, 0.0, "{name}");
        }
        let lone = {
            let m = compile(&format!(
                "{SPRING}array One {{ cell = Spring; mass = 1; fingerprint = [# | 1 ; 1 | #]; }}\n"
            ));
            analyse_model(m, "One")
        };
        let (f, d) = analysis::raf_rad(&x.props, &lone.props);
        assert_close!(f, raf);
        assert_close!(d, raf);
    }
    // D's critical cell is the lone cell in series
    assert_eq!(arrays[3].1.robustness().critical_cell, 3);
    // A: the k worst breaks lose k/4
    let r = arrays[0].1.robustness();
    for w in &r.wfff {
        assert_close!(w.loss, w.k as f64 / 4.0);
    }
    // travel: B longest, A shortest
    let travel: Vec<f64> = arrays
        .iter()
        .map(|a| a.1.props.travel / a.1.props.max_force)
        .collect();
    assert!(travel[1] > travel[2] && travel[1] > travel[3] && travel[0] < travel[4]);
}

#[test]
fn mclu_by_max_flow_on_a_bridge_and_a_dangling_break() {
    // the tour's bridge: 1→2, 2→4, 1→3, 3→4, 2→3 — two disjoint paths
    let m = compile(&format!(
        "{SPRING}array Bridge {{ cell = Spring; mass = 1.0; connect 1: 1 -> 2; connect 2: 2 -> 4; connect 3: 1 -> 3; connect 4: 3 -> 4; connect 5: 2 -> 3; }}\n"
    ));
    let a = analyse_model(m, "Bridge");
    assert_eq!(analysis::mclu(&a.layout), 2);
    // breaking cell 2 (2→4) leaves cell 5 and 4 in series behind cell 1: nothing dangles;
    // breaking cells 2 and 4 disconnects
    let mut broken = vec![false; 5];
    broken[1] = true;
    let sub = analysis::prune(&a.layout, &broken).unwrap();
    assert_eq!(sub.cells, vec![0, 2, 3, 4]);
    broken[3] = true;
    assert!(analysis::prune(&a.layout, &broken).is_none());
    // a series chain's break leaves the rest dangling: the parallel branch goes with it
    let b = analyse(SPRING, "D", "fingerprint = [# | 7 | 1 ; 3 | 1 | #];");
    let sub = analysis::prune(&b.layout, &[true, false, false, false]).unwrap();
    assert_eq!(sub.cells, vec![1, 2, 3]);
    assert!(analysis::prune(&b.layout, &[false, false, false, true]).is_none());
    // the bridge's worst single break: exact search over the five cells
    let r = a.robustness();
    assert_eq!(r.mclu, 2);
    assert_eq!(r.wfff[1].max_force, 0.0);
}

#[test]
fn pmf_is_exact_and_consistent_with_the_moments() {
    for (name, x) in fig33() {
        for p in [0.0, 0.1, 0.5, 0.73, 1.0] {
            let pmf = analysis::pmf(&x.props.sensitivity, 0.0, p, 100_000).unwrap();
            let total: f64 = pmf.iter().map(|q| q.1).sum();
            assert_close!(total, 1.0, 1e-12);
            let mean: f64 = pmf.iter().map(|q| q.0 * q.1).sum();
            let var: f64 = pmf.iter().map(|q| (q.0 - mean).powi(2) * q.1).sum();
            let (m, v) = analysis::stochastic::moments(&x.props.sensitivity, 0.0, p);
            assert_close!(mean, m, 1e-10);
            assert_close!(var, v, 1e-10);
            assert!(
                pmf.windows(2).all(|w| w[0].0 < w[1].0),
                "{name}: sorted, merged"
            );
        }
    }
    // four equal cells: Binomial(4, p) over 0, 1, 2, 3, 4
    let a = &fig33()[0].1;
    let pmf = analysis::pmf(&a.props.sensitivity, 0.0, 0.3, 1000).unwrap();
    let want = [0.2401, 0.4116, 0.2646, 0.0756, 0.0081];
    assert_eq!(pmf.len(), 5);
    for (k, (q, w)) in pmf.iter().zip(want).enumerate() {
        assert_close!(q.0, k as f64);
        assert_close!(q.1, w, 1e-12);
    }
    // D: two sensitivities (1/4 ×3, 3/4) → 8 support points (two coincide: 3/4)
    let d = &fig33()[3].1;
    let pmf = analysis::pmf(&d.props.sensitivity, 0.0, 0.5, 1000).unwrap();
    assert_eq!(pmf.len(), 7);
    assert!(matches!(
        analysis::pmf(&[1.0, 2.0, 4.0, 8.0, 16.0, 32.0], 0.0, 0.5, 10),
        Err(AnalysisError::PmfTooLarge { .. })
    ));
}

/// Simulate `ss` from rest with broadcast on every control (redrawn every `period` s) and
/// return F_L just before each redraw: one sample of the settled tension per draw.
fn broadcast_samples(ss: &StateSpace, p: f64, seed: u64, draws: usize) -> Vec<f64> {
    let period: f64 = 10.0;
    let dt = 0.05;
    let steps = (period / dt).round() as usize;
    let mut rt = SparseModel::new(ss);
    let first = ss.inputs.len() - ss.n_controls;
    let mut drive = Drive {
        signals: (0..ss.inputs.len())
            .map(|k| {
                (k >= first).then(|| {
                    Signal::parse(&format!("broadcast({p}, {}, {seed})", 1.0 / period))
                        .unwrap()
                        .with_stream(k as u64)
                })
            })
            .collect(),
    };
    let mut tr = Trapezoid::new(&rt, dt).unwrap();
    let mut x = vec![0.0; rt.n_states()];
    let mut u = vec![0.0; rt.n_inputs()];
    let mut y = vec![0.0; 2];
    let mut out = Vec::with_capacity(draws);
    let mut t = 0.0;
    for j in 0..draws {
        for s in 0..steps - 1 {
            tr.step(&mut drive, t, &mut x);
            t = (j * steps + s + 1) as f64 * dt;
        }
        drive.eval(t, &mut u);
        rt.outputs(t, &x, &u, &mut y);
        out.push(y[0]);
        // the last step crosses the redraw
        tr.step(&mut drive, t, &mut x);
        t = ((j + 1) * steps) as f64 * dt;
    }
    out
}

#[test]
fn monte_carlo_with_the_broadcast_signal_matches_mean_variance_and_pmf() {
    // D (three in parallel, then one) with damped cells: simulate to rest under each draw
    let x = analyse(DAMPED, "D", "fingerprint = [# | 7 | 1 ; 3 | 1 | #];");
    let sens = &x.props.sensitivity;
    for (p, seed) in [(0.5, 11u64), (0.2, 5)] {
        let n = 400;
        let samples = broadcast_samples(&x.ss, p, seed, n);
        let pmf = analysis::pmf(sens, 0.0, p, 1000).unwrap();
        let (mean, var) = analysis::stochastic::moments(sens, 0.0, p);
        let m4: f64 = pmf.iter().map(|q| (q.0 - mean).powi(4) * q.1).sum();
        let nf = n as f64;
        let smean = samples.iter().sum::<f64>() / nf;
        let svar = samples.iter().map(|s| (s - smean).powi(2)).sum::<f64>() / (nf - 1.0);
        // 4σ confidence intervals
        assert!(
            (smean - mean).abs() < 4.0 * (var / nf).sqrt(),
            "p {p}: mean {smean} vs {mean}"
        );
        let se_var = ((m4 - var * var) / nf).sqrt();
        assert!(
            (svar - var).abs() < 4.0 * se_var,
            "p {p}: variance {svar} vs {var}"
        );
        // every sample is a support point of the PMF; frequencies within 4σ
        let mut count = vec![0usize; pmf.len()];
        for s in &samples {
            let k = pmf
                .iter()
                .position(|q| (q.0 - s).abs() < 1e-6)
                .unwrap_or_else(|| panic!("sample {s} is not in the PMF's support"));
            count[k] += 1;
        }
        for (q, c) in pmf.iter().zip(&count) {
            let f = *c as f64 / nf;
            let sd = (q.1 * (1.0 - q.1) / nf).sqrt();
            assert!(
                (f - q.1).abs() < 4.0 * sd + 1.0 / nf,
                "p {p}: P({}) {f} vs {}",
                q.0,
                q.1
            );
        }
        println!("D at p = {p}: mean {smean:.4} (exact {mean:.4}), variance {svar:.4} (exact {var:.4}), {n} draws");
    }
}

#[test]
fn monte_carlo_of_the_static_map_for_ten_cells() {
    // sample the broadcast signal's draws through the static map: many samples, cheaply
    let x = &fig33()[4].1;
    let p = 0.3;
    let n = 20_000;
    let k = x.ff.n_controls;
    let signals: Vec<Signal> = (0..k)
        .map(|i| {
            Signal::parse(&format!("broadcast({p}, 1, 99)"))
                .unwrap()
                .with_stream(i as u64)
        })
        .collect();
    let mut u = vec![0.0; k];
    let mut samples = Vec::with_capacity(n);
    for j in 0..n {
        for (ui, s) in u.iter_mut().zip(&signals) {
            *ui = s.value(j as f64 + 0.5);
        }
        samples.push(x.ff.tension_at(0.0, 0.0, &u));
    }
    let (mean, var) = analysis::stochastic::moments(&x.props.sensitivity, 0.0, p);
    let nf = n as f64;
    let smean = samples.iter().sum::<f64>() / nf;
    let svar = samples.iter().map(|s| (s - smean).powi(2)).sum::<f64>() / (nf - 1.0);
    assert!((smean - mean).abs() < 4.0 * (var / nf).sqrt());
    assert!((svar - var).abs() < 0.05 * var, "{svar} vs {var}");
}

#[test]
fn the_static_force_function_is_the_steady_state_of_a_simulation() {
    let x = analyse(
        DAMPED,
        "C",
        "fingerprint = [# | 3 | 3 ; 2 | 2 | #]; cell 1 = Spring(k = 2); cell 4 = Spring(k = 0.5, b = 0.3);",
    );
    let u = [0.3, 1.0, 0.0, 0.7];
    let zr = 0.4;
    let mut rt = SparseModel::new(&x.ss);
    let mut inputs = |_t: f64, v: &mut [f64]| {
        v.iter_mut().for_each(|e| *e = 0.0);
        v[1] = zr;
        v[4..].copy_from_slice(&u);
    };
    let mut tr = Trapezoid::new(&rt, 0.02).unwrap();
    let mut s = vec![0.0; rt.n_states()];
    for k in 0..2000 {
        tr.step(&mut inputs, k as f64 * 0.02, &mut s);
    }
    let mut v = vec![0.0; rt.n_inputs()];
    inputs.eval(40.0, &mut v);
    let mut y = vec![0.0; 2];
    rt.outputs(40.0, &s, &v, &mut y);
    assert_close!(y[0], x.ff.tension_at(0.0, zr, &u), 1e-8);
    assert_close!(y[1], -y[0], 1e-8);
    // and the free displacement: with F_R = 0 there is no force at the right end
    let ones = vec![1.0; 4];
    let free = x.props.free_displacement;
    assert_close!(x.ff.tension_at(0.0, -free, &ones), 0.0, 1e-12);
}

#[test]
fn bad_arrays_give_clear_errors_not_nan() {
    // a floating internal mass (mass 3 joined to nothing), described directly
    let x = analyse(SPRING, "S", "fingerprint = [# | 1 | 1 ; 1 | 1 | #];");
    let mut lay = x.layout.clone();
    lay.masses = 4;
    lay.right[1] = 3;
    let e = analysis::force_function(&x.ss, &lay).unwrap_err();
    assert_eq!(e, AnalysisError::FloatingMass { mass: 2 });
    assert!(e.to_string().contains("mass 3 floats"), "{e}");
    // ends not connected
    let lay = Layout {
        masses: 3,
        left: vec![0],
        right: vec![1],
        control_cells: vec![vec![0]],
        cell_kind: vec![],
    };
    let e = analysis::force_function(&x.ss, &lay).unwrap_err();
    assert_eq!(e, AnalysisError::EndsNotConnected);
    // a cell without stiffness in series: the inner mass is undetermined
    let m = compile(
        "cell Pure { input theta; force = theta; }\narray P { cell = Pure; mass = 1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }\n",
    );
    let ss = cellc::stamp::stamp(&m, "P").unwrap();
    let e = analysis::force_function(&ss, &cellc::transform::layout(m.array("P").unwrap()))
        .unwrap_err();
    assert!(matches!(e, AnalysisError::Singular { .. }), "{e:?}");
    assert!(e.to_string().contains("singular"), "{e}");
    // nonlinear cells
    let m = compile(
        "cell N { input theta; force = (xR - xL) + (xR - xL)^3 + theta; }\narray Q { cell = N; mass = 1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }\n",
    );
    let ss = cellc::stamp::stamp(&m, "Q").unwrap();
    let e = force_reference::force_function(&ss).unwrap_err();
    assert!(matches!(e, AnalysisError::Nonlinear { .. }), "{e:?}");
    let lay = cellc::transform::layout(m.array("Q").unwrap());
    let e = analysis::force_function(&ss, &lay).unwrap_err();
    assert_eq!(e, AnalysisError::Nonlinear { cells: 2 });
    assert!(e.to_string().contains("nonlinear"), "{e}");
    // a time-dependent cell is nonlinear too (its remainder reads t)
    let m = compile(
        "cell W { input theta; force = (xR - xL) + sin(t) + theta; }\narray R { cell = W; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let ss = cellc::stamp::stamp(&m, "R").unwrap();
    let e = analysis::force_function(&ss, &cellc::transform::layout(m.array("R").unwrap()))
        .unwrap_err();
    assert_eq!(e, AnalysisError::Nonlinear { cells: 1 });
    // a zero-stiffness cell inside a macro-cell: the singular state is named
    let m = compile(
        "cell Pure { input theta; force = theta; }\n\
         system In { node left port; node right port; node j mass 1; \
           element a = Pure between left j; element b = Pure between j right; }\n\
         cell Stage = system In;\n\
         array M { cell = Stage; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n",
    );
    let ss = cellc::stamp::stamp(&m, "M").unwrap();
    let e = analysis::force_function(&ss, &cellc::transform::layout(m.array("M").unwrap()))
        .unwrap_err();
    match &e {
        AnalysisError::Singular { state: Some(s) } => assert!(s.contains('j'), "{s}"),
        e => panic!("{e:?}"),
    }
    for e in [e, AnalysisError::FloatingMass { mass: 4 }] {
        assert!(!e.to_string().contains("NaN"), "{e}");
    }
}

/// The dense static gain `D − C A⁻¹ B` of the matrices (an independent reference for small
/// models: Gaussian elimination with full pivoting on the dense A).
fn dense_static_gain(ss: &StateSpace) -> [Vec<f64>; 2] {
    let (nx, nu) = (ss.states.len(), ss.inputs.len());
    let mut a = vec![vec![0.0; nx + nu]; nx];
    for &(i, j, v) in &ss.a.entries {
        a[i][j] += v;
    }
    for &(i, j, v) in &ss.b.entries {
        a[i][nx + j] += v;
    }
    // reduce [A | B] to [I | A⁻¹B]
    let mut perm: Vec<usize> = (0..nx).collect();
    for k in 0..nx {
        let (mut pi, mut pj, mut best) = (k, k, 0.0);
        for (i, row) in a.iter().enumerate().skip(k) {
            for (j, &c) in perm.iter().enumerate().skip(k) {
                if row[c].abs() > best {
                    (pi, pj, best) = (i, j, row[c].abs());
                }
            }
        }
        assert!(best > 0.0, "singular");
        a.swap(k, pi);
        perm.swap(k, pj);
        let p = a[k][perm[k]];
        let row = a[k].clone();
        for (i, ai) in a.iter_mut().enumerate() {
            if i != k {
                let f = ai[perm[k]] / p;
                for (x, r) in ai.iter_mut().zip(&row) {
                    *x -= f * r;
                }
            }
        }
    }
    // row k now holds unknown perm[k] times a[k][perm[k]]
    let mut ainvb = vec![vec![0.0; nu]; nx];
    for k in 0..nx {
        for j in 0..nu {
            ainvb[perm[k]][j] = a[k][nx + j] / a[k][perm[k]];
        }
    }
    let mut g = [vec![0.0; nu], vec![0.0; nu]];
    for &(i, j, v) in &ss.d.entries {
        g[i][j] += v;
    }
    for &(i, j, v) in &ss.c.entries {
        for u in 0..nu {
            g[i][u] -= v * ainvb[j][u];
        }
    }
    g
}

#[test]
fn the_static_solve_from_the_structure_matches_the_matrices_for_every_seven_cell_topology() {
    // damped Hill cells (one internal state each) with per-cell parameters, a damper in
    // some cells, and a gain: the structure path against the faer LU of the whole A and
    // against a dense elimination
    let cells = "cell H { param kpe = 20; param kse = 386.52; param kae = 1000; param bde = 500; \
        input theta; state w = 0; let ext = xR - xL; force = kpe*ext + kae*w + theta; \
        der(w) = kse/bde*ext - (kse + kae)/bde*w - theta/bde + (vR - vL); }\n";
    let mut e = cellc::topology::enumerate::Enumerator::range(7, 0, u128::MAX);
    let mut count = 0;
    while let Some(fp) = e.advance() {
        let n = fp.cells();
        let src = format!(
            "{cells}array T {{ cell = H; mass = 0.02; fingerprint = {fp}; cell 2 = H(kae = 700); \
             cell {n} = H(kpe = 35, bde = 90); group a = [1..{}] gain 2.5; group b = [{}..{n}]; }}\n",
            n / 2,
            n / 2 + 1
        );
        let m = compile(&src);
        let ss = cellc::stamp::stamp(&m, "T").unwrap();
        let lay = cellc::transform::layout(m.array("T").unwrap());
        let fast = analysis::force_function(&ss, &lay).unwrap();
        let reference = force_reference::force_function(&ss).unwrap();
        let dense = dense_static_gain(&ss);
        for j in [0, 1, 4, 5] {
            assert_close!(fast.tension[j], reference.tension[j], 1e-9);
            assert_close!(fast.right[j], reference.right[j], 1e-9);
            assert_close!(fast.tension[j], dense[0][j], 1e-9);
            assert_close!(fast.right[j], dense[1][j], 1e-9);
        }
        count += 1;
    }
    assert_eq!(count, 199); // docs/method.md §5 (thesis §2.4.3)
}

/// A macro-cell: `nser` forced springs (k, force u) in series inside a frame of a series
/// spring `ks` and a parallel spring `kp` (the PZT positioner's level 2).
const STAGE: &str = "cell Fs { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n\
    array Inner { cell = Fs(k = 6); mass = 0.01; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; group all = [1..2]; }\n\
    system Frame { node left port; node right port; node j mass 0.02; \
      element arr = Inner between left j; element ks = Spring(k = 4) between j right; \
      element kp = Spring(k = 1.5) between left right; }\n\
    cell Stage = system Frame;\n";

#[test]
fn arrays_of_macro_cells_match_the_closed_form() {
    // Inner: two k = 6 springs in series, each pulling with u: stiffness 3, force u.
    // In the frame: Inner (3, force u) in series with ks = 4, in parallel with kp = 1.5:
    // stage stiffness 3·4/7 + 1.5, isometric force u·4/7 (the series spring shares it).
    let ks = 3.0 * 4.0 / 7.0 + 1.5;
    let fs = 4.0 / 7.0;
    // free displacement of one stage: fs / ks
    for (layers, c) in [(1, 1), (1, 3), (3, 1), (2, 2), (3, 4)] {
        let m = compile(&format!(
            "{STAGE}array G {{ cell = Stage; mass = 0.05; {} group g = [1..{}] gain 2; }}\n",
            grid(layers, c),
            layers * c
        ));
        let x = analyse_model(m, "G");
        let stiffness = c as f64 * ks / layers as f64;
        let max_force = c as f64 * 2.0 * fs;
        assert_close!(x.props.stiffness, stiffness);
        assert_close!(x.props.max_force, max_force);
        assert_close!(x.props.free_displacement, max_force / stiffness);
        assert_close!(x.props.travel, max_force / stiffness / 2.0);
        // the matrices' reference path agrees on every input
        let reference = force_reference::force_function(&x.ss).unwrap();
        for (a, b) in x.ff.tension.iter().zip(&reference.tension) {
            assert_close!(*a, *b);
        }
        let r = x.robustness();
        assert_eq!(r.mclu, c);
        // one stage lost in a layer of c: force (c − 1)/c of a layer… the whole series
        // chain keeps (c−1) stages' force only if layers = 1; otherwise the broken layer's
        // softer stiffness redistributes. Closed form for a series of layers of stiffness
        // K_l = c·ks (one layer (c−1)·ks) each generating c·fs (one (c−1)·fs), isometric:
        // F = Σ_l (F_l/K_l) / Σ_l (1/K_l).
        let (kl, fl) = (c as f64 * ks, c as f64 * 2.0 * fs);
        let (kb, fb) = ((c - 1) as f64 * ks, (c - 1) as f64 * 2.0 * fs);
        let left = if c == 1 {
            0.0
        } else {
            let l = (layers - 1) as f64;
            (l * fl / kl + fb / kb) / (l / kl + 1.0 / kb)
        };
        assert_close!(r.wfff[0].max_force, left);
    }
}

#[test]
fn constant_offsets_are_kept_exactly() {
    // a spring with a built-in pretension f0: T = k (xR − xL) + u + f0
    let cell = "cell Spring { param k = 2.0; param f0 = 0.25; input theta; force = k*(xR - xL) + theta + f0; }\n";
    let x = analyse(cell, "P", &format!("{} group g = [1..6];", grid(2, 3)));
    // two layers of three: stiffness 3k/2, tension at rest 3 f0, fully active 3 (1 + f0)
    assert_close!(x.props.stiffness, 3.0 * 2.0 / 2.0);
    assert_close!(x.props.offset, 0.75);
    assert_close!(x.ff.offset[0], 0.75);
    assert_close!(x.ff.offset[1], -0.75);
    assert_close!(x.props.max_force, 3.0 * 1.25);
    // fully active, free: each layer (stiffness 3k = 6) contracts by 3.75 / 6
    assert_close!(x.props.free_displacement, 2.0 * 3.75 / 6.0);
    // a cell without a control still shifts the static force
    let rows = analysis::broadcast_rows(&x.props.sensitivity, x.props.offset, x.props.max_force);
    assert_close!(rows[0].mean, 0.75);
    assert_close!(rows[10].mean, x.props.max_force);
}

#[test]
fn example_models_solenoid_and_recruitment() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/analysis.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let model = c.module.unwrap();
    // 18 solenoids: two layers of nine 438.7 N/m cells with 11.1 N each
    let s = analyse_model(model.clone(), "Solenoid18");
    assert_close!(s.props.max_force, 9.0 * 11.1);
    assert_close!(s.props.stiffness, 9.0 * 438.7 / 2.0);
    assert_close!(s.props.free_displacement, 2.0 * 11.1 / 438.7); // ≈ 5 cm, as built
    assert_eq!(s.props.sensitivity.len(), 8);
    assert_close!(s.props.sensitivity[0], 3.0 * 11.1 / 2.0);
    assert_close!(s.props.sensitivity[1], 11.1);
    let r = s.robustness();
    assert_eq!(r.mclu, 9);
    assert_eq!(r.wfff.len(), 3);
    // one of nine lost in a layer: (2 f/k)/(1/(8k) + 1/(9k)) = 144 f/17 of 9 f: loses 1/17
    assert_close!(r.critical_cell_loss, 1.0 / 17.0);
    // 14 cells, five groups: the tension doubles with each added group
    let x = analyse_model(model, "Recruit14");
    let steps = analysis::recruitment(&x.props.sensitivity, 0.0, x.props.max_force);
    assert_eq!(steps.len(), 6);
    for w in steps[1..].windows(2) {
        assert_close!(w[1].tension / w[0].tension, 2.0, 1e-9);
    }
    assert_close!(steps[5].tension_normalized, 1.0);
}
