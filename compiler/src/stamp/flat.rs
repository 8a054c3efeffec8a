//! Flattening: any model (array, system, macro-cells nested to any depth) → one network of
//! nodes and primitive cells, with every state, input and output given its index.
//!
//! State order: a bare array follows the thesis (eq 22: inner positions, velocities, then
//! state q of every cell for q = 1, 2, …); a system lists its free nodes' positions and
//! velocities, then each element's states in the element's own order. A macro-cell's states
//! are its system's, so expanding it in place keeps every cell's state slots where the outer
//! order put them.
//!
//! Tunable params: the model's own become its parameters 0, 1, …; an array used as an
//! element of a system brings its tunable params along, named `element.param`. A macro-cell
//! may stand for many cells, so the tunable params of its system are folded in at their
//! defaults, like those of every model nested inside it.

use std::ops::Range;

use crate::ir::{
    ArrayId, CellVariant, ElementKind, End, Expr, Module, NodeId, NodeKind, OutputKind, SystemId,
    Var,
};

/// Where a node's position or velocity comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Pos {
    State(usize),
    Input(usize),
    Zero,
    /// Kinematic node k of the mechanism (its position or velocity, by context).
    Aux(usize),
}

pub(crate) struct FlatNode {
    pub x: Pos,
    pub v: Pos,
    /// Free nodes carry a mass; their `x`, `v` are states.
    pub mass: Option<f64>,
    /// A mass that depends on tunable params: its expression over the model's params.
    pub mass_tunable: Option<Expr>,
    /// The generalized coordinate this node is (its `x`, `v` are states; the forces on it
    /// are generalized forces).
    pub coord: Option<usize>,
}

impl FlatNode {
    /// The index of the kinematic node this is, if it is one.
    pub fn aux(&self) -> Option<usize> {
        match self.x {
            Pos::Aux(k) => Some(k),
            _ => None,
        }
    }
}

/// A cell with equations, placed between two nodes.
pub(crate) struct Prim<'m> {
    pub variant: &'m CellVariant,
    pub left: usize,
    pub right: usize,
    /// State slot of each of the cell's states.
    pub states: Vec<usize>,
    /// For each cell input: the model inputs that drive it, with gains.
    pub inputs: Vec<Vec<(usize, f64)>>,
    /// The variant's params that depend on the model's tunable params (see
    /// [`CellVariant::tunable`]), over the model's param indices.
    pub tunable: Vec<(usize, Expr)>,
}

pub(crate) enum OutputRef {
    X(usize),
    V(usize),
    /// The force that the primitives in `prims` exert on `node`.
    Force {
        node: usize,
        prims: Range<usize>,
    },
    /// Expression `k` of the system's mechanism outputs.
    Mech(usize),
    /// The generalized force on coordinate `coord` of the primitives in `prims` through
    /// their (right-end) node `node`.
    Moment {
        node: usize,
        prims: Range<usize>,
        coord: usize,
    },
}

pub(crate) struct Flat<'m> {
    pub nodes: Vec<FlatNode>,
    pub prims: Vec<Prim<'m>>,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<OutputRef>,
    pub outputs_names: Vec<String>,
    pub x0: Vec<f64>,
    /// States whose initial value is found by a steady-state solve (`state … steady`).
    pub steady: Vec<usize>,
    /// The last `n_controls` inputs are control inputs.
    pub n_controls: usize,
    /// The model's tunable params and their defaults.
    pub params: Vec<(String, f64)>,
    /// The mechanism of the (top-level) system, if it has one.
    pub mechanism: Option<&'m crate::ir::Mechanism>,
    /// Position and velocity state of each coordinate.
    pub coords: Vec<(usize, usize)>,
    /// Each kinematic node: the path it moves along and the reference length.
    pub aux: Vec<(usize, f64)>,
    /// The element on each kinematic node.
    pub aux_elements: Vec<String>,
    /// The expression of each `OutputRef::Mech`.
    pub mech_outputs: Vec<&'m Expr>,
}

/// `e` with tunable param j of a nested model renamed to the model's param `off + j`.
fn shift(e: &Expr, off: usize) -> Expr {
    e.map_vars(&|v| match v {
        Var::Param(j) => Expr::Var(Var::Param(off + j)),
        other => Expr::Var(other),
    })
}

type Drive = Vec<(usize, f64)>;

impl<'m> Flat<'m> {
    fn node(&mut self, x: Pos, v: Pos, mass: Option<f64>) -> usize {
        self.nodes.push(FlatNode {
            x,
            v,
            mass,
            mass_tunable: None,
            coord: None,
        });
        self.nodes.len() - 1
    }

    /// A fresh kinematic node along `path` (one per element, so that each element's force
    /// on it is its own).
    fn aux_node(&mut self, path: usize, reference: f64, element: &str) -> usize {
        let k = self.aux.len();
        self.aux.push((path, reference));
        self.aux_elements.push(element.to_string());
        self.node(Pos::Aux(k), Pos::Aux(k), None)
    }

    #[allow(clippy::too_many_arguments)]
    fn cell(
        &mut self,
        model: &'m Module,
        variant: &'m CellVariant,
        left: usize,
        right: usize,
        slots: &[usize],
        inputs: Vec<Drive>,
        poff: Option<usize>,
    ) {
        let ct = &model.cells[variant.cell_type];
        match ct.system {
            Some(si) => {
                let sys = &model.systems[si];
                let (lp, rp) = sys.ports().expect("macro-cells have two ports (checked)");
                let given = (0..sys.nodes.len())
                    .map(|i| {
                        if NodeId(i) == lp {
                            Some(left)
                        } else if NodeId(i) == rp {
                            Some(right)
                        } else {
                            None
                        }
                    })
                    .collect();
                self.system(model, si, given, slots, &inputs, None);
            }
            None => {
                let steady = &model.cells[variant.cell_type].steady;
                self.steady.extend(steady.iter().map(|&q| slots[q]));
                for (q, &s) in slots.iter().enumerate() {
                    self.x0[s] = variant.init.get(q).copied().unwrap_or(0.0);
                }
                let tunable = match poff {
                    Some(off) => variant
                        .tunable
                        .iter()
                        .map(|(i, e)| (*i, shift(e, off)))
                        .collect(),
                    None => Vec::new(),
                };
                self.prims.push(Prim {
                    variant,
                    left,
                    right,
                    states: slots.to_vec(),
                    inputs,
                    tunable,
                });
            }
        }
    }

    /// Expand array `ai` between two existing nodes; `slots` are its states in its order,
    /// `controls[k]` drives its control k; its tunable param j is the model's `poff + j`
    /// (folded in when `poff` is `None`).
    #[allow(clippy::too_many_arguments)]
    fn array(
        &mut self,
        model: &'m Module,
        ai: ArrayId,
        left: usize,
        right: usize,
        slots: &[usize],
        controls: &[Drive],
        poff: Option<usize>,
    ) {
        let a = &model.arrays[ai];
        let m = a.topology.masses;
        let inner = m.saturating_sub(2);
        let mut node_of = vec![0usize; m];
        node_of[0] = left;
        node_of[m - 1] = right;
        for k in 1..m - 1 {
            node_of[k] = self.node(
                Pos::State(slots[k - 1]),
                Pos::State(slots[inner + k - 1]),
                a.mass[k],
            );
            if let Some(off) = poff {
                let node = node_of[k];
                self.nodes[node].mass_tunable = a
                    .mass_tunable
                    .iter()
                    .find(|t| t.0 == k)
                    .map(|t| shift(&t.1, off));
            }
        }
        // state q of every cell that has one, q = 1, 2, …
        let nstates: Vec<usize> = a
            .cell_variant
            .iter()
            .map(|&v| model.cells[a.variants[v].cell_type].states.len())
            .collect();
        let mut cell_slots: Vec<Vec<usize>> =
            nstates.iter().map(|&q| Vec::with_capacity(q)).collect();
        let mut next = 2 * inner;
        for q in 0..nstates.iter().copied().max().unwrap_or(0) {
            for (n, &count) in nstates.iter().enumerate() {
                if q < count {
                    cell_slots[n].push(slots[next]);
                    next += 1;
                }
            }
        }
        let mut drives: Vec<Vec<Drive>> = a
            .cell_variant
            .iter()
            .map(|&v| vec![Vec::new(); model.cells[a.variants[v].cell_type].inputs.len()])
            .collect();
        for (k, ctrl) in a.controls.iter().enumerate() {
            for t in &ctrl.targets {
                drives[t.cell][t.input]
                    .extend(controls[k].iter().map(|&(col, g)| (col, g * ctrl.gain)));
            }
        }
        for (n, d) in drives.into_iter().enumerate() {
            let variant = a.variant_of(n);
            let (l, r) = (node_of[a.topology.left[n]], node_of[a.topology.right[n]]);
            self.cell(model, variant, l, r, &cell_slots[n], d, poff);
        }
    }

    /// Expand system `si`; `given[i]` is the node standing for its prescribed node i (free
    /// nodes are made here). Returns the global node of each system node and the primitive
    /// range of each element. With `poff`, the system's tunable param j is the model's
    /// `poff + j` and its array elements' tunable params are added to the model's.
    fn system(
        &mut self,
        model: &'m Module,
        si: SystemId,
        given: Vec<Option<usize>>,
        slots: &[usize],
        controls: &[Drive],
        poff: Option<usize>,
    ) -> (Vec<usize>, Vec<Range<usize>>, Vec<usize>) {
        let sys = &model.systems[si];
        let nfree = sys
            .nodes
            .iter()
            .filter(|n| matches!(n.value, NodeKind::Mass(_) | NodeKind::Coord(_)))
            .count();
        let mut free = 0;
        let mut nodes = Vec::with_capacity(sys.nodes.len());
        for (i, n) in sys.nodes.iter().enumerate() {
            let g = match (given[i], n.value) {
                (Some(g), _) => g,
                (None, NodeKind::Mass(m)) => {
                    let id = self.node(
                        Pos::State(slots[free]),
                        Pos::State(slots[nfree + free]),
                        Some(m),
                    );
                    if let Some(off) = poff {
                        self.nodes[id].mass_tunable = sys
                            .mass_tunable
                            .iter()
                            .find(|t| t.0 == i)
                            .map(|t| shift(&t.1, off));
                    }
                    free += 1;
                    id
                }
                (None, NodeKind::Coord(c)) => {
                    let (xs, vs) = (slots[free], slots[nfree + free]);
                    let id = self.node(Pos::State(xs), Pos::State(vs), None);
                    self.nodes[id].coord = Some(c);
                    if let Some(coord) = sys.mechanism.coords.get(c) {
                        self.x0[xs] = coord.value.init;
                        self.x0[vs] = coord.value.rate;
                    }
                    if self.coords.len() <= c {
                        self.coords.resize(c + 1, (0, 0));
                    }
                    self.coords[c] = (xs, vs);
                    free += 1;
                    id
                }
                // each element along a path gets its own node (below)
                (None, _) => self.node(Pos::Zero, Pos::Zero, None),
            };
            nodes.push(g);
        }
        let mut offset = 2 * nfree;
        let mut ctrl = 0;
        let mut ranges = Vec::with_capacity(sys.elements.len());
        let mut rights = Vec::with_capacity(sys.elements.len());
        for e in &sys.elements {
            let start = self.prims.len();
            let mut end = |n: NodeId| match sys.nodes[n.index()].value {
                NodeKind::Path { path, reference } if given[n.index()].is_none() => {
                    self.aux_node(path, reference, &e.name)
                }
                _ => nodes[n.index()],
            };
            let (l, r) = (end(e.left), end(e.right));
            rights.push(r);
            match &e.kind {
                ElementKind::Cell(v) => {
                    let ct = &model.cells[v.cell_type];
                    let (q, ni) = (ct.states.len(), ct.inputs.len());
                    let s = slots[offset..offset + q].to_vec();
                    self.cell(model, v, l, r, &s, controls[ctrl..ctrl + ni].to_vec(), poff);
                    offset += q;
                    ctrl += ni;
                }
                ElementKind::Array(ai) => {
                    let a = &model.arrays[*ai];
                    let (q, ni) = (a.state_count(&model.cells), a.controls.len());
                    let s = slots[offset..offset + q].to_vec();
                    let aoff = poff.map(|_| {
                        let off = self.params.len();
                        self.params.extend(
                            a.params
                                .iter()
                                .map(|p| (format!("{}.{}", e.name, p.name), p.value)),
                        );
                        off
                    });
                    self.array(model, *ai, l, r, &s, &controls[ctrl..ctrl + ni], aoff);
                    offset += q;
                    ctrl += ni;
                }
            }
            ranges.push(start..self.prims.len());
        }
        (nodes, ranges, rights)
    }
}

/// A bare array: its end positions and velocities are inputs (thesis eq 23).
pub(crate) fn from_array(model: &Module, ai: ArrayId) -> Flat<'_> {
    let a = &model.arrays[ai];
    let states = a.state_names(&model.cells);
    let nx = states.len();
    let mut inputs: Vec<String> = ["zL", "zR", "vL", "vR"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    inputs.extend(a.controls.iter().map(|c| c.name.clone()));
    let mut f = Flat {
        nodes: vec![],
        prims: vec![],
        states,
        inputs,
        outputs: vec![],
        outputs_names: vec![],
        x0: vec![0.0; nx],
        steady: Vec::new(),
        n_controls: a.controls.len(),
        params: a.params.iter().map(|p| (p.name.clone(), p.value)).collect(),
        mechanism: None,
        coords: Vec::new(),
        aux: Vec::new(),
        aux_elements: Vec::new(),
        mech_outputs: Vec::new(),
    };
    let left = f.node(Pos::Input(0), Pos::Input(2), None);
    let right = f.node(Pos::Input(1), Pos::Input(3), None);
    let slots: Vec<usize> = (0..nx).collect();
    let controls: Vec<Drive> = (0..a.controls.len()).map(|k| vec![(4 + k, 1.0)]).collect();
    f.array(model, ai, left, right, &slots, &controls, Some(0));
    let all = 0..f.prims.len();
    f.outputs = vec![
        OutputRef::Force {
            node: left,
            prims: all.clone(),
        },
        OutputRef::Force {
            node: right,
            prims: all,
        },
    ];
    f.outputs_names = vec!["F_L".into(), "F_R".into()];
    f
}

/// A system: prescribed nodes (`input`, `port`) give position and velocity inputs.
pub(crate) fn from_system(model: &Module, si: SystemId) -> Flat<'_> {
    let sys = &model.systems[si];
    let nx = sys.states.len();
    let prescribed: Vec<usize> = (0..sys.nodes.len())
        .filter(|&i| matches!(sys.nodes[i].value, NodeKind::Input | NodeKind::Port))
        .collect();
    let np = prescribed.len();
    let mut inputs: Vec<String> = prescribed
        .iter()
        .map(|&i| format!("{}.x", sys.nodes[i].name))
        .collect();
    inputs.extend(
        prescribed
            .iter()
            .map(|&i| format!("{}.v", sys.nodes[i].name)),
    );
    inputs.extend(sys.controls.iter().cloned());
    let mut f = Flat {
        nodes: vec![],
        prims: vec![],
        states: sys.states.clone(),
        inputs,
        outputs: vec![],
        outputs_names: vec![],
        x0: vec![0.0; nx],
        steady: Vec::new(),
        n_controls: sys.controls.len(),
        params: sys
            .params
            .iter()
            .map(|p| (p.name.clone(), p.value))
            .collect(),
        mechanism: (!sys.mechanism.is_empty()).then_some(&sys.mechanism),
        coords: Vec::new(),
        aux: Vec::new(),
        aux_elements: Vec::new(),
        mech_outputs: Vec::new(),
    };
    let mut given = vec![None; sys.nodes.len()];
    for (k, &i) in prescribed.iter().enumerate() {
        given[i] = Some(f.node(Pos::Input(k), Pos::Input(np + k), None));
    }
    let slots: Vec<usize> = (0..nx).collect();
    let controls: Vec<Drive> = (0..sys.controls.len())
        .map(|k| vec![(2 * np + k, 1.0)])
        .collect();
    let (nodes, ranges, rights) = f.system(model, si, given, &slots, &controls, Some(0));
    for o in &sys.outputs {
        f.outputs.push(match o.value {
            OutputKind::NodeX(n) => OutputRef::X(nodes[n.index()]),
            OutputKind::NodeV(n) => OutputRef::V(nodes[n.index()]),
            OutputKind::Force(e, end) => {
                let el = &sys.elements[e];
                let node = nodes[if end == End::Left { el.left } else { el.right }.index()];
                OutputRef::Force {
                    node,
                    prims: ranges[e.index()].clone(),
                }
            }
            OutputKind::NodeForce(n) => OutputRef::Force {
                node: nodes[n.index()],
                prims: 0..f.prims.len(),
            },
            OutputKind::Mech(k) => {
                f.mech_outputs.push(&sys.mech_outputs[k]);
                OutputRef::Mech(f.mech_outputs.len() - 1)
            }
            OutputKind::Moment(e, coord) => OutputRef::Moment {
                node: rights[e.index()],
                prims: ranges[e.index()].clone(),
                coord,
            },
        });
        f.outputs_names.push(o.name.clone());
    }
    f
}
