//! The point-to-point experiments of the Haeufle et al. supplement on `examples/arm26.cell`:
//! its four movements (Table 6: three equilibrium points each, switching times, kp), run
//! under the equilibrium-point controller (`cellarray_studio::control::ep_control`); and
//! their variation — the seven repetitions of the main movement with the EP angles of Table
//! 2, and for the other three movements seven repetitions with their EP angles perturbed by
//! Table 2's per-angle spread (seeded normal draws); the vibrating rod; and the time series
//! of the control hierarchy. Run in full by
//! `cargo run --release -p cellarray-studio --example arm26_tasks -- DIR`; included with
//! `tables.rs` by that example and by the tests that reduce it.

use rand::{rngs::StdRng, RngExt, SeedableRng};

use cellarray::StateSpace;

use cellarray_studio::control::ep_control::{commands, movement, Commands, Ep};
use cellarray_studio::control::hierarchy::Series;

use crate::tables::{Movement, CPG_PHASE, L_CE_OPT, MUSCLES, ROD_CPG, ROD_EP, TABLE2, TABLE6};

/// Seconds simulated after the last switch before the final posture is read.
pub const SETTLE: f64 = 0.5;
/// The RK4 step, s.
pub const DT: f64 = 1e-3;

/// The sample standard deviation of each of Table 2's six angles (ψ, φ per EP), degrees.
pub fn table2_spread() -> [(f64, f64); 3] {
    let sd = |values: Vec<f64>| {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    std::array::from_fn(|k| {
        (
            sd(TABLE2.iter().map(|r| r[k].0).collect()),
            sd(TABLE2.iter().map(|r| r[k].1).collect()),
        )
    })
}

/// The arm's EP at `(ψ°, φ°)` with co-contraction `u_des`, switched to at `t`.
fn arm_ep((psi, phi): (f64, f64), u_des: f64, t: f64) -> Ep {
    Ep {
        posture: vec![
            ("psi".into(), psi.to_radians()),
            ("phi".into(), phi.to_radians()),
        ],
        u_des,
        t,
    }
}

/// The commands of movement `m` with the EP angles `angles` (degrees).
fn movement_commands(
    ss: &StateSpace,
    m: &Movement,
    angles: [(f64, f64); 3],
) -> Result<Commands, String> {
    let eps: Vec<Ep> =
        m.2.iter()
            .zip(angles)
            .map(|(&(_, _, u_des, t), a)| arm_ep(a, u_des, t))
            .collect();
    commands(ss, &muscle_names(), &eps, &ss.param_defaults()).map_err(|e| e.to_string())
}

fn muscle_names() -> Vec<String> {
    MUSCLES.map(String::from).to_vec()
}

/// A standard normal draw (Box–Muller from two uniform draws in (0, 1]).
fn normal(rng: &mut StdRng) -> f64 {
    let (a, b): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

/// The EP angles of repetition `r` (0 = as printed) of the main movement: Table 2's rows.
fn main_movement_angles(r: usize) -> [(f64, f64); 3] {
    if r == 0 {
        TABLE6[0].2.map(|e| (e.0, e.1))
    } else {
        TABLE2[(r - 1) % TABLE2.len()]
    }
}

/// The rod task's commands: its one EP.
fn rod_commands(ss: &StateSpace) -> Result<Commands, String> {
    let (psi, phi, u_des, _) = ROD_EP;
    commands(
        ss,
        &muscle_names(),
        &[arm_ep((psi, phi), u_des, 0.0)],
        &ss.param_defaults(),
    )
    .map_err(|e| e.to_string())
}

/// The params of a rod run at CPG frequency `f`: the EP's kp, the CPG on.
fn rod_params(f: f64) -> [(String, f64); 3] {
    [
        ("kp".to_string(), ROD_EP.3),
        ("u_cpg".to_string(), ROD_CPG.0),
        ("f_cpg".to_string(), f),
    ]
}

/// One run: the movement, its repetition (0 = Table 6 as printed), the EP angles used, the
/// trajectory `(t, ψ°, φ°)` every 10 ms and the final posture's error from the last EP.
#[derive(Clone, Debug)]
pub struct Run {
    pub movement: &'static str,
    pub repetition: usize,
    pub eps: [(f64, f64); 3],
    pub trajectory: Vec<(f64, f64, f64)>,
    pub final_error: (f64, f64),
    /// The time of the last switch (to EP 3), s.
    pub last_switch: f64,
}

impl Run {
    /// How long after the last switch the posture comes within `tol` degrees of EP 3 in both
    /// angles and stays there to the end of the run; `None` if it is not within at the end.
    pub fn time_within(&self, tol: f64) -> Option<f64> {
        let (psi, phi) = self.eps[2];
        let inside = |p: &(f64, f64, f64)| (p.1 - psi).abs() < tol && (p.2 - phi).abs() < tol;
        if !self.trajectory.last().is_some_and(inside) {
            return None;
        }
        let first = self
            .trajectory
            .iter()
            .rposition(|p| !inside(p))
            .map_or(0, |k| k + 1);
        Some((self.trajectory[first].0 - self.last_switch).max(0.0))
    }
}

/// Run movement `m` with the EP angles `angles` (degrees).
pub fn run(
    ss: &StateSpace,
    m: &Movement,
    repetition: usize,
    angles: [(f64, f64); 3],
) -> Result<Run, String> {
    let (name, kp, eps) = *m;
    let cmds = movement_commands(ss, m, angles)
        .map_err(|e| format!("{name} repetition {repetition}: {e}"))?;
    let t_end = eps[2].3 + SETTLE;
    let traj =
        movement(ss, &cmds, &[("kp".into(), kp)], t_end, DT, 10).map_err(|e| e.to_string())?;
    let ip = ss
        .states
        .iter()
        .position(|s| s == "psi.q")
        .ok_or("no psi")?;
    let ifi = ss
        .states
        .iter()
        .position(|s| s == "phi.q")
        .ok_or("no phi")?;
    let trajectory: Vec<(f64, f64, f64)> = traj
        .iter()
        .map(|(t, x)| (*t, x[ip].to_degrees(), x[ifi].to_degrees()))
        .collect();
    let last = trajectory.last().copied().unwrap_or_default();
    Ok(Run {
        movement: name,
        repetition,
        eps: angles,
        final_error: (last.1 - angles[2].0, last.2 - angles[2].1),
        trajectory,
        last_switch: eps[2].3,
    })
}

/// Every run: per movement, repetition 0 (Table 6 as printed) and `reps` repetitions (the
/// main movement: Table 2's rows; the others: Table 6's angles plus normal draws with Table
/// 2's spread, from `seed`).
pub fn all_runs(ss: &StateSpace, reps: usize, seed: u64) -> Result<Vec<Run>, String> {
    let spread = table2_spread();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut runs = Vec::new();
    for (i, m) in TABLE6.iter().enumerate() {
        let printed = m.2.map(|e| (e.0, e.1));
        runs.push(run(ss, m, 0, printed)?);
        for r in 0..reps {
            let angles = if i == 0 {
                main_movement_angles(r + 1)
            } else {
                let mut a = printed;
                for (k, ak) in a.iter_mut().enumerate() {
                    ak.0 += spread[k].0 * normal(&mut rng);
                    ak.1 += spread[k].1 * normal(&mut rng);
                }
                a
            };
            runs.push(run(ss, m, r + 1, angles)?);
        }
    }
    Ok(runs)
}

/// One run of the rod task at CPG frequency `f`: `(t, rod deflection mm, ψ°, φ°)` every 10 ms.
#[derive(Clone, Debug)]
pub struct RodRun {
    pub f: f64,
    pub trajectory: Vec<(f64, f64, f64, f64)>,
}

impl RodRun {
    /// The rod's largest |deflection| over `[t0, t1]`, mm.
    pub fn amplitude(&self, t0: f64, t1: f64) -> f64 {
        self.trajectory
            .iter()
            .filter(|p| p.0 >= t0 && p.0 <= t1)
            .map(|p| p.1.abs())
            .fold(0.0, f64::max)
    }
}

/// The rod task: the rod's own resonance, the resonance on the arm (from the linearisation
/// at the EP, reflex at its kp: the complex pair nearest the rod's own frequency, and its
/// damping ratio), and the runs — repetition 0 at that resonance, then `reps` with the
/// frequency drawn from N(resonance, 0.2 Hz) from `seed`; CPG on for t < 4 s, `t_end` s.
#[derive(Clone, Debug)]
pub struct Rod {
    pub f_alone: f64,
    pub f_arm: f64,
    pub damping: f64,
    pub runs: Vec<RodRun>,
}

pub fn rod(ss: &StateSpace, reps: usize, seed: u64, t_end: f64) -> Result<Rod, String> {
    let kp = ROD_EP.3;
    let cmds = rod_commands(ss)?;
    let rest = &cmds.rests[0];
    // the linearisation at rest with the reflex at kp
    let mut at_kp = ss.clone();
    for p in &mut at_kp.params {
        if p.0 == "kp" {
            p.1 = kp;
        }
    }
    let mut u = rest.u.clone();
    for m in MUSCLES {
        let l = ss.inputs.iter().position(|n| *n == format!("{m}.lambda"));
        let c = ss.states.iter().position(|n| *n == format!("{m}.lCE"));
        if let (Some(l), Some(c)) = (l, c) {
            u[l] = rest.x[c];
        }
    }
    let lin = at_kp.linearize(0.0, &rest.x, &u);
    let n = ss.states.len();
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| lin.a.get(i, j));
    // the rod's spring and mass as `Arm26Rod` writes them (plain params, folded in)
    let (k_rod, m_rod): (f64, f64) = (300.523, 0.3);
    let f_alone = (k_rod / m_rod).sqrt() / (2.0 * std::f64::consts::PI);
    let pole = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .min_by(|x, y| {
            let d =
                |l: &nalgebra::Complex<f64>| (l.im / (2.0 * std::f64::consts::PI) - f_alone).abs();
            d(x).total_cmp(&d(y))
        })
        .copied()
        .ok_or("the linearisation has no oscillating mode")?;
    let f_arm = pole.im / (2.0 * std::f64::consts::PI);
    let damping = -pole.re / pole.norm();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut freqs = vec![f_arm];
    for _ in 0..reps {
        freqs.push(f_arm + ROD_CPG.1 * normal(&mut rng));
    }
    let (is, ip, ifi) = (
        ss.states
            .iter()
            .position(|s| s == "s.q")
            .ok_or("no rod coordinate `s`")?,
        ss.states
            .iter()
            .position(|s| s == "psi.q")
            .ok_or("no psi")?,
        ss.states
            .iter()
            .position(|s| s == "phi.q")
            .ok_or("no phi")?,
    );
    let mut runs = Vec::new();
    for f in freqs {
        let traj = movement(ss, &cmds, &rod_params(f), t_end, DT, 10).map_err(|e| e.to_string())?;
        runs.push(RodRun {
            f,
            trajectory: traj
                .iter()
                .map(|(t, x)| (*t, 1e3 * x[is], x[ip].to_degrees(), x[ifi].to_degrees()))
                .collect(),
        });
    }
    Ok(Rod {
        f_alone,
        f_arm,
        damping,
        runs,
    })
}

/// The levels of the control hierarchy, lowest first, as column names of [`series`]:
/// muscle forces, activations (the Hatze activation state γ; the activation q is a static
/// function of γ and lCE), stimulations (eq 12's u), EP commands (u_open and λ).
pub fn levels() -> Vec<(String, Vec<String>)> {
    let per = |prefix: &str| MUSCLES.iter().map(|m| format!("{prefix}_{m}")).collect();
    let mut ep: Vec<String> = per("uopen");
    ep.extend(per("lambda"));
    vec![
        ("muscle forces".into(), per("F")),
        ("activations".into(), per("gamma")),
        ("stimulations".into(), per("u")),
        ("EP commands".into(), ep),
    ]
}

/// The world columns: the joint angles and rates, and the rod's deflection and rate when the
/// model has the rod.
pub fn world(rod: bool) -> Vec<String> {
    let mut w: Vec<String> = ["psi", "phi", "psi_rate", "phi_rate"]
        .map(String::from)
        .to_vec();
    if rod {
        w.extend(["s", "s_rate"].map(String::from));
    }
    w
}

/// A run's time series every `every` RK4 steps (of 1 ms), for the hierarchy: the world, and every
/// level's actions — forces from the model's outputs, γ from its states, u recomputed from
/// eq 12 (u_open + kp/lCEopt·(λ − lCE(t − δ)) + u_CPG, clamped to [0, 1], the delayed lCE
/// read 10 samples back), the commands from their signals.
fn series(
    ss: &StateSpace,
    cmds: &Commands,
    params: &[(String, f64)],
    t_end: f64,
    every: usize,
) -> Result<Series, String> {
    let traj = movement(ss, cmds, params, t_end, DT, 1).map_err(|e| e.to_string())?;
    let signals = cmds.signals(ss);
    let mut p = ss.param_defaults();
    for (n, v) in params {
        if let Some(i) = ss.params.iter().position(|q| q.0 == *n) {
            p[i] = *v;
        }
    }
    let param = |n: &str| {
        ss.params
            .iter()
            .position(|q| q.0 == n)
            .map_or(0.0, |i| p[i])
    };
    let (kp, u_cpg, f_cpg, delta) = (param("kp"), param("u_cpg"), param("f_cpg"), param("delta"));
    let lag = (delta / DT).round() as usize;
    let find = |names: &[String], n: String| {
        names
            .iter()
            .position(|s| *s == n)
            .ok_or_else(|| format!("{} has no `{n}`", ss.model))
    };
    let per_muscle = |names: &[String], f: &dyn Fn(&str) -> String| {
        MUSCLES
            .iter()
            .map(|m| find(names, f(m)))
            .collect::<Result<Vec<usize>, String>>()
    };
    // where every column is read, found once
    let force = per_muscle(&ss.outputs, &|m| format!("F_{m}"))?;
    let gamma = per_muscle(&ss.states, &|m| format!("{m}.gamma"))?;
    let lce = per_muscle(&ss.states, &|m| format!("{m}.lCE"))?;
    let u_open = per_muscle(&ss.inputs, &|m| format!("{m}.u"))?;
    let lambda = per_muscle(&ss.inputs, &|m| format!("{m}.lambda"))?;
    let has_rod = ss.states.iter().any(|s| s == "s.q");
    let world_states: Vec<usize> = ["psi.q", "phi.q", "psi.rate", "phi.rate", "s.q", "s.rate"]
        .iter()
        .filter_map(|n| ss.states.iter().position(|s| s == n))
        .collect();
    let mut names: Vec<String> = world(has_rod);
    for prefix in ["F", "gamma", "u", "uopen", "lambda"] {
        names.extend(MUSCLES.iter().map(|m| format!("{prefix}_{m}")));
    }
    let mut columns = vec![Vec::with_capacity(traj.len() / every.max(1) + 1); names.len()];
    for (k, (t, x)) in traj.iter().enumerate().step_by(every.max(1)) {
        let u: Vec<f64> = signals
            .iter()
            .map(|s| s.as_ref().map_or(0.0, |s| s.value(*t)))
            .collect();
        let y = ss.output_with(&p, *t, x, &u);
        let delayed = &traj[k.saturating_sub(lag)].1;
        let stimulation = (0..MUSCLES.len()).map(|j| {
            let cpg = if *t < 4.0 {
                u_cpg * (2.0 * std::f64::consts::PI * f_cpg * t + CPG_PHASE[j]).sin()
            } else {
                0.0
            };
            let reflex = kp / L_CE_OPT[j] * (u[lambda[j]] - delayed[lce[j]]);
            (u[u_open[j]] + reflex + cpg).clamp(0.0, 1.0)
        });
        let row = world_states
            .iter()
            .map(|&i| x[i])
            .chain(force.iter().map(|&i| y[i]))
            .chain(gamma.iter().map(|&i| x[i]))
            .chain(stimulation)
            .chain(u_open.iter().map(|&i| u[i]))
            .chain(lambda.iter().map(|&i| u[i]));
        for (c, v) in columns.iter_mut().zip(row) {
            c.push(v);
        }
    }
    Ok(Series { names, columns })
}

/// The main movement's runs for the hierarchy: as printed and its `reps` repetitions from
/// Table 2.
pub fn movement_series(ss: &StateSpace, reps: usize) -> Result<Vec<Series>, String> {
    let m = &TABLE6[0];
    let (_, kp, eps) = *m;
    let mut out = Vec::new();
    for r in 0..=reps {
        let cmds = movement_commands(ss, m, main_movement_angles(r))?;
        out.push(series(
            ss,
            &cmds,
            &[("kp".into(), kp)],
            eps[2].3 + SETTLE,
            1,
        )?);
    }
    Ok(out)
}

/// The rod task's runs for the hierarchy at the CPG frequencies `freqs`, `t_end` s each,
/// sampled every `every` ms.
pub fn rod_series(
    ss: &StateSpace,
    freqs: &[f64],
    t_end: f64,
    every: usize,
) -> Result<Vec<Series>, String> {
    let cmds = rod_commands(ss)?;
    freqs
        .iter()
        .map(|&f| series(ss, &cmds, &rod_params(f), t_end, every))
        .collect()
}
