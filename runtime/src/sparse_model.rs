//! A [`Model`] built from a stamped [`StateSpace`]: CSR matrices and interpreted tapes.

use cellarray_kernel::{
    Mechanism, ParamTape, RemainderInstance, Source, StateSpace, Tape, TapeJacobian, Target,
};

use crate::{Csr, Model};

mod tangent;
pub use tangent::Direction;

/// The runtime's general model: `dx = A x + B u + remainders`, `y = C x + D u + remainders`.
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
    remainders: Vec<Tape>,
    instances: Vec<RemainderInstance>,
    /// Work buffer for remainder evaluation, sized once.
    work: Vec<f64>,
    pattern: Vec<(usize, usize)>,
    /// The analytic Jacobian: remainders' symbolic derivatives and where their values go.
    jac: JacobianPlan,
    /// Tunable params: names, current values (the remainders read them), the rows scaled by a
    /// tunable inverse mass and those inverse masses, recomputed when a param is set.
    params: Params,
    /// The history of every `delay(…)` line.
    delays: crate::delay::DelayLines,
    /// Generalized coordinates and their mass-matrix solve, with its buffers.
    mech: Mech,
    /// The symbolic derivatives for forward sensitivities.
    tangents: tangent::Tangents,
}

/// A model's mechanism at run time: the tape's values at the last evaluation, the forces
/// on the kinematic nodes, the Cholesky scratch.
#[derive(Clone, Debug, Default)]
struct Mech {
    m: Mechanism,
    work: Vec<f64>,
    force: Vec<f64>,
    chol: Vec<f64>,
}

impl Mech {
    fn new(m: &Mechanism) -> Mech {
        let (w, c) = m.work_len();
        Mech {
            m: m.clone(),
            work: vec![0.0; w],
            force: vec![0.0; m.n_aux],
            chol: vec![0.0; c],
        }
    }

    fn is_empty(&self) -> bool {
        self.m.is_empty()
    }

    /// Evaluate the geometry at `x` and clear the forces.
    fn start(&mut self, x: &[f64], p: &[f64]) {
        if !self.m.is_empty() {
            self.m.eval(x, p, &mut self.work);
            self.force.fill(0.0);
        }
    }
}

/// How to assemble `∂f/∂x` in the order of the Jacobian pattern.
#[derive(Clone, Debug, Default)]
struct JacobianPlan {
    /// Pattern index of each entry of A (in A's CSR order).
    a_positions: Vec<usize>,
    /// Symbolic Jacobian of each remainder.
    tapes: Vec<TapeJacobian>,
    /// Per instance: (jacobian tape output, pattern index, scale).
    scatter: Vec<Vec<(usize, usize, f64)>>,
    work: Vec<f64>,
}

impl JacobianPlan {
    fn new(ss: &StateSpace, a: &Csr, pattern: &[(usize, usize)]) -> JacobianPlan {
        let index = |r: usize, c: usize| {
            pattern
                .binary_search(&(r, c))
                .expect("the Jacobian pattern covers A and every remainder read")
        };
        let a_positions = a.triplets().map(|(i, j, _)| index(i, j)).collect();
        let tapes = ss.remainder_jacobians();
        let scatter = ss
            .nonlinear
            .instances
            .iter()
            .map(|inst| {
                let jac = &tapes[inst.remainder];
                let mut plan = Vec::new();
                for (e, &(k, s)) in jac.entries.iter().enumerate() {
                    let Source::State(col) = inst.syms[s as usize] else {
                        continue;
                    };
                    for &(target, scale) in &inst.targets[k] {
                        if let Target::Deriv(r) = target {
                            plan.push((e, index(r, col), scale));
                        }
                    }
                }
                plan
            })
            .collect();
        let slots = tapes.iter().map(|t| t.tape.slots()).max().unwrap_or(0);
        JacobianPlan {
            a_positions,
            tapes,
            scatter,
            work: vec![0.0; slots],
        }
    }
}

impl SparseModel {
    pub fn new(ss: &StateSpace) -> SparseModel {
        let slots = ss
            .nonlinear
            .remainders
            .iter()
            .map(Tape::slots)
            .max()
            .unwrap_or(0);
        let pattern = ss.jacobian_pattern();
        let a = Csr::from_sparse(&ss.a);
        let jac = JacobianPlan::new(ss, &a, &pattern);
        let tangents = tangent::Tangents::new(ss);
        SparseModel {
            a,
            b: Csr::from_sparse(&ss.b),
            c: Csr::from_sparse(&ss.c),
            d: Csr::from_sparse(&ss.d),
            x0: ss.x0.clone(),
            states: ss.states.clone(),
            inputs: ss.inputs.clone(),
            outputs: ss.outputs.clone(),
            remainders: ss.nonlinear.remainders.clone(),
            instances: ss.nonlinear.instances.clone(),
            work: vec![0.0; slots],
            pattern,
            jac,
            params: Params::new(ss),
            delays: crate::delay::DelayLines::new(&ss.delays),
            mech: Mech::new(&ss.mechanism),
            tangents,
        }
    }

    pub fn is_linear(&self) -> bool {
        self.instances.is_empty() && self.params.scales.is_empty() && self.mech.is_empty()
    }

    /// [`Model::derivatives`] of a model with a mechanism: its tape first (the remainders read
    /// the kinematic nodes), the mass-matrix solve last.
    #[inline(never)]
    fn mechanism_derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.mech.start(x, &self.params.values);
        self.a.mul(x, dx);
        self.b.mul_add(u, dx);
        if !self.instances.is_empty() {
            self.add_remainders(t, x, u, Some(dx), None);
        }
        self.params.scale_rows(dx);
        let m = &mut self.mech;
        // a failed pivot leaves NaN accelerations, which `explain_non_finite` explains
        let _ = m.m.finish(&m.work, &m.force, dx, &mut m.chol);
    }

    /// [`Model::outputs`] of a model with a mechanism.
    #[inline(never)]
    fn mechanism_outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.mech.start(x, &self.params.values);
        self.c.mul(x, y);
        self.d.mul_add(u, y);
        if !self.instances.is_empty() {
            self.add_remainders(t, x, u, None, Some(y));
        }
        self.mech
            .m
            .add_outputs(&self.mech.work, &self.mech.force, y);
    }

    /// Start runs from `x0` instead of the model's written initial values (what
    /// [`Model::initial_state`] gives from now on); `x0` has one value per state, e.g. from
    /// [`crate::start::start_state`], which checks names, values and joint limits.
    ///
    /// # Panics
    /// When `x0` is not `n_states` long.
    pub fn set_initial_state(&mut self, x0: &[f64]) {
        assert_eq!(x0.len(), self.x0.len(), "one initial value per state");
        self.x0.copy_from_slice(x0);
    }

    /// The model's mechanism (empty for a 1-D network): its coordinates, joint limits, …
    pub fn mechanism(&self) -> &Mechanism {
        &self.mech.m
    }

    fn add_remainders(
        &mut self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: Option<&mut [f64]>,
        y: Option<&mut [f64]>,
    ) {
        let (mut dx, mut y) = (dx, y);
        if !self.delays.is_empty() {
            self.delays.update(t);
        }
        let mech = &mut self.mech;
        for inst in &self.instances {
            let tape = &self.remainders[inst.remainder];
            let p = &self.params.values;
            let dl = &self.delays.current;
            let aux = &mech.work;
            let sym = |s: u32| source_value(&inst.syms[s as usize], p, dl, &mech.m, aux, t, x, u);
            tape.eval(&sym, &mut self.work);
            for (k, targets) in inst.targets.iter().enumerate() {
                let v = self.work[tape.outputs[k]];
                for &(target, scale) in targets {
                    match (target, &mut dx, &mut y) {
                        (Target::Deriv(r), Some(dx), _) => dx[r] += scale * v,
                        (Target::Output(r), _, Some(y)) => y[r] += scale * v,
                        (Target::Aux(n), _, _) => mech.force[n] += scale * v,
                        // delay inputs are recorded in `accept`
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
        // a 1-D network keeps the plain path; a mechanism has its own (below)
        if !self.mech.is_empty() {
            return self.mechanism_derivatives(t, x, u, dx);
        }
        self.a.mul(x, dx);
        self.b.mul_add(u, dx);
        if !self.instances.is_empty() {
            self.add_remainders(t, x, u, Some(dx), None);
        }
        self.params.scale_rows(dx);
    }
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        if !self.mech.is_empty() {
            return self.mechanism_outputs(t, x, u, y);
        }
        self.c.mul(x, y);
        self.d.mul_add(u, y);
        if !self.instances.is_empty() {
            self.add_remainders(t, x, u, None, Some(y));
        }
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.pattern.clone()
    }
    fn explain_non_finite(&mut self, t: f64, x: &[f64], u: &[f64]) -> Option<(String, String)> {
        self.delays.update(t);
        self.mech.start(x, &self.params.values);
        let p = &self.params.values;
        let dl = &self.delays.current;
        let mech = &self.mech;
        for inst in &self.instances {
            let tape = &self.remainders[inst.remainder];
            tape.eval(
                &|s| source_value(&inst.syms[s as usize], p, dl, &mech.m, &mech.work, t, x, u),
                &mut self.work,
            );
            let bad = (0..tape.outputs.len()).find(|&k| !self.work[tape.outputs[k]].is_finite());
            if let Some(k) = bad {
                let eq = inst.equations.get(k).cloned().unwrap_or_default();
                return Some((inst.label.clone(), eq));
            }
        }
        if self.mech.is_empty() {
            return None;
        }
        let mut dx = vec![0.0; self.states.len()];
        self.derivatives(t, x, u, &mut dx);
        let m = &mut self.mech;
        let posture = m.m.posture(x);
        let lay = m.m.layout();
        if let Some(k) = (0..lay.outputs).find(|&k| !m.m.value(&m.work, k).is_finite()) {
            let what = if k < lay.mass {
                "a path length or its derivative"
            } else if k < lay.bias {
                "the mass matrix"
            } else {
                "the Coriolis and gravity terms"
            };
            return Some((
                crate::MECHANISM.into(),
                format!("{what} (not finite at {posture})"),
            ));
        }
        match m.m.finish(&m.work, &m.force, &mut dx, &mut m.chol) {
            Err(e) => Some((
                crate::MECHANISM.into(),
                format!(
                    "the mass matrix (not positive definite at {posture}: pivot {:e} of `{}`)",
                    e.pivot, m.m.names[e.coordinate]
                ),
            )),
            Ok(()) => None,
        }
    }
    fn min_delay(&self) -> Option<f64> {
        self.delays.tau.iter().copied().reduce(f64::min)
    }
    fn accept(&mut self, t: f64, x: &[f64], u: &[f64]) {
        if self.delays.is_empty() {
            return;
        }
        self.delays.update(t);
        self.mech.start(x, &self.params.values);
        let p = &self.params.values;
        for inst in &self.instances {
            if !inst
                .targets
                .iter()
                .flatten()
                .any(|t| matches!(t.0, Target::Delay(_)))
            {
                continue;
            }
            let tape = &self.remainders[inst.remainder];
            let dl = &self.delays.current;
            let mech = &self.mech;
            tape.eval(
                &|s| source_value(&inst.syms[s as usize], p, dl, &mech.m, &mech.work, t, x, u),
                &mut self.work,
            );
            for (k, targets) in inst.targets.iter().enumerate() {
                for &(target, _) in targets {
                    if let Target::Delay(l) = target {
                        let v = self.work[tape.outputs[k]];
                        self.delays.record(l, t, v);
                    }
                }
            }
        }
    }
    fn jacobian(&mut self, t: f64, x: &[f64], u: &[f64], values: &mut [f64]) -> bool {
        // a mechanism's accelerations come from a dense solve: differences over the pattern
        if !self.mech.is_empty() {
            return false;
        }
        values.fill(0.0);
        if !self.delays.is_empty() {
            self.delays.update(t);
        }
        let plan = &mut self.jac;
        for ((_, _, v), &p) in self.a.triplets().zip(&plan.a_positions) {
            values[p] += v;
        }
        for (inst, scatter) in self.instances.iter().zip(&plan.scatter) {
            let jac = &plan.tapes[inst.remainder];
            let p = &self.params.values;
            let dl = &self.delays.current;
            let m = &self.mech;
            let sym = |s: u32| source_value(&inst.syms[s as usize], p, dl, &m.m, &m.work, t, x, u);
            jac.tape.eval(&sym, &mut plan.work);
            for &(e, p, scale) in scatter {
                values[p] += scale * plan.work[jac.tape.outputs[e]];
            }
        }
        self.params.scale_jacobian(values);
        true
    }
    fn linear_parts(&self) -> Option<(&Csr, &Csr)> {
        self.is_linear().then_some((&self.a, &self.b))
    }
}

// ---- tunable params

/// A model's tunable params at run time.
#[derive(Clone, Debug, Default)]
struct Params {
    names: Vec<String>,
    values: Vec<f64>,
    scales: ParamTape,
    /// `1/mass` of each row of `scales`, at `values`.
    inv_mass: Vec<f64>,
    work: Vec<f64>,
    /// The delay lines' times at the defaults, and those that depend on the params.
    delay_defaults: Vec<f64>,
    delay_times: ParamTape,
    delay_work: Vec<f64>,
    /// `(Jacobian pattern index, row of scales)` of every pattern entry in a scaled row.
    jacobian_rows: Vec<(usize, usize)>,
}

impl Params {
    fn new(ss: &StateSpace) -> Params {
        let mut p = Params {
            names: ss.params.iter().map(|p| p.0.clone()).collect(),
            values: ss.param_defaults(),
            scales: ss.mass_scales.clone(),
            inv_mass: vec![0.0; ss.mass_scales.rows.len()],
            work: vec![0.0; ss.mass_scales.tape.slots()],
            delay_defaults: ss.delays.clone(),
            delay_times: ss.delay_times.clone(),
            delay_work: vec![0.0; ss.delay_times.tape.slots()],
            jacobian_rows: ss
                .jacobian_pattern()
                .iter()
                .enumerate()
                .filter_map(|(i, (r, _))| {
                    let k = ss.mass_scales.rows.iter().position(|x| x == r)?;
                    Some((i, k))
                })
                .collect(),
        };
        p.update();
        p
    }

    fn update(&mut self) {
        self.scales
            .eval(&self.values, &mut self.work, &mut self.inv_mass);
    }

    /// Every delay line's time at the current values into `tau`.
    fn delay_times(&mut self, tau: &mut [f64]) {
        tau.copy_from_slice(&self.delay_defaults);
        self.delay_times
            .scatter(&self.values, &mut self.delay_work, tau);
    }

    /// The Jacobian of [`Params::scale_rows`]`(f)` from that of `f` (pattern order).
    fn scale_jacobian(&self, values: &mut [f64]) {
        for &(i, k) in &self.jacobian_rows {
            values[i] *= self.inv_mass[k];
        }
    }

    /// The forces on a node with a tunable mass, times its inverse mass.
    fn scale_rows(&self, dx: &mut [f64]) {
        for (&r, &m) in self.scales.rows.iter().zip(&self.inv_mass) {
            dx[r] *= m;
        }
    }
}

/// A param name the model does not have.
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownParam {
    pub name: String,
    /// The model's tunable params.
    pub params: Vec<String>,
}

impl std::fmt::Display for UnknownParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.params.is_empty() {
            write!(f, "no tunable param `{}`: the model has none", self.name)
        } else {
            write!(
                f,
                "no tunable param `{}`; the model's are {}",
                self.name,
                self.params.join(", ")
            )
        }
    }
}

impl std::error::Error for UnknownParam {}

/// Param values that make no physical model: a tunable mass or delay time that is not
/// positive (constant ones are checked when the model is compiled).
#[derive(Clone, Debug, PartialEq)]
pub enum BadParams {
    /// The mass of the node whose velocity is state `state` would be `kg`.
    Mass { state: String, kg: f64 },
    /// A delay line's time would be `seconds`.
    Delay { seconds: f64 },
}

impl std::fmt::Display for BadParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BadParams::Mass { state, kg } => write!(
                f,
                "the mass of the node whose velocity is `{state}` would be {kg} kg; a mass \
                 must be positive"
            ),
            BadParams::Delay { seconds } => write!(
                f,
                "a delay line's time would be {seconds} s; a delay time must be a positive \
                 number of seconds"
            ),
        }
    }
}

impl std::error::Error for BadParams {}

impl SparseModel {
    /// Names of the tunable params, in model order.
    pub fn param_names(&self) -> &[String] {
        &self.params.names
    }

    /// Current values of the tunable params (their defaults until set).
    pub fn params(&self) -> &[f64] {
        &self.params.values
    }

    /// Set tunable param `index`; takes effect from the next evaluation. Allocation-free.
    /// Panics if `index` is out of range.
    pub fn set_param_index(&mut self, index: usize, value: f64) {
        self.params.values[index] = value;
        self.params.update();
        self.params.delay_times(&mut self.delays.tau);
    }

    /// The current time of each delay line, s (it may depend on the tunable params).
    pub fn delay_times(&self) -> &[f64] {
        &self.delays.tau
    }

    /// Whether the current params give a physical model: every tunable mass and delay time
    /// positive and finite.
    pub fn check_params(&self) -> Result<(), BadParams> {
        let p = &self.params;
        if let Some(k) = p.inv_mass.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(BadParams::Mass {
                state: self.states[p.scales.rows[k]].clone(),
                kg: 1.0 / p.inv_mass[k],
            });
        }
        match self
            .delays
            .tau
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0))
        {
            Some(&seconds) => Err(BadParams::Delay { seconds }),
            None => Ok(()),
        }
    }

    /// Set a tunable param by name.
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), UnknownParam> {
        match self.params.names.iter().position(|n| n == name) {
            Some(i) => {
                self.set_param_index(i, value);
                Ok(())
            }
            None => Err(UnknownParam {
                name: name.to_string(),
                params: self.params.names.clone(),
            }),
        }
    }
}

/// The value of a remainder symbol read from `source`; a kinematic node's value comes from the
/// mechanism's evaluated tape `aux`.
#[allow(clippy::too_many_arguments)]
fn source_value(
    source: &Source,
    p: &[f64],
    delayed: &[f64],
    mech: &Mechanism,
    aux: &[f64],
    t: f64,
    x: &[f64],
    u: &[f64],
) -> f64 {
    match source {
        Source::Aux(i) => mech.aux(aux, *i),
        Source::Delay(l) => delayed[*l],
        Source::State(j) => x[*j],
        Source::Inputs(cols) => cols.iter().map(|&(j, g)| g * u[j]).sum(),
        Source::Zero => 0.0,
        Source::Time => t,
        Source::Param(i) => p[*i],
    }
}
