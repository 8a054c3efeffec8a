//! The multi-body part of a stamped model: generalized coordinates whose accelerations come
//! from Lagrange's equations `M(q) q̈ = Q + h(q, q̇)`, `h = −c(q, q̇) − ∂V/∂q`.
//!
//! Everything affine stays in the sparse matrices; what a [`Mechanism`] adds is one tape over
//! the states (the geometry, the mass matrix, the bias `h`) evaluated before the remainders, and
//! a small dense solve after them:
//!
//! 1. the tape gives the position and velocity of every *kinematic node* (the moving end of
//!    an element placed along a path: `x = l(q) − l_ref`, `v = dl/dt`), which remainders read as
//!    [`crate::Source::Aux`];
//! 2. the remainders add the forces on those nodes to a buffer ([`crate::Target::Aux`]);
//! 3. each force enters the coordinates as a generalized force `Q_j += F ∂x/∂q_j` (virtual
//!    work), the bias is added, and the coordinates' velocity rows — which held the
//!    generalized forces of the elements placed on coordinates directly — are replaced by
//!    the solution of `M q̈ = Q + h` (Cholesky: `M` is symmetric and must be positive
//!    definite; a failed pivot is reported, not divided by).
//!
//! [`Mechanism::finish`] is that last step, allocation-free, shared by the reference
//! evaluation and the runtime; generated code emits the same arithmetic.

use crate::tape::Tape;

/// The mechanism of a stamped model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mechanism {
    /// Each coordinate's position and velocity state.
    pub coords: Vec<(usize, usize)>,
    /// The coordinates' names, for messages.
    pub names: Vec<String>,
    /// Over the states (symbol j: state j) and the tunable params (symbol `n_states + i`).
    /// Outputs in [`Layout`] order.
    pub tape: Tape,
    /// Number of kinematic nodes.
    pub n_aux: usize,
    /// What each kinematic node is, for messages and tables.
    pub aux_info: Vec<AuxInfo>,
    /// `(kinematic node, coordinate)` of each Jacobian output `∂x_node/∂q_coordinate`.
    pub jac: Vec<(usize, usize)>,
    /// Model output row of each geometric output of the tape.
    pub outputs: Vec<usize>,
    /// `(model output row, Jacobian entry)`: the generalized force of the element on that
    /// node about that coordinate, `F ∂x/∂q`.
    pub moments: Vec<(usize, usize)>,
    /// Joint limits: `(coordinate, low, high)`.
    pub limits: Vec<(usize, f64, f64)>,
}

/// A kinematic node: the element placed on it, the path it moves along, and the reference
/// length subtracted from the path's length (`x = l − reference`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AuxInfo {
    pub element: String,
    pub path: String,
    pub reference: f64,
}

/// Where each group of the tape's outputs starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MechLayout {
    pub aux_x: usize,
    pub aux_v: usize,
    pub jac: usize,
    /// `M`'s lower triangle, row by row: `(i, j)` with `j ≤ i` at `i(i+1)/2 + j`.
    pub mass: usize,
    pub bias: usize,
    pub outputs: usize,
}

/// The mass matrix is not positive definite: the pivot of `coordinate` is `pivot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    pub coordinate: usize,
    pub pivot: f64,
}

impl Mechanism {
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    pub fn n(&self) -> usize {
        self.coords.len()
    }

    pub fn layout(&self) -> MechLayout {
        let n = self.n();
        let aux_x = 0;
        let aux_v = aux_x + self.n_aux;
        let jac = aux_v + self.n_aux;
        let mass = jac + self.jac.len();
        let bias = mass + n * (n + 1) / 2;
        MechLayout {
            aux_x,
            aux_v,
            jac,
            mass,
            bias,
            outputs: bias + n,
        }
    }

    /// Slots [`Tape::eval`] needs, and the length of the `chol` buffer of [`Mechanism::finish`].
    pub fn work_len(&self) -> (usize, usize) {
        let n = self.n();
        (self.tape.slots(), n * (n + 1) / 2 + n)
    }

    /// Evaluate the tape at the states `x` and params `p` into `work`; then
    /// `self.value(work, k)` is tape output k.
    pub fn eval(&self, x: &[f64], p: &[f64], work: &mut [f64]) {
        let nx = x.len();
        self.tape.eval(
            &|s| {
                let s = s as usize;
                if s < nx {
                    x[s]
                } else {
                    p[s - nx]
                }
            },
            work,
        );
    }

    /// Tape output `k` from an evaluated work buffer.
    pub fn value(&self, work: &[f64], k: usize) -> f64 {
        work[self.tape.outputs[k]]
    }

    /// The kinematic node values remainders read: `aux[i]`, i < n_aux, positions, then velocities.
    pub fn aux(&self, work: &[f64], i: usize) -> f64 {
        self.value(work, i)
    }

    /// Step 3: with `work` evaluated and `force[k]` the force on kinematic node k, turn the
    /// coordinates' velocity rows of `dx` (holding the directly applied generalized forces)
    /// into accelerations. `chol` is scratch of [`Mechanism::work_len`]`.1`. On a failed
    /// pivot the rows are set to NaN and the error says which coordinate.
    pub fn finish(
        &self,
        work: &[f64],
        force: &[f64],
        dx: &mut [f64],
        chol: &mut [f64],
    ) -> Result<(), NotPositiveDefinite> {
        let lay = self.layout();
        let n = self.n();
        for (e, &(k, c)) in self.jac.iter().enumerate() {
            dx[self.coords[c].1] += force[k] * self.value(work, lay.jac + e);
        }
        let (l, b) = chol.split_at_mut(n * (n + 1) / 2);
        for i in 0..n {
            b[i] = dx[self.coords[i].1] + self.value(work, lay.bias + i);
        }
        for (k, m) in l.iter_mut().enumerate() {
            *m = self.value(work, lay.mass + k);
        }
        let result = cholesky_solve(n, l, b);
        for (i, &(_, v)) in self.coords.iter().enumerate() {
            dx[v] = if result.is_ok() { b[i] } else { f64::NAN };
        }
        result
    }

    /// The model outputs the mechanism adds: geometric outputs and element moments.
    pub fn add_outputs(&self, work: &[f64], force: &[f64], y: &mut [f64]) {
        let lay = self.layout();
        for (k, &row) in self.outputs.iter().enumerate() {
            y[row] += self.value(work, lay.outputs + k);
        }
        for &(row, e) in &self.moments {
            let (node, _) = self.jac[e];
            y[row] += force[node] * self.value(work, lay.jac + e);
        }
    }

    /// The mass matrix at `work`, dense, row-major (for messages and tests).
    pub fn mass_matrix(&self, work: &[f64]) -> Vec<f64> {
        let n = self.n();
        let base = self.layout().mass;
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let v = self.value(work, base + i * (i + 1) / 2 + j);
                m[i * n + j] = v;
                m[j * n + i] = v;
            }
        }
        m
    }

    /// For each kinematic node at an evaluated `work`: its path's length and the moment arm
    /// `−∂l/∂q_c` about every coordinate (zero where the path does not depend on it).
    pub fn lengths_and_arms(&self, work: &[f64]) -> Vec<(f64, Vec<f64>)> {
        let lay = self.layout();
        let mut out: Vec<(f64, Vec<f64>)> = (0..self.n_aux)
            .map(|k| {
                let reference = self.aux_info.get(k).map_or(0.0, |a| a.reference);
                (
                    self.value(work, lay.aux_x + k) + reference,
                    vec![0.0; self.n()],
                )
            })
            .collect();
        for (e, &(k, c)) in self.jac.iter().enumerate() {
            out[k].1[c] = -self.value(work, lay.jac + e);
        }
        out
    }

    /// The posture at state `x`, for messages: `psi = 1.2, phi = 0.5`.
    pub fn posture(&self, x: &[f64]) -> String {
        self.names
            .iter()
            .zip(&self.coords)
            .map(|(n, &(q, _))| format!("{n} = {}", x[q]))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every joint limit `x` is outside, in the order of [`Mechanism::limits`]:
    /// `(coordinate, value, low, high)`. A NaN coordinate is outside every limit. The one
    /// check of joint limits: the runtime's `LimitWatch` (which every front end reports
    /// from) calls it.
    pub fn limits_crossed<'a>(
        &'a self,
        x: &'a [f64],
    ) -> impl Iterator<Item = (usize, f64, f64, f64)> + 'a {
        self.limits.iter().filter_map(|&(c, lo, hi)| {
            let q = x[self.coords[c].0];
            (!(lo..=hi).contains(&q)).then_some((c, q, lo, hi))
        })
    }
}

/// Solve `L Lᵀ y = b` in place for a symmetric positive definite matrix given by its lower
/// triangle `l` (row by row, overwritten by the factor); `b` becomes `y`. A pivot that is not
/// positive and finite stops the factorisation.
pub fn cholesky_solve(n: usize, l: &mut [f64], b: &mut [f64]) -> Result<(), NotPositiveDefinite> {
    let at = |i: usize, j: usize| i * (i + 1) / 2 + j;
    for j in 0..n {
        let mut d = l[at(j, j)];
        for k in 0..j {
            d -= l[at(j, k)] * l[at(j, k)];
        }
        // relative to the diagonal entry: rounding leaves a tiny positive pivot on a singular M
        let positive = d.is_finite() && d > 1e-12 * l[at(j, j)].abs();
        if !positive {
            return Err(NotPositiveDefinite {
                coordinate: j,
                pivot: d,
            });
        }
        let d = d.sqrt();
        l[at(j, j)] = d;
        for i in j + 1..n {
            let mut s = l[at(i, j)];
            for k in 0..j {
                s -= l[at(i, k)] * l[at(j, k)];
            }
            l[at(i, j)] = s / d;
        }
    }
    cholesky_substitute(n, l, b);
    Ok(())
}

/// Solve `L Lᵀ y = b` in place with the factor `l` that [`cholesky_solve`] left; `b` becomes
/// `y` (another right-hand side with the same matrix).
pub fn cholesky_substitute(n: usize, l: &[f64], b: &mut [f64]) {
    let at = |i: usize, j: usize| i * (i + 1) / 2 + j;
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[at(i, k)] * b[k];
        }
        b[i] = s / l[at(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[at(k, i)] * b[k];
        }
        b[i] = s / l[at(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_spd_system_and_refuses_an_indefinite_one() {
        // M = [[4, 2, 0.4], [2, 5, 1], [0.4, 1, 3]], b = M·[1, -2, 0.5]
        let m = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let y = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| m[i][j] * y[j]).sum())
            .collect();
        let mut l = vec![m[0][0], m[1][0], m[1][1], m[2][0], m[2][1], m[2][2]];
        cholesky_solve(3, &mut l, &mut b).unwrap();
        for i in 0..3 {
            assert!((b[i] - y[i]).abs() < 1e-14, "{b:?}");
        }
        // the factor left in `l` solves another right-hand side
        let mut b2: Vec<f64> = (0..3).map(|i| m[i][i]).collect();
        cholesky_substitute(3, &l, &mut b2);
        for (i, row) in m.iter().enumerate() {
            let back: f64 = (0..3).map(|j| row[j] * b2[j]).sum();
            assert!((back - m[i][i]).abs() < 1e-13, "{b2:?}");
        }
        // [[1, 2], [2, 1]] has eigenvalues 3 and -1
        let mut l = vec![1.0, 2.0, 1.0];
        let mut b = vec![1.0, 1.0];
        let e = cholesky_solve(2, &mut l, &mut b).unwrap_err();
        assert_eq!(e.coordinate, 1);
        assert!(e.pivot < 0.0);
        // singular [[1, 1], [1, 1]]
        let mut l = vec![1.0, 1.0, 1.0];
        assert!(cholesky_solve(2, &mut l, &mut [0.0, 0.0]).is_err());
    }
}
