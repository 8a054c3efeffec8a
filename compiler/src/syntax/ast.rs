//! The abstract syntax tree of a `.cell` file: what was written, with a span on everything.
//!
//! No meaning is attached yet: names are strings, numbers are as written. `sema` resolves
//! names and checks the model.

use crate::diagnostics::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, Default)]
pub struct File {
    pub items: Vec<Item>,
    /// `import "path";`: each path as written (without quotes) and the span of the string.
    pub imports: Vec<(String, Span)>,
    /// Names of items that did not parse (already reported): uses of them are not
    /// reported again as unknown names.
    pub broken: Vec<String>,
}

#[derive(Clone, Debug)]
pub enum Item {
    Cell(CellDef),
    Array(ArrayDef),
    System(SystemDef),
    /// `cell Stage = system Inner;`: a system with two ports used as a cell.
    CellAlias {
        name: Ident,
        system: Ident,
        span: Span,
    },
    /// `cell MEF = Haeufle2014(Fmax = 1420);`: a new cell type, a copy of `base` with these
    /// params' defaults replaced; `… input lambda;` turns params of the base into inputs.
    CellPreset {
        name: Ident,
        base: CellRef,
        inputs: Vec<Ident>,
        span: Span,
    },
}

impl Item {
    pub fn name(&self) -> &Ident {
        match self {
            Item::Cell(c) => &c.name,
            Item::Array(a) => &a.name,
            Item::System(s) => &s.name,
            Item::CellAlias { name, .. } | Item::CellPreset { name, .. } => name,
        }
    }
    pub fn kind(&self) -> &'static str {
        match self {
            Item::Cell(_) | Item::CellAlias { .. } | Item::CellPreset { .. } => "cell",
            Item::Array(_) => "array",
            Item::System(_) => "system",
        }
    }
}

#[derive(Clone, Debug)]
pub struct SystemDef {
    pub name: Ident,
    pub stmts: Vec<SystemStmt>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum NodeKindAst {
    Fixed,
    Input,
    Port,
    Mass(Expr),
}

/// `[tunable] param NAME = VALUE;` in an array or a system: a named value that cell
/// arguments and masses may use; a tunable one stays a parameter of the compiled model.
#[derive(Clone, Debug)]
pub struct ModelParam {
    pub name: Ident,
    pub value: Expr,
    pub tunable: Option<Span>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum SystemStmt {
    Param(ModelParam),
    Node {
        names: Vec<Ident>,
        kind: Option<NodeKindAst>,
        span: Span,
    },
    Element {
        name: Ident,
        target: CellRef,
        place: Placement,
        span: Span,
    },
    Output {
        name: Ident,
        value: OutputValue,
        span: Span,
    },
    /// `coord NAME = INIT [rate RATE] [limits [LO, HI]];`: a generalized coordinate.
    Coord {
        name: Ident,
        init: Expr,
        rate: Option<Expr>,
        limits: Option<(Expr, Expr, Span)>,
        span: Span,
    },
    Link(LinkDef),
    /// `point NAME on LINK at (X, Z);` (`on ground`: in the world frame).
    Point {
        name: Ident,
        link: Ident,
        at: Vec2Ast,
        span: Span,
    },
    /// `path NAME = P1, P2 wraps LINK, …, PN;`
    Path {
        name: Ident,
        points: Vec<(Ident, Option<Ident>)>,
        span: Span,
    },
    /// `gravity = …;`, `kinetic = …;`, `potential = …;`
    Setting {
        kind: MechSetting,
        kw: Span,
        value: Expr,
        span: Span,
    },
}

/// Where an element sits: between two nodes, or along a coordinate or a path.
#[derive(Clone, Debug)]
pub enum Placement {
    Between(Ident, Ident),
    /// `along NAME [ref EXPR]`
    Along {
        of: Ident,
        reference: Option<Expr>,
    },
}

/// What an output reads: a field of a node or an element (`tip.x`), or an expression of
/// the mechanism (`x(hand)`, `moment(flexor, phi)`).
#[derive(Clone, Debug)]
pub enum OutputValue {
    Field { of: Ident, field: Ident },
    Expr(Expr),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MechSetting {
    Gravity,
    Kinetic,
    Potential,
}

/// `(X, Z)`: a point or a direction of the plane.
#[derive(Clone, Debug)]
pub struct Vec2Ast {
    pub x: Expr,
    pub z: Expr,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// `link NAME revolute|prismatic COORD [on PARENT] [at (X, Z)] [axis [world] (AX, AZ)]
/// { PROP = VALUE; … }`
#[derive(Clone, Debug)]
pub struct LinkDef {
    pub name: Ident,
    pub joint: JointKind,
    pub joint_span: Span,
    pub coord: Ident,
    pub parent: Option<Ident>,
    pub at: Option<Vec2Ast>,
    /// The axis of a prismatic joint, and whether it is in the world frame.
    pub axis: Option<(Vec2Ast, bool)>,
    pub props: Vec<(Ident, Expr)>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct CellDef {
    pub name: Ident,
    pub stmts: Vec<CellStmt>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceKind {
    /// `force = T`: a tension, `E_L = T`, `E_R = -T`.
    Tension,
    Left,
    Right,
}

#[derive(Clone, Debug)]
pub enum CellStmt {
    Param {
        name: Ident,
        value: Expr,
        /// `tunable param …`: the span of `tunable` (an error in a cell; see [`ModelParam`]).
        tunable: Option<Span>,
        span: Span,
    },
    Input {
        names: Vec<Ident>,
        span: Span,
    },
    State {
        name: Ident,
        init: Option<Expr>,
        /// `steady`: start where the state's derivative vanishes (`init` is the guess).
        steady: bool,
        span: Span,
    },
    Let {
        name: Ident,
        value: Expr,
        span: Span,
    },
    Der {
        state: Ident,
        value: Expr,
        span: Span,
    },
    Force {
        kind: ForceKind,
        kind_span: Span,
        value: Expr,
        span: Span,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

pub use cellarray_kernel::CmpOp;

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    /// A literal; `text` is kept so diagnostics can quote it.
    Num(f64),
    Var(String),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// Comparisons are only meaningful as the condition of `if(…)`; sema checks that.
    Cmp(CmpOp, Box<Expr>, Box<Expr>),
    Call(Ident, Vec<Expr>),
}

#[derive(Clone, Debug)]
pub struct ArrayDef {
    pub name: Ident,
    pub stmts: Vec<ArrayStmt>,
    pub span: Span,
}

/// An integer as written, with its span (`None` value when it overflowed).
#[derive(Clone, Copy, Debug)]
pub struct Int {
    pub value: u64,
    pub span: Span,
}

/// `3` or `3..6` in an index list.
#[derive(Clone, Copy, Debug)]
pub enum IndexItem {
    One(Int),
    Range(Int, Int, Span),
}

#[derive(Clone, Debug)]
pub struct CellRef {
    pub cell: Ident,
    pub params: Vec<(Ident, Expr)>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ArrayStmt {
    Param(ModelParam),
    DefaultCell(CellRef, Span),
    CellOverride(Vec<IndexItem>, CellRef, Span),
    DefaultMass(Expr, Span),
    MassOverride(Vec<IndexItem>, Expr, Span),
    Fingerprint(FingerprintAst, Span),
    Connect {
        cell: Int,
        from: Int,
        to: Int,
        span: Span,
    },
    Group(GroupDef),
}

#[derive(Clone, Debug)]
pub struct GroupDef {
    pub name: Ident,
    pub members: Vec<IndexItem>,
    pub members_span: Span,
    pub gain: Option<Expr>,
    pub drives: Option<Ident>,
    pub span: Span,
}

/// A fingerprint as written: two rows of layers of entries.
#[derive(Clone, Debug)]
pub struct FingerprintAst {
    pub front: Vec<LayerAst>,
    pub back: Vec<LayerAst>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct LayerAst {
    pub entries: Vec<(String, Span)>,
    pub span: Span,
}
