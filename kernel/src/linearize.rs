//! Linearisation of a stamped model at an operating point: the constant A/B/C/D plus the
//! remainders' symbolic Jacobians ([`Tape::jacobian`]) evaluated there.

use crate::model::{Source, StateSpace, Target};
use crate::sparse::Sparse;
use crate::tape::{Tape, TapeJacobian};

/// `∂f/∂x`, `∂f/∂u`, `∂g/∂x`, `∂g/∂u` of the remainders at one point, as triplets.
#[derive(Default)]
pub struct RemainderJacobians {
    pub a: Vec<(usize, usize, f64)>,
    pub b: Vec<(usize, usize, f64)>,
    pub c: Vec<(usize, usize, f64)>,
    pub d: Vec<(usize, usize, f64)>,
}

impl StateSpace {
    /// The symbolic Jacobian of each remainder (same order as `nonlinear.remainders`).
    pub fn remainder_jacobians(&self) -> Vec<TapeJacobian> {
        self.nonlinear
            .remainders
            .iter()
            .map(Tape::jacobian)
            .collect()
    }

    /// The remainders' contributions to the Jacobians at `(t, x, u)`.
    pub fn remainder_jacobian_at(
        &self,
        jacobians: &[TapeJacobian],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> RemainderJacobians {
        let mut out = RemainderJacobians::default();
        let mut work = Vec::new();
        let mut values = Vec::new();
        let p = self.param_defaults();
        let mut delayed = vec![0.0; self.delays.len()];
        // (kinematic nodes are read as values here: their own derivatives are not included)
        let mut mwork = vec![0.0; self.mechanism.work_len().0];
        if !self.mechanism.is_empty() {
            self.mechanism.eval(x, &p, &mut mwork);
        }
        for inst in &self.nonlinear.instances {
            // delayed values at their steady state, as in the reference evaluation
            self.eval_instance(inst, &p, t, x, u, &mwork, &mut values, &mut delayed);
            let jac = &jacobians[inst.remainder];
            work.resize(jac.tape.slots(), 0.0);
            jac.tape.eval(
                &|s| inst.symbol(s, t, x, u, &p, &delayed, &|i| self.mechanism.aux(&mwork, i)),
                &mut work,
            );
            // ∂ output k / ∂ (state or input column): direct, and through a delay line
            // (a delayed value at steady state moves with its input)
            let mut partials: Vec<(usize, bool, usize, f64)> = Vec::new(); // (k, is_state, col, value)
            let direct =
                |k: usize, s: u32, v: f64, out: &mut Vec<(usize, bool, usize, f64)>| match &inst
                    .syms[s as usize]
                {
                    Source::State(j) => out.push((k, true, *j, v)),
                    Source::Inputs(cols) => {
                        out.extend(cols.iter().map(|&(j, g)| (k, false, j, v * g)))
                    }
                    // (a model with a mechanism is linearised by differences)
                    Source::Zero
                    | Source::Time
                    | Source::Param(_)
                    | Source::Delay(_)
                    | Source::Aux(_) => {}
                };
            // symbol s of output k with partial v: direct, or through the output feeding
            // delay line l and its own symbols (a delay of a delay: again, at most once per
            // line of the instance)
            let lines = inst
                .syms
                .iter()
                .filter(|s| matches!(s, Source::Delay(_)))
                .count();
            let mut stack: Vec<(usize, u32, f64, usize)> = Vec::new();
            for (e, &(k, s)) in jac.entries.iter().enumerate() {
                stack.push((k, s, work[jac.tape.outputs[e]], 0));
                while let Some((k, s, v, depth)) = stack.pop() {
                    direct(k, s, v, &mut partials);
                    if let (Source::Delay(l), true) = (&inst.syms[s as usize], depth < lines) {
                        let feeds =
                            |k2: usize| inst.targets[k2].iter().any(|t| t.0 == Target::Delay(*l));
                        for (e2, &(k2, s2)) in jac.entries.iter().enumerate() {
                            if feeds(k2) {
                                stack.push((k, s2, v * work[jac.tape.outputs[e2]], depth + 1));
                            }
                        }
                    }
                }
            }
            for (k, is_state, col, v) in partials {
                for &(target, scale) in &inst.targets[k] {
                    let (m, r) = match (target, is_state) {
                        (Target::Deriv(r), true) => (&mut out.a, r),
                        (Target::Deriv(r), false) => (&mut out.b, r),
                        (Target::Output(r), true) => (&mut out.c, r),
                        (Target::Output(r), false) => (&mut out.d, r),
                        (Target::Delay(_), _) | (Target::Aux(_), _) => continue,
                    };
                    m.push((r, col, scale * v));
                }
            }
        }
        out
    }

    /// The linear model `d(δx) = A δx + B δu`, `δy = C δx + D δu` of small deviations from
    /// `(t, x, u)`. A linear model is returned unchanged (but for the remainders, which it has
    /// none of).
    pub fn linearize(&self, t: f64, x: &[f64], u: &[f64]) -> StateSpace {
        self.linearize_with(&self.remainder_jacobians(), t, x, u)
    }

    /// [`StateSpace::linearize`] at an operating point where the model can be evaluated:
    /// `dx` and `y` at the point and the linear model, or why the point does not do.
    pub fn linearize_at(&self, t: f64, x: &[f64], u: &[f64]) -> Result<Linearized, LinearizeError> {
        let dx = self.derivatives(t, x, u);
        let y = self.output(t, x, u);
        let bad = |v: &[f64], names: &[String]| {
            v.iter()
                .position(|v| !v.is_finite())
                .map(|i| names[i].clone())
        };
        if let Some(name) = bad(&dx, &self.states).or_else(|| bad(&y, &self.outputs)) {
            return Err(LinearizeError::NotFinite(name));
        }
        let model = self.linearize(t, x, u);
        if [&model.a, &model.b, &model.c, &model.d]
            .iter()
            .any(|m| m.entries.iter().any(|e| !e.2.is_finite()))
        {
            return Err(LinearizeError::Unbounded);
        }
        Ok(Linearized { dx, y, model })
    }

    /// [`StateSpace::linearize`] with the remainders' Jacobians already built.
    pub fn linearize_with(
        &self,
        jacobians: &[TapeJacobian],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> StateSpace {
        if !self.mechanism.is_empty() {
            return self.linearize_by_differences(t, x, u);
        }
        let k = self.remainder_jacobian_at(jacobians, t, x, u);
        // rows of nodes with a tunable mass are the forces times 1/mass(params), which does
        // not depend on the state: their derivatives scale the same way
        let mut scale = vec![1.0; self.states.len()];
        if !self.mass_scales.is_empty() {
            let ms = &self.mass_scales;
            let mut work = vec![0.0; ms.tape.slots()];
            let mut inv = vec![0.0; ms.rows.len()];
            ms.eval(&self.param_defaults(), &mut work, &mut inv);
            for (&r, &s) in ms.rows.iter().zip(&inv) {
                scale[r] = s;
            }
        }
        let merge = |m: &Sparse, extra: Vec<(usize, usize, f64)>, rows_scaled: bool| {
            let mut all = m.entries.clone();
            all.extend(extra);
            if rows_scaled {
                for e in &mut all {
                    e.2 *= scale[e.0];
                }
            }
            Sparse::from_triplets(m.rows, m.cols, all)
        };
        StateSpace {
            a: merge(&self.a, k.a, true),
            b: merge(&self.b, k.b, true),
            c: merge(&self.c, k.c, false),
            d: merge(&self.d, k.d, false),
            x0: x.to_vec(),
            nonlinear: Default::default(),
            mass_scales: Default::default(),
            ..self.clone()
        }
    }

    /// [`StateSpace::linearize`] by central differences of the reference evaluation: for a
    /// model with a mechanism, whose accelerations come from a dense solve. Steps
    /// `1e-6·max(1, |value|)`; the result is dense in the columns that matter.
    fn linearize_by_differences(&self, t: f64, x: &[f64], u: &[f64]) -> StateSpace {
        let (nx, nu, ny) = (self.states.len(), self.inputs.len(), self.outputs.len());
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut c = Vec::new();
        let mut d = Vec::new();
        let column = |x: &[f64], u: &[f64]| (self.derivatives(t, x, u), self.output(t, x, u));
        for j in 0..nx + nu {
            let (mut xp, mut up) = (x.to_vec(), u.to_vec());
            let (mut xm, mut um) = (x.to_vec(), u.to_vec());
            let v = if j < nx { x[j] } else { u[j - nx] };
            let h = 1e-6 * v.abs().max(1.0);
            if j < nx {
                xp[j] += h;
                xm[j] -= h;
            } else {
                up[j - nx] += h;
                um[j - nx] -= h;
            }
            let (fp, gp) = column(&xp, &up);
            let (fm, gm) = column(&xm, &um);
            let (mf, mg, col) = if j < nx {
                (&mut a, &mut c, j)
            } else {
                (&mut b, &mut d, j - nx)
            };
            for i in 0..nx {
                let v = (fp[i] - fm[i]) / (2.0 * h);
                if v != 0.0 {
                    mf.push((i, col, v));
                }
            }
            for i in 0..ny {
                let v = (gp[i] - gm[i]) / (2.0 * h);
                if v != 0.0 {
                    mg.push((i, col, v));
                }
            }
        }
        StateSpace {
            a: Sparse::from_triplets(nx, nx, a),
            b: Sparse::from_triplets(nx, nu, b),
            c: Sparse::from_triplets(ny, nx, c),
            d: Sparse::from_triplets(ny, nu, d),
            x0: x.to_vec(),
            nonlinear: Default::default(),
            mass_scales: Default::default(),
            mechanism: Default::default(),
            ..self.clone()
        }
    }
}

/// A linearisation with its operating point's `dx = f(t, x, u)` and `y`.
#[derive(Clone, Debug)]
pub struct Linearized {
    pub dx: Vec<f64>,
    pub y: Vec<f64>,
    pub model: StateSpace,
}

/// Why a point cannot be linearised at.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearizeError {
    /// This state's derivative or output is not finite there.
    NotFinite(String),
    /// A derivative of the equations is unbounded there.
    Unbounded,
}

impl std::fmt::Display for LinearizeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinearizeError::NotFinite(name) => write!(
                f,
                "the model's equations cannot be evaluated at this operating point: `{name}` is \
                 not finite (a square root of a negative number, a division by zero, an \
                 overflow, …)"
            ),
            LinearizeError::Unbounded => f.write_str(
                "the linearisation is not finite at this operating point (a derivative of sqrt, \
                 abs or a power is unbounded there); choose another point",
            ),
        }
    }
}

impl std::error::Error for LinearizeError {}
