//! Linearisation of a stamped model at an operating point: the constant A/B/C/D plus the
//! kernels' symbolic Jacobians ([`Tape::jacobian`]) evaluated there.

use crate::model::{Source, StateSpace, Target};
use crate::sparse::Sparse;
use crate::tape::{Tape, TapeJacobian};

/// `∂f/∂x`, `∂f/∂u`, `∂g/∂x`, `∂g/∂u` of the kernels at one point, as triplets.
#[derive(Default)]
pub struct KernelJacobians {
    pub a: Vec<(usize, usize, f64)>,
    pub b: Vec<(usize, usize, f64)>,
    pub c: Vec<(usize, usize, f64)>,
    pub d: Vec<(usize, usize, f64)>,
}

impl StateSpace {
    /// The symbolic Jacobian of each kernel (same order as `nonlinear.kernels`).
    pub fn kernel_jacobians(&self) -> Vec<TapeJacobian> {
        self.nonlinear.kernels.iter().map(Tape::jacobian).collect()
    }

    /// The kernels' contributions to the Jacobians at `(t, x, u)`.
    pub fn kernel_jacobian_at(
        &self,
        jacobians: &[TapeJacobian],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> KernelJacobians {
        let mut out = KernelJacobians::default();
        let mut work = Vec::new();
        for inst in &self.nonlinear.instances {
            let jac = &jacobians[inst.kernel];
            work.resize(jac.tape.slots(), 0.0);
            let sym = |s: u32| match &inst.syms[s as usize] {
                Source::State(j) => x[*j],
                Source::Inputs(cols) => cols.iter().map(|&(j, g)| g * u[j]).sum(),
                Source::Zero => 0.0,
                Source::Time => t,
                Source::Param(i) => self.params[*i].1,
            };
            jac.tape.eval(&sym, &mut work);
            for (e, &(k, s)) in jac.entries.iter().enumerate() {
                let v = work[jac.tape.outputs[e]];
                for &(target, scale) in &inst.targets[k] {
                    let (mx, mu, r) = match target {
                        Target::Deriv(r) => (&mut out.a, &mut out.b, r),
                        Target::Output(r) => (&mut out.c, &mut out.d, r),
                    };
                    match &inst.syms[s as usize] {
                        Source::State(j) => mx.push((r, *j, scale * v)),
                        Source::Inputs(cols) => {
                            mu.extend(cols.iter().map(|&(j, g)| (r, j, scale * v * g)))
                        }
                        Source::Zero | Source::Time | Source::Param(_) => {}
                    }
                }
            }
        }
        out
    }

    /// The linear model `d(δx) = A δx + B δu`, `δy = C δx + D δu` of small deviations from
    /// `(t, x, u)`. A linear model is returned unchanged (but for the kernels, which it has
    /// none of).
    pub fn linearize(&self, t: f64, x: &[f64], u: &[f64]) -> StateSpace {
        self.linearize_with(&self.kernel_jacobians(), t, x, u)
    }

    /// [`StateSpace::linearize`] with the kernels' Jacobians already built.
    pub fn linearize_with(
        &self,
        jacobians: &[TapeJacobian],
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> StateSpace {
        let k = self.kernel_jacobian_at(jacobians, t, x, u);
        let merge = |m: &Sparse, extra: Vec<(usize, usize, f64)>| {
            let mut all = m.entries.clone();
            all.extend(extra);
            Sparse::from_triplets(m.rows, m.cols, all)
        };
        StateSpace {
            a: merge(&self.a, k.a),
            b: merge(&self.b, k.b),
            c: merge(&self.c, k.c),
            d: merge(&self.d, k.d),
            x0: x.to_vec(),
            nonlinear: Default::default(),
            ..self.clone()
        }
    }
}
