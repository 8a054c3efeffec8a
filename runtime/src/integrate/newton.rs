//! The implicit trapezoidal rule for any model, linear or not: each step solves
//! `G(x₊) = x₊ − x − h/2·(f(t, x, u) + f(t + h, x₊, u₊)) = 0` by Newton's method, with
//! `∂G/∂x₊ = I − h/2·∂f/∂x` factored by a sparse LU whose symbolic analysis is done once.
//!
//! The Jacobian is the model's own (symbolic, for the sparse model) or, failing that or where
//! it is not finite, finite differences over its sparsity pattern with columns grouped so that no two in a group
//! share a row. It is refreshed at the start of each step and whenever the iteration
//! converges slowly (a simplified Newton in between). Nothing is allocated per step.

use super::Inputs;
use crate::sparse_lu::PatternLu;
use crate::Model;

/// Why a Newton trapezoid step failed. The message states the fact only; a front end adds
/// its own advice (a smaller step, another method) in its own terms.
#[derive(Clone, Debug, PartialEq)]
pub enum NewtonError {
    /// The Jacobian's pattern could not be analysed.
    Pattern,
    /// `I − h/2·∂f/∂x` was singular at time `t`.
    Singular { t: f64 },
    /// The iteration did not converge within its limit in the step starting at `t`.
    NoConvergence { t: f64, iterations: usize },
}

impl std::fmt::Display for NewtonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NewtonError::Pattern => f.write_str("the Jacobian's sparsity pattern is invalid"),
            NewtonError::Singular { t } => {
                write!(f, "I - h/2·∂f/∂x is singular in the step at t = {t}")
            }
            NewtonError::NoConvergence { t, iterations } => write!(
                f,
                "Newton's method did not converge in {iterations} iterations in the step at \
                 t = {t}"
            ),
        }
    }
}

/// Counts of the work a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NewtonStats {
    pub steps: usize,
    pub iterations: usize,
    pub jacobians: usize,
    pub factorizations: usize,
}

pub struct NewtonTrapezoid {
    n: usize,
    pattern: Vec<(usize, usize)>,
    /// Index into the LU's values of each diagonal entry (the first `n`), then of each
    /// Jacobian pattern entry.
    lu_index: Vec<usize>,
    lu: PatternLu,
    jac: Vec<f64>,
    m: Vec<f64>,
    analytic: Option<bool>,
    /// Finite differences: the columns of each colour and, per pattern entry, its colour.
    colours: Vec<Vec<usize>>,
    colour_of: Vec<usize>,
    u0: Vec<f64>,
    u1: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    g: Vec<f64>,
    x1: Vec<f64>,
    xp: Vec<f64>,
    fp: Vec<f64>,
    pub rtol: f64,
    pub atol: f64,
    pub max_iterations: usize,
    pub stats: NewtonStats,
}

impl NewtonTrapezoid {
    pub fn new(model: &dyn Model) -> Result<NewtonTrapezoid, NewtonError> {
        let n = model.n_states();
        let pattern = model.jacobian_pattern();
        // LU pattern: the Jacobian's plus the diagonal.
        let mut lu_pattern = pattern.clone();
        lu_pattern.extend((0..n).map(|i| (i, i)));
        lu_pattern.sort_unstable();
        lu_pattern.dedup();
        let lu = PatternLu::new(n, &lu_pattern).ok_or(NewtonError::Pattern)?;
        let pos = |e: &(usize, usize)| {
            lu_pattern
                .binary_search(e)
                .map_err(|_| NewtonError::Pattern)
        };
        let diagonal = (0..n)
            .map(|i| pos(&(i, i)))
            .collect::<Result<Vec<_>, _>>()?;
        let in_lu = pattern.iter().map(pos).collect::<Result<Vec<_>, _>>()?;
        // Greedy column colouring for finite differences.
        let mut rows_of: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(r, c) in &pattern {
            rows_of[c].push(r);
        }
        let mut colours: Vec<Vec<usize>> = Vec::new();
        let mut used: Vec<Vec<bool>> = Vec::new();
        let mut colour_of_col = vec![0usize; n];
        for c in 0..n {
            let k = (0..colours.len())
                .find(|&k| rows_of[c].iter().all(|&r| !used[k][r]))
                .unwrap_or_else(|| {
                    colours.push(Vec::new());
                    used.push(vec![false; n]);
                    colours.len() - 1
                });
            colours[k].push(c);
            for &r in &rows_of[c] {
                used[k][r] = true;
            }
            colour_of_col[c] = k;
        }
        let colour_of = pattern.iter().map(|&(_, c)| colour_of_col[c]).collect();
        let nu = model.n_inputs();
        let nnz = lu_pattern.len();
        Ok(NewtonTrapezoid {
            n,
            jac: vec![0.0; pattern.len()],
            pattern,
            lu_index: diagonal.into_iter().chain(in_lu).collect(),
            lu,
            m: vec![0.0; nnz],
            analytic: None,
            colours,
            colour_of,
            u0: vec![0.0; nu],
            u1: vec![0.0; nu],
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            g: vec![0.0; n],
            x1: vec![0.0; n],
            xp: vec![0.0; n],
            fp: vec![0.0; n],
            rtol: 1e-10,
            atol: 1e-12,
            max_iterations: 30,
            stats: NewtonStats::default(),
        })
    }

    /// `∂f/∂x` at `(t, x1, u1)` into `self.jac`.
    fn jacobian(&mut self, model: &mut dyn Model, t: f64) {
        self.stats.jacobians += 1;
        if self.analytic != Some(false) {
            let ok = model.jacobian(t, &self.x1, &self.u1, &mut self.jac);
            self.analytic = Some(ok);
            // a symbolic derivative can be unbounded where the function is not (the
            // derivative of sqrt(|x|)^3 at 0): use differences for that evaluation
            if ok && self.jac.iter().all(|v| v.is_finite()) {
                return;
            }
        }
        model.derivatives(t, &self.x1, &self.u1, &mut self.f1);
        for (k, cols) in self.colours.iter().enumerate() {
            self.xp.copy_from_slice(&self.x1);
            for &c in cols {
                self.xp[c] += fd_step(self.x1[c]);
            }
            model.derivatives(t, &self.xp, &self.u1, &mut self.fp);
            for (e, &(r, c)) in self.pattern.iter().enumerate() {
                if self.colour_of[e] == k {
                    self.jac[e] = (self.fp[r] - self.f1[r]) / fd_step(self.x1[c]);
                }
            }
        }
    }

    /// Form and factor `I − h/2·J`.
    fn factor(&mut self, h: f64, t: f64) -> Result<(), NewtonError> {
        self.stats.factorizations += 1;
        self.m.fill(0.0);
        let (diag, entries) = self.lu_index.split_at(self.n);
        for &d in diag {
            self.m[d] = 1.0;
        }
        for (&p, &j) in entries.iter().zip(&self.jac) {
            self.m[p] -= 0.5 * h * j;
        }
        // (a Jacobian that is not finite: the equations cannot be evaluated here)
        if !self.m.iter().all(|v| v.is_finite()) {
            return Err(NewtonError::Singular { t });
        }
        if self.lu.factor(&self.m) {
            Ok(())
        } else {
            Err(NewtonError::Singular { t })
        }
    }

    /// One step of length `h` from `(t, x)`; `x` becomes the state at `t + h`.
    pub fn step(
        &mut self,
        model: &mut dyn Model,
        inputs: &mut dyn Inputs,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<(), NewtonError> {
        inputs.eval(t, &mut self.u0);
        inputs.eval(t + h, &mut self.u1);
        model.accept(t, x, &self.u0);
        model.derivatives(t, x, &self.u0, &mut self.f0);
        // Predictor: explicit Euler.
        for i in 0..self.n {
            self.x1[i] = x[i] + h * self.f0[i];
        }
        let t1 = t + h;
        let mut fresh = false;
        let mut last = f64::INFINITY;
        for it in 0..self.max_iterations {
            if it == 0 || (!fresh && it > 1) {
                self.jacobian(model, t1);
                self.factor(h, t)?;
                fresh = true;
            }
            model.derivatives(t1, &self.x1, &self.u1, &mut self.f1);
            for i in 0..self.n {
                self.g[i] = -(self.x1[i] - x[i] - 0.5 * h * (self.f0[i] + self.f1[i]));
            }
            self.lu.solve(&mut self.g);
            let mut err = 0.0f64;
            for i in 0..self.n {
                self.x1[i] += self.g[i];
                let scale = self.atol + self.rtol * self.x1[i].abs();
                let e = self.g[i].abs() / scale;
                // (`f64::max` would drop a NaN)
                err = if e.is_nan() {
                    f64::INFINITY
                } else {
                    err.max(e)
                };
            }
            self.stats.iterations += 1;
            if !err.is_finite() {
                break;
            }
            if err <= 1.0 {
                x.copy_from_slice(&self.x1);
                self.stats.steps += 1;
                return Ok(());
            }
            // Slow contraction: refresh the Jacobian at the current iterate.
            if err > 0.25 * last {
                fresh = false;
            }
            last = err;
        }
        Err(NewtonError::NoConvergence {
            t,
            iterations: self.max_iterations,
        })
    }
}

fn fd_step(x: f64) -> f64 {
    f64::EPSILON.sqrt() * x.abs().max(1e-3)
}
