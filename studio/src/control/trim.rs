//! Equilibrium postures (trim): inputs and states where a model is at rest.
//!
//! Some states are **held** at given values (a mechanism's coordinates at a posture, their
//! rates at zero); the others are unknowns, and so are the **free** inputs, each within its
//! bounds; the remaining inputs keep given values. Sought: every state derivative zero, and
//! among those rest points the one closest to a desired input level,
//! `min Σ (u_i − u_des)²` over the free inputs (the equilibrium-point controller's
//! co-contraction rule).
//!
//! Method: sequential quadratic programming on the equality constraints `f(x, u) = 0`
//! (derivatives of the reference evaluation, delayed values at their steady state) with a
//! primal active set for the input bounds. Each iteration linearises `f` by central
//! differences, solves the dense KKT system of the quadratic objective (a tiny weight on the
//! unknown states keeps it regular) with the active inputs fixed at their bounds, adds a
//! bound that the step crosses or frees one whose multiplier has the wrong sign, and takes
//! a backtracking step on the merit `objective + ρ‖f‖₁`. Equations that no unknown can
//! change (a held position's derivative, its held rate) are dropped when already zero and
//! reported when not.

use nalgebra::{DMatrix, DVector};

use cellarray::StateSpace;

/// What to hold, what to free and what to aim at.
#[derive(Clone, Debug)]
pub struct TrimProblem {
    /// `(state, value)`: states held at values (the others are unknowns, starting at `x0`).
    pub held: Vec<(usize, f64)>,
    /// `(input, lower, upper)`: inputs the solve chooses.
    pub free: Vec<(usize, f64, f64)>,
    /// Every input's value (the free ones: ignored, they start at `u_des` clamped).
    pub u: Vec<f64>,
    /// The desired level of every free input.
    pub u_des: f64,
    /// The tunable params.
    pub params: Vec<f64>,
}

/// A rest point found.
#[derive(Clone, Debug, PartialEq)]
pub struct Trim {
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    /// The largest |derivative| at `(x, u)`, and its state.
    pub residual: f64,
    pub residual_state: usize,
    /// `Σ (u_i − u_des)²` over the free inputs.
    pub objective: f64,
    /// The free inputs at a bound, by index into [`TrimProblem::free`].
    pub at_bounds: Vec<usize>,
    pub iterations: usize,
}

/// Why no rest point was found.
#[derive(Clone, Debug, PartialEq)]
pub enum TrimError {
    /// The derivatives are not finite at the starting point or along the way.
    NotFinite { state: usize },
    /// No inputs within the bounds make `state`'s derivative vanish (the residual that
    /// remains at the best point found, with the inputs there).
    Infeasible {
        state: usize,
        residual: f64,
        u: Vec<f64>,
    },
}

/// Residual below which a held state's derivative counts as zero (for a coordinate's rate,
/// rad/s² or m/s²: a drift of 2e-8 over 2 s).
const TOL: f64 = 1e-8;
/// A solve that stalls (no step improves) below this residual has found the rest point to
/// the resolution of its differenced Jacobian (reported as the residual it reached).
const STALL_TOL: f64 = 1e-4;
/// Residual below which a settled state's derivative counts as zero.
const SETTLE_TOL: f64 = 1e-11;
const MAX_ITER: usize = 200;
/// The stabilising term of the KKT matrix's equation block.
const STABILISE: f64 = 1e-12;
/// The largest weight of the equations in the merit function.
const MAX_RHO: f64 = 1e8;

struct Eval<'a> {
    ss: &'a StateSpace,
    p: &'a TrimProblem,
    /// The unknown states: settled (their own derivatives zero) at every input point.
    states: Vec<usize>,
    /// Their values at the last point settled (the next settle's start).
    z: std::cell::RefCell<Vec<f64>>,
}

impl Eval<'_> {
    /// The outer unknowns: the free inputs.
    fn n(&self) -> usize {
        self.p.free.len()
    }

    /// The state and inputs at the unknown states `z` and free inputs `w`.
    fn point_at(&self, z: &[f64], w: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut x = self.ss.x0.clone();
        for &(s, v) in &self.p.held {
            x[s] = v;
        }
        for (k, &s) in self.states.iter().enumerate() {
            x[s] = z[k];
        }
        let mut u = self.p.u.clone();
        for (k, &(i, _, _)) in self.p.free.iter().enumerate() {
            u[i] = w[k];
        }
        (x, u)
    }

    fn f_at(&self, z: &[f64], w: &[f64]) -> Vec<f64> {
        let (x, u) = self.point_at(z, w);
        self.ss.derivatives_with(&self.p.params, 0.0, &x, &u)
    }

    /// The settled state and the inputs at free inputs `w` (`Err(state)`: the unknown
    /// states could not be settled, `state` the worst).
    fn point(&self, w: &[f64]) -> Result<(Vec<f64>, Vec<f64>), usize> {
        let mut z = self.z.borrow().clone();
        settle(self, &mut z, w)?;
        let pt = self.point_at(&z, w);
        *self.z.borrow_mut() = z;
        Ok(pt)
    }

    /// The derivatives at free inputs `w`, the unknown states settled; a state that
    /// cannot be settled reads NaN.
    fn f(&self, w: &[f64]) -> Vec<f64> {
        match self.point(w) {
            Ok((x, u)) => self.ss.derivatives_with(&self.p.params, 0.0, &x, &u),
            Err(s) => {
                let mut r = vec![0.0; self.ss.states.len()];
                r[s] = f64::NAN;
                r
            }
        }
    }

    /// `∂f/∂w` by central differences (the settled derivatives are smooth in the inputs).
    fn jacobian(&self, w: &[f64]) -> DMatrix<f64> {
        let nx = self.ss.states.len();
        let mut j = DMatrix::zeros(nx, self.n());
        let mut wk = w.to_vec();
        for c in 0..self.n() {
            let h = 1e-6 * w[c].abs().max(1e-2);
            wk[c] = w[c] + h;
            let fp = self.f(&wk);
            wk[c] = w[c] - h;
            let fm = self.f(&wk);
            wk[c] = w[c];
            for r in 0..nx {
                j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
            }
        }
        j
    }

    fn objective(&self, w: &[f64]) -> f64 {
        w.iter().map(|v| (v - self.p.u_des).powi(2)).sum()
    }
}

fn largest(r: &[f64], rows: &[usize]) -> (usize, f64) {
    rows.iter()
        .map(|&i| (i, r[i].abs()))
        .fold((rows.first().copied().unwrap_or(0), 0.0), |a, b| {
            if b.1 > a.1 {
                b
            } else {
                a
            }
        })
}

/// The equations left to the inputs: the held states' derivatives (the others are settled)
/// that some input moves, relative to the Jacobian's largest entry.
fn input_rows(jac: &DMatrix<f64>, held: &[usize]) -> Vec<usize> {
    let scale = jac.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    held.iter()
        .copied()
        .filter(|&i| jac.row(i).iter().any(|v| v.abs() > 1e-9 * scale))
        .collect()
}

/// The QP step from `w`, with the active set updated until the step respects the bounds
/// (a bound the full step crosses becomes active, one whose multiplier pulls inwards is
/// freed), and the merit weight `rho` raised to the multipliers; `None` when no step was
/// tried to the end.
fn qp_step(
    e: &Eval,
    w: &[f64],
    jac: &DMatrix<f64>,
    r: &[f64],
    rows: &[usize],
    active: &mut [Option<f64>],
    rho: &mut f64,
) -> Option<Vec<f64>> {
    let n = e.n();
    let p = e.p;
    let bounds = |k: usize| (p.free[k].1, p.free[k].2);
    let mut step = None;
    for _ in 0..=2 * n + 1 {
        let (dw, nu) = kkt_step(e, w, jac, r, rows, active);
        // a bound the full step crosses becomes active
        let mut crossed = false;
        for k in 0..n {
            if active[k].is_some() {
                continue;
            }
            let (lo, hi) = bounds(k);
            let v = w[k] + dw[k];
            if v < lo - 1e-14 {
                active[k] = Some(lo);
                crossed = true;
            } else if v > hi + 1e-14 {
                active[k] = Some(hi);
                crossed = true;
            }
        }
        if crossed {
            continue;
        }
        // a bound whose multiplier pulls inwards is freed
        let mut freed = false;
        for k in 0..n {
            let Some(b) = active[k] else { continue };
            let (lo, hi) = bounds(k);
            if lo == hi {
                continue;
            }
            let mut g = w[k] + dw[k] - p.u_des;
            for (q, &i) in rows.iter().enumerate() {
                g += jac[(i, k)] * nu[q];
            }
            // the Lagrangian's slope: at the lower bound it must not fall inwards
            if (b == lo && g < -1e-9) || (b == hi && g > 1e-9) {
                active[k] = None;
                freed = true;
            }
        }
        let nu_max = nu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        *rho = rho.max(2.0 * nu_max + 1.0).min(MAX_RHO);
        step = Some(dw);
        if !freed {
            break;
        }
    }
    step
}

/// A backtracking step along `dw` (clamped to the bounds) on the merit
/// `objective + rho·‖f‖₁`, or accepted when the equations' violation falls clearly; `w`
/// and `r` moved to the point accepted. Whether one was.
fn line_search(
    e: &Eval,
    w: &mut Vec<f64>,
    r: &mut Vec<f64>,
    dw: &[f64],
    rows: &[usize],
    rho: f64,
) -> bool {
    let n = e.n();
    let p = e.p;
    let bounds = |k: usize| (p.free[k].1, p.free[k].2);
    let violation = |r: &[f64]| rows.iter().map(|&i| r[i].abs()).sum::<f64>();
    let merit = |w: &[f64], r: &[f64]| e.objective(w) + rho * violation(r);
    let m0 = merit(w, r);
    let mut alpha = 1.0;
    while alpha > 1e-6 {
        let trial: Vec<f64> = (0..n)
            .map(|k| {
                let (lo, hi) = bounds(k);
                (w[k] + alpha * dw[k]).clamp(lo, hi)
            })
            .collect();
        let rt = e.f(&trial);
        // accepted when the merit falls, or (a filter's second test) when the
        // equations' violation falls clearly
        if rt.iter().all(|v| v.is_finite())
            && (merit(&trial, &rt) <= m0 * (1.0 + 1e-12) || violation(&rt) <= 0.5 * violation(r))
        {
            *w = trial;
            *r = rt;
            return true;
        }
        alpha /= 2.0;
    }
    false
}

/// Find the rest point of `p` closest to its desired input level.
pub fn trim(ss: &StateSpace, p: &TrimProblem) -> Result<Trim, TrimError> {
    let nx = ss.states.len();
    let held: Vec<usize> = p.held.iter().map(|h| h.0).collect();
    let states: Vec<usize> = (0..nx).filter(|s| !held.contains(s)).collect();
    let e = Eval {
        ss,
        p,
        z: std::cell::RefCell::new(states.iter().map(|&s| ss.x0[s]).collect()),
        states,
    };
    let n = e.n();
    let mut w: Vec<f64> = p
        .free
        .iter()
        .map(|&(_, lo, hi)| p.u_des.clamp(lo, hi))
        .collect();
    let bounds = |k: usize| (p.free[k].1, p.free[k].2);
    // active bounds: Some(value) for a free input held at its bound
    let mut active: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let (lo, hi) = bounds(k);
            (lo == hi).then_some(lo)
        })
        .collect();
    let mut r = e.f(&w);
    if let Some(s) = r.iter().position(|v| !v.is_finite()) {
        return Err(TrimError::NotFinite { state: s });
    }
    let mut iterations = 0;
    let mut rho: f64 = 1.0;
    loop {
        iterations += 1;
        let jac = e.jacobian(&w);
        if let Some(s) = (0..nx).find(|&r| jac.row(r).iter().any(|v| !v.is_finite())) {
            return Err(TrimError::NotFinite { state: s });
        }
        // the equations left to the inputs; one no input moves is dropped when zero and
        // reported when not
        let rows = input_rows(&jac, &held);
        if let Some(&i) = held
            .iter()
            .find(|i| !rows.contains(i) && r[**i].abs() > TOL)
        {
            return Err(infeasible(&e, &w, &r, i));
        }
        let (worst, res) = largest(&r, &rows);
        if res < TOL {
            return finish(&e, &w, &r, &active, iterations);
        }
        let Some(dw) = qp_step(&e, &w, &jac, &r, &rows, &mut active, &mut rho) else {
            return Err(infeasible(&e, &w, &r, worst));
        };
        let accepted = line_search(&e, &mut w, &mut r, &dw, &rows, rho);
        let (_, res_now) = largest(&r, &rows);
        if res_now < TOL {
            return finish(&e, &w, &r, &active, iterations);
        }
        if !accepted || iterations >= MAX_ITER {
            // stalled at the level the differenced Jacobian resolves: a rest point still
            if res_now < STALL_TOL {
                return finish(&e, &w, &r, &active, iterations);
            }
            return Err(infeasible(&e, &w, &r, largest(&r, &rows).0));
        }
    }
}

fn finish(
    e: &Eval,
    w: &[f64],
    r: &[f64],
    active: &[Option<f64>],
    iterations: usize,
) -> Result<Trim, TrimError> {
    let nx = e.ss.states.len();
    let (x, u) = e.point(w).map_err(|s| TrimError::NotFinite { state: s })?;
    let (residual_state, residual) = largest(r, &(0..nx).collect::<Vec<_>>());
    Ok(Trim {
        x,
        u,
        residual,
        residual_state,
        objective: e.objective(w),
        at_bounds: (0..w.len()).filter(|&k| active[k].is_some()).collect(),
        iterations,
    })
}

/// The unknown states `z` where their own derivatives vanish at the free inputs `w`
/// (damped Newton on the square system, the Jacobian by forward differences: a muscle's
/// rest length sits on the kink of its force-velocity relation, where a one-sided slope
/// keeps Newton converging). `Err(state)` when it does not converge.
fn settle(e: &Eval, z: &mut [f64], w: &[f64]) -> Result<(), usize> {
    let ns = e.states.len();
    if ns == 0 {
        return Ok(());
    }
    let norm = |r: &[f64]| largest(r, &e.states).1;
    let worst = |r: &[f64]| largest(r, &e.states).0;
    let mut r = e.f_at(z, w);
    for _ in 0..100 {
        if !r.iter().all(|v| v.is_finite()) {
            return Err(e
                .states
                .iter()
                .copied()
                .find(|&s| !r[s].is_finite())
                .unwrap_or(0));
        }
        if norm(&r) < SETTLE_TOL {
            return Ok(());
        }
        let mut a = DMatrix::zeros(ns, ns);
        let mut zk = z.to_vec();
        for j in 0..ns {
            let h = 1e-8 * z[j].abs().max(1e-2);
            zk[j] = z[j] + h;
            let fp = e.f_at(&zk, w);
            zk[j] = z[j];
            for (i, &s) in e.states.iter().enumerate() {
                a[(i, j)] = (fp[s] - r[s]) / h;
            }
        }
        let b = DVector::from_fn(ns, |i, _| -r[e.states[i]]);
        let Some(dz) = a.lu().solve(&b) else {
            return Err(worst(&r));
        };
        let mut alpha = 1.0;
        loop {
            let trial: Vec<f64> = (0..ns).map(|i| z[i] + alpha * dz[i]).collect();
            let rt = e.f_at(&trial, w);
            if rt.iter().all(|v| v.is_finite()) && norm(&rt) < norm(&r) {
                z.copy_from_slice(&trial);
                r = rt;
                break;
            }
            alpha /= 2.0;
            if alpha < 1e-8 {
                // no progress: accept a point already at rounding level
                return if norm(&r) < 10.0 * SETTLE_TOL {
                    Ok(())
                } else {
                    Err(worst(&r))
                };
            }
        }
    }
    if norm(&r) < 10.0 * SETTLE_TOL {
        Ok(())
    } else {
        Err(worst(&r))
    }
}

fn infeasible(e: &Eval, w: &[f64], r: &[f64], state: usize) -> TrimError {
    TrimError::Infeasible {
        state,
        residual: r[state],
        u: e.point(w).map(|p| p.1).unwrap_or_else(|_| e.p.u.clone()),
    }
}

/// The step `dw` of the quadratic programme at `w` and the multipliers of the equations
/// `rows`, the active inputs fixed at their bounds. The KKT matrix is stabilised (a tiny
/// negative diagonal in its equation block), so equations the free inputs cannot all meet
/// get a least-squares step rather than none.
fn kkt_step(
    e: &Eval,
    w: &[f64],
    jac: &DMatrix<f64>,
    r: &[f64],
    rows: &[usize],
    active: &[Option<f64>],
) -> (Vec<f64>, Vec<f64>) {
    let n = e.n();
    let mut dw = vec![0.0; n];
    let mut cols = Vec::new();
    for c in 0..n {
        match active[c] {
            Some(b) => dw[c] = b - w[c],
            None => cols.push(c),
        }
    }
    let (nc, m) = (cols.len(), rows.len());
    let mut k = DMatrix::zeros(nc + m, nc + m);
    let mut rhs = DVector::zeros(nc + m);
    for (a, &c) in cols.iter().enumerate() {
        k[(a, a)] = 1.0;
        rhs[a] = -(w[c] - e.p.u_des);
        for (q, &i) in rows.iter().enumerate() {
            k[(a, nc + q)] = jac[(i, c)];
            k[(nc + q, a)] = jac[(i, c)];
        }
    }
    for (q, &i) in rows.iter().enumerate() {
        let fixed: f64 = (0..n).map(|c| jac[(i, c)] * dw[c]).sum();
        rhs[nc + q] = -r[i] - fixed;
        k[(nc + q, nc + q)] = -STABILISE;
    }
    // regular by construction (identity block, negative definite equation block)
    let sol = k.lu().solve(&rhs).unwrap_or_else(|| DVector::zeros(nc + m));
    for (a, &c) in cols.iter().enumerate() {
        dw[c] = sol[a];
    }
    (dw, (0..m).map(|q| sol[nc + q]).collect())
}
