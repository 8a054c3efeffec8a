//! The two minimisers of a fit ([`crate::control::fit`]), over any [`LeastSquares`] problem
//! with box bounds: Levenberg–Marquardt with an active set (a variable at a bound whose
//! gradient points out of the box is held there) for smooth problems, and Nelder–Mead kept in
//! the box for non-smooth ones. Both keep the best point so far and stop when the problem's
//! `keep_going` says so (an interrupt), returning that point.

use nalgebra::{DMatrix, DVector};

/// A weighted least-squares problem: residuals `r(p)` (already weighted) and, for
/// Levenberg–Marquardt, their Jacobian.
pub trait LeastSquares {
    type Error;
    fn n_residuals(&self) -> usize;
    /// `r(p)` into `r`.
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Self::Error>;
    /// `r(p)` into `r` and `∂r/∂p` into `j` (residuals × variables).
    fn jacobian(
        &mut self,
        p: &[f64],
        r: &mut [f64],
        j: &mut DMatrix<f64>,
    ) -> Result<(), Self::Error>;
    /// Called after every iteration with the best point so far and its cost `½|r|²`: `false`
    /// stops the search there.
    fn keep_going(&mut self, iteration: usize, best: &[f64], cost: f64) -> bool;
}

/// Limits of a search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub max_iterations: usize,
    /// Stop when an iteration lowers the cost by less than this fraction.
    pub ftol: f64,
    /// Stop when a step moves every variable by less than this fraction of its value (plus
    /// this much).
    pub xtol: f64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_iterations: 200,
            ftol: 1e-12,
            xtol: 1e-10,
        }
    }
}

/// Where a search ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    pub p: Vec<f64>,
    /// `½|r|²` at `p`.
    pub cost: f64,
    pub iterations: usize,
    /// Why it stopped: converged, the iteration limit, or stopped by `keep_going`.
    pub end: End,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    Converged,
    IterationLimit,
    Stopped,
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

fn clamp(p: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((v, l), h) in p.iter_mut().zip(lo).zip(hi) {
        *v = v.clamp(*l, *h);
    }
}

/// Levenberg–Marquardt (Marquardt's diagonal scaling) from `p0` within `[lo, hi]`.
pub fn levenberg_marquardt<P: LeastSquares>(
    problem: &mut P,
    p0: &[f64],
    lo: &[f64],
    hi: &[f64],
    limits: Limits,
) -> Result<Found, P::Error> {
    let (m, n) = (problem.n_residuals(), p0.len());
    let mut p = p0.to_vec();
    let mut r = vec![0.0; m];
    let mut j = DMatrix::zeros(m, n);
    problem.jacobian(&p, &mut r, &mut j)?;
    let mut f = cost(&r);
    let mut lambda = 1e-3;
    let mut trial = vec![0.0; n];
    let mut r_trial = vec![0.0; m];
    for iteration in 1..=limits.max_iterations {
        let jt = j.transpose();
        let g = &jt * DVector::from_column_slice(&r);
        let h = &jt * &j;
        // the active set: at a bound, pushed outwards by the gradient
        let free: Vec<usize> = (0..n)
            .filter(|&i| !((p[i] <= lo[i] && g[i] > 0.0) || (p[i] >= hi[i] && g[i] < 0.0)))
            .collect();
        let mut improved = false;
        let mut small_step = free.is_empty();
        while !free.is_empty() {
            let Some(step) = lm_step(&h, &g, &free, lambda) else {
                lambda *= 10.0;
                if lambda > 1e16 {
                    break;
                }
                continue;
            };
            trial.copy_from_slice(&p);
            for (k, &i) in free.iter().enumerate() {
                trial[i] += step[k];
            }
            clamp(&mut trial, lo, hi);
            small_step =
                (0..n).all(|i| (trial[i] - p[i]).abs() <= limits.xtol * (p[i].abs() + limits.xtol));
            problem.residuals(&trial, &mut r_trial)?;
            let f_trial = cost(&r_trial);
            if f_trial < f {
                let drop = (f - f_trial) / f.max(f64::MIN_POSITIVE);
                p.copy_from_slice(&trial);
                f = f_trial;
                lambda = (lambda / 3.0).max(1e-12);
                improved = drop > limits.ftol;
                break;
            }
            lambda *= 4.0;
            if small_step || lambda > 1e16 {
                break;
            }
        }
        if !problem.keep_going(iteration, &p, f) {
            return Ok(Found {
                p,
                cost: f,
                iterations: iteration,
                end: End::Stopped,
            });
        }
        if !improved || small_step {
            return Ok(Found {
                p,
                cost: f,
                iterations: iteration,
                end: End::Converged,
            });
        }
        problem.jacobian(&p, &mut r, &mut j)?;
    }
    let iterations = limits.max_iterations;
    Ok(Found {
        p,
        cost: f,
        iterations,
        end: End::IterationLimit,
    })
}

/// The damped Gauss–Newton step over the free variables: `(H + λ diag H) δ = −g`.
fn lm_step(h: &DMatrix<f64>, g: &DVector<f64>, free: &[usize], lambda: f64) -> Option<Vec<f64>> {
    let k = free.len();
    let top = free.iter().map(|&i| h[(i, i)]).fold(0.0, f64::max);
    let mut a = DMatrix::zeros(k, k);
    let mut b = DVector::zeros(k);
    for (r, &i) in free.iter().enumerate() {
        for (c, &jj) in free.iter().enumerate() {
            a[(r, c)] = h[(i, jj)];
        }
        // an insensitive variable still gets a damping of its own
        a[(r, r)] += lambda * h[(i, i)].max(1e-12 * top).max(f64::MIN_POSITIVE);
        b[r] = -g[i];
    }
    let step = a.cholesky()?.solve(&b);
    step.iter()
        .all(|v| v.is_finite())
        .then(|| step.iter().copied().collect())
}

/// Nelder–Mead (standard coefficients) from `p0` within `[lo, hi]`; the first simplex
/// steps 10 % of each variable (of its range, for a variable at 0) into the box.
pub fn nelder_mead<P: LeastSquares>(
    problem: &mut P,
    p0: &[f64],
    lo: &[f64],
    hi: &[f64],
    limits: Limits,
) -> Result<Found, P::Error> {
    let n = p0.len();
    let mut r = vec![0.0; problem.n_residuals()];
    let mut eval = |problem: &mut P, p: &[f64]| -> Result<f64, P::Error> {
        problem.residuals(p, &mut r)?;
        Ok(cost(&r))
    };
    let mut simplex = vec![(p0.to_vec(), eval(problem, p0)?)];
    for i in 0..n {
        let mut v = p0.to_vec();
        let span = if hi[i].is_finite() && lo[i].is_finite() {
            hi[i] - lo[i]
        } else {
            1.0
        };
        let d = if p0[i] != 0.0 {
            0.1 * p0[i].abs()
        } else {
            0.1 * span
        };
        v[i] = if p0[i] + d <= hi[i] {
            p0[i] + d
        } else {
            p0[i] - d
        };
        clamp(&mut v, lo, hi);
        let f = eval(problem, &v)?;
        simplex.push((v, f));
    }
    let max_iterations = limits.max_iterations * (n + 1) * 5;
    for iteration in 1..=max_iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0].1, simplex[n].1);
        if !problem.keep_going(iteration, &simplex[0].0, best) {
            let (p, cost) = simplex.swap_remove(0);
            return Ok(Found {
                p,
                cost,
                iterations: iteration,
                end: End::Stopped,
            });
        }
        let size = (1..=n)
            .flat_map(|k| (0..n).map(move |i| (k, i)))
            .all(|(k, i)| {
                let (a, b) = (simplex[k].0[i], simplex[0].0[i]);
                (a - b).abs() <= limits.xtol.sqrt() * (b.abs() + limits.xtol)
            });
        if (worst - best) <= limits.ftol * best.abs() + f64::MIN_POSITIVE || size {
            let (p, cost) = simplex.swap_remove(0);
            return Ok(Found {
                p,
                cost,
                iterations: iteration,
                end: End::Converged,
            });
        }
        let centroid: Vec<f64> = (0..n)
            .map(|i| simplex[..n].iter().map(|s| s.0[i]).sum::<f64>() / n as f64)
            .collect();
        let along = |c: f64| -> Vec<f64> {
            let mut v: Vec<f64> = (0..n)
                .map(|i| centroid[i] + c * (simplex[n].0[i] - centroid[i]))
                .collect();
            clamp(&mut v, lo, hi);
            v
        };
        let reflected = along(-1.0);
        let fr = eval(problem, &reflected)?;
        if fr < best {
            let expanded = along(-2.0);
            let fe = eval(problem, &expanded)?;
            simplex[n] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (reflected, fr);
        } else {
            let contracted = if fr < worst { along(-0.5) } else { along(0.5) };
            let fc = eval(problem, &contracted)?;
            if fc < fr.min(worst) {
                simplex[n] = (contracted, fc);
            } else {
                // shrink towards the best point
                for k in 1..=n {
                    let v: Vec<f64> = (0..n)
                        .map(|i| 0.5 * (simplex[0].0[i] + simplex[k].0[i]))
                        .collect();
                    let f = eval(problem, &v)?;
                    simplex[k] = (v, f);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (p, cost) = simplex.swap_remove(0);
    Ok(Found {
        p,
        cost,
        iterations: max_iterations,
        end: End::IterationLimit,
    })
}
