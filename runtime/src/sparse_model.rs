//! A [`Model`] built from a stamped [`StateSpace`]: CSR matrices and interpreted kernels.

use cellarray_kernel::{KernelInstance, Source, StateSpace, Tape, Target};

use crate::{Csr, Model};

/// The runtime's general model: `dx = A x + B u + kernels`, `y = C x + D u + kernels`.
#[derive(Clone, Debug)]
pub struct SparseModel {
    pub a: Csr,
    pub b: Csr,
    pub c: Csr,
    pub d: Csr,
    x0: Vec<f64>,
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    kernels: Vec<Tape>,
    instances: Vec<KernelInstance>,
    /// Work buffer for kernel evaluation, sized once.
    work: Vec<f64>,
    pattern: Vec<(usize, usize)>,
}

impl SparseModel {
    pub fn new(ss: &StateSpace) -> SparseModel {
        let slots = ss
            .nonlinear
            .kernels
            .iter()
            .map(Tape::slots)
            .max()
            .unwrap_or(0);
        let pattern = ss.jacobian_pattern();
        SparseModel {
            a: Csr::from_sparse(&ss.a),
            b: Csr::from_sparse(&ss.b),
            c: Csr::from_sparse(&ss.c),
            d: Csr::from_sparse(&ss.d),
            x0: ss.x0.clone(),
            states: ss.states.clone(),
            inputs: ss.inputs.clone(),
            outputs: ss.outputs.clone(),
            kernels: ss.nonlinear.kernels.clone(),
            instances: ss.nonlinear.instances.clone(),
            work: vec![0.0; slots],
            pattern,
        }
    }

    pub fn is_linear(&self) -> bool {
        self.instances.is_empty()
    }

    fn kernels(
        &mut self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: Option<&mut [f64]>,
        y: Option<&mut [f64]>,
    ) {
        let (mut dx, mut y) = (dx, y);
        for inst in &self.instances {
            let tape = &self.kernels[inst.kernel];
            let sym = |s: u32| match &inst.syms[s as usize] {
                Source::State(j) => x[*j],
                Source::Inputs(cols) => cols.iter().map(|&(j, g)| g * u[j]).sum(),
                Source::Zero => 0.0,
                Source::Time => t,
            };
            tape.eval(&sym, &mut self.work);
            for (k, targets) in inst.targets.iter().enumerate() {
                let v = self.work[tape.outputs[k]];
                for &(target, scale) in targets {
                    match (target, &mut dx, &mut y) {
                        (Target::Deriv(r), Some(dx), _) => dx[r] += scale * v,
                        (Target::Output(r), _, Some(y)) => y[r] += scale * v,
                        _ => {}
                    }
                }
            }
        }
    }
}

impl Model for SparseModel {
    fn n_states(&self) -> usize {
        self.states.len()
    }
    fn n_inputs(&self) -> usize {
        self.inputs.len()
    }
    fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    fn state_names(&self) -> Vec<String> {
        self.states.clone()
    }
    fn input_names(&self) -> Vec<String> {
        self.inputs.clone()
    }
    fn output_names(&self) -> Vec<String> {
        self.outputs.clone()
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.a.mul(x, dx);
        self.b.mul_add(u, dx);
        if !self.instances.is_empty() {
            self.kernels(t, x, u, Some(dx), None);
        }
    }
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.c.mul(x, y);
        self.d.mul_add(u, y);
        if !self.instances.is_empty() {
            self.kernels(t, x, u, None, Some(y));
        }
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.pattern.clone()
    }
    fn linear_parts(&self) -> Option<(&Csr, &Csr)> {
        self.is_linear().then_some((&self.a, &self.b))
    }
}
