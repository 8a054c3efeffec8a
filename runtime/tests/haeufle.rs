//! The Haeufle et al. 2014 muscle-tendon unit (examples/lib/haeufle2014.cell) against the
//! authors' reference code and against the defining checks of docs/method.md §7.4.
//!
//! - For each of the six Arm26 muscles, the isometric step (u = 1 from t = 0, both ends
//!   fixed) run with the runtime's dopri5 (rtol 1e-12, atol 1e-14, samples every 1 ms)
//!   matches the reference trajectory of runtime/tests/golden/haeufle/<MUSCLE>.csv (GNU Octave, the
//!   authors' unmodified `mtc_model_matlab`, RK4 at h = 1.25e-5; see its README.md) in
//!   F_MTU, lCE and gamma to 1e-6 pointwise relative, and in dlCE to 1e-6 of max|dlCE|.
//! - The eccentric run MEF_sine.csv (l_MTU = 0.274 + 0.01 sin(4πt), the right end driven
//!   by `zR`/`vR` sine signals) likewise.
//! - The defining checks (docs/method.md §7.4), each at a state chosen to isolate it, through the
//!   stamped model's reference evaluation (`StateSpace::derivatives` / `output`):
//!   der(lCE) is the cell's solved CE velocity, `F_L` is F_MTU = F_SEE + F_SDE.
//!
//! Measured figures are printed (`cargo test -p cellarray --test haeufle -- --nocapture`).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method};
use cellarray::{Model, SparseModel, StateSpace};

const MUSCLES: [&str; 6] = ["MEF", "MEE", "MSA", "MSR", "BEFSA", "BEESR"];
const TOL: f64 = 1e-6;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The stamped `<muscle>_isometric` array of examples/lib/haeufle2014.cell.
fn stamp(muscle: &str) -> StateSpace {
    let path = root().join("examples/lib/haeufle2014.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), &format!("{muscle}_isometric"))
        .unwrap_or_else(|e| panic!("{muscle}: {e}"))
}

/// A CSV with a header: the column of each name.
struct Csv {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(rel: &str) -> Csv {
        let text = std::fs::read_to_string(root().join(rel))
            .unwrap_or_else(|e| panic!("cannot read {rel}: {e}"));
        let mut lines = text.lines();
        let names = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        Csv { names, rows }
    }
    fn col(&self, name: &str) -> Vec<f64> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[j]).collect()
    }
}

/// Index of the input or state whose name is `name` or starts with `name[`.
fn index(names: &[String], name: &str) -> usize {
    names
        .iter()
        .position(|n| n == name || n.starts_with(&format!("{name}[")))
        .unwrap_or_else(|| panic!("no {name} in {names:?}"))
}

/// The muscle's control input: the one control of the array (the cell's `u`).
fn control(ss: &StateSpace) -> usize {
    assert_eq!(ss.n_controls, 1, "{:?}", ss.inputs);
    let k = ss.inputs.len() - 1;
    assert!(ss.inputs[k].starts_with('u'), "{:?}", ss.inputs);
    k
}

/// A run's samples: t, states, outputs, and der(lCE) at each sample (the cell's dlCE).
#[derive(Default)]
struct Run {
    t: Vec<f64>,
    x: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    dlce: Vec<f64>,
}

/// dopri5 at rtol 1e-12 / atol 1e-14, a sample every 1 ms over [0, 1] s.
fn run(ss: &StateSpace, signals: Vec<Option<Signal>>) -> Run {
    let mut model = SparseModel::new(ss);
    let mut drive = Drive { signals };
    let mut r = Run::default();
    let mut samples = Vec::new();
    simulate(
        &mut model,
        &mut drive,
        Method::Dopri5 {
            rtol: 1e-12,
            atol: 1e-14,
            dt_out: 1e-3,
        },
        1.0,
        1,
        &mut |t, x, y| samples.push((t, x.to_vec(), y.to_vec())),
        &mut |_| {},
    )
    .unwrap();
    let i_lce = index(&ss.states, "lCE");
    let mut u = vec![0.0; ss.inputs.len()];
    let mut dx = vec![0.0; ss.states.len()];
    for (t, x, y) in samples {
        use cellarray::integrate::Inputs;
        drive.eval(t, &mut u);
        model.derivatives(t, &x, &u, &mut dx);
        r.dlce.push(dx[i_lce]);
        r.t.push(t);
        r.x.push(x);
        r.y.push(y);
    }
    r
}

/// The worst pointwise relative error of `got` against `want` (0 where they are equal) and
/// the sample where it is.
fn worst(got: &[f64], want: &[f64]) -> (f64, usize) {
    assert_eq!(got.len(), want.len());
    got.iter()
        .zip(want)
        .enumerate()
        .map(|(k, (g, w))| {
            let e = if g == w {
                0.0
            } else {
                (g - w).abs() / w.abs().max(f64::MIN_POSITIVE)
            };
            (if e.is_nan() { f64::INFINITY } else { e }, k)
        })
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// The worst error of `got` against `want` relative to max|want|.
fn worst_of_max(got: &[f64], want: &[f64]) -> (f64, usize) {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    got.iter()
        .zip(want)
        .enumerate()
        .map(|(k, (g, w))| ((g - w).abs() / scale, k))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// Compare a run with a reference CSV (columns t, lCE, gamma, F_MTU, dlCE); returns the
/// worst figures `(F_MTU, lCE, gamma, dlCE)`.
fn compare(what: &str, ss: &StateSpace, r: &Run, reference: &Csv) -> [f64; 4] {
    let t = reference.col("t");
    assert_eq!(r.t.len(), t.len(), "{what}: sample count");
    for (k, (a, b)) in r.t.iter().zip(&t).enumerate() {
        assert!(
            (a - b).abs() < 1e-9,
            "{what}: sample {k} at t = {a}, want {b}"
        );
    }
    let (f_l, f_r) = (index(&ss.outputs, "F_L"), index(&ss.outputs, "F_R"));
    // F_L is the tension F_MTU (the force the muscle pulls its left end with), F_R = -F_L
    let f: Vec<f64> = r.y.iter().map(|y| y[f_l]).collect();
    for y in &r.y {
        assert_eq!(y[f_r], -y[f_l], "{what}: F_R = -F_L");
    }
    let lce: Vec<f64> = r.x.iter().map(|x| x[index(&ss.states, "lCE")]).collect();
    let gamma: Vec<f64> = r.x.iter().map(|x| x[index(&ss.states, "gamma")]).collect();
    let figs = [
        ("F_MTU", worst(&f, &reference.col("F_MTU"))),
        ("lCE", worst(&lce, &reference.col("lCE"))),
        ("gamma", worst(&gamma, &reference.col("gamma"))),
        ("dlCE", worst_of_max(&r.dlce, &reference.col("dlCE"))),
    ];
    let line: Vec<String> = figs
        .iter()
        .map(|(n, (e, k))| format!("{n} {e:.2e} (t = {:.3})", t[*k]))
        .collect();
    println!("{what}: worst relative error {}", line.join(", "));
    for (n, (e, k)) in figs {
        assert!(
            e <= TOL,
            "{what}: {n} differs from the reference by {e:e} at t = {}",
            t[k]
        );
    }
    figs.map(|f| f.1 .0)
}

#[test]
fn isometric_step_matches_the_authors_code() {
    let mut worst_all = [0.0f64; 4];
    for muscle in MUSCLES {
        let ss = stamp(muscle);
        let mut signals = vec![None; ss.inputs.len()];
        signals[control(&ss)] = Some(Signal::Step { t0: 0.0, v: 1.0 });
        let r = run(&ss, signals);
        let reference = Csv::read(&format!("runtime/tests/golden/haeufle/{muscle}.csv"));
        let figs = compare(&format!("{muscle} isometric"), &ss, &r, &reference);
        for (w, f) in worst_all.iter_mut().zip(figs) {
            *w = w.max(f);
        }
    }
    println!(
        "all six muscles: worst F_MTU {:.2e}, lCE {:.2e}, gamma {:.2e} (pointwise relative), \
         dlCE {:.2e} (of max|dlCE|)",
        worst_all[0], worst_all[1], worst_all[2], worst_all[3]
    );
}

#[test]
fn eccentric_sine_run_matches_the_authors_code() {
    use std::f64::consts::PI;
    let ss = stamp("MEF");
    let mut signals = vec![None; ss.inputs.len()];
    signals[control(&ss)] = Some(Signal::Step { t0: 0.0, v: 1.0 });
    // l_MTU = l_MTU0 + zR = 0.274 + 0.01 sin(4πt), dl_MTU = vR = 0.04π cos(4πt)
    signals[index(&ss.inputs, "zR")] = Some(Signal::parse("sine(0.01, 2, 0)").unwrap());
    signals[index(&ss.inputs, "vR")] = Some(Signal::Sine {
        amp: 0.01 * 4.0 * PI,
        freq: 2.0,
        phase: PI / 2.0,
        offset: 0.0,
    });
    let r = run(&ss, signals);
    let reference = Csv::read("runtime/tests/golden/haeufle/MEF_sine.csv");
    let eccentric = reference.col("dlCE").iter().filter(|v| **v > 0.0).count();
    assert!(
        eccentric > 400,
        "the reference run is eccentric in {eccentric} samples"
    );
    let ours = r.dlce.iter().filter(|v| **v > 0.0).count();
    println!("MEF sine: {ours} eccentric samples (reference {eccentric}) of 1001");
    compare("MEF sine (eccentric)", &ss, &r, &reference);
}

// ---------------------------------------------------------------------------------------
// The checks of docs/method.md §7.4 at chosen states. The test's own formulas (the supplement's,
// Table 5 parameters) give what a state must produce; the cell gives the solved velocity
// (der(lCE)) and F_MTU (F_L).

/// The muscle parameters the checks use (MEF, Table 4) and the shared ones (Table 5).
struct P {
    fmax: f64,
    lopt: f64,
    lsee0: f64,
}

const MEF: P = P {
    fmax: 1420.0,
    lopt: 0.092,
    lsee0: 0.182,
};
const A_REL0: f64 = 0.2;
const B_REL0: f64 = 2.0;
const F_ECC: f64 = 1.5;
const S_ECC: f64 = 2.0;
const D_SE: f64 = 0.3;
const R_SE: f64 = 0.01;

impl P {
    fn d_max(&self) -> f64 {
        D_SE * self.fmax * A_REL0 / (self.lopt * B_REL0)
    }
    fn f_isom(&self, lce: f64) -> f64 {
        let l = lce / self.lopt;
        if lce >= self.lopt {
            (-((l - 1.0) / 0.45).abs().powf(1.5)).exp()
        } else {
            (-((l - 1.0) / 0.45).abs().powf(3.0)).exp()
        }
    }
    fn f_pee(&self, lce: f64) -> f64 {
        let l0 = 0.95 * self.lopt;
        let k = 2.0 * self.fmax / (self.lopt * (0.45 + 1.0 - 0.95)).powf(2.5);
        if lce >= l0 {
            k * (lce - l0).powf(2.5)
        } else {
            0.0
        }
    }
    fn f_see(&self, l_see: f64) -> f64 {
        let df0 = 0.4 * self.fmax;
        let l_nll = (1.0 + 0.0425) * self.lsee0;
        let nu = 0.0425 / 0.017;
        let k_nl = df0 / (0.0425 * self.lsee0).powf(nu);
        let k_l = df0 / (0.017 * self.lsee0);
        if l_see <= self.lsee0 {
            0.0
        } else if l_see < l_nll {
            k_nl * (l_see - self.lsee0).powf(nu)
        } else {
            df0 + k_l * (l_see - l_nll)
        }
    }
    /// The SEE length carrying a force `f` above dF_SEE0 (the linear part).
    fn l_see_linear(&self, f: f64) -> f64 {
        let df0 = 0.4 * self.fmax;
        assert!(f >= df0);
        (1.0 + 0.0425) * self.lsee0 + (f - df0) / (df0 / (0.017 * self.lsee0))
    }
    /// Hatze: q(gamma, lCE).
    fn q(&self, gamma: f64, lce: f64) -> f64 {
        let l = lce / self.lopt;
        let rho = 1.37e-4 * 5.27e4 * (2.9 - 1.0) / (2.9 - l) * l;
        let rg = (gamma * rho).powi(3);
        (0.005 + rg) / (1.0 + rg)
    }
    /// The Hill parameters (A_rel, B_rel) of the branch of velocity `v`.
    fn hill(&self, q: f64, lce: f64, v: f64) -> (f64, f64) {
        let fi = self.f_isom(lce);
        let a_c = if lce < self.lopt { 1.0 } else { fi } * A_REL0 * (1.0 + 3.0 * q) / 4.0;
        let b_c = B_REL0 * (3.0 + 4.0 * q) / 7.0;
        if v > 0.0 {
            let b_e = q * fi * (1.0 - F_ECC) / (q * fi + a_c) * b_c / S_ECC;
            (-F_ECC * q * fi, b_e)
        } else {
            (a_c, b_c)
        }
    }
    fn f_ce(&self, q: f64, lce: f64, v: f64) -> f64 {
        let (a, b) = self.hill(q, lce, v);
        self.fmax * ((q * self.f_isom(lce) + a) / (1.0 - v / (self.lopt * b)) - a)
    }
    fn f_sde(&self, q: f64, lce: f64, v: f64, dl_mtu: f64) -> f64 {
        let f = self.f_ce(q, lce, v) + self.f_pee(lce);
        self.d_max() * ((1.0 - R_SE) * f / self.fmax + R_SE) * (dl_mtu - v)
    }
}

/// A state of the MEF cell: CE length, Hatze state, MTU length and rate.
struct At {
    lce: f64,
    gamma: f64,
    l_mtu: f64,
    dl_mtu: f64,
}

/// The cell at a state: `(dlCE, F_MTU)` from the stamped model's reference evaluation.
fn eval(ss: &StateSpace, p: &P, at: &At) -> (f64, f64) {
    let mut x = vec![0.0; ss.states.len()];
    x[index(&ss.states, "lCE")] = at.lce;
    x[index(&ss.states, "gamma")] = at.gamma;
    let mut u = vec![0.0; ss.inputs.len()];
    u[index(&ss.inputs, "zR")] = at.l_mtu - (p.lopt + p.lsee0);
    u[index(&ss.inputs, "vR")] = at.dl_mtu;
    u[control(ss)] = 1.0;
    let dx = ss.derivatives(0.0, &x, &u);
    let y = ss.output(0.0, &x, &u);
    assert_eq!(y[index(&ss.outputs, "F_R")], -y[index(&ss.outputs, "F_L")]);
    (dx[index(&ss.states, "lCE")], y[index(&ss.outputs, "F_L")])
}

/// A Hatze state large enough that q = 1 to the last bit.
const GAMMA_Q1: f64 = 1e7;

#[test]
fn test_formulas_are_self_consistent() {
    // the test's own formulas: q = 1 at GAMMA_Q1, F_isom(lCEopt) = 1
    let p = MEF;
    assert_eq!(p.q(GAMMA_Q1, p.lopt), 1.0);
    assert_eq!(p.f_isom(p.lopt), 1.0);
    assert!((p.q(0.0, p.lopt) - 0.005).abs() < 1e-18);
    assert!((p.q(1.0, p.lopt) - 0.99736).abs() < 1e-5);
}

/// F_isom(lCEopt) = 1 and, at q = 1, F_CE(lCEopt, dlCE = 0) = Fmax: with the tendon carrying
/// Fmax·q + F_PEE(lCEopt) and l_MTU fixed, the cell's solved velocity is 0 (at q = 1 and at
/// a partial activation), and F_MTU − F_PEE = F_CE = Fmax·q.
#[test]
fn isometric_force_at_optimal_length() {
    let ss = stamp("MEF");
    let p = MEF;
    for gamma in [GAMMA_Q1, 0.5, 0.2] {
        let q = p.q(gamma, p.lopt);
        let f_pee = p.f_pee(p.lopt);
        let l_see = p.l_see_linear(p.fmax * q + f_pee);
        let at = At {
            lce: p.lopt,
            gamma,
            l_mtu: p.lopt + l_see,
            dl_mtu: 0.0,
        };
        let (v, f) = eval(&ss, &p, &at);
        let f_ce = f - f_pee;
        // the force error a velocity v stands for: the slope of F_CE(v) at v = 0
        let (a, b) = p.hill(q, p.lopt, -1.0);
        let slope = p.fmax * (q + a) / (p.lopt * b) + p.d_max();
        println!(
            "gamma = {gamma:e} (q = {q}): dlCE = {v:.3e} m/s (≈ {:.2e} N of force), \
             F_CE = {f_ce} N, F_CE/(Fmax q) - 1 = {:.2e}",
            v.abs() * slope,
            f_ce / (p.fmax * q) - 1.0
        );
        assert!(
            v.abs() * slope < 1e-9,
            "dlCE = {v} at the isometric balance"
        );
        assert!((f_ce / (p.fmax * q) - 1.0).abs() < 1e-12, "F_CE = {f_ce}");
        if gamma == GAMMA_Q1 {
            assert!(
                (f_ce - p.fmax).abs() < 1e-9,
                "F_CE = {f_ce} at q = 1, want Fmax"
            );
        }
    }
}

/// The maximum shortening velocity at q = 1, L = 1 is −lCEopt·B/A·q·F_isom = −10 lCEopt:
/// with the tendon slack (F_SEE = 0) and the MTU shortening so that the SDE carries exactly
/// F_PEE, the force balance has F_CE = 0, and the cell's solved velocity must be −10 lCEopt.
#[test]
fn maximum_shortening_velocity() {
    let ss = stamp("MEF");
    let p = MEF;
    let v_max = -10.0 * p.lopt;
    let f_pee = p.f_pee(p.lopt);
    // F_SDE = d_max ((1 − R_SE) F_PEE/Fmax + R_SE)(dl_MTU − v_max) = F_PEE
    let dl_mtu = v_max + f_pee / (p.d_max() * ((1.0 - R_SE) * f_pee / p.fmax + R_SE));
    let at = At {
        lce: p.lopt,
        gamma: GAMMA_Q1,
        l_mtu: p.lopt + 0.9 * p.lsee0,
        dl_mtu,
    };
    let (v, f) = eval(&ss, &p, &at);
    println!(
        "max shortening velocity: dlCE = {v} m/s = {} lCEopt/s (dl_MTU = {dl_mtu}), \
         F_MTU - F_PEE = {:.3e} N",
        v / p.lopt,
        f - f_pee
    );
    assert!((v / v_max - 1.0).abs() < 1e-9, "dlCE = {v}, want {v_max}");
    assert!((f - f_pee).abs() < 1e-9, "F_CE = {} at v_max", f - f_pee);
    // the spec's form of it
    let (a, b) = p.hill(1.0, p.lopt, -1.0);
    assert!((-p.lopt * b / a - v_max).abs() < 1e-15);
}

/// F_CE → F_ecc·q·F_isom·Fmax for large lengthening: at q = 1, L = 1 and ever faster MTU
/// lengthening (tendon slack, so the SDE alone drags the CE: dl_MTU well above
/// Fmax/d_max ≈ 3 m/s), the cell's F_CE = F_MTU − F_PEE rises towards 1.5 Fmax,
/// exactly on the eccentric hyperbola 1.5 Fmax − F_CE = 0.5 Fmax / (1 + dlCE/(lCEopt |B_e|)).
#[test]
fn eccentric_force_asymptote() {
    let ss = stamp("MEF");
    let p = MEF;
    let f_pee = p.f_pee(p.lopt);
    let (_, b_e) = p.hill(1.0, p.lopt, 1.0);
    let mut last_gap = f64::INFINITY;
    for dl_mtu in [10.0, 30.0, 100.0, 1000.0, 10000.0] {
        let at = At {
            lce: p.lopt,
            gamma: GAMMA_Q1,
            l_mtu: p.lopt + 0.9 * p.lsee0,
            dl_mtu,
        };
        let (v, f) = eval(&ss, &p, &at);
        assert!(v > 0.0, "eccentric: dlCE = {v}");
        let f_ce = f - f_pee;
        let gap = F_ECC * p.fmax - f_ce;
        let hyperbola = 0.5 * p.fmax / (1.0 + v / (p.lopt * b_e.abs()));
        println!(
            "dl_MTU = {dl_mtu:e}: dlCE = {v:.6e} m/s, F_CE/(F_ecc Fmax) = {:.9}, \
             gap {gap:.3e} N (hyperbola {hyperbola:.3e} N)",
            f_ce / (F_ECC * p.fmax)
        );
        assert!(
            gap > 0.0 && gap < last_gap,
            "F_CE = {f_ce} does not rise to 1.5 Fmax"
        );
        assert!(
            (gap - hyperbola).abs() <= 1e-9 * p.fmax,
            "gap {gap} vs {hyperbola}"
        );
        last_gap = gap;
    }
    assert!(last_gap < 1e-3 * p.fmax, "F_CE stays {last_gap} N short");
}

/// The force balance F_SEE + F_SDE − F_CE − F_PEE vanishes (< 1e-9 N) at the cell's solved
/// velocity, concentric and eccentric, with dl_MTU ≠ 0; F_MTU = F_SEE + F_SDE.
#[test]
fn force_balance_residual_at_the_solved_velocity() {
    let ss = stamp("MEF");
    let p = MEF;
    let mut kinds = [0usize; 2];
    let mut worst_r = 0.0f64;
    let mut worst_f = 0.0f64;
    for (lce_rel, gamma, l_see_rel, dl_mtu) in [
        // concentric: a loaded tendon shorter than the CE's isometric force needs
        (1.0, 1.0, 1.03, -0.05),
        (0.9, 0.5, 1.02, 0.02),
        (1.05, 0.3, 1.01, -0.2),
        (0.97, GAMMA_Q1, 1.045, 0.1),
        // eccentric: the tendon stretched beyond the CE's isometric force, or fast lengthening
        (1.0, 1.0, 1.08, 0.05),
        (0.95, 0.5, 1.07, -0.02),
        (1.1, 0.3, 1.09, 0.3),
        (1.0, GAMMA_Q1, 1.075, 0.5),
    ] {
        let lce = lce_rel * p.lopt;
        let l_see = l_see_rel * p.lsee0;
        let at = At {
            lce,
            gamma,
            l_mtu: lce + l_see,
            dl_mtu,
        };
        let (v, f_mtu) = eval(&ss, &p, &at);
        let q = p.q(gamma, lce);
        let (f_see, f_sde) = (p.f_see(l_see), p.f_sde(q, lce, v, dl_mtu));
        let (f_ce, f_pee) = (p.f_ce(q, lce, v), p.f_pee(lce));
        let residual = f_see + f_sde - f_ce - f_pee;
        let f_err = (f_mtu - (f_see + f_sde)).abs();
        let kind = if v > 0.0 { "eccentric" } else { "concentric" };
        kinds[usize::from(v > 0.0)] += 1;
        println!(
            "{kind}: L = {lce_rel}, q = {q:.6}, dl_MTU = {dl_mtu}: dlCE = {v:.6e} m/s, \
             F_MTU = {f_mtu:.6} N, residual {residual:.2e} N, |F_MTU - F_SEE - F_SDE| {f_err:.2e} N"
        );
        assert!(residual.abs() < 1e-9, "{kind}: residual {residual} N");
        assert!(f_err < 1e-9, "{kind}: F_MTU {f_mtu} vs {}", f_see + f_sde);
        worst_r = worst_r.max(residual.abs());
        worst_f = worst_f.max(f_err);
    }
    println!("worst residual {worst_r:.2e} N, worst F_MTU mismatch {worst_f:.2e} N");
    assert!(
        kinds[0] >= 3 && kinds[1] >= 3,
        "states not spread over both branches: {kinds:?}"
    );
}
