//! Simulation against closed forms: a mass on a spring and a damper (the analytic step and
//! sine responses), the thesis's 6-cell array (the exact LTI step response through the
//! matrix exponential, and the static gain), dopri5's tolerance control, divergence
//! reporting, and signals driving the inputs they are given to.
//!
//! Measured figures are printed (`cargo test -- --nocapture` shows them).

use cellarray::signal::Signal;
use cellarray::simulate::{simulate, Drive, Method, RunStats, SimError};
use cellarray::{SparseModel, StateSpace};
use nalgebra::{DMatrix, DVector};

fn compile(text: &str) -> cellc::ir::Module {
    let c = cellc::compile_str("<test>", text);
    assert!(!c.has_errors(), "{}", c.render(false));
    c.module.unwrap()
}

fn thesis6() -> StateSpace {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/thesis6.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    cellc::stamp::stamp(&c.module.unwrap(), "Thesis6").unwrap()
}

fn idx(names: &[String], n: &str) -> usize {
    names
        .iter()
        .position(|x| x == n)
        .unwrap_or_else(|| panic!("no {n} in {names:?}"))
}

/// Every sample of a run.
struct Run {
    t: Vec<f64>,
    x: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    stats: RunStats,
}

fn run(
    ss: &StateSpace,
    signals: Vec<Option<Signal>>,
    method: Method,
    t_end: f64,
    every: usize,
) -> Result<Run, SimError> {
    assert_eq!(signals.len(), ss.inputs.len());
    let mut model = SparseModel::new(ss);
    let mut drive = Drive { signals };
    let (mut t, mut x, mut y) = (Vec::new(), Vec::new(), Vec::new());
    let stats = simulate(
        &mut model,
        &mut drive,
        method,
        t_end,
        every,
        &mut |ts, xs, ys| {
            t.push(ts);
            x.push(xs.to_vec());
            y.push(ys.to_vec());
        },
        &mut |_| {},
    )?;
    Ok(Run { t, x, y, stats })
}

/// Every control input stepped to `v` at t = 0; the end (prescribed) inputs stay 0.
fn controls_stepped(ss: &StateSpace, v: f64) -> Vec<Option<Signal>> {
    let first = ss.inputs.len() - ss.n_controls;
    (0..ss.inputs.len())
        .map(|k| (k >= first).then_some(Signal::Step { t0: 0.0, v }))
        .collect()
}

// ---------------------------------------------------------------------------------------
// A mass on a spring and a damper: m x'' + b x' + k x = f(t), x(0) = x'(0) = 0.

const M: f64 = 0.5;
const K: f64 = 50.0;
const B: f64 = 1.0; // ω_n = 10 rad/s, ζ = 0.1: underdamped

const MSD: &str = "
cell Push { input f; force = -f; }
system Msd {
    node base fixed;
    node m mass 0.5;
    element push = Push between base m;
    element spring = Spring(k = 50) between base m;
    element damper = Damper(b = 1) between base m;
    output x = m.x;
}
// two independent oscillators with different parameters, one input each
system Two {
    node base fixed;
    node a mass 0.5;
    node c mass 0.2;
    element pa = Push between base a;
    element ka = Spring(k = 50) between base a;
    element da = Damper(b = 1) between base a;
    element pc = Push between base c;
    element kc = Spring(k = 80) between base c;
    element dc = Damper(b = 0.8) between base c;
    output xa = a.x;
    output xc = c.x;
}
";

/// `m x'' + b x' + k x = f(t)` (underdamped).
struct Oscillator {
    m: f64,
    k: f64,
    b: f64,
}

/// The forcing `amp·sin(ω t + φ) + offset`.
struct Sine {
    amp: f64,
    omega: f64,
    phase: f64,
    offset: f64,
}

/// The analytic response from rest at time `t`.
fn oscillator(o: &Oscillator, f: &Sine, t: f64) -> f64 {
    let (m, k, b) = (o.m, o.k, o.b);
    let (amp, omega, phase, offset) = (f.amp, f.omega, f.phase, f.offset);
    // particular solution P sin(ωt+φ) + Q cos(ωt+φ) + offset/k
    let re = k - m * omega * omega;
    let im = b * omega;
    let den = re * re + im * im;
    let (p, q) = (amp * re / den, -amp * im / den);
    let xp = |t: f64| p * (omega * t + phase).sin() + q * (omega * t + phase).cos() + offset / k;
    let vp0 = omega * (p * phase.cos() - q * phase.sin());
    // homogeneous part cancelling x_p(0), x_p'(0)
    let sigma = b / (2.0 * m);
    let wd = (k / m - sigma * sigma).sqrt();
    let (x0, v0) = (-xp(0.0), -vp0);
    let xh = (-sigma * t).exp() * (x0 * (wd * t).cos() + (v0 + sigma * x0) / wd * (wd * t).sin());
    xp(t) + xh
}

/// The unit-force step response from rest.
fn step_response(t: f64) -> f64 {
    let wn = (K / M).sqrt();
    let zeta = B / (2.0 * (K * M).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    (1.0 - (-zeta * wn * t).exp()
        * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
        / K
}

const F: f64 = 2.0;

/// Max |x − x_exact| over all samples of the mass under a step force F at t = 0.
fn msd_error(method: Method, t_end: f64) -> (f64, RunStats) {
    let ss = cellc::stamp::stamp(&compile(MSD), "Msd").unwrap();
    assert_eq!(ss.inputs, ["push.f"]);
    assert_eq!(ss.outputs, ["x"]);
    let r = run(
        &ss,
        vec![Some(Signal::Step { t0: 0.0, v: F })],
        method,
        t_end,
        1,
    )
    .unwrap();
    assert!(r.t.len() > 50, "samples at many times: {}", r.t.len());
    assert!((r.t.last().unwrap() - t_end).abs() < 1e-12);
    let err =
        r.t.iter()
            .zip(&r.y)
            .map(|(&t, y)| (y[0] - F * step_response(t)).abs())
            .fold(0.0, f64::max);
    (err, r.stats)
}

#[test]
fn closed_forms_of_the_oscillator_agree() {
    // the general forced response reduces to the textbook step response
    for k in 0..50 {
        let t = 0.07 * k as f64;
        let a = oscillator(
            &Oscillator { m: M, k: K, b: B },
            &Sine {
                amp: 0.0,
                omega: 1.0,
                phase: 0.0,
                offset: 1.0,
            },
            t,
        );
        assert!((a - step_response(t)).abs() < 1e-15, "t = {t}: {a}");
    }
}

#[test]
fn mass_spring_damper_step_rk4() {
    // RK4's global error is ~ (ω h)⁴ ω t / 120 of the amplitude: ~3e-9·F/k for h = 1 ms, t = 3 s
    let (err, stats) = msd_error(Method::Rk4 { dt: 1e-3 }, 3.0);
    let rel = err / (F / K);
    println!(
        "msd rk4 dt=1e-3: max error {err:.3e} ({rel:.3e} of F/k), {} steps",
        stats.steps
    );
    assert_eq!(stats.steps, 3000);
    assert!(rel < 1e-8, "{rel:e}");
}

#[test]
fn mass_spring_damper_step_trapezoid_is_second_order() {
    let errs: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
        .iter()
        .map(|&dt| msd_error(Method::Trapezoid { dt }, 3.0).0)
        .collect();
    let ratios = [errs[0] / errs[1], errs[1] / errs[2]];
    println!(
        "msd trapezoid errors {:.3e} {:.3e} {:.3e} (F/k = {:.3e}); ratios {ratios:.3?}",
        errs[0],
        errs[1],
        errs[2],
        F / K
    );
    // the phase error (ω h)² ω t / 12 dominates: ~2.5e-2·F/k at h = 10 ms, t = 3 s
    assert!(errs[0] / (F / K) < 5e-2, "{errs:?}");
    for r in ratios {
        assert!(
            (3.8..4.2).contains(&r),
            "halving dt divides the error by {r}, not ≈ 4"
        );
    }
}

#[test]
fn mass_spring_damper_step_dopri5() {
    for rtol in [1e-6, 1e-9] {
        let atol = rtol * 1e-3;
        let (err, stats) = msd_error(
            Method::Dopri5 {
                rtol,
                atol,
                dt_out: 0.01,
            },
            3.0,
        );
        let rel = err / (F / K);
        println!(
            "msd dopri5 rtol={rtol:e}: max error {rel:.3e} of F/k ({:.1}·rtol), {} steps, {} rejected",
            rel / rtol,
            stats.steps,
            stats.rejected
        );
        assert!(rel < 50.0 * rtol, "{rel:e} at rtol {rtol:e}");
    }
}

// ---------------------------------------------------------------------------------------
// The thesis's 6-cell array against its exact LTI solution.

fn dense(s: &cellc::stamp::Sparse) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(s.rows, s.cols);
    for &(i, j, v) in &s.entries {
        m[(i, j)] = v;
    }
    m
}

/// `dx = A x + B u`, `y = C x + D u` with a constant `u` from x(0) = 0.
struct Lti {
    a: DMatrix<f64>,
    bu: DVector<f64>,
    c: DMatrix<f64>,
    du: DVector<f64>,
}

impl Lti {
    fn new(ss: &StateSpace, u: &[f64]) -> Lti {
        assert!(ss.nonlinear.is_empty() && ss.x0.iter().all(|&v| v == 0.0));
        let u = DVector::from_column_slice(u);
        Lti {
            a: dense(&ss.a),
            bu: dense(&ss.b) * &u,
            c: dense(&ss.c),
            du: dense(&ss.d) * &u,
        }
    }

    /// x(t) = A⁻¹ (e^{At} − I) B u
    fn x(&self, t: f64) -> DVector<f64> {
        let n = self.a.nrows();
        let e = (&self.a * t).exp() - DMatrix::identity(n, n);
        self.a
            .clone()
            .lu()
            .solve(&(e * &self.bu))
            .expect("A invertible")
    }

    /// The same through the exponential of the augmented matrix [[A, Bu], [0, 0]], whose
    /// top right block is ∫₀ᵗ e^{As} ds B u (no inverse): a check on the reference.
    fn x_augmented(&self, t: f64) -> DVector<f64> {
        let n = self.a.nrows();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&self.a);
        m.view_mut((0, n), (n, 1)).copy_from(&self.bu);
        (m * t).exp().column(n).rows(0, n).clone_owned()
    }

    /// The outputs of the trapezoidal rule with step `h` after each of `steps` (increasing)
    /// steps, computed densely.
    fn trapezoid_recursion(&self, h: f64, steps: &[usize]) -> Vec<DVector<f64>> {
        let n = self.a.nrows();
        let i = DMatrix::<f64>::identity(n, n);
        let lu = (&i - &self.a * (0.5 * h)).lu();
        let p = lu.solve(&(&i + &self.a * (0.5 * h))).unwrap();
        let q = lu.solve(&(&self.bu * h)).unwrap();
        let mut x = DVector::zeros(n);
        let mut out = Vec::new();
        for k in 1..=*steps.last().unwrap() {
            x = &p * &x + &q;
            if steps.contains(&k) {
                out.push(&self.c * &x + &self.du);
            }
        }
        out
    }

    fn y(&self, t: f64) -> DVector<f64> {
        &self.c * self.x(t) + &self.du
    }

    /// The final value: −C A⁻¹ B u + D u (solved, not inverted).
    fn y_static(&self) -> DVector<f64> {
        let xs = self.a.clone().lu().solve(&self.bu).expect("A invertible");
        &self.du - &self.c * xs
    }
}

/// ‖y − y*‖∞ / ‖y*‖∞.
fn rel_err(y: &[f64], want: &DVector<f64>) -> f64 {
    let scale = want.amax();
    y.iter()
        .zip(want.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

fn thesis6_lti() -> (StateSpace, Lti) {
    let ss = thesis6();
    assert_eq!(ss.n_controls, 6);
    assert_eq!(ss.outputs, ["F_L", "F_R"]);
    let mut u = vec![0.0; ss.inputs.len()];
    for v in u.iter_mut().skip(ss.inputs.len() - ss.n_controls) {
        *v = 1.0;
    }
    let lti = Lti::new(&ss, &u);
    (ss, lti)
}

const CHECK_TIMES: [f64; 4] = [0.1, 0.5, 1.0, 2.0];

/// The samples of `r` at (within 1e-9 of) the check times.
fn at_check_times(r: &Run) -> Vec<(f64, Vec<f64>)> {
    CHECK_TIMES
        .iter()
        .map(|&tc| {
            let k =
                r.t.iter()
                    .position(|&t| (t - tc).abs() < 1e-9)
                    .unwrap_or_else(|| panic!("no sample at t = {tc}"));
            (r.t[k], r.y[k].clone())
        })
        .collect()
}

#[test]
fn thesis6_step_matches_the_exact_lti_solution() {
    let (ss, lti) = thesis6_lti();
    for &t in &CHECK_TIMES {
        let (p, q) = (lti.x(t), lti.x_augmented(t));
        let d = (&p - &q).amax() / q.amax();
        assert!(d < 1e-10, "the two exact forms differ by {d:e} at t = {t}");
    }
    let runs = [
        ("rk4", Method::Rk4 { dt: 1e-4 }, 100),
        ("trapezoid", Method::Trapezoid { dt: 1e-4 }, 100),
        (
            "dopri5",
            Method::Dopri5 {
                rtol: 1e-9,
                atol: 1e-12,
                dt_out: 0.01,
            },
            1,
        ),
    ];
    // Tolerances, from the error of each method on the step's fastest lightly damped
    // mode (eigenvalues −0.98 ± 581i, also ±440i, ±222i; a few % of the output):
    // - RK4, h = 1e-4: a phase error (ωh)⁵/120 per step, ω⁵h⁴t/120 ≈ 5.5e-5 rad per s;
    //   times the mode's share, ≲ 1e-5 at t = 2 s (measured ≤ 6e-6).
    // - trapezoid, h = 1e-4: a phase error (ωh)³/12 per step, ω³h²t/12 ≈ 0.16 rad per s:
    //   percent-level at t = 2 s (measured 2.2e-2; 5.0e-3 at h = 5e-5, O(h²)). That it is
    //   the method's own error, not a fault, is checked below against the trapezoid
    //   recursion computed densely.
    // - dopri5, rtol 1e-9: the global error is ≈ 20–45·rtol over these horizons (see
    //   `dopri5_honours_rtol`; SciPy's RK45 does the same), so 1e-7.
    let tol = [2e-5, 5e-2, 1e-7];
    let mut at: Vec<Vec<(f64, Vec<f64>)>> = Vec::new();
    for ((name, method, every), tol) in runs.into_iter().zip(tol) {
        let r = run(&ss, controls_stepped(&ss, 1.0), method, 2.0, every).unwrap();
        let samples = at_check_times(&r);
        for (t, y) in &samples {
            let e = rel_err(y, &lti.y(*t));
            println!("thesis6 {name}: t = {t}: y = {y:.6?}, relative error {e:.3e}");
            assert!(e < tol, "{name} at t = {t}: relative error {e:e} ≥ {tol:e}");
        }
        at.push(samples);
    }
    // the trapezoid run is the trapezoid recursion x₊ = (I − h/2·A)⁻¹((I + h/2·A) x + h B u)
    let h = 1e-4;
    let want = lti.trapezoid_recursion(h, &CHECK_TIMES.map(|t| (t / h).round() as usize));
    for ((t, y), w) in at[1].iter().zip(&want) {
        let e = rel_err(y, w);
        println!("thesis6 trapezoid: t = {t}: {e:.2e} from the dense recursion");
        assert!(
            e < 1e-9,
            "trapezoid at t = {t}: {e:e} from the dense recursion"
        );
    }
    // with each other, within the sum of their tolerances
    for k in 0..CHECK_TIMES.len() {
        let want = DVector::from_column_slice(&at[0][k].1);
        let d_dopri = rel_err(&at[2][k].1, &want);
        let d_trap = rel_err(&at[1][k].1, &want);
        assert!(
            d_dopri < tol[0] + tol[2],
            "rk4 vs dopri5 at {}: {d_dopri:e}",
            CHECK_TIMES[k]
        );
        assert!(
            d_trap < tol[0] + tol[1],
            "rk4 vs trapezoid at {}: {d_trap:e}",
            CHECK_TIMES[k]
        );
    }
}

#[test]
fn dopri5_honours_rtol() {
    let (ss, lti) = thesis6_lti();
    let t_end: f64 = 1.0;
    let dt_out = 0.05;
    let exact: Vec<DVector<f64>> = (0..=(t_end / dt_out).round() as usize)
        .map(|k| lti.y(k as f64 * dt_out))
        .collect();
    let mut last_steps = 0;
    let mut report = Vec::new();
    for p in 3..=10 {
        let rtol = 10f64.powi(-p);
        let method = Method::Dopri5 {
            rtol,
            atol: rtol * 1e-3,
            dt_out,
        };
        let r = run(&ss, controls_stepped(&ss, 1.0), method, t_end, 1).unwrap();
        assert_eq!(r.t.len(), exact.len());
        let err =
            r.t.iter()
                .zip(&r.y)
                .enumerate()
                .map(|(k, (&t, y))| {
                    assert!((t - k as f64 * dt_out).abs() < 1e-12, "sample times");
                    rel_err(y, &exact[k])
                })
                .fold(0.0, f64::max);
        report.push(format!(
            "rtol {rtol:.0e}: err/rtol {:.2}, {} steps ({} rejected)",
            err / rtol,
            r.stats.steps,
            r.stats.rejected
        ));
        assert!(
            err < 50.0 * rtol,
            "rtol {rtol:e}: max relative error {err:e} = {}·rtol",
            err / rtol
        );
        assert!(
            r.stats.steps > last_steps,
            "rtol {rtol:e}: {} accepted steps, not more than {last_steps} at the looser tolerance",
            r.stats.steps
        );
        last_steps = r.stats.steps;
    }
    println!("dopri5 tolerance sweep:\n  {}", report.join("\n  "));
}

#[test]
fn final_isometric_force_is_the_static_gain() {
    let (ss, lti) = thesis6_lti();
    let want = lti.y_static();
    let method = Method::Dopri5 {
        rtol: 1e-10,
        atol: 1e-13,
        dt_out: 1.0,
    };
    let r = run(&ss, controls_stepped(&ss, 1.0), method, 60.0, 1).unwrap();
    assert_eq!(r.stats.t_end, 60.0);
    let y = r.y.last().unwrap();
    for (k, name) in ss.outputs.iter().enumerate() {
        let e = (y[k] - want[k]).abs() / want[k].abs();
        println!(
            "steady {name}: {:.12} vs gain {:.12}: {e:.2e}",
            y[k], want[k]
        );
        assert!(e < 1e-6, "{name}: {} vs {}: {e:e}", y[k], want[k]);
    }
    // the isometric array pulls both ends equally
    assert!((want[0] + want[1]).abs() < 1e-12 * want[0].abs());
    // and the velocities have died out
    for (i, s) in ss.states.iter().enumerate() {
        if s.starts_with('v') {
            assert!(
                r.x.last().unwrap()[i].abs() < 1e-9,
                "{s} = {}",
                r.x.last().unwrap()[i]
            );
        }
    }
}

#[test]
fn divergence_is_reported() {
    let ss = thesis6();
    // |λ h| ≈ 29 for the 581 rad/s mode: far outside RK4's stability region (≈ 2.8)
    let err = run(
        &ss,
        controls_stepped(&ss, 1.0),
        Method::Rk4 { dt: 0.05 },
        100.0,
        1,
    )
    .err()
    .expect("a far too large step must diverge");
    match err {
        SimError::Diverged { t, state, value } => {
            println!("diverged at t = {t}, state {} = {value}", ss.states[state]);
            assert!(t.is_finite() && t > 0.0 && t <= 100.0, "t = {t}");
            assert!(state < ss.states.len(), "state {state}");
            assert!(!value.is_finite(), "value {value}");
            // the step count: t is a whole number of steps
            let k = t / 0.05;
            assert!((k - k.round()).abs() < 1e-6, "t = {t}");
        }
        e => panic!("expected Diverged, got {e:?}"),
    }
    // the same model at a stable step does not
    run(
        &ss,
        controls_stepped(&ss, 1.0),
        Method::Rk4 { dt: 1e-3 },
        0.2,
        10,
    )
    .unwrap();
}

#[test]
fn signals_drive_the_right_inputs() {
    let ss = cellc::stamp::stamp(&compile(MSD), "Two").unwrap();
    let (pa, pc) = (idx(&ss.inputs, "pa.f"), idx(&ss.inputs, "pc.f"));
    let (xa, xc) = (idx(&ss.outputs, "xa"), idx(&ss.outputs, "xc"));
    let method = Method::Dopri5 {
        rtol: 1e-10,
        atol: 1e-13,
        dt_out: 0.01,
    };
    let t_end = 2.0;
    // scale of each response, for relative errors
    let scale_a = 2.0 / 50.0;
    let scale_c = 1.0 / 80.0;

    // a step of 2 N at t = 0.25 on `pa.f` only
    let mut signals = vec![None; ss.inputs.len()];
    signals[pa] = Some(Signal::parse("step(0.25, 2)").unwrap());
    let r = run(&ss, signals, method, t_end, 1).unwrap();
    let mut worst = 0.0f64;
    for (&t, y) in r.t.iter().zip(&r.y) {
        assert_eq!(
            y[xc], 0.0,
            "the undriven oscillator stays at rest (t = {t})"
        );
        let want = if t < 0.25 {
            0.0
        } else {
            oscillator(
                &Oscillator {
                    m: 0.5,
                    k: 50.0,
                    b: 1.0,
                },
                &Sine {
                    amp: 0.0,
                    omega: 1.0,
                    phase: 0.0,
                    offset: 2.0,
                },
                t - 0.25,
            )
        };
        worst = worst.max((y[xa] - want).abs() / scale_a);
    }
    println!("step on pa.f: max relative error {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");

    // sine(0.8 N, 3 Hz, phase 0.4, offset 0.3) on `pc.f` only
    let mut signals = vec![None; ss.inputs.len()];
    signals[pc] = Some(Signal::parse("sine(0.8, 3, 0.4, 0.3)").unwrap());
    let r = run(&ss, signals, method, t_end, 1).unwrap();
    let omega = 2.0 * std::f64::consts::PI * 3.0;
    let mut worst = 0.0f64;
    for (&t, y) in r.t.iter().zip(&r.y) {
        assert_eq!(
            y[xa], 0.0,
            "the undriven oscillator stays at rest (t = {t})"
        );
        let want = oscillator(
            &Oscillator {
                m: 0.2,
                k: 80.0,
                b: 0.8,
            },
            &Sine {
                amp: 0.8,
                omega,
                phase: 0.4,
                offset: 0.3,
            },
            t,
        );
        worst = worst.max((y[xc] - want).abs() / scale_c);
    }
    println!("sine on pc.f: max relative error {worst:.2e}");
    assert!(worst < 1e-7, "{worst:e}");
}

/// `simulate_with`: a closure as the inputs gives the run a `Drive` gives, and a progress
/// that returns false stops the run after that step, with the samples so far recorded.
#[test]
fn simulate_with_takes_any_inputs_and_stops_when_asked() {
    use cellarray::simulate::simulate_with;
    let ss = thesis6();
    let want = run(
        &ss,
        controls_stepped(&ss, 1.0),
        Method::Rk4 { dt: 1e-3 },
        0.1,
        1,
    )
    .unwrap();
    let first = ss.inputs.len() - ss.n_controls;
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::Dopri5 {
            rtol: 1e-8,
            atol: 1e-12,
            dt_out: 1e-3,
        },
    ] {
        let mut model = SparseModel::new(&ss);
        let mut inputs = |_t: f64, u: &mut [f64]| {
            for (k, v) in u.iter_mut().enumerate() {
                *v = if k >= first { 1.0 } else { 0.0 };
            }
        };
        let (mut t, mut y) = (Vec::new(), Vec::new());
        let mut calls = 0;
        let r = simulate_with(
            &mut model,
            &mut inputs,
            method,
            0.1,
            1,
            &mut |ts, _xs, ys| {
                t.push(ts);
                y.push(ys.to_vec());
            },
            &mut |_| {
                calls += 1;
                calls < 40
            },
        );
        let Err(SimError::Stopped { t: stopped }) = r else {
            panic!("{method:?}: expected a stop, got {r:?}");
        };
        assert!(stopped > 0.0 && stopped < 0.1, "{stopped}");
        assert!(*t.last().unwrap() <= stopped && t.len() >= 2);
        if let Method::Rk4 { .. } = method {
            // the same steps as the Drive run, up to the stop: t = 0 and the 40 steps taken
            assert_eq!(t.len(), 41);
            assert_eq!(y, want.y[..41].to_vec());
            assert_eq!(stopped, want.t[40]);
        }
    }
}

/// A model run a second time from t = 0 starts its delay lines' history again: the reflex
/// rod (two delay lines) under a command of 0.1 after a first run under 0.3 equals a fresh
/// model's run, with RK4 and with dopri5 (before the fix it read the first run's past).
#[test]
fn a_model_run_again_forgets_its_delay_history() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/reflex_rod.cell");
    let c = cellc::compile_file(&path);
    assert!(!c.has_errors(), "{}", c.render(false));
    let ss = cellc::stamp::stamp(&c.module.unwrap(), "ReflexRod").unwrap();
    assert_eq!(ss.delays.len(), 2);
    let go = |m: &mut SparseModel, level: f64, method: Method| {
        let mut drive = Drive {
            signals: controls_stepped(&ss, level),
        };
        let mut all: Vec<f64> = Vec::new();
        simulate(
            m,
            &mut drive,
            method,
            0.2,
            10,
            &mut |_, x, y| {
                all.extend_from_slice(x);
                all.extend_from_slice(y);
            },
            &mut |_| {},
        )
        .unwrap();
        all
    };
    for method in [
        Method::Rk4 { dt: 1e-4 },
        Method::Dopri5 {
            rtol: 1e-8,
            atol: 1e-10,
            dt_out: 1e-3,
        },
    ] {
        let mut reused = SparseModel::new(&ss);
        let first = go(&mut reused, 0.3, method);
        let again = go(&mut reused, 0.1, method);
        let fresh = go(&mut SparseModel::new(&ss), 0.1, method);
        assert_eq!(again, fresh, "{method:?}");
        assert_ne!(
            first, fresh,
            "{method:?}: the two commands gave the same run"
        );
    }
}
