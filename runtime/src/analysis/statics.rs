//! The static problem of a linear network, assembled straight from its stamped
//! [`Structure`](cellarray_kernel::Structure) (nodes, cell variants with their affine
//! equations, primitive cells) and solved by the buffer-reusing sparse LU of [`super::lu`].
//!
//! At rest every velocity is zero, so the static problem is: each free node's force balance
//! (`Σ E_L` of the cells starting there `+ Σ E_R` of those ending there `= 0`) and each cell
//! state's equation (`dw/dt = 0`), in the free node positions and the cell states. That is
//! `A X + B U = 0` of the stamped model without its trivial velocity half; solving it gives
//! the same force function `Y = (−C A⁻¹ B + D) U` (one LU, two transposed solves, never an
//! inverse). Working from the structure rather than the matrices lets the analysis
//! drop cells (a break, with whatever dangles) without re-stamping, and build a new topology
//! of a known cell (the `enumerate --analyze` sweep) without the compiler.
//!
//! It covers every model whose equations are affine: linear cells, cells with constant
//! offsets (a nonlinear remainder that reads no symbol is a constant and is kept exactly, as
//! an extra input of value 1), and macro-cells, whose primitive cells and internal nodes are
//! part of the flattened structure. A remainder that reads a symbol is nonlinear:
//! [`AnalysisError::Nonlinear`].
//!
//! [`Workspace`] owns every buffer (assembly, LU, graph search). [`Sweep`] analyses one
//! topology after another of one cell type with a single workspace: after the first
//! topology of the largest size it allocates nothing (`cli/tests/analysis_alloc.rs`).

use std::ops::Range;

use cellarray_kernel::{Local, Slot, StateSpace, VariantInfo};

use super::graph::GraphScratch;
use super::lu::Lu;
use super::{AnalysisError, ForceFunction, Layout, SubArray};

const NONE: usize = usize::MAX;

/// A network in flat arrays: nodes, primitive cells, and what drives their inputs.
#[derive(Clone, Debug, Default)]
pub struct Network {
    /// Cell variants (affine equations: 0 `E_L`, 1 `E_R`, then `dw_q/dt`).
    pub variants: Vec<VariantInfo>,
    /// Per variant: constant terms `(equation, value)` (remainders that read no symbol).
    pub constants: Vec<Vec<(usize, f64)>>,
    /// Per variant: it has a remainder that reads a symbol.
    pub nonlinear: Vec<bool>,
    /// Model inputs (`zL zR vL vR` then the controls).
    pub n_inputs: usize,
    pub n_controls: usize,
    /// Position of each node: `X(j)` free (state j), `U(j)` prescribed by input j, `Zero` fixed.
    pub node_x: Vec<Slot>,
    /// Velocity of each node; only `U(j)` (a prescribed velocity) matters at rest.
    pub node_v: Vec<Slot>,
    pub prim_variant: Vec<usize>,
    pub prim_left: Vec<usize>,
    pub prim_right: Vec<usize>,
    /// Offsets into `state_slot` (one more than there are cells).
    pub prim_state: Vec<usize>,
    /// Model state index of each cell state (for messages), `usize::MAX` if none.
    pub state_slot: Vec<usize>,
    /// Offsets into `drives` (one more than there are cells).
    pub prim_drive: Vec<usize>,
    /// `(cell input, model input, gain)`.
    pub drives: Vec<(usize, usize, f64)>,
    /// The nodes whose forces are the outputs `F_L`, `F_R`.
    pub ends: [usize; 2],
    /// State names for messages (may be empty).
    pub names: Vec<String>,
}

/// Check that `ss` is a bare array: inputs `zL zR vL vR` and the controls, outputs `F_L F_R`.
pub fn check_bare_array(ss: &StateSpace) -> Result<(), AnalysisError> {
    if ss.outputs.len() != 2 || ss.outputs[0] != "F_L" || ss.outputs[1] != "F_R" {
        return Err(AnalysisError::NotAnArray(format!(
            "its outputs are `{}`, not `F_L F_R`",
            ss.outputs.join(" ")
        )));
    }
    let heads = ["zL", "zR", "vL", "vR"];
    if ss.inputs.len() < 4
        || ss.inputs.iter().zip(heads).any(|(a, b)| a != b)
        || ss.inputs.len() - 4 != ss.n_controls
    {
        return Err(AnalysisError::NotAnArray(format!(
            "its inputs are `{}`, not `zL zR vL vR` and the controls",
            ss.inputs.join(" ")
        )));
    }
    Ok(())
}

impl Network {
    /// The network of a stamped bare array (any cells, macro-cells included).
    pub fn from_state_space(ss: &StateSpace) -> Result<Network, AnalysisError> {
        check_bare_array(ss)?;
        let st = &ss.structure;
        let find = |j: usize| st.nodes.iter().position(|n| n.x == Slot::U(j));
        let (Some(l), Some(r)) = (find(0), find(1)) else {
            return Err(AnalysisError::NotAnArray(
                "its stamped structure has no end nodes".into(),
            ));
        };
        let mut constants = vec![Vec::new(); st.variants.len()];
        let mut nonlinear = vec![false; st.variants.len()];
        for (v, info) in st.variants.iter().enumerate() {
            let Some((k, which)) = &info.remainder else {
                continue;
            };
            let tape = ss
                .nonlinear
                .remainders
                .get(*k)
                .ok_or_else(|| AnalysisError::NotAnArray("a remainder is missing".into()))?;
            if tape.symbols().is_empty() {
                let mut work = vec![0.0; tape.slots()];
                tape.eval(&|_| 0.0, &mut work);
                for (i, &o) in tape.outputs.iter().enumerate() {
                    constants[v].push((which[i], work[o]));
                }
            } else {
                nonlinear[v] = true;
            }
        }
        let mut net = Network {
            variants: st.variants.clone(),
            constants,
            nonlinear,
            n_inputs: ss.inputs.len(),
            n_controls: ss.n_controls,
            node_x: st.nodes.iter().map(|n| n.x).collect(),
            node_v: st.nodes.iter().map(|n| n.v).collect(),
            ends: [l, r],
            names: ss.states.clone(),
            ..Network::default()
        };
        net.prim_state.push(0);
        net.prim_drive.push(0);
        for c in &st.cells {
            net.prim_variant.push(c.variant);
            net.prim_left.push(c.left);
            net.prim_right.push(c.right);
            net.state_slot.extend(&c.states);
            net.prim_state.push(net.state_slot.len());
            for (i, d) in c.inputs.iter().enumerate() {
                net.drives.extend(d.iter().map(|&(u, g)| (i, u, g)));
            }
            net.prim_drive.push(net.drives.len());
        }
        Ok(net)
    }

    pub fn prims(&self) -> usize {
        self.prim_variant.len()
    }

    /// Forget the topology (nodes, cells, drives), keep the cell variants and the buffers.
    fn clear_topology(&mut self) {
        self.node_x.clear();
        self.node_v.clear();
        self.prim_variant.clear();
        self.prim_left.clear();
        self.prim_right.clear();
        self.prim_state.clear();
        self.prim_state.push(0);
        self.state_slot.clear();
        self.prim_drive.clear();
        self.prim_drive.push(0);
        self.drives.clear();
    }

    /// This network becomes an array of `masses` masses whose cell n, a copy of the one
    /// cell of `cell` (a one-cell bare array, macro-cells included), joins `left[n]` to
    /// `right[n]`; each copy has its own controls. Allocates nothing once the buffers are
    /// large enough (the variants must already be `cell`'s).
    pub fn instantiate(&mut self, cell: &Network, masses: usize, left: &[usize], right: &[usize]) {
        self.clear_topology();
        let tc = cell.n_controls;
        self.n_controls = tc * left.len();
        self.n_inputs = 4 + self.n_controls;
        // ends, then the inner masses in order, then each copy's internal nodes
        self.node_x.extend([Slot::U(0), Slot::U(1)]);
        self.node_v.extend([Slot::U(2), Slot::U(3)]);
        for _ in 2..masses {
            self.node_x.push(Slot::X(NONE));
            self.node_v.push(Slot::X(NONE));
        }
        self.ends = [0, 1];
        let mass_node = |m: usize| match m {
            0 => 0,
            m if m + 1 == masses => 1,
            m => m + 1,
        };
        let [cl, cr] = cell.ends;
        for n in 0..left.len() {
            let first_internal = self.node_x.len();
            // the cell's internal nodes, in its order
            for k in 0..cell.node_x.len() {
                if k != cl && k != cr {
                    self.node_x.push(cell.node_x[k]);
                    self.node_v.push(cell.node_v[k]);
                }
            }
            let node = |k: usize| {
                if k == cl {
                    mass_node(left[n])
                } else if k == cr {
                    mass_node(right[n])
                } else {
                    first_internal + k - (k > cl) as usize - (k > cr) as usize
                }
            };
            for p in 0..cell.prims() {
                self.prim_variant.push(cell.prim_variant[p]);
                self.prim_left.push(node(cell.prim_left[p]));
                self.prim_right.push(node(cell.prim_right[p]));
                for _ in cell.prim_state[p]..cell.prim_state[p + 1] {
                    self.state_slot.push(NONE);
                }
                self.prim_state.push(self.state_slot.len());
                for &(i, u, g) in &cell.drives[cell.prim_drive[p]..cell.prim_drive[p + 1]] {
                    let u = if u >= 4 { 4 + n * tc + (u - 4) } else { u };
                    self.drives.push((i, u, g));
                }
                self.prim_drive.push(self.drives.len());
            }
        }
    }
}

/// Where a local symbol of a cell is read from, at rest.
#[derive(Clone, Copy)]
enum Src {
    Unknown(usize),
    Input(usize),
    Nothing,
}

/// Every buffer of the static solve and of the graph searches.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    lu: Lu,
    node_col: Vec<usize>,
    prim_col: Vec<usize>,
    used: Vec<bool>,
    /// Model state index of each unknown, for messages.
    unknown_slot: Vec<usize>,
    /// `B` entries `(row, input, value)`; input `n_inputs` is the constant 1.
    b: Vec<(usize, usize, f64)>,
    c: [Vec<f64>; 2],
    /// `∂F_L/∂U`, `∂F_R/∂U`, with the constant term last.
    gains: [Vec<f64>; 2],
    pub(crate) graph: GraphScratch,
}

impl Workspace {
    pub fn new() -> Workspace {
        Workspace::default()
    }

    /// Solve the static problem of `net` restricted to the cells marked in `active` (all
    /// when `None`; nodes no active cell touches are dropped). The gains are then in
    /// [`Workspace::tension`], [`Workspace::right`] and [`Workspace::offsets`].
    pub fn solve(&mut self, net: &Network, active: Option<&[bool]>) -> Result<(), AnalysisError> {
        let is_active = |p: usize| active.is_none_or(|a| a[p]);
        let prims = net.prims();
        let nl = (0..prims)
            .filter(|&p| is_active(p) && net.nonlinear[net.prim_variant[p]])
            .count();
        if nl > 0 {
            return Err(AnalysisError::Nonlinear { cells: nl });
        }
        self.number_unknowns(net, active);
        let nx = self.unknown_slot.len();
        let nu = net.n_inputs;
        self.lu.clear(nx);
        self.b.clear();
        for v in &mut self.c {
            v.clear();
            v.resize(nx, 0.0);
        }
        for g in &mut self.gains {
            g.clear();
            g.resize(nu + 1, 0.0);
        }
        for p in (0..prims).filter(|&p| is_active(p)) {
            self.assemble(net, p);
        }
        if nx > 0 {
            self.eliminate(net)?;
        }
        if self.gains.iter().flatten().any(|g| !g.is_finite()) {
            return Err(AnalysisError::Singular { state: None });
        }
        Ok(())
    }

    /// Number the unknowns: each active cell's states, then the free nodes an active cell
    /// touches.
    fn number_unknowns(&mut self, net: &Network, active: Option<&[bool]>) {
        let is_active = |p: usize| active.is_none_or(|a| a[p]);
        let nodes = net.node_x.len();
        let prims = net.prims();
        self.used.clear();
        self.used.resize(nodes, false);
        self.prim_col.clear();
        self.prim_col.resize(prims, NONE);
        self.unknown_slot.clear();
        for p in (0..prims).filter(|&p| is_active(p)) {
            self.used[net.prim_left[p]] = true;
            self.used[net.prim_right[p]] = true;
            self.prim_col[p] = self.unknown_slot.len();
            self.unknown_slot
                .extend(&net.state_slot[net.prim_state[p]..net.prim_state[p + 1]]);
        }
        self.node_col.clear();
        self.node_col.resize(nodes, NONE);
        for k in 0..nodes {
            if let (true, Slot::X(j)) = (self.used[k], net.node_x[k]) {
                self.node_col[k] = self.unknown_slot.len();
                self.unknown_slot.push(j);
            }
        }
    }

    /// Add cell `p`'s affine equations: their unknowns' coefficients to the matrix (balance
    /// and state rows) and to the outputs `c`, their inputs' to `B` and the output gains.
    fn assemble(&mut self, net: &Network, p: usize) {
        let nu = net.n_inputs;
        let var = &net.variants[net.prim_variant[p]];
        let (ln, rn) = (net.prim_left[p], net.prim_right[p]);
        let drives = &net.drives[net.prim_drive[p]..net.prim_drive[p + 1]];
        let node_x = |k: usize| match net.node_x[k] {
            Slot::X(_) => Src::Unknown(self.node_col[k]),
            Slot::U(j) => Src::Input(j),
            Slot::Zero => Src::Nothing,
        };
        let node_v = |k: usize| match net.node_v[k] {
            Slot::U(j) => Src::Input(j),
            _ => Src::Nothing,
        };
        let col = self.prim_col[p];
        for (k, eq) in var.eqs.iter().enumerate() {
            // where equation k goes: a balance row, a state row, an output
            let (row, out) = match k {
                0 | 1 => {
                    let nd = if k == 0 { ln } else { rn };
                    let out = net.ends.iter().position(|&e| e == nd);
                    (self.node_col[nd], out)
                }
                q => (col + q - 2, None),
            };
            let mut add = |src: Src, v: f64, lu: &mut Lu| match src {
                Src::Unknown(j) => {
                    if row != NONE {
                        lu.push(row, j, v);
                    }
                    if let Some(o) = out {
                        self.c[o][j] += v;
                    }
                }
                Src::Input(j) => {
                    if row != NONE {
                        self.b.push((row, j, v));
                    }
                    if let Some(o) = out {
                        self.gains[o][j] += v;
                    }
                }
                Src::Nothing => {}
            };
            for &(s, coef) in eq {
                match var.symbols().local(s) {
                    Local::XL => add(node_x(ln), coef, &mut self.lu),
                    Local::XR => add(node_x(rn), coef, &mut self.lu),
                    Local::VL => add(node_v(ln), coef, &mut self.lu),
                    Local::VR => add(node_v(rn), coef, &mut self.lu),
                    Local::T => {}
                    Local::State(q) => add(Src::Unknown(col + q), coef, &mut self.lu),
                    // the affine equations read no tunable param and no delay line
                    Local::Param(_) | Local::Delay(_) => {}
                    Local::Input(i) => {
                        for &(ci, u, g) in drives {
                            if ci == i {
                                add(Src::Input(u), coef * g, &mut self.lu);
                            }
                        }
                    }
                }
            }
            for &(e, v) in &net.constants[net.prim_variant[p]] {
                if e == k {
                    add(Src::Input(nu), v, &mut self.lu);
                }
            }
        }
    }

    /// Factor the assembled matrix and eliminate the unknowns from the end tensions: the
    /// gains become `∂F/∂U − λᵀB` with `Aᵀλ = c`.
    fn eliminate(&mut self, net: &Network) -> Result<(), AnalysisError> {
        // the same equations with every row scaled to a largest coefficient of 1
        self.lu.equilibrate_rows();
        let scale = self.lu.row_scale();
        for e in &mut self.b {
            e.2 *= scale[e.0];
        }
        if let Err(j) = self.lu.factor() {
            return Err(AnalysisError::Singular {
                state: net.names.get(self.unknown_slot[j]).cloned(),
            });
        }
        for o in 0..2 {
            self.lu.solve_transpose(&mut self.c[o]);
            let (lambda, gains) = (&self.c[o], &mut self.gains[o]);
            for &(row, j, v) in &self.b {
                gains[j] -= lambda[row] * v;
            }
        }
        Ok(())
    }

    /// `∂F_L/∂U` after [`Workspace::solve`].
    pub fn tension(&self) -> &[f64] {
        &self.gains[0][..self.gains[0].len() - 1]
    }

    /// `∂F_R/∂U`.
    pub fn right(&self) -> &[f64] {
        &self.gains[1][..self.gains[1].len() - 1]
    }

    /// `F_L`, `F_R` with every input 0 (the cells' constant offsets).
    pub fn offsets(&self) -> [f64; 2] {
        [
            self.gains[0][self.gains[0].len() - 1],
            self.gains[1][self.gains[1].len() - 1],
        ]
    }

    /// The force function of the last solve of `net`.
    pub fn force_function(&self, inputs: &[String], n_controls: usize) -> ForceFunction {
        ForceFunction {
            inputs: inputs.to_vec(),
            n_controls,
            tension: self.tension().to_vec(),
            right: self.right().to_vec(),
            offset: self.offsets(),
        }
    }
}

/// A stamped bare array ready for repeated static solves of itself and of what is left of it
/// when cells break: its [`Network`] and the primitive cells of each array cell (a
/// macro-cell is several).
#[derive(Clone, Debug)]
pub struct StaticArray {
    pub net: Network,
    /// The primitive cells of each array cell.
    pub cell_prims: Vec<Range<usize>>,
    inputs: Vec<String>,
    ws: Workspace,
    active: Vec<bool>,
}

impl StaticArray {
    /// `prims_per_cell[n]`: how many primitive cells array cell n flattens into (1 for a
    /// primitive cell); empty means one each.
    pub fn new(
        ss: &StateSpace,
        layout: &Layout,
        prims_per_cell: &[usize],
    ) -> Result<StaticArray, AnalysisError> {
        let net = Network::from_state_space(ss)?;
        let n = layout.cells();
        let counts: Vec<usize> = if prims_per_cell.is_empty() {
            vec![1; n]
        } else {
            prims_per_cell.to_vec()
        };
        if counts.len() != n || counts.iter().sum::<usize>() != net.prims() {
            return Err(AnalysisError::NotAnArray(format!(
                "its {} cells do not account for the {} primitive cells stamped",
                n,
                net.prims()
            )));
        }
        let mut cell_prims = Vec::with_capacity(n);
        let mut at = 0;
        for c in counts {
            cell_prims.push(at..at + c);
            at += c;
        }
        Ok(StaticArray {
            active: vec![true; net.prims()],
            net,
            cell_prims,
            inputs: ss.inputs.clone(),
            ws: Workspace::new(),
        })
    }

    /// The force function of the whole array.
    pub fn force_function(&mut self) -> Result<ForceFunction, AnalysisError> {
        self.ws.solve(&self.net, None)?;
        Ok(self.ws.force_function(&self.inputs, self.net.n_controls))
    }

    /// The force function of what is left (`sub`, from [`super::prune`]); controls keep
    /// their indices (a control whose cells are all gone has gain 0).
    pub fn sub_force_function(&mut self, sub: &SubArray) -> Result<ForceFunction, AnalysisError> {
        self.active.iter_mut().for_each(|a| *a = false);
        for &c in &sub.cells {
            for p in self.cell_prims[c].clone() {
                self.active[p] = true;
            }
        }
        self.ws.solve(&self.net, Some(&self.active))?;
        Ok(self.ws.force_function(&self.inputs, self.net.n_controls))
    }
}

/// The static properties `enumerate --analyze` lists for one topology.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepRow {
    pub stiffness: f64,
    pub max_force: f64,
    pub free_displacement: f64,
    pub travel: f64,
    pub mclu: usize,
    /// Broadcast variance at p = 0.5 over `max_force²`.
    pub variance_normalized: f64,
    pub masses: usize,
}

/// One cell type analysed over many topologies with one set of buffers: after warm-up (a
/// topology at least as large as any later one), [`Sweep::analyse`] allocates nothing.
#[derive(Clone, Debug)]
pub struct Sweep {
    cell: Network,
    net: Network,
    ws: Workspace,
    left: Vec<usize>,
    right: Vec<usize>,
}

impl Sweep {
    /// `cell`: the stamped one-cell bare array of the cell type (its controls become each
    /// copy's controls).
    pub fn new(cell: &StateSpace) -> Result<Sweep, AnalysisError> {
        let cell = Network::from_state_space(cell)?;
        if cell.nonlinear.iter().any(|&n| n) {
            return Err(AnalysisError::Nonlinear {
                cells: cell.prims(),
            });
        }
        let net = Network {
            variants: cell.variants.clone(),
            constants: cell.constants.clone(),
            nonlinear: cell.nonlinear.clone(),
            ..Network::default()
        };
        Ok(Sweep {
            cell,
            net,
            ws: Workspace::new(),
            left: Vec::new(),
            right: Vec::new(),
        })
    }

    /// Analyse a layered topology given layer by layer, each mass as (front cells of the
    /// previous layer, cells leaving it to the right), as a fingerprint lists them
    /// ([`layered_topology`]).
    pub fn analyse_layers<'a, L, M>(&mut self, layers: L) -> Result<SweepRow, AnalysisError>
    where
        L: IntoIterator<Item = M>,
        M: IntoIterator<Item = (Option<&'a [usize]>, Option<usize>)>,
    {
        let mut left = std::mem::take(&mut self.left);
        let mut right = std::mem::take(&mut self.right);
        let masses = layered_topology(layers, &mut left, &mut right);
        let r = self.analyse(masses, &left, &right);
        self.left = left;
        self.right = right;
        r
    }

    /// Analyse the array of `masses` masses whose cell n joins `left[n]` to `right[n]`.
    pub fn analyse(
        &mut self,
        masses: usize,
        left: &[usize],
        right: &[usize],
    ) -> Result<SweepRow, AnalysisError> {
        self.ws.graph.check(masses, left, right)?;
        let mclu = self.ws.graph.mclu(masses, left, right);
        self.net.instantiate(&self.cell, masses, left, right);
        self.ws.solve(&self.net, None)?;
        let (t, r, off) = (self.ws.tension(), self.ws.right(), self.ws.offsets());
        let s = super::summary(t, r, off)?;
        let s2: f64 = t[4..].iter().map(|s| s * s).sum();
        Ok(SweepRow {
            stiffness: s.stiffness,
            max_force: s.max_force,
            free_displacement: s.free_displacement,
            travel: s.travel,
            mclu,
            variance_normalized: 0.25 * s2 / (s.max_force * s.max_force),
            masses,
        })
    }
}

/// The cells of a layered topology (a fingerprint's, thesis §2.4): `layers` gives, layer by
/// layer and mass by mass, the cells of the previous layer that end at the mass (0-based
/// within that layer; `None` for the left end) and how many cells leave it to the right
/// (`None` for the right end). Cells are numbered layer by layer in mass order, masses in
/// order. Fills `left`, `right` (buffers reused) and returns the number of masses.
pub fn layered_topology<'a, L, M>(layers: L, left: &mut Vec<usize>, right: &mut Vec<usize>) -> usize
where
    L: IntoIterator<Item = M>,
    M: IntoIterator<Item = (Option<&'a [usize]>, Option<usize>)>,
{
    left.clear();
    right.clear();
    let mut mass = 0;
    let mut prev_first = 0;
    for layer in layers {
        let this_first = left.len();
        for (front, back) in layer {
            for &b in front.unwrap_or(&[]) {
                if let Some(r) = right.get_mut(prev_first + b) {
                    *r = mass;
                }
            }
            for _ in 0..back.unwrap_or(0) {
                left.push(mass);
                right.push(0);
            }
            mass += 1;
        }
        prev_first = this_first;
    }
    mass
}
