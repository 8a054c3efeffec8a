//! Stamping: a checked model → sparse state space `dX = A X + B U + f(t, X, U)`,
//! `Y = C X + D U + g(t, X, U)` (thesis §3.3–3.4, ch. 4).
//!
//! Every model — a bare array, a system with loads and several arrays, macro-cells nested to
//! any depth — is first flattened into one network of nodes and primitive cells
//! ([`flat`]); hierarchy is the recursion of that flattening, so two arrays sharing a node
//! share its state by construction (thesis §4.2). Then each primitive cell's affine
//! coefficients are scattered into triplets: Newton on every free node
//! (`φ_m p̈_m = Σ E_R of cells ending at m + Σ E_L of cells starting at m`, eq 71), each
//! cell state's own equation, and the outputs. Cost O(nnz); no dense intermediate.
//!
//! Tunable params stay symbols: a term whose coefficient depends on one goes to the cell's
//! kernel, which reads the param ([`Source::Param`]); a node whose mass depends on one has
//! its forces stamped unscaled and its velocity row scaled at run time ([`MassScales`]).

mod equations;
mod flat;

use cellarray_kernel::{CellInfo, Local, LocalSymbols, NodeInfo, Slot, Structure, VariantInfo};
pub use cellarray_kernel::{
    KernelInstance, MassScales, Nonlinear, Source, Sparse, StateSpace, Target,
};
pub use equations::{cell_equations, CellEquations};

use std::collections::HashMap;

use crate::diagnostics::{Diagnostic, Span};
use crate::ir::Model;
use crate::symbolic::Pool;
use flat::{Flat, OutputRef, Pos};

/// Why a model could not be stamped: a message and, where the cause is one place in the
/// source (a `steady` state that cannot be solved), a located diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct StampError {
    pub message: String,
    pub diagnostic: Option<Diagnostic>,
}

impl StampError {
    fn new(message: String) -> StampError {
        StampError {
            message,
            diagnostic: None,
        }
    }
}

impl std::fmt::Display for StampError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Stamp the array or system called `name`.
pub fn stamp(model: &Model, name: &str) -> Result<StateSpace, StampError> {
    let flat = if let Some(ai) = model.arrays.iter().position(|a| a.name == name) {
        flat::from_array(model, ai)
    } else if let Some(si) = model.systems.iter().position(|s| s.name == name) {
        flat::from_system(model, si)
    } else {
        let mut names: Vec<&str> = model.arrays.iter().map(|a| a.name.as_str()).collect();
        names.extend(model.systems.iter().map(|s| s.name.as_str()));
        return Err(StampError::new(format!(
            "no array or system named `{name}`; the models are: {}",
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names.join(", ")
            }
        )));
    };
    stamp_flat(model, name, flat)
}

fn stamp_flat(model: &Model, name: &str, flat: Flat) -> Result<StateSpace, StampError> {
    let nx = flat.states.len();
    let nu = flat.inputs.len();
    let ny = flat.outputs.len();
    let mut pool = Pool::new();
    let mut cache: HashMap<(usize, Vec<u64>, String), usize> = HashMap::new();
    let mut eqs: Vec<CellEquations> = Vec::new();
    let mut kernel_of: Vec<Option<usize>> = Vec::new();
    let mut nonlinear = Nonlinear::default();
    let (mut a, mut b, mut c, mut d) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());

    // positions integrate velocities
    for n in &flat.nodes {
        if let (Pos::State(x), Pos::State(v), Some(_)) = (n.x, n.v, n.mass) {
            a.push((x, v, 1.0));
        }
    }
    // outputs that read a node's motion directly
    for (o, out) in flat.outputs.iter().enumerate() {
        let pos = match out {
            OutputRef::X(n) => flat.nodes[*n].x,
            OutputRef::V(n) => flat.nodes[*n].v,
            OutputRef::Force { .. } => continue,
        };
        match pos {
            Pos::State(j) => c.push((o, j, 1.0)),
            Pos::Input(j) => d.push((o, j, 1.0)),
            Pos::Zero => {}
        }
    }
    // end-force outputs by node
    let mut force_outputs: HashMap<usize, Vec<(usize, std::ops::Range<usize>)>> = HashMap::new();
    for (o, out) in flat.outputs.iter().enumerate() {
        if let OutputRef::Force { node, prims } = out {
            force_outputs
                .entry(*node)
                .or_default()
                .push((o, prims.clone()));
        }
    }

    let mut structure = Structure {
        nodes: flat
            .nodes
            .iter()
            .map(|n| NodeInfo {
                x: slot(n.x),
                v: slot(n.v),
                // a tunable mass scales its row at run time (`mass_scales`)
                inv_mass: n.mass.map(|m| {
                    if n.mass_tunable.is_some() {
                        1.0
                    } else {
                        1.0 / m
                    }
                }),
            })
            .collect(),
        ..Structure::default()
    };
    // where each state of a primitive cell is declared, for located stamping errors
    let mut state_decl: Vec<Option<Span>> = vec![None; nx];
    for p in &flat.prims {
        let ct = &model.cells[p.variant.cell_type];
        for (q, &s) in p.states.iter().enumerate() {
            if let (Some(slot), Some(decl)) = (state_decl.get_mut(s), ct.states.get(q)) {
                *slot = Some(decl.span);
            }
        }
    }
    let mut delays: Vec<f64> = Vec::new();
    for (pi, p) in flat.prims.iter().enumerate() {
        let delay_base = delays.len();
        let v = &p.variant;
        let key = (
            v.cell_type,
            v.params.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            format!("{:?}", p.tunable),
        );
        let ei = match cache.get(&key) {
            Some(&e) => e,
            None => {
                let ct = &model.cells[v.cell_type];
                let e = cell_equations(&mut pool, ct, &v.params, &p.tunable);
                for (k, af) in e.eqs.iter().enumerate() {
                    if let Some(bad) = af.coefs.iter().find(|c| !c.1.is_finite()) {
                        return Err(StampError::new(format!(
                            "cell `{}`: a coefficient of {} in {} is {} (a division by zero in its params?)",
                            ct.name,
                            sym_name(ct, bad.0),
                            eq_name(ct, k),
                            bad.1
                        )));
                    }
                }
                let kidx = e.kernel.as_ref().map(|(tape, _)| {
                    nonlinear.kernels.push(tape.clone());
                    nonlinear.kernels.len() - 1
                });
                kernel_of.push(kidx);
                structure.variants.push(VariantInfo {
                    states: e.states,
                    inputs: e.inputs,
                    eqs: e.eqs.iter().map(|a| a.coefs.clone()).collect(),
                    kernel: kidx.map(|k| {
                        (
                            k,
                            e.kernel.as_ref().map(|x| x.1.clone()).unwrap_or_default(),
                        )
                    }),
                });
                eqs.push(e);
                cache.insert(key, eqs.len() - 1);
                eqs.len() - 1
            }
        };
        let e = &eqs[ei];
        structure.cells.push(CellInfo {
            variant: ei,
            left: p.left,
            right: p.right,
            states: p.states.clone(),
            inputs: p.inputs.clone(),
        });
        let (ln, rn) = (&flat.nodes[p.left], &flat.nodes[p.right]);
        // rows each equation feeds: (target, scale)
        let mut rows: Vec<Vec<(Target, f64)>> = vec![Vec::new(); e.eqs.len()];
        for (k, node_idx, node) in [(0usize, p.left, ln), (1usize, p.right, rn)] {
            if let (Some(m), Pos::State(vrow)) = (node.mass, node.v) {
                let scale = if node.mass_tunable.is_some() {
                    1.0
                } else {
                    1.0 / m
                };
                rows[k].push((Target::Deriv(vrow), scale));
            }
            if let Some(outs) = force_outputs.get(&node_idx) {
                for (o, range) in outs {
                    if range.contains(&pi) {
                        rows[k].push((Target::Output(*o), 1.0));
                    }
                }
            }
        }
        for q in 0..e.states {
            rows[2 + q].push((Target::Deriv(p.states[q]), 1.0));
        }
        // the source of each local symbol
        let syms = e.symbols();
        let source = |s: u32| -> Source {
            match syms.local(s) {
                Local::XL => pos_source(ln.x),
                Local::XR => pos_source(rn.x),
                Local::VL => pos_source(ln.v),
                Local::VR => pos_source(rn.v),
                Local::T => Source::Time,
                Local::State(q) => Source::State(p.states[q]),
                Local::Input(i) => Source::Inputs(p.inputs[i].clone()),
                Local::Param(k) => Source::Param(e.params[k]),
                Local::Delay(d) => Source::Delay(delay_base + d),
            }
        };
        for (k, af) in e.eqs.iter().enumerate() {
            for &(s, coef) in &af.coefs {
                let src = source(s);
                for &(target, scale) in &rows[k] {
                    let (mx, mu, row) = match target {
                        Target::Deriv(r) => (&mut a, &mut b, r),
                        Target::Output(r) => (&mut c, &mut d, r),
                        Target::Delay(_) => continue,
                    };
                    match &src {
                        Source::State(j) => mx.push((row, *j, coef * scale)),
                        Source::Inputs(cols) => {
                            for &(j, g) in cols {
                                mu.push((row, j, coef * g * scale));
                            }
                        }
                        // a tunable coefficient is never affine (see `cell_equations`)
                        Source::Zero | Source::Time | Source::Param(_) | Source::Delay(_) => {}
                    }
                }
            }
        }
        if let (Some(kernel), Some((_, which))) = (kernel_of[ei], &e.kernel) {
            let nsyms = syms.len();
            // a delay line's input is a kernel output of its own (equation 2 + states + d)
            let target_of = |k: usize| -> Vec<(Target, f64)> {
                if k < rows.len() {
                    rows[k].clone()
                } else {
                    vec![(Target::Delay(delay_base + k - rows.len()), 1.0)]
                }
            };
            let ct = &model.cells[v.cell_type];
            let states: Vec<&str> = p.states.iter().map(|&s| flat.states[s].as_str()).collect();
            nonlinear.instances.push(KernelInstance {
                kernel,
                syms: (0..nsyms as u32).map(source).collect(),
                targets: which.iter().map(|&k| target_of(k)).collect(),
                label: if states.is_empty() {
                    format!("cell {} (`{}`)", pi + 1, ct.name)
                } else {
                    format!(
                        "cell {} (`{}`, states {})",
                        pi + 1,
                        ct.name,
                        states.join(", ")
                    )
                },
                equations: which.iter().map(|&k| eq_name(ct, k)).collect(),
            });
        }
        for &tau in &e.delays {
            if !(tau > 0.0 && tau.is_finite()) {
                return Err(StampError::new(format!(
                    "cell {} (`{}`): the delay time of `delay(…)` is {tau}; it must be a \
                     positive number of seconds",
                    pi + 1,
                    model.cells[v.cell_type].name
                )));
            }
            delays.push(tau);
        }
    }
    // inverse masses of the nodes whose mass is tunable, as a tape over the params
    let mut mass_pool = Pool::new();
    let mut roots = Vec::new();
    let mut rows = Vec::new();
    for n in &flat.nodes {
        if let (Some(e), Pos::State(vrow)) = (&n.mass_tunable, n.v) {
            let m = equations::model_expr(&mut mass_pool, e);
            let one = mass_pool.constant(1.0);
            roots.push(mass_pool.div(one, m));
            rows.push(vrow);
        }
    }
    let mass_scales = MassScales {
        tape: mass_pool.tape(&roots),
        rows,
    };
    let steady = flat.steady.clone();
    let mut ss = StateSpace {
        model: name.to_string(),
        a: Sparse::from_triplets(nx, nx, a),
        b: Sparse::from_triplets(nx, nu, b),
        c: Sparse::from_triplets(ny, nx, c),
        d: Sparse::from_triplets(ny, nu, d),
        states: flat.states,
        inputs: flat.inputs,
        outputs: flat.outputs_names,
        n_controls: flat.n_controls,
        x0: flat.x0,
        nonlinear,
        structure,
        params: flat.params,
        mass_scales,
        delays,
    };
    let zero_u = vec![0.0; ss.inputs.len()];
    if let Some((cell, eq)) = ss.non_finite_equation(0.0, &ss.x0, &zero_u) {
        return Err(StampError::new(format!(
            "{cell}: equation `{eq}` cannot be evaluated at the initial state (inputs 0): \
             a square root or logarithm of a negative number, a division by zero, …; \
             guard it (e.g. `sqrt(max(x, 0))`) or change the initial values"
        )));
    }
    if let Err(e) = ss.solve_steady(&steady) {
        let what = |s: usize| format!("`{}`", ss.states[s]);
        let (state, problem, help) = match e {
            cellarray_kernel::SteadyError::NotFinite { state } => (
                state,
                format!(
                    "the steady initial value of {} cannot be found: the equations are not \
                     finite near the guess",
                    what(state)
                ),
                "give a better initial value",
            ),
            cellarray_kernel::SteadyError::Singular {
                state,
                value,
                residual,
            } => (
                state,
                format!(
                    "the steady initial value of {} is not determined: at {} = {value:e} its \
                     derivative is {residual:e}, and the steady states' Jacobian is singular \
                     there (there may be no root)",
                    what(state),
                    what(state)
                ),
                "give another guess or drop `steady`",
            ),
            cellarray_kernel::SteadyError::NoConvergence { state, residual } => (
                state,
                format!(
                    "no steady initial value of {} found from the guess (der = {residual:e} \
                     after 100 Newton steps)",
                    what(state)
                ),
                "give a better initial value",
            ),
        };
        let diagnostic = state_decl.get(state).copied().flatten().map(|span| {
            Diagnostic::error("E0227", problem.clone())
                .at(span, "declared `steady` here")
                .note(
                    "solved for der = 0 at t = 0, with inputs 0 and the other states at their \
                     initial values",
                )
                .help(format!(
                    "{help} (the value in the declaration is the guess)"
                ))
        });
        return Err(StampError {
            message: format!("{problem}; {help}"),
            diagnostic,
        });
    }
    Ok(ss)
}

fn slot(p: Pos) -> Slot {
    match p {
        Pos::State(j) => Slot::X(j),
        Pos::Input(j) => Slot::U(j),
        Pos::Zero => Slot::Zero,
    }
}

fn pos_source(p: Pos) -> Source {
    match p {
        Pos::State(j) => Source::State(j),
        Pos::Input(j) => Source::Inputs(vec![(j, 1.0)]),
        Pos::Zero => Source::Zero,
    }
}

fn sym_name(ct: &crate::ir::CellType, s: u32) -> String {
    let syms = LocalSymbols {
        states: ct.states.len(),
        inputs: ct.inputs.len(),
        ..LocalSymbols::default()
    };
    match syms.local(s) {
        Local::XL | Local::XR | Local::VL | Local::VR | Local::T => {
            cellarray_kernel::symbols::FIXED_NAMES[s as usize].into()
        }
        Local::State(q) => ct.states[q].name.clone(),
        Local::Input(i) => ct.inputs[i].name.clone(),
        Local::Param(_) | Local::Delay(_) => {
            unreachable!("tunable and delayed values are never affine")
        }
    }
}

fn eq_name(ct: &crate::ir::CellType, k: usize) -> String {
    match k {
        0 => "force_left".into(),
        1 => "force_right".into(),
        k if k - 2 < ct.states.len() => format!("der({})", ct.states[k - 2].name),
        k => format!("delay #{}", k - 2 - ct.states.len() + 1),
    }
}
