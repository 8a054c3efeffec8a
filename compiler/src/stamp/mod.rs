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
//! remainder, which reads the param ([`Source::Param`]); a node whose mass depends on one has
//! its forces stamped unscaled and its velocity row scaled at run time ([`ParamTape`]).

mod equations;
mod flat;
mod mechanics;

use cellarray_kernel::{CellInfo, Local, LocalSymbols, NodeInfo, Slot, Structure, VariantInfo};
pub use cellarray_kernel::{
    Linearized, Nonlinear, ParamTape, RemainderInstance, Source, Sparse, StateSpace, Target,
};
pub use equations::{cell_equations, CellEquations};

use std::collections::HashMap;

use crate::ast::BinOp;
use crate::diagnostics::{Diagnostic, Span};
use crate::ir::{CellTypeId, Expr, Module};
use crate::symbolic::Pool;
use flat::{Flat, FlatNode, OutputRef, Pos, Prim};

/// Why a model could not be stamped: a message and, where the cause is one place in the
/// source (a `steady` state that cannot be solved), a located diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct StampError {
    pub message: String,
    /// Boxed: an error path, kept small.
    pub diagnostic: Option<Box<Diagnostic>>,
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
pub fn stamp(model: &Module, name: &str) -> Result<StateSpace, StampError> {
    let flat = if let Some(ai) = model.array_id(name) {
        flat::from_array(model, ai)
    } else if let Some(si) = model.system_id(name) {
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

fn stamp_flat(model: &Module, name: &str, flat: Flat) -> Result<StateSpace, StampError> {
    let (nx, nu, ny) = (flat.states.len(), flat.inputs.len(), flat.outputs.len());
    let mut st = Stamper {
        model,
        flat: &flat,
        pool: Pool::new(),
        cache: HashMap::new(),
        eqs: Vec::new(),
        remainder_of: Vec::new(),
        nonlinear: Nonlinear::default(),
        t: Triplets::default(),
        structure: structure(&flat),
        force_outputs: force_outputs(&flat),
        delays: Vec::new(),
        delay_tunable: Vec::new(),
    };
    st.node_motion();
    for (pi, p) in flat.prims.iter().enumerate() {
        st.prim(pi, p)?;
    }
    let Stamper {
        t,
        nonlinear,
        structure,
        delays,
        delay_tunable,
        ..
    } = st;
    let state_decl = state_decls(model, &flat);
    let mass_scales = param_tape(
        flat.nodes
            .iter()
            .filter_map(|n| match (&n.mass_tunable, n.v) {
                (Some(e), Pos::State(vrow)) => Some((
                    vrow,
                    Expr::Bin(BinOp::Div, Box::new(Expr::Const(1.0)), Box::new(e.clone())),
                )),
                _ => None,
            }),
    );
    let delay_times = param_tape(delay_tunable.into_iter());
    let mechanism = match flat.mechanism {
        Some(mech) => mechanics::build(mech, &flat)?,
        None => Default::default(),
    };
    let steady = flat.steady.clone();
    let mut ss = StateSpace {
        model: name.to_string(),
        a: Sparse::from_triplets(nx, nx, t.a),
        b: Sparse::from_triplets(nx, nu, t.b),
        c: Sparse::from_triplets(ny, nx, t.c),
        d: Sparse::from_triplets(ny, nu, t.d),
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
        delay_times,
        mechanism,
    };
    if let Some(e) = overflowed_sum(&ss, &flat.nodes, &flat.prims, model) {
        return Err(e);
    }
    let zero_u = vec![0.0; ss.inputs.len()];
    if let Some((cell, eq)) = ss.non_finite_equation(0.0, &ss.x0, &zero_u) {
        let message = format!(
            "{cell}: equation `{eq}` cannot be evaluated at the initial state (inputs 0): \
             a square root or logarithm of a negative number, a division by zero, …; \
             guard it (e.g. `sqrt(max(x, 0))`) or change the initial values"
        );
        let prim = instance_prim(&ss, &flat.prims, &cell);
        let diagnostic = prim.map(|p| {
            let ct = &model.cells[p.variant.cell_type];
            equation_error(
                "E0270",
                format!("{cell}: equation `{eq}` cannot be evaluated at the initial state"),
                ct,
                &eq,
                &p.variant.params,
                "not a finite number at the initial state",
            )
            .note("evaluated at t = 0 with inputs 0 and every state at its initial value")
            .help("guard the expression (e.g. `sqrt(max(x, 0))`, `if(…)`) or change the initial values or params")
        });
        return Err(StampError {
            message,
            diagnostic: diagnostic.map(Box::new),
        });
    }
    if let Err(e) = ss.solve_steady(&steady) {
        return Err(steady_error(e, &ss.states, &state_decl));
    }
    Ok(ss)
}

/// The triplets of A, B, C and D: `(row, column, value)`.
#[derive(Default)]
struct Triplets {
    a: Vec<(usize, usize, f64)>,
    b: Vec<(usize, usize, f64)>,
    c: Vec<(usize, usize, f64)>,
    d: Vec<(usize, usize, f64)>,
}

/// The end-force outputs of each node: (output, the primitive cells it sums).
type ForceOutputs = HashMap<usize, Vec<(usize, std::ops::Range<usize>)>>;

/// The state of one stamping: what the cells stamped so far have produced.
struct Stamper<'m, 'f> {
    model: &'m Module,
    flat: &'f Flat<'m>,
    pool: Pool,
    /// The equations of each (cell type, param values, tunables) seen, by index in `eqs`.
    cache: HashMap<(CellTypeId, Vec<u64>, String), usize>,
    eqs: Vec<CellEquations>,
    /// The remainder of each entry of `eqs`, if it has one.
    remainder_of: Vec<Option<usize>>,
    nonlinear: Nonlinear,
    t: Triplets,
    structure: Structure,
    force_outputs: ForceOutputs,
    delays: Vec<f64>,
    /// `(line, time over the tunable params)` of the delay lines whose time depends on them.
    delay_tunable: Vec<(usize, Expr)>,
}

impl Stamper<'_, '_> {
    /// Positions integrate velocities; outputs that read a node's motion read it directly.
    fn node_motion(&mut self) {
        let flat = self.flat;
        for n in &flat.nodes {
            if let (Pos::State(x), Pos::State(v), true) =
                (n.x, n.v, n.mass.is_some() || n.coord.is_some())
            {
                self.t.a.push((x, v, 1.0));
            }
        }
        for (o, out) in flat.outputs.iter().enumerate() {
            let pos = match out {
                OutputRef::X(n) => flat.nodes[*n].x,
                OutputRef::V(n) => flat.nodes[*n].v,
                OutputRef::Force { .. } | OutputRef::Mech(_) | OutputRef::Moment { .. } => continue,
            };
            match pos {
                Pos::State(j) => self.t.c.push((o, j, 1.0)),
                Pos::Input(j) => self.t.d.push((o, j, 1.0)),
                // kinematic nodes have no outputs of their own (sema)
                Pos::Zero | Pos::Aux(_) => {}
            }
        }
    }

    /// The index in `eqs` of the equations of primitive cell `p`, derived once per variant.
    fn equations_of(&mut self, p: &Prim) -> Result<usize, StampError> {
        let v = &p.variant;
        // a cell on a kinematic node reads and drives it through its remainder only
        let kinematic =
            self.flat.nodes[p.left].aux().is_some() || self.flat.nodes[p.right].aux().is_some();
        let key = (
            v.cell_type,
            v.params.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            format!("{:?}{kinematic}", p.tunable),
        );
        if let Some(&e) = self.cache.get(&key) {
            return Ok(e);
        }
        let ct = &self.model.cells[v.cell_type];
        let e = cell_equations(&mut self.pool, ct, &v.params, &p.tunable, kinematic);
        for (k, af) in e.eqs.iter().enumerate() {
            if let Some(bad) = af.coefs.iter().find(|c| !c.1.is_finite()) {
                let (sym, eq) = (sym_name(ct, bad.0), eq_name(ct, k));
                let message = format!(
                    "cell `{}`: a coefficient of {sym} in {eq} is {} (a division by zero in its params?)",
                    ct.name, bad.1
                );
                let diagnostic = equation_error(
                    "E0271",
                    format!(
                        "cell `{}`: the coefficient of `{sym}` in `{eq}` is {}",
                        ct.name, bad.1
                    ),
                    ct,
                    &eq,
                    &v.params,
                    format!("the factor of `{sym}` here is {}", bad.1),
                )
                .help("a param makes the factor overflow (a division by zero or by a tiny number, a huge product): change its value");
                return Err(StampError {
                    message,
                    diagnostic: Some(Box::new(diagnostic)),
                });
            }
        }
        // a constant of the nonlinear part that is not finite (a param folded into `1/p`,
        // `exp(p)`, … in a branch not taken at the initial state) has no value in any target
        let bad_const = e.remainder.as_ref().and_then(|(tape, which)| {
            let (c, k) = non_finite_constant(tape)?;
            Some((
                c,
                which
                    .get(k)
                    .map_or_else(|| "force_left".into(), |&q| eq_name(ct, q)),
            ))
        });
        if let Some((c, eq)) = bad_const {
            let message = format!(
                "cell `{}`: a constant in its equations is {c} once its params are folded in",
                ct.name
            );
            let diagnostic = equation_error(
                "E0271",
                message.clone(),
                ct,
                &eq,
                &v.params,
                format!("a term here is {c} (from its params)"),
            )
            .help("a param makes a term overflow or leave its domain (a division by a tiny number, `ln` of 0, `exp` of a huge value): change its value");
            return Err(StampError {
                message,
                diagnostic: Some(Box::new(diagnostic)),
            });
        }
        let ridx = e.remainder.as_ref().map(|(tape, _)| {
            self.nonlinear.remainders.push(tape.clone());
            self.nonlinear.remainders.len() - 1
        });
        self.remainder_of.push(ridx);
        self.structure.variants.push(VariantInfo {
            states: e.states,
            inputs: e.inputs,
            eqs: e.eqs.iter().map(|a| a.coefs.clone()).collect(),
            remainder: ridx.map(|k| {
                (
                    k,
                    e.remainder
                        .as_ref()
                        .map(|x| x.1.clone())
                        .unwrap_or_default(),
                )
            }),
        });
        self.eqs.push(e);
        self.cache.insert(key, self.eqs.len() - 1);
        Ok(self.eqs.len() - 1)
    }

    /// Stamp primitive cell `pi`: its affine part into the triplets, its nonlinear part as a
    /// remainder instance, its delay lines.
    fn prim(&mut self, pi: usize, p: &Prim) -> Result<(), StampError> {
        let delay_base = self.delays.len();
        let ei = self.equations_of(p)?;
        let e = &self.eqs[ei];
        self.structure.cells.push(CellInfo {
            variant: ei,
            left: p.left,
            right: p.right,
            states: p.states.clone(),
            inputs: p.inputs.clone(),
        });
        let rows = rows(self.flat, &self.force_outputs, pi, p, e);
        let sources = Sources {
            left: &self.flat.nodes[p.left],
            right: &self.flat.nodes[p.right],
            p,
            e,
            delay_base,
            n_aux: self.flat.aux.len(),
        };
        self.t.scatter(e, &rows, &sources);
        if let (Some(remainder), Some((_, which))) = (self.remainder_of[ei], &e.remainder) {
            let instance =
                remainder_instance(self.model, self.flat, pi, remainder, which, &rows, &sources);
            self.nonlinear.instances.push(instance);
        }
        for (&tau, tunable) in e.delays.iter().zip(&e.delay_tunable) {
            if !(tau > 0.0 && tau.is_finite()) {
                let ct = &self.model.cells[p.variant.cell_type];
                let message = format!(
                    "cell {} (`{}`): the delay time of `delay(…)` is {tau}; it must be a \
                     positive number of seconds",
                    pi + 1,
                    ct.name
                );
                let diagnostic = Diagnostic::error("E0225", message.clone())
                    .at(ct.span, "cell type defined here")
                    .help("`delay(value, tau)` needs a positive delay time in seconds");
                return Err(StampError {
                    message,
                    diagnostic: Some(Box::new(diagnostic)),
                });
            }
            if let Some(expr) = tunable {
                self.delay_tunable.push((self.delays.len(), expr.clone()));
            }
            self.delays.push(tau);
        }
        Ok(())
    }
}

impl Triplets {
    /// The affine coefficients of `e`, each into every row its equation feeds.
    fn scatter(&mut self, e: &CellEquations, rows: &[Vec<(Target, f64)>], sources: &Sources) {
        for (k, af) in e.eqs.iter().enumerate() {
            for &(s, coef) in &af.coefs {
                let src = sources.of(s);
                for &(target, scale) in &rows[k] {
                    let (mx, mu, row) = match target {
                        Target::Deriv(r) => (&mut self.a, &mut self.b, r),
                        Target::Output(r) => (&mut self.c, &mut self.d, r),
                        // (a cell on a kinematic node has no affine part)
                        Target::Delay(_) | Target::Aux(_) => continue,
                    };
                    match &src {
                        Source::State(j) => mx.push((row, *j, coef * scale)),
                        Source::Inputs(cols) => {
                            for &(j, g) in cols {
                                mu.push((row, j, coef * g * scale));
                            }
                        }
                        // a tunable coefficient is never affine (see `cell_equations`)
                        Source::Zero
                        | Source::Time
                        | Source::Param(_)
                        | Source::Delay(_)
                        | Source::Aux(_) => {}
                    }
                }
            }
        }
    }
}

/// The rows each equation of primitive cell `pi` feeds, as (target, scale): the end forces
/// the velocity rows of the two end nodes (and the end-force outputs that sum this cell),
/// each state equation its own derivative.
fn rows(
    flat: &Flat,
    force_outputs: &ForceOutputs,
    pi: usize,
    p: &Prim,
    e: &CellEquations,
) -> Vec<Vec<(Target, f64)>> {
    let mut rows: Vec<Vec<(Target, f64)>> = vec![Vec::new(); e.eqs.len()];
    for (k, node_idx) in [(0usize, p.left), (1usize, p.right)] {
        let node = &flat.nodes[node_idx];
        if let (Some(m), Pos::State(vrow)) = (node.mass, node.v) {
            let scale = if node.mass_tunable.is_some() {
                1.0
            } else {
                1.0 / m
            };
            rows[k].push((Target::Deriv(vrow), scale));
        }
        // a generalized force: the mechanism's solve turns the row into an acceleration
        if let (Some(_), Pos::State(vrow)) = (node.coord, node.v) {
            rows[k].push((Target::Deriv(vrow), 1.0));
        }
        if let Some(a) = node.aux() {
            rows[k].push((Target::Aux(a), 1.0));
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
    rows
}

/// Where each local symbol of one primitive cell comes from in the model.
struct Sources<'a> {
    left: &'a FlatNode,
    right: &'a FlatNode,
    p: &'a Prim<'a>,
    e: &'a CellEquations,
    /// Index of the cell's first delay line among the model's.
    delay_base: usize,
    /// Number of kinematic nodes (their velocities follow their positions in `Source::Aux`).
    n_aux: usize,
}

impl Sources<'_> {
    fn of(&self, s: u32) -> Source {
        let (e, p) = (self.e, self.p);
        match e.symbols().local(s) {
            Local::XL => pos_source(self.left.x, 0),
            Local::XR => pos_source(self.right.x, 0),
            Local::VL => pos_source(self.left.v, self.n_aux),
            Local::VR => pos_source(self.right.v, self.n_aux),
            Local::T => Source::Time,
            Local::State(q) => Source::State(p.states[q]),
            Local::Input(i) => Source::Inputs(p.inputs[i].clone()),
            Local::Param(k) => Source::Param(e.params[k]),
            Local::Delay(d) => Source::Delay(self.delay_base + d),
        }
    }
}

/// The remainder instance of primitive cell `pi`: the sources of its symbols and the targets of
/// the remainder outputs `which`.
fn remainder_instance(
    model: &Module,
    flat: &Flat,
    pi: usize,
    remainder: usize,
    which: &[usize],
    rows: &[Vec<(Target, f64)>],
    sources: &Sources,
) -> RemainderInstance {
    let (e, p) = (sources.e, sources.p);
    let nsyms = e.symbols().len();
    // a delay line's input is a remainder output of its own (equation 2 + states + d)
    let target_of = |k: usize| -> Vec<(Target, f64)> {
        if k < rows.len() {
            rows[k].clone()
        } else {
            vec![(Target::Delay(sources.delay_base + k - rows.len()), 1.0)]
        }
    };
    let ct = &model.cells[p.variant.cell_type];
    let states: Vec<&str> = p.states.iter().map(|&s| flat.states[s].as_str()).collect();
    RemainderInstance {
        remainder,
        syms: (0..nsyms as u32).map(|s| sources.of(s)).collect(),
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
    }
}

/// The end-force outputs, by node.
fn force_outputs(flat: &Flat) -> ForceOutputs {
    let mut force_outputs: ForceOutputs = HashMap::new();
    for (o, out) in flat.outputs.iter().enumerate() {
        match out {
            OutputRef::Force { node, prims } => {
                force_outputs
                    .entry(*node)
                    .or_default()
                    .push((o, prims.clone()));
            }
            // on a coordinate, an element's moment is its force on it
            OutputRef::Moment { node, prims, coord } if flat.nodes[*node].coord == Some(*coord) => {
                force_outputs
                    .entry(*node)
                    .or_default()
                    .push((o, prims.clone()));
            }
            _ => {}
        }
    }
    force_outputs
}

/// The structure of the model before any cell is stamped: its nodes.
fn structure(flat: &Flat) -> Structure {
    Structure {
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
    }
}

/// Where each state of a primitive cell is declared, for located stamping errors.
fn state_decls(model: &Module, flat: &Flat) -> Vec<Option<Span>> {
    let mut state_decl: Vec<Option<Span>> = vec![None; flat.states.len()];
    for p in &flat.prims {
        let ct = &model.cells[p.variant.cell_type];
        for (q, &s) in p.states.iter().enumerate() {
            if let (Some(slot), Some(decl)) = (state_decl.get_mut(s), ct.states.get(q)) {
                *slot = Some(decl.span);
            }
        }
    }
    state_decl
}

/// `(row, expression over the tunable params)` pairs as one tape over the params.
fn param_tape(exprs: impl Iterator<Item = (usize, Expr)>) -> ParamTape {
    let mut pool = Pool::new();
    let mut roots = Vec::new();
    let mut rows = Vec::new();
    for (row, e) in exprs {
        roots.push(equations::model_expr(&mut pool, &e));
        rows.push(row);
    }
    ParamTape {
        tape: pool.tape(&roots),
        rows,
    }
}

/// A steady state that could not be solved, located at its declaration.
fn steady_error(
    e: cellarray_kernel::SteadyError,
    states: &[String],
    state_decl: &[Option<Span>],
) -> StampError {
    let what = |s: usize| format!("`{}`", states[s]);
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
    StampError {
        message: format!("{problem}; {help}"),
        diagnostic: diagnostic.map(Box::new),
    }
}

fn slot(p: Pos) -> Slot {
    match p {
        Pos::State(j) => Slot::X(j),
        Pos::Input(j) => Slot::U(j),
        // (the per-variant loops that read the structure do not take mechanisms)
        Pos::Zero | Pos::Aux(_) => Slot::Zero,
    }
}

/// The source of a node's position or velocity; a kinematic node's velocity is `Aux`
/// value `offset + k`.
fn pos_source(p: Pos, offset: usize) -> Source {
    match p {
        Pos::State(j) => Source::State(j),
        Pos::Input(j) => Source::Inputs(vec![(j, 1.0)]),
        Pos::Zero => Source::Zero,
        Pos::Aux(k) => Source::Aux(offset + k),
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

/// An entry of A, B, C or D that is not finite although each coefficient is (their sum
/// overflows: several cells of huge stiffness on one node), located at a cell that feeds
/// its row.
fn overflowed_sum(
    ss: &StateSpace,
    nodes: &[FlatNode],
    prims: &[Prim],
    model: &Module,
) -> Option<StampError> {
    let mats = [
        ("A", &ss.a, true),
        ("B", &ss.b, true),
        ("C", &ss.c, false),
        ("D", &ss.d, false),
    ];
    let (m, (r, c, v), state_row) = mats.iter().find_map(|(m, mat, state_row)| {
        mat.entries
            .iter()
            .find(|e| !e.2.is_finite())
            .map(|&e| (*m, e, *state_row))
    })?;
    let feeds = |p: &&Prim| {
        state_row
            && (p.states.contains(&r)
                || [p.left, p.right]
                    .iter()
                    .any(|&n| matches!(nodes[n].v, Pos::State(j) if j == r)))
    };
    let prim = prims.iter().find(feeds).or(prims.first());
    let message = format!(
        "model `{}`: entry ({}, {}) of {m} is {v}: the coefficients added there overflow",
        ss.model,
        r + 1,
        c + 1
    );
    let diagnostic = prim.map(|p| {
        let ct = &model.cells[p.variant.cell_type];
        let eq = match ct.states.iter().zip(&p.states).find(|(_, &j)| state_row && j == r) {
            Some((s, _)) => format!("der({})", s.name),
            None => "force_left".to_string(),
        };
        equation_error("E0271", message.clone(), ct, &eq, &p.variant.params, "one of the terms added there")
            .help("the cells on one node together give a coefficient beyond the largest number (about 1.8e308): use smaller params or rescale the units")
    });
    Some(StampError {
        message,
        diagnostic: diagnostic.map(Box::new),
    })
}

/// The primitive cell whose remainder instance is labelled `label` (a message's "cell 3 (…)").
fn instance_prim<'f, 'm>(
    ss: &StateSpace,
    prims: &'f [Prim<'m>],
    label: &str,
) -> Option<&'f Prim<'m>> {
    let inst = ss.nonlinear.instances.iter().find(|i| i.label == label)?;
    let variant = ss
        .structure
        .variants
        .iter()
        .position(|v| v.remainder.as_ref().map(|k| k.0) == Some(inst.remainder))?;
    let pi = ss
        .structure
        .cells
        .iter()
        .position(|c| c.variant == variant)?;
    prims.get(pi)
}

/// The equation of `ct` that `eq_name` names ("force_left", "der(w)"), with its span; a
/// tension stands for both end forces. `None` for a delay line's input or an unknown name.
fn equation<'c>(ct: &'c crate::ir::CellType, eq: &str) -> Option<(&'c crate::ir::Expr, Span)> {
    use crate::ir::Forces;
    let spans = &ct.eq_spans;
    let e = match (&ct.forces, eq) {
        (Forces::Tension(f), "force_left" | "force_right") => (f, spans.forces.first()),
        (Forces::Ends { left, .. }, "force_left") => (left, spans.forces.first()),
        (Forces::Ends { right, .. }, "force_right") => (right, spans.forces.get(1)),
        _ => {
            let name = eq.strip_prefix("der(")?.strip_suffix(')')?;
            let q = ct.states.iter().position(|s| s.name == name)?;
            (ct.der.get(q)?, spans.der.get(q))
        }
    };
    Some((e.0, e.1.copied().unwrap_or(ct.span)))
}

/// E0272: equation `eq` of the cell a remainder instance's `label` names (`cell 3 (\`R\`,
/// states …)`, as [`cellarray_kernel::Nonlinear`]'s instances and a run's "cannot be
/// evaluated" give it) as a diagnostic at the equation, labelled `what`; `None` when the
/// label names no cell type of `model` or the equation has no source (a delay line's input).
pub fn run_failure(
    model: &Module,
    label: &str,
    eq: &str,
    message: String,
    what: &str,
) -> Option<Diagnostic> {
    let ct = model.cell(label.split('`').nth(1)?)?;
    let (_, span) = equation(ct, eq)?;
    Some(Diagnostic::error("E0272", message).at(span, what))
}

/// The params an expression of `ct` reads, directly or through its lets, in order.
fn params_read(ct: &crate::ir::CellType, e: &crate::ir::Expr) -> Vec<usize> {
    use crate::ir::Var;
    let (mut params, mut lets_seen) = (Vec::new(), vec![false; ct.lets.len()]);
    let mut todo = vec![e];
    while let Some(e) = todo.pop() {
        e.visit_vars(&mut |v| match v {
            Var::Param(i) if !params.contains(&i) => params.push(i),
            Var::Let(i) if i < lets_seen.len() && !lets_seen[i] => {
                lets_seen[i] = true;
                todo.push(&ct.lets[i].value);
            }
            _ => {}
        });
    }
    params.sort_unstable();
    params
}

/// A param value for a message (the one formatter of messages).
fn short(v: f64) -> String {
    crate::diagnostics::number(v)
}

/// A located error for equation `eq` of `ct` (its params `values` as this cell has them):
/// at the equation, with the params it reads that are zero, subnormal or huge (the likely
/// cause of a non-finite value) labelled at their declarations, or else a note of the
/// params it reads and their values.
fn equation_error(
    code: &'static str,
    message: String,
    ct: &crate::ir::CellType,
    eq: &str,
    values: &[f64],
    label: impl Into<String>,
) -> Diagnostic {
    let Some((e, span)) = equation(ct, eq) else {
        return Diagnostic::error(code, message).at(ct.span, "in this cell type");
    };
    let mut d = Diagnostic::error(code, message).at(span, label);
    let read = params_read(ct, e);
    let value = |i: usize| values.get(i).copied().unwrap_or(f64::NAN);
    let extreme = |v: f64| !v.is_normal() || v.abs() > 1e100;
    let mut suspects = 0;
    for &i in read.iter().filter(|&&i| extreme(value(i))) {
        if let Some(p) = ct.params.get(i) {
            d = d.also(
                p.span,
                format!("param `{}` is {} in this cell", p.name, short(value(i))),
            );
            suspects += 1;
        }
    }
    if suspects == 0 && !read.is_empty() {
        let list: Vec<String> = read
            .iter()
            .take(8)
            .filter_map(|&i| {
                ct.params
                    .get(i)
                    .map(|p| format!("{} = {}", p.name, short(value(i))))
            })
            .collect();
        d = d.note(format!(
            "the params it reads, as this cell has them: {}",
            list.join(", ")
        ));
    }
    d
}

/// A constant of `tape` that is not finite, and the first output that depends on it.
fn non_finite_constant(tape: &cellarray_kernel::Tape) -> Option<(f64, usize)> {
    use cellarray_kernel::Op;
    let bad = |c: &f64| (!c.is_finite()).then_some(*c);
    let mut tainted: Vec<Option<f64>> = Vec::with_capacity(tape.ops.len());
    for op in &tape.ops {
        let from = |slots: &[usize]| {
            slots
                .iter()
                .find_map(|&i| tainted.get(i).copied().flatten())
        };
        let t = match op {
            Op::Const(c) => bad(c),
            Op::Sym(_) => None,
            Op::Sum(c, terms) => bad(c)
                .or_else(|| terms.iter().find_map(|t| bad(&t.1)))
                .or_else(|| from(&terms.iter().map(|t| t.0).collect::<Vec<_>>())),
            Op::Product(factors) => factors
                .iter()
                .find_map(|t| bad(&t.1))
                .or_else(|| from(&factors.iter().map(|t| t.0).collect::<Vec<_>>())),
            Op::Pow(a, b) => from(&[*a, *b]),
            Op::Call(_, a, b) => from(&[*a, *b]),
            Op::If(_, parts) => from(parts),
        };
        tainted.push(t);
    }
    tape.outputs
        .iter()
        .enumerate()
        .find_map(|(k, &o)| tainted.get(o).copied().flatten().map(|c| (c, k)))
}

fn eq_name(ct: &crate::ir::CellType, k: usize) -> String {
    match k {
        0 => "force_left".into(),
        1 => "force_right".into(),
        k if k - 2 < ct.states.len() => format!("der({})", ct.states[k - 2].name),
        k => format!("delay #{}", k - 2 - ct.states.len() + 1),
    }
}
