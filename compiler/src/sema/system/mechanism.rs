//! The mechanism of a system: generalized coordinates (`coord`), a planar serial linkage
//! (`link`), points fixed in links (`point`), paths through points (`path`), gravity and
//! energies (`gravity`, `kinetic`, `potential`), the elements placed `along` a coordinate
//! or a path, and the outputs written as expressions of the mechanism.
//!
//! Everything that shapes the mechanism is a constant over the system's plain params;
//! energies and output expressions are lowered with params folded and the mechanism's
//! values as [`Var::Mech`]. The geometry (frames, kinematics, path lengths) is the stamping's.

use super::{Checker, What, GROUND};
use crate::ast::{self, ExprKind, JointKind, MechSetting, SystemStmt};
use crate::diagnostics::{number, Diagnostic, Span};
use crate::ir::{self, Element, Expr, MVar, Named, NodeKind, OutputKind, Var};
use crate::sema::cell::{lower, Names};
use crate::sema::params::Scope;
use crate::sema::suggest;

/// The mechanism being checked.
#[derive(Default)]
pub(super) struct Mech {
    pub ir: ir::Mechanism,
}

/// The links, points and paths of a system whose names were accepted, in statement order
/// (their index is their position here).
#[derive(Default)]
pub(super) struct Parts<'a> {
    links: Vec<&'a ast::LinkDef>,
    points: Vec<&'a SystemStmt>,
    paths: Vec<&'a SystemStmt>,
}

/// Whether a statement belongs to a mechanism (then `ground` is reserved as the world).
pub(super) fn is_mechanism(st: &SystemStmt) -> bool {
    match st {
        SystemStmt::Coord { .. }
        | SystemStmt::Link(_)
        | SystemStmt::Point { .. }
        | SystemStmt::Path { .. }
        | SystemStmt::Setting { .. } => true,
        SystemStmt::Element { place, .. } => matches!(place, ast::Placement::Along { .. }),
        SystemStmt::Param(_) | SystemStmt::Node { .. } | SystemStmt::Output { .. } => false,
    }
}

/// Where the first part of a checked mechanism was declared, if it has one.
pub(super) fn first_part(m: &ir::Mechanism) -> Option<Span> {
    let spans = m.coords.iter().map(|c| c.span);
    let spans = spans.chain(m.links.iter().map(|l| l.span));
    let spans = spans.chain(m.points.iter().map(|p| p.span));
    let spans = spans.chain(m.paths.iter().map(|p| p.span));
    let spans = spans.chain(m.kinetic.iter().chain(&m.potential).map(|e| e.span));
    spans.min_by_key(|s| s.lo)
}

/// The names a cell equation reads and a mechanism cannot.
const CELL_ONLY: [&str; 5] = ["xL", "xR", "vL", "vR", "t"];

/// The link properties and their defaults.
const PROPS: [(&str, f64); 5] = [
    ("length", 0.0),
    ("com", 0.0),
    ("mass", 0.0),
    ("inertia", 0.0),
    ("gravity", 1.0),
];

/// A name looked up as one kind of thing: its index, or why not (`None`: already reported,
/// as a declaration that was refused).
fn find(
    kinds: &std::collections::HashMap<String, What>,
    names: &std::collections::HashMap<String, Span>,
    sname: &str,
    id: &str,
    span: Span,
    want: Want,
) -> Result<What, Option<Diagnostic>> {
    let want_word = want.word();
    match kinds.get(id) {
        Some(&w) if want.accepts(w) => Ok(w),
        Some(&w) => Err(Some(
            Diagnostic::error("E0251", format!("`{id}` is {}, not a {want_word}", w.a()))
                .at(span, format!("a {want_word} is needed here"))
                .help(want.help()),
        )),
        None if names.contains_key(id) => Err(None),
        None => {
            let mut d = Diagnostic::error(
                "E0250",
                format!("unknown {want_word} `{id}` in system `{sname}`"),
            )
            .at(span, format!("no {want_word} of this name"));
            let cands = kinds
                .iter()
                .filter(|(_, &w)| want.accepts(w))
                .map(|(n, _)| n.as_str());
            d = match suggest(id, cands) {
                Some(x) => d.help(format!("did you mean `{x}`?")),
                None => d.help(want.declare(id)),
            };
            Err(Some(d))
        }
    }
}

/// The kind of name a place in the mechanism needs.
#[derive(Clone, Copy, PartialEq)]
enum Want {
    Coord,
    Link,
    Point,
    Path,
    /// A coordinate or a path (`along`).
    Along,
}

impl Want {
    fn word(self) -> &'static str {
        match self {
            Want::Coord => "coordinate",
            Want::Link => "link",
            Want::Point => "point",
            Want::Path => "path",
            Want::Along => "coordinate or path",
        }
    }
    /// Whether `w` is this kind of name.
    fn accepts(self, w: What) -> bool {
        matches!(
            (self, w),
            (Want::Coord | Want::Along, What::Coord(_))
                | (Want::Link, What::Link(_))
                | (Want::Point, What::Point(_))
                | (Want::Path | Want::Along, What::Path(_))
        )
    }
    fn help(self) -> &'static str {
        match self {
            Want::Coord => "declare a coordinate with `coord NAME = INITIAL;`",
            Want::Link => {
                "links are declared with `link NAME revolute COORD { … }`; the world is `ground`"
            }
            Want::Point => "points are declared with `point NAME on LINK at (X, Z);`",
            Want::Path => "paths are declared with `path NAME = P1, P2, …;`",
            Want::Along => {
                "an element is placed `along` a coordinate or a path, or `between` two nodes"
            }
        }
    }
    fn declare(self, id: &str) -> String {
        match self {
            Want::Coord => format!("declare it, e.g. `coord {id} = 0;`"),
            Want::Link => format!("declare it, e.g. `link {id} revolute q {{ length = 0.3; mass = 1; }}`, or use `ground` (the world)"),
            Want::Point => format!("declare it, e.g. `point {id} on LINK at (0, -0.1);`"),
            Want::Path => format!("declare it, e.g. `path {id} = P1, P2;`"),
            Want::Along => format!("declare `coord {id} = 0;` or `path {id} = P1, P2;`"),
        }
    }
}

/// The index of a coordinate, link, point or path among its kind.
fn index(w: What) -> usize {
    match w {
        What::Coord(i) | What::Link(i) | What::Point(i) | What::Path(i) => i,
        // never asked of these (`Want::accepts` lets none of them through)
        What::Node | What::Element => 0,
    }
}

impl<'a> Checker<'a> {
    /// Declare the name of a link, a point or a path (in statement order, with the nodes);
    /// whether `st` is one of those.
    pub(super) fn declare_part(&mut self, st: &'a SystemStmt) -> bool {
        match st {
            SystemStmt::Link(l) => {
                if !self.declare(&l.name, What::Link(self.parts.links.len())) {
                    self.parts.links.push(l);
                }
            }
            SystemStmt::Point { name, .. } => {
                if !self.declare(name, What::Point(self.parts.points.len())) {
                    self.parts.points.push(st);
                }
            }
            SystemStmt::Path { name, .. } => {
                if !self.declare(name, What::Path(self.parts.paths.len())) {
                    self.parts.paths.push(st);
                }
            }
            _ => return false,
        }
        true
    }

    /// Look `id` up as a `want`; errors are reported.
    fn find(&mut self, id: &ast::Ident, want: Want) -> Option<usize> {
        self.find_what(id, want).map(index)
    }

    /// Look `id` up as a `want`, and say what it is; errors are reported.
    fn find_what(&mut self, id: &ast::Ident, want: Want) -> Option<What> {
        match find(
            &self.kinds,
            &self.names,
            self.sname,
            &id.name,
            id.span,
            want,
        ) {
            Ok(i) => Some(i),
            Err(d) => {
                self.errs.extend(d);
                None
            }
        }
    }

    /// A link or the ground (`Some(None)`), or `None` (reported).
    fn find_link(&mut self, id: &ast::Ident) -> Option<Option<usize>> {
        if id.name == GROUND {
            return Some(None);
        }
        self.find(id, Want::Link).map(Some)
    }

    /// A constant of the mechanism (NaN when it is in error, reported).
    fn constant(&mut self, scope: &Scope, e: &ast::Expr, what: &str) -> f64 {
        scope
            .value(e, what, false, &mut self.errs)
            .map_or(f64::NAN, |v| v.value)
    }

    /// `(X, Z)` as constants.
    fn vec2(&mut self, scope: &Scope, v: &ast::Vec2Ast, what: &str) -> ir::Vec2 {
        [
            self.constant(scope, &v.x, &format!("the x of {what}")),
            self.constant(scope, &v.z, &format!("the z of {what}")),
        ]
    }

    /// `coord NAME = INIT [rate R] [limits [LO, HI]];`, coordinate number `index`; `None`
    /// when its name is refused (reported).
    pub(super) fn coord(
        &mut self,
        scope: &Scope,
        st: &SystemStmt,
        index: usize,
    ) -> Option<Named<ir::Coord>> {
        let SystemStmt::Coord {
            name,
            init,
            rate,
            limits,
            ..
        } = st
        else {
            return None;
        };
        if self.declare(name, What::Coord(index)) {
            return None;
        }
        let n = &name.name;
        let init_v = self.constant(
            scope,
            init,
            &format!("the initial value of coordinate `{n}`"),
        );
        let rate_v = rate.as_ref().map_or(0.0, |r| {
            self.constant(scope, r, &format!("the initial rate of coordinate `{n}`"))
        });
        let limits_v = limits.as_ref().map(|(lo, hi, span)| {
            let a = self.constant(scope, lo, &format!("the lower limit of coordinate `{n}`"));
            let b = self.constant(scope, hi, &format!("the upper limit of coordinate `{n}`"));
            if a > b {
                self.errs.push(
                    Diagnostic::error(
                        "E0259",
                        format!("the limits of coordinate `{n}` are reversed: {a} > {b}"),
                    )
                    .at(*span, "lower limit above the upper one")
                    .help(format!("write `limits [{b}, {a}]`")),
                );
            } else if !(a..=b).contains(&init_v) && [a, b, init_v].iter().all(|v| v.is_finite()) {
                self.errs.push(
                    Diagnostic::error(
                        "E0259",
                        format!(
                            "coordinate `{n}` starts at {}, outside its limits [{}, {}]",
                            number(init_v),
                            number(a),
                            number(b)
                        ),
                    )
                    .at(init.span, "initial value outside the limits")
                    .also(*span, "limits")
                    .help("start the coordinate inside its limits, or widen them"),
                );
            }
            (a, b)
        });
        Some(Named {
            name: n.clone(),
            span: name.span,
            value: ir::Coord {
                init: init_v,
                rate: rate_v,
                limits: limits_v,
            },
        })
    }

    /// The links, points, paths and gravity (the energies come after the elements, whose
    /// names they must know).
    pub(super) fn mechanism(&mut self, scope: &Scope, coords: Vec<Named<ir::Coord>>) -> Mech {
        let mut m = Mech::default();
        m.ir.coords = coords;
        // every name was declared with the nodes: a link may be jointed on one written after it
        let Parts {
            links,
            points,
            paths,
        } = std::mem::take(&mut self.parts);
        m.ir.links = self.links(scope, &links);
        for st in points {
            let SystemStmt::Point { name, link, at, .. } = st else {
                continue;
            };
            let link = self.find_link(link).flatten();
            let at = self.vec2(scope, at, &format!("point `{}`", name.name));
            m.ir.points.push(Named {
                name: name.name.clone(),
                span: name.span,
                value: ir::Point { link, at },
            });
        }
        for st in paths {
            let SystemStmt::Path {
                name, points, span, ..
            } = st
            else {
                continue;
            };
            let path = self.path(name, points, *span);
            if let Some(w) = zero_segment(&m.ir, &path, name, points) {
                self.warnings.push(w.about(self.sname.as_str()));
            }
            m.ir.paths.push(Named {
                name: name.name.clone(),
                span: name.span,
                value: path,
            });
        }
        let mut gravity: Option<Span> = None;
        for st in &self.s.stmts {
            if let SystemStmt::Setting {
                kind: MechSetting::Gravity,
                kw,
                value,
                ..
            } = st
            {
                if self.once(&mut gravity, *kw, "gravity") {
                    m.ir.gravity = self.constant(scope, value, "gravity");
                }
            }
        }
        m
    }

    /// Whether a setting seen at `at` is the first (`first` records it); else E0263.
    fn once(&mut self, first: &mut Option<Span>, at: Span, what: &str) -> bool {
        if let Some(f) = first {
            self.errs.push(
                Diagnostic::error("E0263", format!("`{what}` is given twice"))
                    .at(at, "second setting")
                    .also(*f, "first setting")
                    .help("give it once"),
            );
            return false;
        }
        *first = Some(at);
        true
    }

    /// The checked links: joints, parents, properties; then the default joint points, the
    /// coordinates driven twice and the loops.
    fn links(&mut self, scope: &Scope, defs: &[&ast::LinkDef]) -> Vec<Named<ir::Link>> {
        let mut out = Vec::new();
        let mut explicit_at = Vec::new();
        for l in defs {
            let n = &l.name.name;
            let coord = self.find(&l.coord, Want::Coord).unwrap_or(0);
            let parent = match &l.parent {
                Some(p) => self.find_link(p).flatten(),
                None => None,
            };
            let [length, com, mass, inertia, gravity] = self.link_props(scope, l);
            let at =
                l.at.as_ref()
                    .map(|v| self.vec2(scope, v, &format!("the joint of link `{n}`")));
            explicit_at.push(at.is_some());
            let at = at.unwrap_or([0.0, 0.0]);
            let joint = self.joint(scope, l, coord, at);
            out.push(Named {
                name: n.clone(),
                span: l.name.span,
                value: ir::Link {
                    parent,
                    joint,
                    length,
                    com,
                    mass,
                    inertia,
                    gravity,
                },
            });
        }
        // the default joint point: the parent's far end, or the world's origin
        let lengths: Vec<f64> = out.iter().map(|l| l.value.length).collect();
        for (l, explicit) in out.iter_mut().zip(explicit_at) {
            if explicit {
                continue;
            }
            let end = l.value.parent.map_or([0.0, 0.0], |p| [0.0, -lengths[p]]);
            match &mut l.value.joint {
                ir::Joint::Revolute { at, .. } | ir::Joint::Prismatic { at, .. } => *at = end,
            }
        }
        self.driven_twice(defs, &out);
        self.loops(defs, &out);
        out
    }

    /// The properties of link `l` (`length`, `com`, `mass`, `inertia`, `gravity`, each its
    /// default when not given), checking the names, repeats and signs.
    fn link_props(&mut self, scope: &Scope, l: &ast::LinkDef) -> [f64; 5] {
        let n = &l.name.name;
        let mut vals = PROPS.map(|(_, d)| d);
        let mut seen: [Option<Span>; 5] = [None; 5];
        for (p, e) in &l.props {
            let Some(i) = PROPS.iter().position(|(k, _)| *k == p.name) else {
                let mut d =
                    Diagnostic::error("E0258", format!("a link has no property `{}`", p.name))
                        .at(p.span, "unknown property");
                d = match suggest(&p.name, PROPS.iter().map(|(k, _)| *k)) {
                Some(x) => d.help(format!("did you mean `{x}`?")),
                None => d.note("a link's properties are `length`, `com` (the distance of its centre of mass from the joint), `mass`, `inertia` (about the centre of mass) and `gravity` (a factor on the system's gravity)"),
            };
                self.errs.push(d);
                continue;
            };
            if !self.once(&mut seen[i], p.span, &format!("{}` of link `{n}", p.name)) {
                continue;
            }
            let v = self.constant(scope, e, &format!("the {} of link `{n}`", p.name));
            if (p.name == "mass" || p.name == "inertia") && v < 0.0 {
                self.errs.push(
                    Diagnostic::error(
                        "E0257",
                        format!("the {} of link `{n}` is negative ({v})", p.name),
                    )
                    .at(e.span, "negative")
                    .help(format!("a {} is zero or positive", p.name)),
                );
            }
            vals[i] = v;
        }
        vals
    }

    /// The joint of link `l` on coordinate `coord` at `at`: a prismatic joint's axis
    /// normalised, a missing or superfluous axis reported.
    fn joint(&mut self, scope: &Scope, l: &ast::LinkDef, coord: usize, at: [f64; 2]) -> ir::Joint {
        let n = &l.name.name;
        match (l.joint, &l.axis) {
            (JointKind::Revolute, None) => ir::Joint::Revolute { coord, at },
            (JointKind::Revolute, Some((v, _))) => {
                self.errs.push(
                    Diagnostic::error(
                        "E0256",
                        format!("link `{n}` turns on a revolute joint: it has no axis"),
                    )
                    .at(v.span, "an axis")
                    .also(l.joint_span, "revolute")
                    .help("remove the axis, or make the joint `prismatic`"),
                );
                ir::Joint::Revolute { coord, at }
            }
            (JointKind::Prismatic, None) => {
                self.errs.push(
                Diagnostic::error(
                    "E0256",
                    format!("the prismatic joint of link `{n}` has no axis"),
                )
                .at(l.joint_span, "slides along what?")
                .help(format!("give its direction in the parent's frame, `prismatic {c} axis (1, 0)`, or in the world's, `axis world (1, 0)`", c = l.coord.name)),
            );
                ir::Joint::Prismatic {
                    coord,
                    at,
                    axis: [1.0, 0.0],
                    world: false,
                }
            }
            (JointKind::Prismatic, Some((v, world))) => {
                let [ax, az] = self.vec2(scope, v, &format!("the axis of link `{n}`"));
                let norm = ax.hypot(az);
                let axis = if norm > 0.0 && norm.is_finite() {
                    [ax / norm, az / norm]
                } else {
                    if !norm.is_nan() {
                        self.errs.push(
                        Diagnostic::error(
                            "E0256",
                            format!("the axis of link `{n}` is zero"),
                        )
                        .at(v.span, "no direction")
                        .help("give the direction of the slide, e.g. `(1, 0)` (it is normalised)"),
                    );
                    }
                    [1.0, 0.0]
                };
                ir::Joint::Prismatic {
                    coord,
                    at,
                    axis,
                    world: *world,
                }
            }
        }
    }

    /// E0252: a coordinate that two joints turn or slide.
    fn driven_twice(&mut self, defs: &[&ast::LinkDef], links: &[Named<ir::Link>]) {
        let coord = |l: &ir::Link| match l.joint {
            ir::Joint::Revolute { coord, .. } | ir::Joint::Prismatic { coord, .. } => coord,
        };
        for (i, l) in links.iter().enumerate() {
            let c = coord(&l.value);
            if self.kinds.get(&defs[i].coord.name) != Some(&What::Coord(c)) {
                continue; // not found (reported)
            }
            if let Some(j) = (0..i).find(|&j| coord(&links[j].value) == c) {
                self.errs.push(
                    Diagnostic::error(
                        "E0252",
                        format!(
                            "coordinate `{}` is driven by two joints (links `{}` and `{}`)",
                            defs[i].coord.name, links[j].name, l.name
                        ),
                    )
                    .at(defs[i].coord.span, "second joint on this coordinate")
                    .also(defs[j].coord.span, "first joint")
                    .help("each joint needs a coordinate of its own: declare another `coord`"),
                );
            }
        }
    }

    /// E0253: links whose chain of parents comes back to them.
    fn loops(&mut self, defs: &[&ast::LinkDef], links: &[Named<ir::Link>]) {
        let mut reported = vec![false; links.len()];
        for start in 0..links.len() {
            if reported[start] {
                continue;
            }
            let mut chain = vec![start];
            let mut at = links[start].value.parent;
            while let Some(p) = at {
                if p == start {
                    for &k in &chain {
                        reported[k] = true;
                    }
                    let names: Vec<String> = chain
                        .iter()
                        .map(|&k| format!("`{}`", links[k].name))
                        .collect();
                    let span = defs[start]
                        .parent
                        .as_ref()
                        .map_or(defs[start].span, |p| p.span);
                    self.errs.push(
                        Diagnostic::error(
                            "E0253",
                            format!("the links {} form a joint loop", names.join(" → ")),
                        )
                        .at(span, format!("`{}` is jointed on this link, whose chain of parents comes back to `{}`", links[start].name, links[start].name))
                        .note("a planar serial linkage is a tree: every chain of parents ends at the ground")
                        .help(format!("joint one of them `on {GROUND}` (the default) or on a link outside the loop")),
                    );
                    break;
                }
                if chain.len() > links.len() || chain.contains(&p) {
                    break; // a loop that does not pass through `start`
                }
                chain.push(p);
                at = links[p].value.parent;
            }
        }
    }

    /// `path NAME = P1, P2 wraps L, …;`
    fn path(
        &mut self,
        name: &ast::Ident,
        pts: &[(ast::Ident, Option<ast::Ident>)],
        span: Span,
    ) -> ir::Path {
        let mut points = Vec::new();
        for (p, wraps) in pts {
            let point = self.find(p, Want::Point).unwrap_or(0);
            let wraps = wraps.as_ref().and_then(|w| {
                if w.name == GROUND {
                    self.errs.push(
                        Diagnostic::error("E0251", format!("`{GROUND}` has no joint to wrap"))
                            .at(w.span, "the world")
                            .help(
                                "a conditional via point wraps the joint of a link: name the link",
                            ),
                    );
                    return None;
                }
                self.find(w, Want::Link)
            });
            points.push(ir::PathPoint { point, wraps });
        }
        let n = &name.name;
        if pts.len() < 2 {
            self.errs.push(
                Diagnostic::error(
                    "E0255",
                    format!(
                        "path `{n}` has {} point; a path needs at least two",
                        pts.len()
                    ),
                )
                .at(span, "one point")
                .help("give its origin and insertion, e.g. `path NAME = origin, insertion;`"),
            );
        } else {
            for (i, (p, w)) in pts.iter().enumerate() {
                let Some(w) = w else { continue };
                if i == 0 || i + 1 == pts.len() {
                    let end = if i == 0 { "first" } else { "last" };
                    self.errs.push(
                        Diagnostic::error(
                            "E0255",
                            format!("the {end} point of path `{n}` cannot be conditional"),
                        )
                        .at(p.span.to(w.span), "the path's end is always used")
                        .help(format!(
                            "remove `wraps {}`: only via points between the ends may wrap a joint",
                            w.name
                        )),
                    );
                }
            }
        }
        ir::Path { points }
    }

    /// The kinetic and potential energies (after the elements, so that a name of one is
    /// recognised).
    pub(super) fn energies(&mut self, scope: &Scope, m: &mut Mech) {
        let mut first: [Option<Span>; 2] = [None, None];
        for st in &self.s.stmts {
            let SystemStmt::Setting {
                kind,
                kw,
                value,
                span,
            } = st
            else {
                continue;
            };
            let (slot, word) = match kind {
                MechSetting::Gravity => continue,
                MechSetting::Kinetic => (0, "kinetic"),
                MechSetting::Potential => (1, "potential"),
            };
            if !self.once(&mut first[slot], *kw, word) {
                continue;
            }
            let what = format!("the {word} energy");
            let e = self.mech_expr(scope, value, &what, slot == 0);
            let named = Named {
                name: word.to_string(),
                span: *span,
                value: e,
            };
            if slot == 0 {
                m.ir.kinetic = Some(named);
            } else {
                m.ir.potential = Some(named);
            }
        }
    }

    /// An expression of the mechanism (an energy, an output), lowered.
    fn mech_expr(&mut self, scope: &Scope, e: &ast::Expr, what: &str, rates: bool) -> Expr {
        let mut names = MechNames {
            kinds: &self.kinds,
            names: &self.names,
            sname: self.sname,
            scope,
            what,
            rates,
        };
        let mut diags = Vec::new();
        let out = lower(e, &mut names, &mut diags);
        self.errs.append(&mut diags);
        out
    }

    /// The node element `name` is placed on by `along OF [ref R]`: a coordinate's node, or
    /// the hidden node of a path at that reference length (added to `nodes` on first use).
    pub(super) fn along(
        &mut self,
        scope: &Scope,
        nodes: &mut Vec<Named<NodeKind>>,
        m: &Mech,
        name: &ast::Ident,
        of: &ast::Ident,
        reference: Option<&ast::Expr>,
    ) -> Option<ir::NodeId> {
        if self.kinds.get(of.name.as_str()) == Some(&What::Node) {
            self.errs.push(
                Diagnostic::error(
                    "E0251",
                    format!("`{}` is a node, not a coordinate or path", of.name),
                )
                .at(of.span, "a node")
                .help(format!(
                    "place an element on nodes with `between {} OTHER`",
                    of.name
                )),
            );
            return None;
        }
        let found = self.find_what(of, Want::Along)?;
        self.placed_along.push(name.name.clone());
        if let What::Coord(i) = found {
            if let Some(r) = reference {
                self.errs.push(
                    Diagnostic::error(
                        "E0251",
                        format!("`ref` is for a path; `{}` is a coordinate", of.name),
                    )
                    .at(r.span, "a reference length")
                    .help("an element along a coordinate reads the coordinate itself: remove `ref …`, or offset it in the element (a spring's rest position)"),
                );
            }
            return nodes
                .iter()
                .position(|n| n.value == NodeKind::Coord(i))
                .map(ir::NodeId);
        }
        let path = index(found);
        let reference = reference.map_or(0.0, |r| {
            self.constant(
                scope,
                r,
                &format!("the reference length of element `{}`", name.name),
            )
        });
        let kind = NodeKind::Path { path, reference };
        if let Some(k) = nodes.iter().position(|n| n.value == kind) {
            return Some(ir::NodeId(k));
        }
        nodes.push(Named {
            name: format!("{}@{reference}", m.ir.paths[path].name),
            span: of.span,
            value: kind,
        });
        Some(ir::NodeId(nodes.len() - 1))
    }

    /// The hidden `ground` node the elements `along` something pull against (added once).
    pub(super) fn ground_node(&mut self, nodes: &mut Vec<Named<NodeKind>>) -> ir::NodeId {
        if let Some(i) = nodes
            .iter()
            .position(|n| n.name == GROUND && n.value == NodeKind::Fixed)
        {
            return ir::NodeId(i);
        }
        nodes.push(Named {
            name: GROUND.to_string(),
            span: self.s.name.span,
            value: NodeKind::Fixed,
        });
        ir::NodeId(nodes.len() - 1)
    }

    /// `output NAME = EXPR;`: `moment(element, coord)`, or an expression of the mechanism
    /// (pushed to `exprs`).
    pub(super) fn output_expr(
        &mut self,
        scope: &Scope,
        elements: &[Element],
        name: &str,
        e: &ast::Expr,
        exprs: &mut Vec<ir::MExpr>,
    ) -> Option<OutputKind> {
        if let ExprKind::Call(f, args) = &e.kind {
            if f.name == "moment" {
                return self.moment(elements, f, args, e.span);
            }
        }
        let ex = self.mech_expr(scope, e, &format!("output `{name}`"), true);
        exprs.push(ex);
        Some(OutputKind::Mech(exprs.len() - 1))
    }

    /// `moment(ELEMENT, COORD)`: the generalized force of an element placed `along`
    /// something on a coordinate.
    fn moment(
        &mut self,
        elements: &[Element],
        f: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
    ) -> Option<OutputKind> {
        let [el, coord] = args else {
            self.errs.push(
                Diagnostic::error(
                    "E0115",
                    format!("`moment` takes 2 arguments, not {}", args.len()),
                )
                .at(span, "wrong number of arguments")
                .help("write `moment(ELEMENT, COORDINATE)`"),
            );
            return None;
        };
        let el_name = name_arg(el, f, "an element");
        let coord_name = name_arg(coord, f, "a coordinate");
        let (el_name, coord_name) = match (el_name, coord_name) {
            (Ok(a), Ok(b)) => (a, b),
            (a, b) => {
                self.errs.extend(a.err());
                self.errs.extend(b.err());
                return None;
            }
        };
        let c = self.find(&coord_name, Want::Coord);
        let e = match self.kinds.get(el_name.name.as_str()) {
            Some(What::Element) => elements.iter().position(|x| x.name == el_name.name),
            Some(w) => {
                self.errs.push(
                    Diagnostic::error("E0251", format!("`{}` is {}, not an element", el_name.name, w.a()))
                        .at(el_name.span, "an element is needed here")
                        .help("`moment(ELEMENT, COORDINATE)` is the generalized force of an element placed `along` a path or a coordinate"),
                );
                None
            }
            None if self.names.contains_key(el_name.name.as_str()) => None,
            None => {
                let mut d = Diagnostic::error(
                    "E0250",
                    format!(
                        "unknown element `{}` in system `{}`",
                        el_name.name, self.sname
                    ),
                )
                .at(el_name.span, "no element of this name");
                d = match suggest(&el_name.name, elements.iter().map(|x| x.name.as_str())) {
                    Some(x) => d.help(format!("did you mean `{x}`?")),
                    None => d.help("`moment(ELEMENT, COORDINATE)` names an element placed `along` a path or a coordinate"),
                };
                self.errs.push(d);
                None
            }
        };
        let (e, c) = (e?, c?);
        if !self.placed_along.contains(&elements[e].name) {
            self.errs.push(
                Diagnostic::error(
                    "E0260",
                    format!("element `{}` is not placed along a path or a coordinate", el_name.name),
                )
                .at(el_name.span, "placed `between` two nodes")
                .also(elements[e].span, "declared here")
                .help("`moment(…)` is the generalized force of an element placed `along` a path or a coordinate; for a 1-D element, output its force: `NAME.force`"),
            );
            return None;
        }
        Some(OutputKind::Moment(ir::ElementId(e), c))
    }

    /// E0254: a coordinate that nothing gives inertia to or acts on (checked when nothing
    /// else is wrong).
    pub(super) fn touched(&mut self, m: &Mech, nodes: &[Named<NodeKind>], elements: &[Element]) {
        if !self.errs.is_empty() {
            return;
        }
        for (c, coord) in m.ir.coords.iter().enumerate() {
            let joint = m.ir.links.iter().any(|l| match l.value.joint {
                ir::Joint::Revolute { coord, .. } | ir::Joint::Prismatic { coord, .. } => {
                    coord == c
                }
            });
            let element = elements
                .iter()
                .any(|e| nodes[e.right.index()].value == NodeKind::Coord(c));
            let energy = m.ir.kinetic.iter().chain(&m.ir.potential).any(|e| {
                e.value
                    .reads(&|v| matches!(v, Var::Mech(MVar::Coord(k) | MVar::Rate(k)) if k == c))
            });
            if !(joint || element || energy) {
                self.errs.push(
                    Diagnostic::error(
                        "E0254",
                        format!("coordinate `{}` has no inertia: no joint, element or energy uses it", coord.name),
                    )
                    .at(coord.span, "nothing moves with this coordinate")
                    .help(format!(
                        "joint a link on it (`link L revolute {0} {{ mass = …; inertia = …; }}`), write a kinetic energy with `rate({0})`, or remove it",
                        coord.name
                    )),
                );
            }
        }
    }
}

/// The name an argument of a mechanism function must be (E0264 if it is not).
fn name_arg(a: &ast::Expr, f: &ast::Ident, want: &str) -> Result<ast::Ident, Diagnostic> {
    match &a.kind {
        ExprKind::Var(n) => Ok(ast::Ident {
            name: n.clone(),
            span: a.span,
        }),
        _ => Err(Diagnostic::error(
            "E0264",
            format!("the argument of `{}` must be the name of {want}", f.name),
        )
        .at(a.span, "not a name")
        .help(format!("write `{}(NAME)` with the name of {want}", f.name))),
    }
}

/// The names an expression of the mechanism reads: coordinates, the functions of points and
/// paths, and the system's plain params (folded).
struct MechNames<'a> {
    kinds: &'a std::collections::HashMap<String, What>,
    names: &'a std::collections::HashMap<String, Span>,
    sname: &'a str,
    scope: &'a Scope,
    /// What the expression is ("the kinetic energy"), for messages.
    what: &'a str,
    /// Whether it may read rates (not the potential energy).
    rates: bool,
}

impl MechNames<'_> {
    fn find(&self, id: &ast::Ident, want: Want) -> Result<usize, Diagnostic> {
        self.find_what(id, want).map(index)
    }

    fn find_what(&self, id: &ast::Ident, want: Want) -> Result<What, Diagnostic> {
        find(self.kinds, self.names, self.sname, &id.name, id.span, want).map_err(|d| {
            // a refused declaration was reported; this value is NaN and the system fails
            d.unwrap_or_else(|| {
                Diagnostic::error("E0250", format!("`{}` is not usable here", id.name))
                    .at(id.span, "its declaration has an error")
            })
        })
    }
}

impl Names for MechNames<'_> {
    fn name(&mut self, name: &str, span: Span) -> Result<Expr, Diagnostic> {
        let what = self.what;
        if let Some(&w) = self.kinds.get(name) {
            let help = match w {
                What::Coord(c) => return Ok(Expr::Var(Var::Mech(MVar::Coord(c)))),
                What::Point(_) => format!("a point's world position is `x({name})`, `z({name})`, its velocity `vx({name})`, `vz({name})`"),
                What::Path(_) => format!("a path's length is `length({name})`, its rate `rate({name})`, its moment arm about a coordinate `arm({name}, COORD)`"),
                What::Link(_) => "a link is read through its coordinate and the points on it (`point P on LINK at (x, z);`, then `x(P)`)".to_string(),
                What::Node => format!("the nodes of the 1-D network are not part of the mechanism; output a node's position with `{name}.x`"),
                What::Element => format!("output an element's force with `{name}.force`, or its generalized force on a coordinate with `moment({name}, COORD)`"),
            };
            return Err(Diagnostic::error(
                "E0251",
                format!("{what} cannot read {} `{name}` as a value", w.word()),
            )
            .at(span, format!("a {}", w.word()))
            .help(help));
        }
        if CELL_ONLY.contains(&name) {
            return Err(Diagnostic::error("E0262", format!("{what} cannot read `{name}`"))
                .at(span, "a name of cell equations")
                .note("`xL`, `xR`, `vL`, `vR` and `t` exist only inside a cell")
                .help("the mechanism's expressions read its coordinates, `rate(COORD)`, `x(P)`, `z(P)`, `vx(P)`, `vz(P)`, `length(PATH)`, `rate(PATH)`, `arm(PATH, COORD)` and the system's params"));
        }
        if let Some(r) = self.scope.folded(name, span, what) {
            return r;
        }
        let mut d = Diagnostic::error("E0250", format!("unknown name `{name}` in {what}"))
            .at(span, format!("not declared in system `{}`", self.sname));
        let cands = self
            .kinds
            .iter()
            .filter(|(_, w)| matches!(w, What::Coord(_)))
            .map(|(n, _)| n.as_str())
            .chain(self.scope.names());
        d = match suggest(name, cands) {
            Some(x) => d.help(format!("did you mean `{x}`?")),
            None => d.help("the mechanism's expressions read its coordinates, `rate(COORD)`, `x(P)`, `z(P)`, `vx(P)`, `vz(P)`, `length(PATH)`, `rate(PATH)`, `arm(PATH, COORD)` and the system's plain params"),
        };
        Err(d)
    }

    fn call(
        &mut self,
        f: &ast::Ident,
        args: &[ast::Expr],
        span: Span,
    ) -> Option<Result<Expr, Diagnostic>> {
        let fname = f.name.as_str();
        let arity = match fname {
            "x" | "z" | "vx" | "vz" | "rate" | "length" => 1,
            "arm" => 2,
            "moment" => {
                return Some(Err(Diagnostic::error(
                    "E0260",
                    "`moment(…)` can only be a whole output",
                )
                .at(span, "inside an expression")
                .help("write it as an output of its own: `output M = moment(ELEMENT, COORD);`")))
            }
            "delay" => {
                return Some(Err(Diagnostic::error("E0262", format!("{} cannot use `delay`", self.what))
                    .at(span, "a delay line")
                    .help("`delay` is for cell equations; the mechanism's expressions are functions of its present state")))
            }
            _ => return None,
        };
        if args.len() != arity {
            let usage = match fname {
                "arm" => "`arm(PATH, COORD)`",
                "rate" => "`rate(COORD)` or `rate(PATH)`",
                "length" => "`length(PATH)`",
                _ => "`x(POINT)`, `z(POINT)`, `vx(POINT)` or `vz(POINT)`",
            };
            return Some(Err(Diagnostic::error(
                "E0115",
                format!(
                    "`{fname}` takes {arity} argument{}, not {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            )
            .at(span, "wrong number of arguments")
            .help(format!("write {usage}"))));
        }
        let is_rate = matches!(fname, "vx" | "vz" | "rate");
        if is_rate && !self.rates {
            return Some(Err(Diagnostic::error(
                "E0262",
                format!("{} cannot read rates", self.what),
            )
            .at(span, "a rate")
            .help("a potential energy is a function of the coordinates and point positions; velocities belong in `kinetic = …;`")));
        }
        let want = match fname {
            "x" | "z" | "vx" | "vz" => "a point",
            "rate" => "a coordinate or a path",
            _ => "a path",
        };
        Some((|| {
            let a = name_arg(&args[0], f, want)?;
            let v = match fname {
                "x" => MVar::PointX(self.find(&a, Want::Point)?),
                "z" => MVar::PointZ(self.find(&a, Want::Point)?),
                "vx" => MVar::PointVX(self.find(&a, Want::Point)?),
                "vz" => MVar::PointVZ(self.find(&a, Want::Point)?),
                "length" => MVar::Length(self.find(&a, Want::Path)?),
                "rate" => match self.find_what(&a, Want::Along)? {
                    What::Coord(c) => MVar::Rate(c),
                    w => MVar::LengthRate(index(w)),
                },
                _ => {
                    let p = self.find(&a, Want::Path)?;
                    let c = name_arg(&args[1], f, "a coordinate")?;
                    MVar::MomentArm(p, self.find(&c, Want::Coord)?)
                }
            };
            Ok(Expr::Var(Var::Mech(v)))
        })())
    }
}

/// Where point `p` is, reduced to the first frame it is fixed in: a point at the joint of a
/// revolute link (its origin) is the joint's point of the link's parent, and so on down.
fn anchor(mech: &ir::Mechanism, p: &ir::Point) -> (Option<usize>, ir::Vec2) {
    let (mut frame, mut at) = (p.link, p.at);
    while let Some(l) = frame {
        match mech.links.get(l).map(|l| (&l.value.joint, l.value.parent)) {
            Some((ir::Joint::Revolute { at: joint, .. }, parent)) if at == [0.0, 0.0] => {
                frame = parent;
                at = *joint;
            }
            _ => break,
        }
    }
    (frame, at)
}

/// W0203: two consecutive points of a path that are one place at every posture (the same
/// point twice, or points fixed at one spot of one frame): a segment of zero length, whose
/// direction is undefined.
fn zero_segment(
    mech: &ir::Mechanism,
    path: &ir::Path,
    name: &ast::Ident,
    pts: &[(ast::Ident, Option<ast::Ident>)],
) -> Option<Diagnostic> {
    let at = |k: usize| {
        mech.points
            .get(path.points[k].point)
            .map(|p| anchor(mech, &p.value))
    };
    let k = (1..path.points.len().min(pts.len()))
        .find(|&k| at(k - 1).is_some() && at(k - 1) == at(k))?;
    let (a, b) = (&pts[k - 1].0, &pts[k].0);
    let whole = path.points.len() == 2;
    Some(
        Diagnostic::warning(
            "W0203",
            format!(
                "{}path `{}` has zero length at every posture: `{}` and `{}` are one place",
                if whole { "" } else { "a segment of " },
                name.name,
                a.name,
                b.name
            ),
        )
        .at(b.span, "at the same place as the point before it")
        .also(a.span, "this point")
        .note("a segment of zero length adds nothing to the path's length and has no direction: the force along it acts nowhere")
        .help("drop the repeated point, or move one of the two"),
    )
}
