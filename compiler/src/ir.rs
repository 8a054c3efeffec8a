//! The intermediate representation: a checked [`Module`], names resolved, constants evaluated.
//!
//! A [`CellType`] is a cell's equations over typed variable references ([`Var`]); an
//! [`Array`] is a [`Topology`] with, per cell, a [`CellVariant`] (type + evaluated params,
//! shared by identical cells), per-mass values and the control inputs that drive the cells.
//! Later stages (symbolic split, stamping, code generation) read only this.

use crate::ast::{BinOp, CmpOp};
use crate::diagnostics::Span;
use crate::topology::{Fingerprint, Topology};
pub use cellarray_kernel::Func;

/// A typed index into one of a [`Module`]'s (or an [`Array`]'s) lists, so that a reference to
/// a cell type cannot be read as one to an array or a variant. `slice[id]` works on the list
/// the id points into; `.index()` gives the plain position where one is needed (a name, a
/// diagnostic).
macro_rules! id {
    ($(#[$doc:meta])* $name:ident => $item:ty) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub usize);

        impl $name {
            pub fn index(self) -> usize {
                self.0
            }
        }

        impl std::ops::Index<$name> for Vec<$item> {
            type Output = $item;
            fn index(&self, id: $name) -> &$item {
                &self[id.0]
            }
        }

        impl std::ops::IndexMut<$name> for Vec<$item> {
            fn index_mut(&mut self, id: $name) -> &mut $item {
                &mut self[id.0]
            }
        }

        impl std::ops::Index<$name> for [$item] {
            type Output = $item;
            fn index(&self, id: $name) -> &$item {
                &self[id.0]
            }
        }

        impl std::ops::IndexMut<$name> for [$item] {
            fn index_mut(&mut self, id: $name) -> &mut $item {
                &mut self[id.0]
            }
        }
    };
}

id!(
    /// A cell type: an index into [`Module::cells`].
    CellTypeId => CellType
);
id!(
    /// A cell variant of an array: an index into [`Array::variants`].
    VariantId => CellVariant
);
id!(
    /// A node of a system: an index into [`System::nodes`].
    NodeId => Named<NodeKind>
);
id!(
    /// An element of a system: an index into [`System::elements`].
    ElementId => Element
);
id!(
    /// An array: an index into [`Module::arrays`].
    ArrayId => Array
);
id!(
    /// A system: an index into [`Module::systems`].
    SystemId => System
);

/// A variable a cell equation may read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Var {
    Param(usize),
    Input(usize),
    State(usize),
    Let(usize),
    /// `xL`, `xR`, `vL`, `vR`: end positions and velocities (displacements).
    XL,
    XR,
    VL,
    VR,
    /// `t`: time.
    T,
    /// A value of a system's mechanism (only in [`Mechanism`] expressions).
    Mech(MVar),
}

/// An expression tree over [`Var`]s.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Const(f64),
    Var(Var),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
    /// `if(a <op> b, then, else)`.
    If(CmpOp, Box<[Expr; 4]>),
    /// `delay(value, tau)`: `value` as it was `tau` seconds ago (tau: a constant).
    Delay(Box<[Expr; 2]>),
}

impl Expr {
    /// Evaluate with a lookup for variables.
    pub fn eval(&self, var: &dyn Fn(Var) -> f64) -> f64 {
        match self {
            Expr::Const(c) => *c,
            Expr::Var(v) => var(*v),
            Expr::Neg(e) => -e.eval(var),
            Expr::Bin(op, a, b) => {
                let (a, b) = (a.eval(var), b.eval(var));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => a.powf(b),
                }
            }
            Expr::Call(f, args) => {
                let a = args.first().map_or(f64::NAN, |e| e.eval(var));
                let b = args.get(1).map_or(f64::NAN, |e| e.eval(var));
                f.apply(a, b)
            }
            // without a history, a delayed value is the value (its steady state)
            Expr::Delay(parts) => parts[0].eval(var),
            Expr::If(op, parts) => {
                let [a, b, t, e] = &**parts;
                let (a, b) = (a.eval(var), b.eval(var));
                if op.compare(a, b) {
                    t.eval(var)
                } else {
                    e.eval(var)
                }
            }
        }
    }

    /// The expression with every variable replaced by `f(var)`.
    pub fn map_vars(&self, f: &dyn Fn(Var) -> Expr) -> Expr {
        match self {
            Expr::Const(c) => Expr::Const(*c),
            Expr::Var(v) => f(*v),
            Expr::Neg(e) => Expr::Neg(Box::new(e.map_vars(f))),
            Expr::Bin(op, a, b) => Expr::Bin(*op, Box::new(a.map_vars(f)), Box::new(b.map_vars(f))),
            Expr::Call(func, args) => {
                Expr::Call(*func, args.iter().map(|a| a.map_vars(f)).collect())
            }
            Expr::Delay(parts) => {
                Expr::Delay(Box::new([parts[0].map_vars(f), parts[1].map_vars(f)]))
            }
            Expr::If(op, parts) => {
                let [a, b, t, e] = &**parts;
                Expr::If(
                    *op,
                    Box::new([a.map_vars(f), b.map_vars(f), t.map_vars(f), e.map_vars(f)]),
                )
            }
        }
    }

    /// Whether the expression reads a variable for which `f` holds.
    pub fn reads(&self, f: &dyn Fn(Var) -> bool) -> bool {
        let mut any = false;
        self.visit_vars(&mut |v| any |= f(v));
        any
    }

    /// Visit every variable the expression reads.
    pub fn visit_vars(&self, f: &mut dyn FnMut(Var)) {
        match self {
            Expr::Const(_) => {}
            Expr::Var(v) => f(*v),
            Expr::Neg(e) => e.visit_vars(f),
            Expr::Bin(_, a, b) => {
                a.visit_vars(f);
                b.visit_vars(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.visit_vars(f)),
            Expr::If(_, parts) => parts.iter().for_each(|a| a.visit_vars(f)),
            Expr::Delay(parts) => parts.iter().for_each(|a| a.visit_vars(f)),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Named<T> {
    pub name: String,
    pub span: Span,
    pub value: T,
}

/// How a cell gives its end forces.
#[derive(Clone, Debug)]
pub enum Forces {
    /// `force = T`: `E_L = T`, `E_R = -T` (thesis eq 55).
    Tension(Expr),
    /// `force_left = E_L; force_right = E_R` (thesis eqs 17–18).
    Ends { left: Expr, right: Expr },
}

/// A checked cell type. Params are constant expressions over earlier params; states carry an
/// initial-value expression over params; `der[q]` is the derivative of state `q`.
#[derive(Clone, Debug)]
pub struct CellType {
    pub name: String,
    pub span: Span,
    pub params: Vec<Named<Expr>>,
    pub inputs: Vec<Named<()>>,
    pub states: Vec<Named<Expr>>,
    /// States marked `steady`: their initial values are guesses for the solve of
    /// `der(state) = 0` at t = 0 (inputs 0, the other states at their initial values).
    pub steady: Vec<usize>,
    pub lets: Vec<Named<Expr>>,
    pub forces: Forces,
    pub der: Vec<Expr>,
    /// For a macro-cell (`cell Stage = system Inner;`): the system it stands for. Its
    /// `inputs` and `states` are then the system's controls and states; `forces` and `der`
    /// are unused.
    pub system: Option<SystemId>,
    /// Where the equations are written, for errors found after sema (stamping).
    pub eq_spans: EquationSpans,
}

/// Where a cell type's equations are written: the force equations in the order of
/// [`Forces`] (`force`, or `force_left` then `force_right`) and each state's `der`. Empty
/// for a cell type no source text wrote (a macro-cell, a transform's cell).
#[derive(Clone, Debug, Default)]
pub struct EquationSpans {
    pub forces: Vec<Span>,
    pub der: Vec<Span>,
}

impl CellType {
    /// Evaluate params in order, with overrides (by param index) taking precedence.
    pub fn eval_params(&self, overrides: &[(usize, f64)]) -> Vec<f64> {
        let mut vals: Vec<f64> = Vec::with_capacity(self.params.len());
        for (i, p) in self.params.iter().enumerate() {
            let v = match overrides.iter().rev().find(|o| o.0 == i) {
                Some(o) => o.1,
                None => p.value.eval(&|v| match v {
                    Var::Param(j) => vals.get(j).copied().unwrap_or(f64::NAN),
                    _ => f64::NAN,
                }),
            };
            vals.push(v);
        }
        vals
    }
}

/// One concrete cell: a type with its evaluated params and initial state values.
#[derive(Clone, Debug, PartialEq)]
pub struct CellVariant {
    pub cell_type: CellTypeId,
    /// Every param's value; for a param in `tunable`, its value at the defaults.
    pub params: Vec<f64>,
    pub init: Vec<f64>,
    /// `(param index, expression)` of the params that depend on tunable params of the
    /// enclosing array or system: `Var::Param(j)` in the expression is its tunable param j.
    /// Sorted by param index; empty for a cell that is folded in completely.
    pub tunable: Vec<(usize, Expr)>,
}

/// Tunable params of an array or a system: one model parameter each, `value` its default.
pub type TunableParams = Vec<Named<f64>>;

/// A control input of an array: drives input `input` of each target cell with `gain·u`.
#[derive(Clone, Debug)]
pub struct Control {
    pub name: String,
    pub span: Span,
    pub targets: Vec<ControlTarget>,
    pub gain: f64,
}

/// One cell input a control drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControlTarget {
    /// The cell's position in the array (0-based).
    pub cell: usize,
    /// The input's index within the cell's type.
    pub input: usize,
}

/// A checked array.
#[derive(Clone, Debug)]
pub struct Array {
    pub name: String,
    pub span: Span,
    pub topology: Topology,
    /// The fingerprint it was written with, or the one recognised from `connect`s.
    pub fingerprint: Option<Fingerprint>,
    pub variants: Vec<CellVariant>,
    /// Variant of each cell.
    pub cell_variant: Vec<VariantId>,
    /// Value of each mass; `None` for the two ends (their motion is an input).
    pub mass: Vec<Option<f64>>,
    pub controls: Vec<Control>,
    /// Tunable params (model parameters), in declaration order.
    pub params: TunableParams,
    /// Masses that depend on tunable params: `(mass index, expression)`; `mass` holds their
    /// value at the defaults.
    pub mass_tunable: Vec<(usize, Expr)>,
}

impl Array {
    /// The variant of cell `n` (its position in the array).
    pub fn variant_of(&self, n: usize) -> &CellVariant {
        &self.variants[self.cell_variant[n]]
    }

    /// Number of internal states of the bare array: positions and velocities of the inner
    /// masses, then every cell's own states.
    pub fn state_count(&self, cells: &[CellType]) -> usize {
        let inner = self.topology.masses.saturating_sub(2);
        let cell_states: usize = self
            .cell_variant
            .iter()
            .map(|&v| cells[self.variants[v].cell_type].states.len())
            .sum();
        2 * inner + cell_states
    }

    /// State names in state order (thesis eq 22): `p2…`, `v2…`, then state q of every cell
    /// that has one, `w[3]`, for q = 1, 2, …
    pub fn state_names(&self, cells: &[CellType]) -> Vec<String> {
        let m = self.topology.masses;
        let mut names: Vec<String> = (1..m.saturating_sub(1))
            .map(|k| format!("p{}", k + 1))
            .collect();
        names.extend((1..m.saturating_sub(1)).map(|k| format!("v{}", k + 1)));
        let types: Vec<&CellType> = self
            .cell_variant
            .iter()
            .map(|&v| &cells[self.variants[v].cell_type])
            .collect();
        let qmax = types.iter().map(|t| t.states.len()).max().unwrap_or(0);
        for q in 0..qmax {
            for (n, t) in types.iter().enumerate() {
                if let Some(s) = t.states.get(q) {
                    names.push(format!("{}[{}]", s.name, n + 1));
                }
            }
        }
        names
    }
}

/// What a system node is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeKind {
    Fixed,
    /// Position and velocity prescribed as inputs.
    Input,
    /// One of a macro-cell's two ends (an input when the system is simulated on its own).
    Port,
    /// A free node with this mass.
    Mass(f64),
    /// Generalized coordinate `c` of the system's [`Mechanism`]: its position and velocity
    /// are states, and the forces of the elements on it are generalized forces (the
    /// mechanism's mass-matrix solve gives its acceleration).
    Coord(usize),
    /// The moving end of the elements placed along path `path` of the [`Mechanism`]
    /// (`element … along PATH`): position `l(q) − reference`, velocity `dl/dt`. Never a
    /// state; the force on it enters the coordinates as `Q_j = F ∂l/∂q_j`.
    Path {
        path: usize,
        reference: f64,
    },
}

#[derive(Clone, Debug)]
pub enum ElementKind {
    /// A cell (possibly a macro-cell) with evaluated params.
    Cell(CellVariant),
    /// A whole array.
    Array(ArrayId),
}

#[derive(Clone, Debug)]
pub struct Element {
    pub name: String,
    pub span: Span,
    pub kind: ElementKind,
    pub left: NodeId,
    pub right: NodeId,
}

/// Which end force of an element an output reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    Left,
    Right,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    NodeX(NodeId),
    NodeV(NodeId),
    /// The force an element exerts on its left or right node.
    Force(ElementId, End),
    /// The force all elements exert on a node (for a fixed node: its reaction).
    NodeForce(NodeId),
    /// An expression of the mechanism's geometry (`output hand_x = x(hand);`).
    Mech(usize),
    /// The generalized force of an element on a coordinate (`moment(element, coord)`): the
    /// joint moment (N m) or force of that element.
    Moment(ElementId, usize),
}

/// A generalized coordinate: its initial value and rate, and optional limits (a range that
/// `check` and the trim tool enforce and a run reports when crossed).
#[derive(Clone, Debug, PartialEq)]
pub struct Coord {
    pub init: f64,
    pub rate: f64,
    pub limits: Option<(f64, f64)>,
}

/// A point `(x, z)` of the plane (x forward, z up).
pub type Vec2 = [f64; 2];

/// How a link moves relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub enum Joint {
    /// Turns by coordinate `coord` (radians, positive counter-clockwise seen with x to the
    /// right and z up) about the parent's point `at` (in the parent's frame).
    Revolute { coord: usize, at: Vec2 },
    /// Slides by coordinate `coord` (metres) along `axis` (a unit vector; in the world frame
    /// when `world`, else in the parent's frame) from the parent's point `at`. With a world
    /// axis the link does not turn; otherwise it turns with its parent.
    Prismatic {
        coord: usize,
        at: Vec2,
        axis: Vec2,
        world: bool,
    },
}

/// A rigid body of a planar serial linkage. Its frame: origin at its joint; at rest
/// (all coordinates 0) its axes are the world's (x forward, z up) and the link hangs along
/// −z: its far end is at `(0, −length)`, its centre of mass at `(0, −com)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// The link it is jointed to; `None`: the ground (the world frame).
    pub parent: Option<usize>,
    pub joint: Joint,
    pub length: f64,
    pub com: f64,
    pub mass: f64,
    /// Moment of inertia about the centre of mass, kg m².
    pub inertia: f64,
    /// Factor on the system's gravity for this body (0: its weight is carried, as by a rail).
    pub gravity: f64,
}

/// A point fixed in a link's frame (`link: None`: in the world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub link: Option<usize>,
    pub at: Vec2,
}

/// One point of a path; a via point with `wraps: Some(l)` is conditional: it is used only
/// while the straight line from the last used point to the path's end would pass between
/// it and the joint of link `l` — the point on the side of that line opposite to the one
/// the joint lies on in the zero configuration (every coordinate 0).
#[derive(Clone, Debug, PartialEq)]
pub struct PathPoint {
    pub point: usize,
    pub wraps: Option<usize>,
}

/// A polyline through points (first: origin, last: insertion); its length is a function of
/// the coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub points: Vec<PathPoint>,
}

/// A value the mechanism's expressions (energies, outputs) may read, besides params.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MVar {
    /// Coordinate c.
    Coord(usize),
    /// Its rate.
    Rate(usize),
    /// World x, z of a point, and their rates.
    PointX(usize),
    PointZ(usize),
    PointVX(usize),
    PointVZ(usize),
    /// Length of a path, and its rate.
    Length(usize),
    LengthRate(usize),
    /// Moment arm of path p about coordinate c: `−∂l_p/∂q_c`.
    MomentArm(usize, usize),
}

/// An expression of the mechanism: params folded, [`MVar`]s as `Var::Mech`.
pub type MExpr = Expr;

/// The mechanism of a system: generalized coordinates and the inertia and potential that
/// give Lagrange's equations `M(q) q̈ = Q − c(q, q̇) − ∂V/∂q`, from a planar serial linkage
/// (links, gravity) and/or energies written as expressions.
#[derive(Clone, Debug, Default)]
pub struct Mechanism {
    pub coords: Vec<Named<Coord>>,
    /// Gravity, m/s², along −z.
    pub gravity: f64,
    pub links: Vec<Named<Link>>,
    pub points: Vec<Named<Point>>,
    pub paths: Vec<Named<Path>>,
    /// `kinetic = …;`: added to the links' kinetic energy; must be a quadratic form in the
    /// rates. Reads [`MVar`]s and nothing else.
    pub kinetic: Option<Named<MExpr>>,
    /// `potential = …;`: added to the links' potential energy; reads coordinates and points.
    pub potential: Option<Named<MExpr>>,
}

impl Mechanism {
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }
}

/// A checked system: a network of nodes and elements (thesis ch. 4).
#[derive(Clone, Debug)]
pub struct System {
    pub name: String,
    pub span: Span,
    pub nodes: Vec<Named<NodeKind>>,
    pub elements: Vec<Element>,
    pub outputs: Vec<Named<OutputKind>>,
    /// Names of the control inputs (`element.input`), in order.
    pub controls: Vec<String>,
    /// Names of the states, in order: free-node positions, velocities, element states.
    pub states: Vec<String>,
    /// Tunable params (model parameters), in declaration order.
    pub params: TunableParams,
    /// Free nodes whose mass depends on tunable params: `(node index, expression)`.
    pub mass_tunable: Vec<(usize, Expr)>,
    /// Its generalized coordinates, linkage, points and paths (empty for a 1-D network).
    pub mechanism: Mechanism,
    /// The expressions of [`OutputKind::Mech`] outputs.
    pub mech_outputs: Vec<MExpr>,
}

impl System {
    /// The two port nodes (left end, right end), when the system is a macro-cell.
    pub fn ports(&self) -> Option<(NodeId, NodeId)> {
        let p: Vec<NodeId> = (0..self.nodes.len())
            .map(NodeId)
            .filter(|&i| self.nodes[i].value == NodeKind::Port)
            .collect();
        match p.as_slice() {
            [a, b] => Some((*a, *b)),
            _ => None,
        }
    }
}

/// A checked file (with its imports and the prelude): cell types, arrays and systems, each in
/// dependency order. Named `Module` so as not to be confused with the runtime's `Model` trait
/// (one simulatable model) or with the model a user names (`--model NAME`: one array or
/// system of a module).
#[derive(Clone, Debug, Default)]
pub struct Module {
    pub cells: Vec<CellType>,
    pub arrays: Vec<Array>,
    pub systems: Vec<System>,
}

impl Module {
    pub fn array(&self, name: &str) -> Option<&Array> {
        self.arrays.iter().find(|a| a.name == name)
    }
    pub fn cell(&self, name: &str) -> Option<&CellType> {
        self.cells.iter().find(|c| c.name == name)
    }
    /// The model a command means when it is given none: the file's one system, or, with no
    /// system, its one array. `Err` lists the candidates when there are several (or none).
    pub fn sole_model(&self) -> Result<&str, Vec<&str>> {
        match (self.systems.as_slice(), self.arrays.as_slice()) {
            ([s], _) => Ok(&s.name),
            ([], [a]) => Ok(&a.name),
            _ => Err(self
                .systems
                .iter()
                .map(|s| s.name.as_str())
                .chain(self.arrays.iter().map(|a| a.name.as_str()))
                .collect()),
        }
    }
    /// The cell type of each cell of array `a`, by name.
    pub fn array_cell_types<'m>(&'m self, a: &Array) -> Vec<&'m str> {
        (0..a.topology.cells())
            .map(|n| self.cells[a.variant_of(n).cell_type].name.as_str())
            .collect()
    }
    pub fn system(&self, name: &str) -> Option<&System> {
        self.systems.iter().find(|s| s.name == name)
    }
    /// The id of the array called `name`.
    pub fn array_id(&self, name: &str) -> Option<ArrayId> {
        self.arrays.iter().position(|a| a.name == name).map(ArrayId)
    }
    /// The id of the system called `name`.
    pub fn system_id(&self, name: &str) -> Option<SystemId> {
        self.systems
            .iter()
            .position(|s| s.name == name)
            .map(SystemId)
    }
}
