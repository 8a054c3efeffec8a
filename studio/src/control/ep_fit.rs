//! Fitting an equilibrium-point schedule to a target trajectory, as the Haeufle et al.
//! supplement found its Table 6: some of the EPs' angles, co-contraction levels and
//! switching times, and the reflex gain `kp`, chosen by a derivative-free search
//! ([`crate::control::fit_solve::nelder_mead`]) so that a movement
//! ([`crate::control::ep_control::movement`], from rest at the first EP, each EP's commands
//! from a trim) follows measured coordinates. Each evaluation trims every EP and runs the
//! movement; a schedule whose EPs cannot be trimmed, or whose run fails, costs a large
//! constant (the search backs away from it) and is counted.

use cellarray::StateSpace;

use crate::control::ep_control::{commands, movement, Ep, EpError};
use crate::control::fit_solve::{nelder_mead, End, LeastSquares, Limits};

/// What a schedule variable moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knob {
    /// Coordinate `coord` (an index into the EP's posture) of EP `ep` (from 0), radians.
    Angle { ep: usize, coord: usize },
    /// The co-contraction level `u_des` of EP `ep`.
    CoContraction { ep: usize },
    /// The switching time of EP `ep`, s.
    Switch { ep: usize },
    /// The reflex gain `kp`.
    Kp,
}

/// A schedule variable: its knob, start and bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knobbed {
    pub knob: Knob,
    pub start: f64,
    pub lo: f64,
    pub hi: f64,
}

/// The target: coordinates (state names) at times, with one noise level (the residuals'
/// scale).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub states: Vec<String>,
    pub t: Vec<f64>,
    /// `[time][state]`.
    pub values: Vec<Vec<f64>>,
    pub sigma: f64,
}

/// The schedule found.
#[derive(Clone, Debug)]
pub struct ScheduleFit {
    pub eps: Vec<Ep>,
    pub kp: f64,
    /// The variables' values, in their order.
    pub values: Vec<f64>,
    /// The RMS of the coordinates' residuals, in the target's units.
    pub rms: f64,
    pub iterations: usize,
    /// Movements run (each after its trims), and how many of them could not be trimmed or
    /// run.
    pub runs: usize,
    pub failed: usize,
    pub end: End,
}

/// The schedule `eps`, `kp` with the variables set to `p`.
fn apply(eps: &[Ep], kp: f64, vars: &[Knobbed], p: &[f64]) -> (Vec<Ep>, f64) {
    let (mut eps, mut kp) = (eps.to_vec(), kp);
    for (v, &x) in vars.iter().zip(p) {
        match v.knob {
            Knob::Angle { ep, coord } => eps[ep].posture[coord].1 = x,
            Knob::CoContraction { ep } => eps[ep].u_des = x,
            Knob::Switch { ep } => eps[ep].t = x,
            Knob::Kp => kp = x,
        }
    }
    (eps, kp)
}

struct Problem<'a> {
    ss: &'a StateSpace,
    muscles: &'a [String],
    eps: &'a [Ep],
    kp: f64,
    vars: &'a [Knobbed],
    target: &'a Target,
    states: Vec<usize>,
    t_end: f64,
    dt: f64,
    runs: usize,
    failed: usize,
    watch: &'a mut dyn FnMut(usize, f64) -> bool,
}

/// The cost of a schedule that cannot be trimmed or run, per residual.
const FAILED: f64 = 1e3;

impl Problem<'_> {
    fn trajectory(&self, p: &[f64]) -> Result<Vec<(f64, Vec<f64>)>, EpError> {
        let (eps, kp) = apply(self.eps, self.kp, self.vars, p);
        let cmds = commands(self.ss, self.muscles, &eps, &self.ss.param_defaults())?;
        movement(self.ss, &cmds, &[("kp".into(), kp)], self.t_end, self.dt, 1)
    }
}

impl LeastSquares for Problem<'_> {
    type Error = EpError;
    fn n_residuals(&self) -> usize {
        self.target.t.len() * self.states.len()
    }
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), EpError> {
        self.runs += 1;
        let Ok(traj) = self.trajectory(p) else {
            self.failed += 1;
            r.fill(FAILED);
            return Ok(());
        };
        let ns = self.states.len();
        for (k, &tk) in self.target.t.iter().enumerate() {
            // the samples are every step: the one at or just before tk, and the next
            let i = traj.partition_point(|s| s.0 <= tk).clamp(1, traj.len() - 1);
            let ((t0, x0), (t1, x1)) = (&traj[i - 1], &traj[i]);
            let w = ((tk - t0) / (t1 - t0)).clamp(0.0, 1.0);
            for (c, &s) in self.states.iter().enumerate() {
                let model = x0[s] + w * (x1[s] - x0[s]);
                r[k * ns + c] = (model - self.target.values[k][c]) / self.target.sigma;
            }
        }
        Ok(())
    }
    /// Forward differences (the search itself is derivative-free).
    fn jacobian(
        &mut self,
        p: &[f64],
        r: &mut [f64],
        j: &mut nalgebra::DMatrix<f64>,
    ) -> Result<(), EpError> {
        self.residuals(p, r)?;
        let mut q = p.to_vec();
        let mut moved = vec![0.0; r.len()];
        for k in 0..p.len() {
            let h = 1e-4 * p[k].abs().max(1e-2);
            q[k] = p[k] + h;
            self.residuals(&q, &mut moved)?;
            q[k] = p[k];
            for i in 0..r.len() {
                j[(i, k)] = (moved[i] - r[i]) / h;
            }
        }
        Ok(())
    }
    fn keep_going(&mut self, iteration: usize, _: &[f64], cost: f64) -> bool {
        (self.watch)(iteration, cost)
    }
}

/// Fit the variables `vars` of the schedule `eps` (and `kp`) of the movement of `muscles`
/// over `[0, t_end]` (RK4 at `dt`) to `target`. `watch(iteration, cost)` may stop the search.
#[allow(clippy::too_many_arguments)]
pub fn fit_schedule(
    ss: &StateSpace,
    muscles: &[String],
    eps: &[Ep],
    kp: f64,
    vars: &[Knobbed],
    target: &Target,
    (t_end, dt): (f64, f64),
    limits: Limits,
    watch: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<ScheduleFit, String> {
    let states = target
        .states
        .iter()
        .map(|n| {
            ss.states
                .iter()
                .position(|s| s == n)
                .ok_or_else(|| format!("{} has no state `{n}`", ss.model))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut problem = Problem {
        ss,
        muscles,
        eps,
        kp,
        vars,
        target,
        states,
        t_end,
        dt,
        runs: 0,
        failed: 0,
        watch,
    };
    let p0: Vec<f64> = vars.iter().map(|v| v.start).collect();
    let lo: Vec<f64> = vars.iter().map(|v| v.lo).collect();
    let hi: Vec<f64> = vars.iter().map(|v| v.hi).collect();
    // the start must be a schedule that runs: a failure there is the user's to see
    problem
        .trajectory(&p0)
        .map_err(|e| format!("the start: {e}"))?;
    let found = nelder_mead(&mut problem, &p0, &lo, &hi, limits).map_err(|e| e.to_string())?;
    let (eps, kp) = apply(eps, kp, vars, &found.p);
    let m = problem.n_residuals().max(1) as f64;
    Ok(ScheduleFit {
        eps,
        kp,
        values: found.p.clone(),
        rms: (2.0 * found.cost / m).sqrt() * target.sigma,
        iterations: found.iterations,
        runs: problem.runs,
        failed: problem.failed,
        end: found.end,
    })
}
