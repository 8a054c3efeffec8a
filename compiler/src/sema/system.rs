//! Checking a `system` (nodes, elements, outputs; thesis ch. 4; its mechanism in
//! `mechanism`) and a macro-cell (`cell Stage = system Inner;`, thesis §4.4), which turns a
//! two-port system into a cell type.

mod mechanism;

use cellarray_kernel::UnionFind;
use std::collections::HashMap;

use super::array::mass_value;
use super::params::Scope;
use super::suggest;
use crate::ast::{self, NodeKindAst, OutputValue, Placement, SystemStmt};
use crate::diagnostics::{agree, plural, Diagnostic, Span};
use crate::ir::{self, Element, ElementKind, End, Named, NodeKind, OutputKind};

/// The world in a system with a mechanism: the parent of a first link, the frame of a fixed
/// point, and the hidden node the elements placed `along` something pull against.
const GROUND: &str = "ground";

/// A checked system, its expanded size (cells and masses) and its warnings.
pub(crate) fn check_system(
    model: &ir::Module,
    sizes: &super::size::Sizes,
    broken: &[String],
    s: &ast::SystemDef,
) -> Result<(ir::System, u64, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut ck = Checker {
        model,
        sizes,
        broken,
        s,
        sname: &s.name.name,
        names: HashMap::new(),
        kinds: HashMap::new(),
        has_mechanism: s.stmts.iter().any(mechanism::is_mechanism),
        placed_along: Vec::new(),
        parts: mechanism::Parts::default(),
        errs: Vec::new(),
        warnings: Vec::new(),
    };
    let decls: Vec<&ast::ModelParam> = s
        .stmts
        .iter()
        .filter_map(|st| match st {
            SystemStmt::Param(p) => Some(p),
            _ => None,
        })
        .collect();
    let (scope, tunables) = Scope::declare(format!("system `{}`", ck.sname), &decls, &mut ck.errs);
    let (mut nodes, mass_tunable, coords) = ck.nodes(&scope);
    let mut mech = ck.mechanism(&scope, coords);
    let declared = nodes.len();
    let Some(elements) = ck.elements(&scope, &mut nodes, &mech) else {
        return Err(ck.errs);
    };
    ck.energies(&scope, &mut mech);
    ck.network(&nodes, &elements.elements);
    let (outputs, mech_outputs) = ck.outputs(&scope, &nodes[..declared], &elements.elements);
    ck.touched(&mech, &nodes, &elements.elements);
    if !ck.errs.is_empty() {
        return Err(ck.errs);
    }
    // positions of the free nodes and coordinates in node order, then their velocities
    // (a coordinate's are `q.q` and `q.rate`: never the name of an output, which has no dot)
    let moving: Vec<&Named<NodeKind>> = nodes
        .iter()
        .filter(|n| matches!(n.value, NodeKind::Mass(_) | NodeKind::Coord(_)))
        .collect();
    let mut states: Vec<String> = moving
        .iter()
        .map(|n| match n.value {
            NodeKind::Coord(_) => format!("{}.q", n.name),
            _ => format!("{}.x", n.name),
        })
        .collect();
    states.extend(moving.iter().map(|n| match n.value {
        NodeKind::Coord(_) => format!("{}.rate", n.name),
        _ => format!("{}.v", n.name),
    }));
    states.extend(elements.states);
    let size = elements.size;
    Ok((
        ir::System {
            name: ck.sname.clone(),
            span: s.name.span,
            nodes,
            elements: elements.elements,
            outputs,
            controls: elements.controls,
            states,
            params: tunables,
            mass_tunable,
            mechanism: std::mem::take(&mut mech.ir),
            mech_outputs,
        },
        size,
        ck.warnings,
    ))
}

/// The nodes of a system, the nodes whose mass is tunable (`(node index, expression)`), and
/// the coordinates.
type Nodes = (
    Vec<Named<NodeKind>>,
    Vec<(usize, ir::Expr)>,
    Vec<Named<ir::Coord>>,
);

/// The elements of a system with the names of the controls and states they bring, and the
/// system's expanded size.
#[derive(Default)]
struct Elements {
    elements: Vec<Element>,
    controls: Vec<String>,
    states: Vec<String>,
    size: u64,
}

/// The checks of one system, one method per part, collecting errors in order.
struct Checker<'a> {
    model: &'a ir::Module,
    /// The expanded size of the arrays and systems checked so far, and the limit.
    sizes: &'a super::size::Sizes,
    /// Cells and arrays that exist but failed their own checks.
    broken: &'a [String],
    s: &'a ast::SystemDef,
    sname: &'a String,
    /// Names of nodes, elements, coordinates, links, points and paths: they share one
    /// namespace (outputs say `name.field`).
    names: HashMap<String, Span>,
    /// What each name declares.
    kinds: HashMap<String, What>,
    /// Whether the system has mechanism statements (then `ground` is the world).
    has_mechanism: bool,
    /// The elements placed `along` a coordinate or a path.
    placed_along: Vec<String>,
    /// The links, points and paths whose names were accepted, in statement order.
    parts: mechanism::Parts<'a>,
    errs: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
}

/// What a name of a system declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum What {
    Node,
    Element,
    Coord(usize),
    Link(usize),
    Point(usize),
    Path(usize),
}

impl What {
    fn word(self) -> &'static str {
        match self {
            What::Node => "node",
            What::Element => "element",
            What::Coord(_) => "coordinate",
            What::Link(_) => "link",
            What::Point(_) => "point",
            What::Path(_) => "path",
        }
    }

    /// The word with its article: "a node", "an element".
    fn a(self) -> String {
        match self {
            What::Element => "an element".to_string(),
            w => format!("a {}", w.word()),
        }
    }
}

impl<'a> Checker<'a> {
    /// Whether `id` is declared a second time or takes a reserved name (reported); else it
    /// is declared now, as a `what`.
    fn declare(&mut self, id: &ast::Ident, what: What) -> bool {
        if self.dup(id) {
            return true;
        }
        self.kinds.insert(id.name.clone(), what);
        false
    }

    /// Whether `id` is declared a second time or takes a reserved name (reported); else it
    /// is declared now.
    fn dup(&mut self, id: &ast::Ident) -> bool {
        let sname = self.sname;
        if self.has_mechanism && id.name == GROUND {
            self.errs.push(
                Diagnostic::error("E0101", format!("`{GROUND}` is a reserved name"))
                    .at(id.span, "cannot be declared")
                    .note(format!("in a system with a mechanism, `{GROUND}` is the world: links and points are `on {GROUND}`, and elements placed `along` something pull against it"))
                    .help("choose another name"),
            );
            return true;
        }
        if let Some(first) = self.names.get(id.name.as_str()) {
            self.errs.push(
                Diagnostic::error(
                    "E0102",
                    format!("`{}` is declared twice in system `{sname}`", id.name),
                )
                .at(id.span, "second declaration")
                .also(*first, "first declared here")
                .help("nodes, elements, coordinates, links, points and paths of a system share one namespace"),
            );
            true
        } else {
            self.names.insert(id.name.clone(), id.span);
            false
        }
    }

    /// The nodes and their kinds (a coordinate is a node too, in statement order), the
    /// nodes whose mass is tunable, and the coordinates.
    fn nodes(&mut self, scope: &Scope) -> Nodes {
        let sname = self.sname;
        let mut mass_tunable = Vec::new();
        let mut nodes: Vec<Named<NodeKind>> = Vec::new();
        let mut coords: Vec<Named<ir::Coord>> = Vec::new();
        let stmts = &self.s.stmts;
        for st in stmts {
            if self.declare_part(st) {
                continue;
            }
            if let SystemStmt::Coord { .. } = st {
                if let Some(c) = self.coord(scope, st, coords.len()) {
                    nodes.push(Named {
                        name: c.name.clone(),
                        span: c.span,
                        value: NodeKind::Coord(coords.len()),
                    });
                    coords.push(c);
                }
                continue;
            }
            let SystemStmt::Node {
                names: ns,
                kind,
                span,
            } = st
            else {
                continue;
            };
            let k = match kind {
                None => {
                    self.errs.push(
                        Diagnostic::error("E0230", format!("node{} {} of system `{sname}` ha{} no kind", plural(ns.len()), ns.iter().map(|n| format!("`{}`", n.name)).collect::<Vec<_>>().join(", "), agree(ns.len(), "s", "ve")))
                            .at(*span, "a free node without a mass")
                            .help("write `fixed`, `input`, `port` or `mass <kg>` before the `;`")
                            .note("massless junctions are future work: give a free node a small positive mass"),
                    );
                    None
                }
                Some(NodeKindAst::Fixed) => Some(NodeKind::Fixed),
                Some(NodeKindAst::Input) => Some(NodeKind::Input),
                Some(NodeKindAst::Port) => Some(NodeKind::Port),
                Some(NodeKindAst::Mass(e)) => mass_value(scope, e, &mut self.errs).map(|v| {
                    if let Some(t) = v.tunable {
                        mass_tunable.extend((0..ns.len()).map(|k| (nodes.len() + k, t.clone())));
                    }
                    NodeKind::Mass(v.value)
                }),
            };
            for n in ns {
                if !self.declare(n, What::Node) {
                    nodes.push(Named {
                        name: n.name.clone(),
                        span: n.span,
                        value: k.unwrap_or(NodeKind::Fixed),
                    });
                }
            }
        }
        (nodes, mass_tunable, coords)
    }

    /// The index of node `id`, or `None` (reported).
    fn node_index(&mut self, nodes: &[Named<NodeKind>], id: &ast::Ident) -> Option<ir::NodeId> {
        match self.kinds.get(id.name.as_str()) {
            Some(What::Node) => {
                if let Some(i) = nodes.iter().position(|n| n.name == id.name) {
                    return Some(ir::NodeId(i));
                }
            }
            Some(&w) => {
                let help = match w {
                    What::Coord(_) => format!(
                        "place an element on a coordinate with `element … along {}`",
                        id.name
                    ),
                    What::Path(_) => format!(
                        "place an element on a path with `element … along {} [ref LENGTH]`",
                        id.name
                    ),
                    _ => "`between` takes two nodes".to_string(),
                };
                self.errs.push(
                    Diagnostic::error("E0251", format!("`{}` is {}, not a node", id.name, w.a()))
                        .at(id.span, "not a node")
                        .help(help),
                );
                return None;
            }
            // a node whose declaration was refused (reported there)
            None if self.names.contains_key(id.name.as_str()) => return None,
            None => {}
        }
        let mut d = Diagnostic::error(
            "E0231",
            format!("unknown node `{}` in system `{}`", id.name, self.sname),
        )
        .at(id.span, "no node of this name");
        d = match suggest(&id.name, nodes.iter().map(|n| n.name.as_str())) {
            Some(x) => d.help(format!("did you mean `{x}`?")),
            None => d.help(format!("declare it, e.g. `node {} mass 0.1;`", id.name)),
        };
        self.errs.push(d);
        None
    }

    /// Every `element`; `None` when one uses a broken cell or array (already reported: the
    /// checks of the whole network would only cascade). An element placed `along` a
    /// coordinate or a path sits between a hidden `ground` node and the coordinate's node or
    /// a hidden node of the path (one per path and reference length), appended to `nodes`
    /// in that order (the ground first, then the paths' nodes in order of first use).
    fn elements(
        &mut self,
        scope: &Scope,
        nodes: &mut Vec<Named<NodeKind>>,
        mech: &mechanism::Mech,
    ) -> Option<Elements> {
        let mut out = Elements::default();
        let mut uses_broken = false;
        // a port is the node of the array or system the macro-cell sits in
        let own = nodes.iter().filter(|n| n.value != NodeKind::Port).count();
        let mut tally = super::size::Tally::new(self.sizes, own as u64);
        let what = format!("system `{}`", self.sname);
        for st in &self.s.stmts {
            let SystemStmt::Element {
                name,
                target,
                place,
                span,
            } = st
            else {
                continue;
            };
            let duplicate = self.declare(name, What::Element);
            let (l, r) = match place {
                Placement::Between(left, right) => {
                    let l = self.node_index(nodes, left);
                    let r = self.node_index(nodes, right);
                    if let (Some(a), Some(b)) = (l, r) {
                        if a == b {
                            self.errs.push(
                                Diagnostic::error(
                                    "E0232",
                                    format!(
                                        "element `{}` joins node `{}` to itself",
                                        name.name, left.name
                                    ),
                                )
                                .at(right.span, "same node at both ends")
                                .help("an element sits between two different nodes"),
                            );
                        }
                    }
                    (l, r)
                }
                Placement::Along { of, reference } => {
                    // the hidden ground comes before the hidden nodes of the paths
                    let l = self.ground_node(nodes);
                    let r = self.along(scope, nodes, mech, name, of, reference.as_ref());
                    (Some(l), r)
                }
            };
            let tname = &target.cell.name;
            // refused before the controls and states of a huge expansion are listed
            if let Err(d) = tally.add(1, self.element_size(tname), target.span, &what, tname) {
                self.errs.push(d);
                return None;
            }
            let kind = if let Some(ti) = self.model.cells.iter().position(|c| &c.name == tname) {
                self.cell_element(scope, name, target, ti, &mut out)
            } else if let Some(ai) = self.model.array_id(tname) {
                self.array_element(name, target, ai, &mut out)
            } else {
                if self.broken.contains(tname) {
                    uses_broken = true;
                } else {
                    self.unknown_target(target);
                }
                None
            };
            if let (Some(kind), Some(l), Some(r), false) = (kind, l, r, duplicate) {
                out.elements.push(Element {
                    name: name.name.clone(),
                    span: *span,
                    kind,
                    left: l,
                    right: r,
                });
            }
        }
        out.size = tally.total();
        (!uses_broken).then_some(out)
    }

    /// The expanded size of one element of type `tname` (a cell, a macro-cell or an array;
    /// 0 for an unknown name, which is reported on its own).
    fn element_size(&self, tname: &str) -> u64 {
        if let Some(ct) = self.model.cell(tname) {
            self.sizes.cell(ct)
        } else if let Some(ai) = self.model.array_id(tname) {
            self.sizes.array(ai)
        } else {
            0
        }
    }

    /// An element of cell type `ti` with the param settings of `target`.
    fn cell_element(
        &mut self,
        scope: &Scope,
        name: &ast::Ident,
        target: &ast::CellRef,
        ti: usize,
        out: &mut Elements,
    ) -> Option<ElementKind> {
        let errs = &mut self.errs;
        let ct = &self.model.cells[ti];
        let mut ov = Vec::new();
        for (p, e) in &target.params {
            match ct.params.iter().position(|q| q.name == p.name) {
                Some(pi) => {
                    let what = format!("the value of `{}`", p.name);
                    if let Ok(v) = scope.value(e, &what, true, errs) {
                        ov.push((pi, v, p.span.to(e.span)));
                    }
                }
                None => errs.push(super::unknown_param(ct, p)),
            }
        }
        let values: Vec<(usize, f64)> = ov.iter().map(|s| (s.0, s.1.value)).collect();
        let params = ct.eval_params(&values);
        if let Some((p, v)) = ct.params.iter().zip(&params).find(|(_, v)| !v.is_finite()) {
            errs.push(
                Diagnostic::error(
                    "E0118",
                    format!(
                        "param `{}` of element `{}` evaluates to {v}",
                        p.name, name.name
                    ),
                )
                .at(target.span, "with these settings"),
            );
        }
        let variant = super::params::variant(ir::CellTypeId(ti), ct, &ov, errs);
        if let Some(v) = &variant {
            let what = format!("element `{}`", name.name);
            errs.extend(super::can_start::check(ct, v, target.span, &what));
        }
        out.controls.extend(
            ct.inputs
                .iter()
                .map(|i| format!("{}.{}", name.name, i.name)),
        );
        out.states.extend(
            ct.states
                .iter()
                .map(|st| format!("{}.{}", name.name, st.name)),
        );
        variant.map(ElementKind::Cell)
    }

    /// An element that is array `ai` (which takes no param settings).
    fn array_element(
        &mut self,
        name: &ast::Ident,
        target: &ast::CellRef,
        ai: ir::ArrayId,
        out: &mut Elements,
    ) -> Option<ElementKind> {
        let (model, tname) = (self.model, &target.cell.name);
        if let Some((p, _)) = target.params.first() {
            self.errs.push(
                Diagnostic::error(
                    "E0235",
                    format!("`{tname}` is an array: it has no params to set"),
                )
                .at(p.span, "not a cell param")
                .help("set cell params inside the array, e.g. `cell = DampedHill(kse = 400);`"),
            );
        }
        let a = &model.arrays[ai];
        out.controls.extend(
            a.controls
                .iter()
                .map(|c| format!("{}.{}", name.name, c.name)),
        );
        out.states.extend(
            a.state_names(&model.cells)
                .into_iter()
                .map(|n| format!("{}.{n}", name.name)),
        );
        Some(ElementKind::Array(ai))
    }

    /// E0204: an element of a type that is neither a cell nor an array.
    fn unknown_target(&mut self, target: &ast::CellRef) {
        let (model, tname) = (self.model, &target.cell.name);
        let mut d = Diagnostic::error("E0204", format!("unknown cell or array `{tname}`"))
            .at(target.cell.span, "no cell or array of this name");
        let cands = model
            .cells
            .iter()
            .map(|c| c.name.as_str())
            .chain(model.arrays.iter().map(|a| a.name.as_str()));
        d = match suggest(tname, cands) {
            Some(x) => d.help(format!("did you mean `{x}`?")),
            None if model.systems.iter().any(|s| &s.name == tname) => {
                d.help(format!("`{tname}` is a system: make it a cell with `cell {tname}Cell = system {tname};`"))
            }
            None => d.help("elements are cells, macro-cells, arrays or the built-in `Spring(k = …)` and `Damper(b = …)`"),
        };
        self.errs.push(d);
    }

    /// Every node is used; every free node is held by something prescribed (checked only
    /// when nothing else is wrong).
    fn network(&mut self, nodes: &[Named<NodeKind>], elements: &[Element]) {
        let sname = self.sname;
        let mut used = vec![false; nodes.len()];
        let mut sets = UnionFind::new(nodes.len());
        for e in elements {
            used[e.left.index()] = true;
            used[e.right.index()] = true;
            sets.union(e.left.index(), e.right.index());
        }
        if !self.errs.is_empty() {
            return;
        }
        for (i, n) in nodes.iter().enumerate() {
            // a coordinate needs no element (a joint or an energy may move it: `touched`)
            if !used[i] && !matches!(n.value, NodeKind::Coord(_)) {
                self.errs.push(
                    Diagnostic::error(
                        "E0233",
                        format!("node `{}` of system `{sname}` has no element", n.name),
                    )
                    .at(n.span, "nothing is attached here")
                    .help("attach an element to it with `element … between …`, or remove it"),
                );
            }
        }
        let mut held = vec![false; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            if !matches!(n.value, NodeKind::Mass(_)) {
                let r = sets.find(i);
                held[r] = true;
            }
        }
        let mut reported = vec![false; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            let r = sets.find(i);
            if used[i] && !held[r] && !reported[r] {
                reported[r] = true;
                let group: Vec<String> = (0..nodes.len())
                    .filter(|&j| sets.find(j) == r)
                    .map(|j| format!("`{}`", nodes[j].name))
                    .collect();
                self.errs.push(
                    Diagnostic::error("E0234", format!("nothing holds node{} {} of system `{sname}`", plural(group.len()), group.join(", ")))
                        .at(n.span, "free, and connected to no fixed, input or port node")
                        .help("attach an element (a spring, say) to a `fixed` node; a floating body has no static equilibrium"),
                );
            }
        }
    }

    /// Every `output NAME = node.field`, `element.field` or expression of the mechanism;
    /// `nodes` are the declared ones (not the hidden nodes of `along`). Also returns the
    /// expressions of the [`OutputKind::Mech`] outputs.
    fn outputs(
        &mut self,
        scope: &Scope,
        nodes: &[Named<NodeKind>],
        elements: &[Element],
    ) -> (Vec<Named<OutputKind>>, Vec<ir::MExpr>) {
        let mut outputs: Vec<Named<OutputKind>> = Vec::new();
        let mut exprs = Vec::new();
        let mut out_names: HashMap<&str, Span> = HashMap::new();
        for st in &self.s.stmts {
            let SystemStmt::Output { name, value, .. } = st else {
                continue;
            };
            if let Some(first) = out_names.get(name.name.as_str()) {
                self.errs.push(
                    Diagnostic::error("E0102", format!("output `{}` is declared twice", name.name))
                        .at(name.span, "second output of this name")
                        .also(*first, "first declared here"),
                );
                continue;
            }
            out_names.insert(&name.name, name.span);
            let kind = match value {
                OutputValue::Field { of, field } => self.output_kind(nodes, elements, of, field),
                OutputValue::Expr(e) => {
                    self.output_expr(scope, elements, &name.name, e, &mut exprs)
                }
            };
            if let Some(k) = kind {
                outputs.push(Named {
                    name: name.name.clone(),
                    span: name.span,
                    value: k,
                });
            }
        }
        (outputs, exprs)
    }

    /// What `of.field` reads, or `None` (reported).
    fn output_kind(
        &mut self,
        nodes: &[Named<NodeKind>],
        elements: &[Element],
        of: &ast::Ident,
        field: &ast::Ident,
    ) -> Option<OutputKind> {
        if let Some(ni) = nodes.iter().position(|n| n.name == of.name).map(ir::NodeId) {
            if let NodeKind::Coord(_) = nodes[ni.index()].value {
                self.errs.push(
                    Diagnostic::error(
                        "E0236",
                        format!("a coordinate has no `{}`", field.name),
                    )
                    .at(of.span, "a coordinate")
                    .help(format!(
                        "write the coordinate itself, `output {0} = {0};`, or its rate, `rate({0})`",
                        of.name
                    )),
                );
                return None;
            }
            match field.name.as_str() {
                "x" => Some(OutputKind::NodeX(ni)),
                "v" => Some(OutputKind::NodeV(ni)),
                "force" => Some(OutputKind::NodeForce(ni)),
                _ => {
                    self.errs.push(
                        Diagnostic::error("E0236", format!("a node has no `{}`", field.name))
                            .at(field.span, "unknown node field")
                            .help(format!(
                                "use `{0}.x` (position), `{0}.v` (velocity) or `{0}.force` (what all its elements exert on it)",
                                of.name
                            )),
                    );
                    None
                }
            }
        } else if let Some(ei) = elements
            .iter()
            .position(|e| e.name == of.name)
            .map(ir::ElementId)
        {
            match field.name.as_str() {
                "force" | "force_left" => Some(OutputKind::Force(ei, End::Left)),
                "force_right" => Some(OutputKind::Force(ei, End::Right)),
                _ => {
                    self.errs.push(
                        Diagnostic::error("E0236", format!("an element has no `{}`", field.name))
                            .at(field.span, "unknown element field")
                            .help(format!("use `{0}.force_left`, `{0}.force_right` or `{0}.force` (= force_left, the tension)", of.name)),
                    );
                    None
                }
            }
        } else {
            if let Some(w) = self.kinds.get(of.name.as_str()) {
                self.errs.push(
                    Diagnostic::error(
                        "E0251",
                        format!("`{}` is {}: it has no fields", of.name, w.a()),
                    )
                    .at(of.span, "not a node or an element")
                    .help("outputs of the mechanism are expressions: `x(P)`, `z(P)`, `vx(P)`, `vz(P)` of a point, `length(PATH)`, `arm(PATH, COORD)`, a coordinate or `rate(COORD)`"),
                );
            } else if !self.names.contains_key(of.name.as_str()) {
                let mut d = Diagnostic::error(
                    "E0231",
                    format!(
                        "unknown node or element `{}` in system `{}`",
                        of.name, self.sname
                    ),
                )
                .at(of.span, "not declared in this system");
                if let Some(x) = suggest(&of.name, self.names.keys().map(String::as_str)) {
                    d = d.help(format!("did you mean `{x}`?"));
                }
                self.errs.push(d);
            }
            None
        }
    }
}

/// `cell Stage = system Inner;`: a cell type standing for a system with two ports.
pub(crate) fn macro_cell(
    model: &ir::Module,
    broken: &[String],
    name: &ast::Ident,
    system: &ast::Ident,
) -> Result<ir::CellType, Vec<Diagnostic>> {
    let Some(si) = model.system_id(&system.name) else {
        if broken.contains(&system.name) {
            return Err(vec![]);
        }
        let mut d = Diagnostic::error("E0237", format!("unknown system `{}`", system.name))
            .at(system.span, "no system of this name");
        if let Some(x) = suggest(&system.name, model.systems.iter().map(|s| s.name.as_str())) {
            d = d.help(format!("did you mean `{x}`?"));
        }
        return Err(vec![d]);
    };
    let s = &model.systems[si];
    if let Some(at) = mechanism::first_part(&s.mechanism) {
        return Err(vec![Diagnostic::error("E0261", format!("system `{}` has a mechanism: it cannot be a macro-cell", s.name))
            .at(system.span, "used as a cell here")
            .also(at, "part of its mechanism")
            .note("macro-cells are 1-D: their states and forces act between two ports; coordinates, links, points, paths and energies in a macro-cell are not supported")
            .help(format!("simulate `{}` as a model of its own, or move the 1-D part that is the cell into a system without a mechanism", s.name))]);
    }
    let ports: Vec<&Named<NodeKind>> = s
        .nodes
        .iter()
        .filter(|n| n.value == NodeKind::Port)
        .collect();
    if ports.len() != 2 {
        return Err(vec![Diagnostic::error("E0238", format!("system `{}` has {} port node{}; a macro-cell needs exactly two", s.name, ports.len(), plural(ports.len())))
            .at(system.span, "used as a cell here")
            .also(s.span, "defined here")
            .help("declare its two ends as `node left port; node right port;` (the first port is the cell's left end)")]);
    }
    if let Some(n) = s.nodes.iter().find(|n| n.value == NodeKind::Input) {
        return Err(vec![Diagnostic::error("E0238", format!("system `{}` has an `input` node; a macro-cell's only prescribed nodes are its two ports", s.name))
            .at(system.span, "used as a cell here")
            .also(n.span, "input node")
            .help("make the node `fixed`, give it a mass, or make it a port")]);
    }
    Ok(ir::CellType {
        name: name.name.clone(),
        span: name.span,
        params: vec![],
        steady: vec![],
        inputs: s
            .controls
            .iter()
            .map(|c| Named {
                name: c.clone(),
                span: name.span,
                value: (),
            })
            .collect(),
        states: s
            .states
            .iter()
            .map(|c| Named {
                name: c.clone(),
                span: name.span,
                value: ir::Expr::Const(0.0),
            })
            .collect(),
        lets: vec![],
        forces: ir::Forces::Tension(ir::Expr::Const(0.0)),
        der: vec![],
        system: Some(si),
        eq_spans: Default::default(),
    })
}
