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
}

impl Item {
    pub fn name(&self) -> &Ident {
        match self {
            Item::Cell(c) => &c.name,
            Item::Array(a) => &a.name,
            Item::System(s) => &s.name,
            Item::CellAlias { name, .. } => name,
        }
    }
    pub fn kind(&self) -> &'static str {
        match self {
            Item::Cell(_) | Item::CellAlias { .. } => "cell",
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
        left: Ident,
        right: Ident,
        span: Span,
    },
    Output {
        name: Ident,
        of: Ident,
        field: Ident,
        span: Span,
    },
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
