//! Initial states found by a solve rather than given: the states marked `steady` start where
//! their own derivatives vanish, the other states held at their initial values (e.g. a
//! muscle's contractile-element length at rest, from its force balance).
//!
//! Damped Newton on `f_S(x) = 0` over the unknowns `S`, with the symbolic Jacobian
//! ([`StateSpace::linearize`]). The unknowns split into groups that do not influence each
//! other's derivatives (connected components of the Jacobian's pattern), each solved with a
//! small dense LU, so a thousand independent cells cost a thousand tiny solves.

use crate::model::StateSpace;
use crate::union_find::UnionFind;

/// Why a steady initial state could not be found.
#[derive(Clone, Debug, PartialEq)]
pub enum SteadyError {
    /// The derivatives are not finite at the starting guess or along the way.
    NotFinite { state: usize },
    /// The Jacobian block of a group of coupled unknowns is singular where Newton stood:
    /// `state` is the group's state with the largest derivative, `value` its value there
    /// and `residual` that derivative (not zero: no root was reached).
    Singular {
        state: usize,
        value: f64,
        residual: f64,
    },
    /// No convergence within the iteration limit; the largest residual is at `state`.
    NoConvergence { state: usize, residual: f64 },
}

impl StateSpace {
    /// Replace `x0[s]` for every `s` in `unknowns` by the solution of `dx[s]/dt = 0` at
    /// `t = 0` with all inputs zero, starting from the current `x0` as the guess.
    pub fn solve_steady(&mut self, unknowns: &[usize]) -> Result<(), SteadyError> {
        if unknowns.is_empty() {
            return Ok(());
        }
        let u = vec![0.0; self.inputs.len()];
        let n = self.states.len();
        let mut is_unknown = vec![usize::MAX; n];
        for (k, &s) in unknowns.iter().enumerate() {
            is_unknown[s] = k;
        }
        // groups: connected components of the pattern restricted to the unknowns
        let lin = self.linearize(0.0, &self.x0, &u);
        let mut sets = UnionFind::new(unknowns.len());
        for &(i, j, _) in &lin.a.entries {
            let (a, b) = (is_unknown[i], is_unknown[j]);
            if a != usize::MAX && b != usize::MAX {
                sets.union(a, b);
            }
        }
        let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        for (k, &s) in unknowns.iter().enumerate() {
            groups.entry(sets.find(k)).or_default().push(s);
        }
        let groups: Vec<Vec<usize>> = groups.into_values().collect();
        let mut x = self.x0.clone();
        newton(self, &groups, &mut x, &u)?;
        self.x0 = x;
        Ok(())
    }
}

fn residuals(
    ss: &StateSpace,
    x: &[f64],
    u: &[f64],
    groups: &[Vec<usize>],
) -> Result<Vec<f64>, SteadyError> {
    let dx = ss.derivatives(0.0, x, u);
    for g in groups {
        if let Some(&s) = g.iter().find(|&&s| !dx[s].is_finite()) {
            return Err(SteadyError::NotFinite { state: s });
        }
    }
    Ok(dx)
}

fn group_norm(dx: &[f64], g: &[usize]) -> f64 {
    g.iter().fold(0.0f64, |m, &s| m.max(dx[s].abs()))
}

/// Damped Newton on all groups at once: one derivative and Jacobian evaluation per
/// iteration serves every group; each group has its own step length and convergence.
fn newton(
    ss: &StateSpace,
    groups: &[Vec<usize>],
    x: &mut [f64],
    u: &[f64],
) -> Result<(), SteadyError> {
    let jacobians = ss.remainder_jacobians();
    let mut active: Vec<usize> = (0..groups.len()).collect();
    let mut dx = residuals(ss, x, u, groups)?;
    for _ in 0..100 {
        active.retain(|&g| group_norm(&dx, &groups[g]) > 0.0);
        if active.is_empty() {
            return Ok(());
        }
        let lin = ss.linearize_with(&jacobians, 0.0, x, u);
        // Newton direction of each active group
        let mut steps: Vec<(usize, Vec<f64>, Vec<f64>, f64)> = Vec::new();
        for &g in &active {
            let group = &groups[g];
            let k = group.len();
            let mut m = vec![0.0; k * k];
            for (a, &i) in group.iter().enumerate() {
                for (b, &j) in group.iter().enumerate() {
                    m[a * k + b] = lin.a.get(i, j);
                }
            }
            let mut delta: Vec<f64> = group.iter().map(|&s| -dx[s]).collect();
            if let Err(a) = solve_dense(&mut m, &mut delta, k) {
                // name the unsatisfied equation: the group's largest derivative (for one
                // state, the state itself; `a`, the failing pivot, may already be at rest)
                let state = group
                    .iter()
                    .copied()
                    .max_by(|&p, &q| dx[p].abs().total_cmp(&dx[q].abs()))
                    .unwrap_or(group[a]);
                return Err(SteadyError::Singular {
                    state,
                    value: x[state],
                    residual: dx[state],
                });
            }
            let start = group.iter().map(|&s| x[s]).collect();
            steps.push((g, start, delta, 1.0));
        }
        // damped steps: halve a group's step until its residual decreases
        let mut pending: Vec<usize> = (0..steps.len()).collect();
        let mut next = dx.clone();
        while !pending.is_empty() {
            for &p in &pending {
                let (g, start, delta, lambda) = &steps[p];
                for (a, &s) in groups[*g].iter().enumerate() {
                    x[s] = start[a] + lambda * delta[a];
                }
            }
            let trial = ss.derivatives(0.0, x, u);
            let mut still = Vec::new();
            for &p in &pending {
                let (g, _, _, lambda) = &mut steps[p];
                let group = &groups[*g];
                let finite = group.iter().all(|&s| trial[s].is_finite());
                if finite && (group_norm(&trial, group) < group_norm(&dx, group) || *lambda < 1e-6)
                {
                    for &s in group {
                        next[s] = trial[s];
                    }
                } else if *lambda < 1e-6 {
                    return Err(SteadyError::NotFinite { state: group[0] });
                } else {
                    *lambda *= 0.5;
                    still.push(p);
                }
            }
            pending = still;
        }
        dx = next;
        let mut done = Vec::new();
        for (g, _, delta, lambda) in &steps {
            let converged = groups[*g]
                .iter()
                .enumerate()
                .all(|(a, &s)| (lambda * delta[a]).abs() <= 1e-14 * x[s].abs().max(1e-12));
            if converged {
                done.push(*g);
            }
        }
        active.retain(|g| !done.contains(g));
        if active.is_empty() {
            return Ok(());
        }
    }
    let (state, residual) = active
        .iter()
        .flat_map(|&g| groups[g].iter().map(|&s| (s, dx[s])))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((0, 0.0));
    Err(SteadyError::NoConvergence { state, residual })
}

/// Solve `m · x = b` (k×k, row-major) in place by LU with partial pivoting; `Err(column)`
/// when singular.
///
/// Dense and written here because the groups are tiny (a cell's own states, a few
/// unknowns) and `cellarray-kernel` is the leaf crate every other one builds on: it cannot reach
/// the runtime's sparse LUs, and a dependency on faer for a handful of 2×2 solves would be
/// a bad trade.
fn solve_dense(m: &mut [f64], b: &mut [f64], k: usize) -> Result<(), usize> {
    for c in 0..k {
        let p = (c..k)
            .max_by(|&i, &j| m[i * k + c].abs().total_cmp(&m[j * k + c].abs()))
            .unwrap_or(c);
        if m[p * k + c] == 0.0 || !m[p * k + c].is_finite() {
            return Err(c);
        }
        if p != c {
            for j in 0..k {
                m.swap(p * k + j, c * k + j);
            }
            b.swap(p, c);
        }
        for i in c + 1..k {
            let f = m[i * k + c] / m[c * k + c];
            for j in c..k {
                m[i * k + j] -= f * m[c * k + j];
            }
            b[i] -= f * b[c];
        }
    }
    for c in (0..k).rev() {
        let s: f64 = (c + 1..k).map(|j| m[c * k + j] * b[j]).sum();
        b[c] = (b[c] - s) / m[c * k + c];
    }
    Ok(())
}

impl StateSpace {
    /// The first cell equation that is not finite at `(t, x, u)` with the default params:
    /// `(cell, equation)`, e.g. a square root of a negative number at the initial state.
    pub fn non_finite_equation(&self, t: f64, x: &[f64], u: &[f64]) -> Option<(String, String)> {
        let mut work = Vec::new();
        let p = self.param_defaults();
        let mut delayed = vec![0.0; self.delays.len()];
        let mut mwork = vec![0.0; self.mechanism.work_len().0];
        if !self.mechanism.is_empty() {
            self.mechanism.eval(x, &p, &mut mwork);
        }
        for inst in &self.nonlinear.instances {
            let tape = &self.nonlinear.remainders[inst.remainder];
            self.eval_instance(inst, &p, t, x, u, &mwork, &mut work, &mut delayed);
            if let Some(k) = (0..tape.outputs.len()).find(|&k| !work[tape.outputs[k]].is_finite()) {
                let eq = inst.equations.get(k).cloned().unwrap_or_default();
                return Some((inst.label.clone(), eq));
            }
        }
        None
    }
}
