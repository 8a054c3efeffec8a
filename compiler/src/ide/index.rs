//! The names of a model: every definition (cells, arrays, systems, their params, inputs,
//! states, lets, nodes, elements, outputs, coordinates, links, points, paths, groups, and
//! the imports) with its span and container, and every use resolved to its definition.
//!
//! Scopes are as `sema` has them: item names are global across a file and its imports; a
//! cell's, an array's or a system's own names are seen inside it; the names in an override
//! list `Cell(k = …)` are the params of `Cell`.

use crate::ast::*;
use crate::diagnostics::{FileId, Span};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymbolKind {
    Cell,
    Array,
    System,
    Param,
    Input,
    State,
    Let,
    Node,
    Element,
    Output,
    Coord,
    Link,
    Point,
    Path,
    Group,
    Import,
}

/// A definition: its name's span, the whole statement's, and the definition it is inside.
#[derive(Clone, Debug)]
pub struct Def {
    pub name: String,
    pub kind: SymbolKind,
    pub span: Span,
    pub full: Span,
    pub parent: Option<usize>,
    /// For an import: the file it brings in, when it was read.
    pub target: Option<FileId>,
}

/// A use of a name, resolved.
#[derive(Clone, Copy, Debug)]
pub struct Use {
    pub span: Span,
    pub def: usize,
}

/// The definitions and uses of a set of parsed files.
#[derive(Clone, Debug, Default)]
pub struct Index {
    pub defs: Vec<Def>,
    pub uses: Vec<Use>,
}

impl Index {
    /// Index `files` (each parsed file; an import's target is looked up by `import_target`,
    /// given the importing file and the import's path as written).
    pub fn build(
        files: &[(FileId, &File)],
        import_target: impl Fn(FileId, &str) -> Option<FileId>,
    ) -> Index {
        let mut ix = Index::default();
        for (id, f) in files {
            for (path, span) in &f.imports {
                let target = import_target(*id, path);
                ix.def(path, SymbolKind::Import, *span, *span, None).target = target;
            }
            for item in &f.items {
                ix.item_defs(item);
            }
        }
        for (_, f) in files {
            for item in &f.items {
                ix.item_uses(item);
            }
        }
        ix
    }

    /// The definition whose name or one of whose uses covers byte `at` of `file`.
    pub fn def_at(&self, file: FileId, at: usize) -> Option<usize> {
        let covers = |s: &Span| s.file == file && s.lo <= at && at <= s.hi;
        let by_def = self.defs.iter().position(|d| covers(&d.span));
        by_def.or_else(|| self.uses.iter().find(|u| covers(&u.span)).map(|u| u.def))
    }

    /// The spans of definition `def`'s name and of every use of it.
    pub fn references(&self, def: usize) -> Vec<Span> {
        let uses = self.uses.iter().filter(|u| u.def == def).map(|u| u.span);
        std::iter::once(self.defs[def].span).chain(uses).collect()
    }

    /// The item-level definitions of one kind (across every file).
    pub fn items(&self, kind: SymbolKind) -> impl Iterator<Item = &Def> {
        self.defs
            .iter()
            .filter(move |d| d.kind == kind && d.parent.is_none())
    }

    /// The definitions directly inside `parent`.
    pub fn children(&self, parent: usize) -> impl Iterator<Item = (usize, &Def)> {
        let p = Some(parent);
        self.defs
            .iter()
            .enumerate()
            .filter(move |(_, d)| d.parent == p)
    }

    fn def(
        &mut self,
        name: &str,
        kind: SymbolKind,
        span: Span,
        full: Span,
        parent: Option<usize>,
    ) -> &mut Def {
        self.defs.push(Def {
            name: name.to_string(),
            kind,
            span,
            full,
            parent,
            target: None,
        });
        self.defs.last_mut().expect("just pushed")
    }

    fn add(&mut self, id: &Ident, kind: SymbolKind, full: Span, parent: usize) {
        self.def(&id.name, kind, id.span, full, Some(parent));
    }

    fn item_defs(&mut self, item: &Item) {
        use SymbolKind as K;
        let name = item.name();
        let (kind, full) = match item {
            Item::Cell(c) => (K::Cell, c.span),
            Item::Array(a) => (K::Array, a.span),
            Item::System(s) => (K::System, s.span),
            Item::CellAlias { span, .. } | Item::CellPreset { span, .. } => (K::Cell, *span),
        };
        self.def(&name.name, kind, name.span, full, None);
        let me = self.defs.len() - 1;
        match item {
            Item::Cell(c) => c.stmts.iter().for_each(|s| self.cell_stmt_defs(s, me)),
            Item::Array(a) => {
                for s in &a.stmts {
                    match s {
                        ArrayStmt::Param(p) => self.add(&p.name, K::Param, p.span, me),
                        ArrayStmt::Group(g) => self.add(&g.name, K::Group, g.span, me),
                        _ => {}
                    }
                }
            }
            Item::System(s) => s.stmts.iter().for_each(|s| self.system_stmt_defs(s, me)),
            Item::CellPreset { inputs, span, .. } => {
                inputs.iter().for_each(|i| self.add(i, K::Input, *span, me));
            }
            Item::CellAlias { .. } => {}
        }
    }

    fn cell_stmt_defs(&mut self, s: &CellStmt, me: usize) {
        use SymbolKind as K;
        match s {
            CellStmt::Param { name, span, .. } => self.add(name, K::Param, *span, me),
            CellStmt::Input { names, span } => {
                names.iter().for_each(|n| self.add(n, K::Input, *span, me))
            }
            CellStmt::State { name, span, .. } => self.add(name, K::State, *span, me),
            CellStmt::Let { name, span, .. } => self.add(name, K::Let, *span, me),
            CellStmt::Der { .. } | CellStmt::Force { .. } => {}
        }
    }

    fn system_stmt_defs(&mut self, s: &SystemStmt, me: usize) {
        use SymbolKind as K;
        match s {
            SystemStmt::Param(p) => self.add(&p.name, K::Param, p.span, me),
            SystemStmt::Node { names, span, .. } => {
                names.iter().for_each(|n| self.add(n, K::Node, *span, me))
            }
            SystemStmt::Element { name, span, .. } => self.add(name, K::Element, *span, me),
            SystemStmt::Output { name, span, .. } => self.add(name, K::Output, *span, me),
            SystemStmt::Coord { name, span, .. } => self.add(name, K::Coord, *span, me),
            SystemStmt::Link(l) => self.add(&l.name, K::Link, l.span, me),
            SystemStmt::Point { name, span, .. } => self.add(name, K::Point, *span, me),
            SystemStmt::Path { name, span, .. } => self.add(name, K::Path, *span, me),
            SystemStmt::Setting { .. } => {}
        }
    }

    /// The item-level definition named `name` (a cell type, an array or a system).
    pub fn item(&self, name: &str) -> Option<usize> {
        self.defs
            .iter()
            .position(|d| d.parent.is_none() && d.kind != SymbolKind::Import && d.name == name)
    }

    /// The definition named `name` inside `scope` (of one of `kinds`, or any when empty).
    pub fn local(&self, scope: usize, name: &str, kinds: &[SymbolKind]) -> Option<usize> {
        self.children(scope)
            .find(|(_, d)| d.name == name && (kinds.is_empty() || kinds.contains(&d.kind)))
            .map(|(i, _)| i)
    }

    fn use_of(&mut self, span: Span, def: Option<usize>) {
        if let Some(def) = def {
            self.uses.push(Use { span, def });
        }
    }

    /// Uses in an expression: its variables in `scope` (a variable that is no local name may
    /// be no definition at all: `xL`, `t`, `pi`).
    fn expr(&mut self, e: &Expr, scope: usize) {
        match &e.kind {
            ExprKind::Var(name) => {
                let d = self.local(scope, name, &[]);
                self.use_of(e.span, d);
            }
            ExprKind::Num(_) => {}
            ExprKind::Neg(a) => self.expr(a, scope),
            ExprKind::Bin(_, a, b) | ExprKind::Cmp(_, a, b) => {
                self.expr(a, scope);
                self.expr(b, scope);
            }
            ExprKind::Call(_, args) => args.iter().for_each(|a| self.expr(a, scope)),
        }
    }

    fn cell_ref(&mut self, r: &CellRef, scope: usize) {
        let target = self.item(&r.cell.name);
        self.use_of(r.cell.span, target);
        for (name, value) in &r.params {
            let d = target.and_then(|t| self.local(t, &name.name, &[SymbolKind::Param]));
            self.use_of(name.span, d);
            self.expr(value, scope);
        }
    }

    fn item_uses(&mut self, item: &Item) {
        let Some(me) = self.item_index(item) else {
            return;
        };
        match item {
            Item::Cell(c) => c.stmts.iter().for_each(|s| self.cell_stmt_uses(s, me)),
            Item::Array(a) => a.stmts.iter().for_each(|s| self.array_stmt_uses(s, me)),
            Item::System(s) => s.stmts.iter().for_each(|s| self.system_stmt_uses(s, me)),
            Item::CellAlias { system, .. } => {
                let d = self.item(&system.name);
                self.use_of(system.span, d);
            }
            Item::CellPreset { base, inputs, .. } => {
                self.cell_ref(base, me);
                let target = self.item(&base.cell.name);
                for i in inputs {
                    let d = target.and_then(|t| self.local(t, &i.name, &[SymbolKind::Param]));
                    self.use_of(i.span, d);
                }
            }
        }
    }

    fn item_index(&self, item: &Item) -> Option<usize> {
        let span = item.name().span;
        self.defs
            .iter()
            .position(|d| d.parent.is_none() && d.span == span)
    }

    fn cell_stmt_uses(&mut self, s: &CellStmt, me: usize) {
        match s {
            CellStmt::Param { value, .. }
            | CellStmt::Let { value, .. }
            | CellStmt::Force { value, .. } => self.expr(value, me),
            CellStmt::State { init, .. } => init.iter().for_each(|e| self.expr(e, me)),
            CellStmt::Der { state, value, .. } => {
                let d = self.local(me, &state.name, &[SymbolKind::State]);
                self.use_of(state.span, d);
                self.expr(value, me);
            }
            CellStmt::Input { .. } => {}
        }
    }

    fn array_stmt_uses(&mut self, s: &ArrayStmt, me: usize) {
        match s {
            ArrayStmt::Param(p) => self.expr(&p.value, me),
            ArrayStmt::DefaultCell(r, _) | ArrayStmt::CellOverride(_, r, _) => self.cell_ref(r, me),
            ArrayStmt::DefaultMass(e, _) | ArrayStmt::MassOverride(_, e, _) => self.expr(e, me),
            ArrayStmt::Group(g) => g.gain.iter().for_each(|e| self.expr(e, me)),
            ArrayStmt::Fingerprint(..) | ArrayStmt::Connect { .. } => {}
        }
    }

    fn system_stmt_uses(&mut self, s: &SystemStmt, me: usize) {
        use SymbolKind as K;
        let name_use = |ix: &mut Index, id: &Ident, kinds: &[K]| {
            let d = ix.local(me, &id.name, kinds);
            ix.use_of(id.span, d);
        };
        match s {
            SystemStmt::Param(p) => self.expr(&p.value, me),
            SystemStmt::Node {
                kind: Some(NodeKindAst::Mass(e)),
                ..
            } => self.expr(e, me),
            SystemStmt::Node { .. } => {}
            SystemStmt::Element { target, place, .. } => {
                self.cell_ref(target, me);
                match place {
                    Placement::Between(a, b) => {
                        name_use(self, a, &[K::Node]);
                        name_use(self, b, &[K::Node]);
                    }
                    Placement::Along { of, reference } => {
                        name_use(self, of, &[K::Coord, K::Path]);
                        reference.iter().for_each(|e| self.expr(e, me));
                    }
                }
            }
            SystemStmt::Output { value, .. } => match value {
                OutputValue::Field { of, .. } => name_use(self, of, &[K::Node, K::Element]),
                OutputValue::Expr(e) => self.expr(e, me),
            },
            SystemStmt::Coord {
                init, rate, limits, ..
            } => {
                self.expr(init, me);
                rate.iter().for_each(|e| self.expr(e, me));
                if let Some((lo, hi, _)) = limits {
                    self.expr(lo, me);
                    self.expr(hi, me);
                }
            }
            SystemStmt::Link(l) => {
                name_use(self, &l.coord, &[K::Coord]);
                if let Some(p) = &l.parent {
                    name_use(self, p, &[K::Link]);
                }
                for v in l.at.iter().chain(l.axis.iter().map(|a| &a.0)) {
                    self.expr(&v.x, me);
                    self.expr(&v.z, me);
                }
                l.props.iter().for_each(|(_, e)| self.expr(e, me));
            }
            SystemStmt::Point { link, at, .. } => {
                name_use(self, link, &[K::Link]);
                self.expr(&at.x, me);
                self.expr(&at.z, me);
            }
            SystemStmt::Path { points, .. } => {
                for (p, wraps) in points {
                    name_use(self, p, &[K::Point]);
                    if let Some(w) = wraps {
                        name_use(self, w, &[K::Link]);
                    }
                }
            }
            SystemStmt::Setting { value, .. } => self.expr(value, me),
        }
    }
}
