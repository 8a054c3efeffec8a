//! Lowering: the pest parse tree of `compiler/grammar/cell.pest` → the [`ast`](super::ast), with
//! spans. Numbers out of range are the only errors found here.

use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};

use super::ast::*;
use super::grammar::Rule;
use crate::diagnostics::{Diagnostic, FileId, Span};

type PResult<T> = Result<T, Diagnostic>;

/// Lowers the parse tree of one text (or of one chunk of it, `base` bytes into the file).
pub(super) struct Builder {
    file: FileId,
    base: usize,
}

fn pratt() -> &'static PrattParser<Rule> {
    use std::sync::OnceLock;
    static P: OnceLock<PrattParser<Rule>> = OnceLock::new();
    P.get_or_init(|| {
        PrattParser::new()
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
            .op(Op::prefix(Rule::neg))
            .op(Op::infix(Rule::pow, Assoc::Right))
    })
}

impl Builder {
    pub(super) fn new(file: FileId, base: usize) -> Builder {
        Builder { file, base }
    }
    fn span(&self, s: pest::Span) -> Span {
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }
    fn ident(&self, p: Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(p.as_span()),
        }
    }
    fn int(&self, p: Pair<Rule>) -> PResult<Int> {
        let span = self.span(p.as_span());
        match p.as_str().parse::<u64>() {
            Ok(value) if value <= u32::MAX as u64 => Ok(Int { value, span }),
            _ => Err(Diagnostic::error("E0002", "number too large").at(span, "this does not fit")),
        }
    }

    /// One top-level item: an import is recorded, anything else built.
    pub(super) fn top(&self, p: Pair<Rule>, file: &mut File, diags: &mut Vec<Diagnostic>) {
        if p.as_rule() == Rule::import_decl {
            let s = p.into_inner().nth(1).expect("string");
            let text = s.as_str();
            file.imports
                .push((text[1..text.len() - 1].to_string(), self.span(s.as_span())));
            return;
        }
        // every item's second token is its name
        let name = p
            .clone()
            .into_inner()
            .nth(1)
            .map(|n| n.as_str().to_string());
        match self.item(p) {
            Ok(item) => file.items.push(item),
            Err(d) => {
                diags.push(d);
                file.broken.extend(name);
            }
        }
    }

    fn item(&self, p: Pair<Rule>) -> PResult<Item> {
        match p.as_rule() {
            Rule::cell_def => self.cell_def(p).map(Item::Cell),
            Rule::array_def => self.array_def(p).map(Item::Array),
            Rule::system_def => self.system_def(p).map(Item::System),
            Rule::cell_alias => {
                let span = self.span(p.as_span());
                let mut it = p.into_inner();
                it.next();
                let name = self.ident(it.next().expect("name"));
                it.next();
                let system = self.ident(it.next().expect("system"));
                Ok(Item::CellAlias { name, system, span })
            }
            Rule::cell_preset => {
                let span = self.span(p.as_span());
                let mut it = p.into_inner();
                it.next();
                let name = self.ident(it.next().expect("name"));
                let base = self.cell_ref(it.next().expect("base"))?;
                let inputs = it
                    .filter(|q| q.as_rule() == Rule::ident)
                    .map(|q| self.ident(q))
                    .collect();
                Ok(Item::CellPreset {
                    name,
                    base,
                    inputs,
                    span,
                })
            }
            r => unreachable!("item {r:?}"),
        }
    }

    fn cell_def(&self, p: Pair<Rule>) -> PResult<CellDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next(); // kw_cell
        let name = self.ident(it.next().expect("cell name"));
        let mut stmts = Vec::new();
        for s in it {
            stmts.push(self.cell_stmt(s)?);
        }
        Ok(CellDef { name, stmts, span })
    }

    fn cell_stmt(&self, p: Pair<Rule>) -> PResult<CellStmt> {
        let span = self.span(p.as_span());
        let rule = p.as_rule();
        let mut it = p.into_inner();
        Ok(match rule {
            Rule::param_decl => {
                let ModelParam {
                    name,
                    value,
                    tunable,
                    span,
                } = self.param_decl(span, it)?;
                CellStmt::Param {
                    name,
                    value,
                    tunable,
                    span,
                }
            }
            Rule::input_decl => {
                it.next();
                CellStmt::Input {
                    names: it.map(|i| self.ident(i)).collect(),
                    span,
                }
            }
            Rule::state_decl => {
                it.next();
                let name = self.ident(it.next().expect("name"));
                let mut init = None;
                let mut steady = false;
                for p in it {
                    if p.as_rule() == Rule::kw_steady {
                        steady = true;
                    } else {
                        init = Some(self.expr(p)?);
                    }
                }
                CellStmt::State {
                    name,
                    init,
                    steady,
                    span,
                }
            }
            Rule::let_decl => {
                it.next();
                let name = self.ident(it.next().expect("name"));
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Let { name, value, span }
            }
            Rule::der_eq => {
                it.next();
                let state = self.ident(it.next().expect("state"));
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Der { state, value, span }
            }
            Rule::force_eq => {
                let k = it.next().expect("kind");
                let kind_span = self.span(k.as_span());
                let kind = match k.as_str() {
                    "force" => ForceKind::Tension,
                    "force_left" => ForceKind::Left,
                    _ => ForceKind::Right,
                };
                let value = self.expr(it.next().expect("value"))?;
                CellStmt::Force {
                    kind,
                    kind_span,
                    value,
                    span,
                }
            }
            r => unreachable!("cell stmt {r:?}"),
        })
    }

    /// `[tunable] param NAME = VALUE;` from the parts of a `param_decl`.
    fn param_decl(&self, span: Span, mut it: pest::iterators::Pairs<Rule>) -> PResult<ModelParam> {
        let mut kw = it.next().expect("keyword");
        let mut tunable = None;
        if kw.as_rule() == Rule::kw_tunable {
            tunable = Some(self.span(kw.as_span()));
            kw = it.next().expect("param");
        }
        debug_assert_eq!(kw.as_rule(), Rule::kw_param);
        let name = self.ident(it.next().expect("name"));
        let value = self.expr(it.next().expect("value"))?;
        Ok(ModelParam {
            name,
            value,
            tunable,
            span,
        })
    }

    fn expr(&self, p: Pair<Rule>) -> PResult<Expr> {
        debug_assert_eq!(p.as_rule(), Rule::expr);
        pratt()
            .map_primary(|q| self.primary(q))
            .map_prefix(|op, rhs| {
                let rhs = rhs?;
                let span = self.span(op.as_span()).to(rhs.span);
                Ok(Expr {
                    kind: ExprKind::Neg(Box::new(rhs)),
                    span,
                })
            })
            .map_infix(|lhs, op, rhs| {
                let (lhs, rhs) = (lhs?, rhs?);
                let op = match op.as_rule() {
                    Rule::add => BinOp::Add,
                    Rule::sub => BinOp::Sub,
                    Rule::mul => BinOp::Mul,
                    Rule::div => BinOp::Div,
                    _ => BinOp::Pow,
                };
                let span = lhs.span.to(rhs.span);
                Ok(Expr {
                    kind: ExprKind::Bin(op, Box::new(lhs), Box::new(rhs)),
                    span,
                })
            })
            .parse(p.into_inner())
    }

    fn primary(&self, p: Pair<Rule>) -> PResult<Expr> {
        let span = self.span(p.as_span());
        match p.as_rule() {
            Rule::number => {
                let v: f64 = p.as_str().parse().unwrap_or(f64::INFINITY);
                if !v.is_finite() {
                    return Err(Diagnostic::error("E0002", "number too large")
                        .at(span, "this is beyond the range of a 64-bit float"));
                }
                Ok(Expr {
                    kind: ExprKind::Num(v),
                    span,
                })
            }
            Rule::ident => Ok(Expr {
                kind: ExprKind::Var(p.as_str().to_string()),
                span,
            }),
            Rule::expr => {
                let mut e = self.expr(p)?;
                e.span = span;
                Ok(e)
            }
            Rule::call => {
                let mut it = p.into_inner();
                let f = self.ident(it.next().expect("function"));
                let args = it.map(|a| self.arg(a)).collect::<PResult<Vec<_>>>()?;
                Ok(Expr {
                    kind: ExprKind::Call(f, args),
                    span,
                })
            }
            r => unreachable!("primary {r:?}"),
        }
    }

    fn arg(&self, p: Pair<Rule>) -> PResult<Expr> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        let lhs = self.expr(it.next().expect("arg"))?;
        let Some(op) = it.next() else {
            return Ok(lhs);
        };
        let rhs = self.expr(it.next().expect("rhs"))?;
        let op = match op.as_str() {
            "<" => CmpOp::Lt,
            "<=" => CmpOp::Le,
            ">" => CmpOp::Gt,
            ">=" => CmpOp::Ge,
            "==" => CmpOp::Eq,
            _ => CmpOp::Ne,
        };
        Ok(Expr {
            kind: ExprKind::Cmp(op, Box::new(lhs), Box::new(rhs)),
            span,
        })
    }

    fn array_def(&self, p: Pair<Rule>) -> PResult<ArrayDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("array name"));
        let stmts = it
            .map(|s| self.array_stmt(s))
            .collect::<PResult<Vec<_>>>()?;
        Ok(ArrayDef { name, stmts, span })
    }

    fn system_def(&self, p: Pair<Rule>) -> PResult<SystemDef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("system name"));
        let mut stmts = Vec::new();
        for s in it {
            let sspan = self.span(s.as_span());
            let rule = s.as_rule();
            let mut parts = s.into_inner();
            if rule == Rule::param_decl {
                stmts.push(SystemStmt::Param(self.param_decl(sspan, parts)?));
                continue;
            }
            let kw = parts.next().expect("keyword");
            let (kw_span, kw_rule) = (self.span(kw.as_span()), kw.as_rule());
            stmts.push(match rule {
                Rule::node_decl => self.node_decl(sspan, parts)?,
                Rule::element_decl => self.element_decl(sspan, parts)?,
                Rule::output_decl => self.output_decl(sspan, parts)?,
                Rule::coord_decl => self.coord_decl(sspan, parts)?,
                Rule::link_decl => SystemStmt::Link(self.link(sspan, parts)?),
                Rule::point_decl => {
                    let name = self.ident(parts.next().expect("point name"));
                    parts.next(); // on
                    let link = self.ident(parts.next().expect("link"));
                    parts.next(); // at
                    let at = self.vec2(parts.next().expect("position"))?;
                    SystemStmt::Point {
                        name,
                        link,
                        at,
                        span: sspan,
                    }
                }
                Rule::path_decl => {
                    let name = self.ident(parts.next().expect("path name"));
                    let points = parts
                        .map(|pp| {
                            let mut q = pp.into_inner();
                            let point = self.ident(q.next().expect("point"));
                            q.next(); // wraps
                            (point, q.next().map(|l| self.ident(l)))
                        })
                        .collect();
                    SystemStmt::Path {
                        name,
                        points,
                        span: sspan,
                    }
                }
                Rule::mech_setting => {
                    let kind = match kw_rule {
                        Rule::kw_gravity => MechSetting::Gravity,
                        Rule::kw_kinetic => MechSetting::Kinetic,
                        _ => MechSetting::Potential,
                    };
                    SystemStmt::Setting {
                        kind,
                        kw: kw_span,
                        value: self.expr(parts.next().expect("value"))?,
                        span: sspan,
                    }
                }
                r => unreachable!("system stmt {r:?}"),
            });
        }
        Ok(SystemDef { name, stmts, span })
    }

    /// `node a, b [fixed | input | port | mass M];`, from after the keyword.
    fn node_decl(&self, sspan: Span, parts: pest::iterators::Pairs<Rule>) -> PResult<SystemStmt> {
        let mut names = Vec::new();
        let mut kind = None;
        for q in parts {
            match q.as_rule() {
                Rule::ident => names.push(self.ident(q)),
                _ => {
                    let mut k = q.into_inner();
                    let kw = k.next().expect("node kind");
                    kind = Some(match kw.as_rule() {
                        Rule::kw_fixed => NodeKindAst::Fixed,
                        Rule::kw_input => NodeKindAst::Input,
                        Rule::kw_port => NodeKindAst::Port,
                        _ => NodeKindAst::Mass(self.expr(k.next().expect("mass"))?),
                    });
                }
            }
        }
        Ok(SystemStmt::Node {
            names,
            kind,
            span: sspan,
        })
    }

    /// `element NAME = CELL between A B;` or `... along A [ref R];`, from after the keyword.
    fn element_decl(
        &self,
        sspan: Span,
        mut parts: pest::iterators::Pairs<Rule>,
    ) -> PResult<SystemStmt> {
        let name = self.ident(parts.next().expect("element name"));
        let target = self.cell_ref(parts.next().expect("element type"))?;
        let p = parts.next().expect("placement");
        let is_between = p.as_rule() == Rule::between;
        let mut q = p.into_inner();
        q.next(); // between | along
        let first = self.ident(q.next().expect("node"));
        let place = if is_between {
            Placement::Between(first, self.ident(q.next().expect("right node")))
        } else {
            q.next(); // ref
            let reference = q.next().map(|e| self.expr(e)).transpose()?;
            Placement::Along {
                of: first,
                reference,
            }
        };
        Ok(SystemStmt::Element {
            name,
            target,
            place,
            span: sspan,
        })
    }

    /// `output NAME = of.field;` or `output NAME = EXPR;`, from after the keyword.
    fn output_decl(
        &self,
        sspan: Span,
        mut parts: pest::iterators::Pairs<Rule>,
    ) -> PResult<SystemStmt> {
        let name = self.ident(parts.next().expect("output name"));
        let v = parts.next().expect("output value");
        let value = if v.as_rule() == Rule::field_ref {
            let mut f = v.into_inner();
            let of = self.ident(f.next().expect("node or element"));
            let field = self.ident(f.next().expect("field"));
            OutputValue::Field { of, field }
        } else {
            OutputValue::Expr(self.expr(v)?)
        };
        Ok(SystemStmt::Output {
            name,
            value,
            span: sspan,
        })
    }

    /// `coord NAME = INIT [rate R] [limits [A, B]];`, from after the keyword.
    fn coord_decl(
        &self,
        sspan: Span,
        mut parts: pest::iterators::Pairs<Rule>,
    ) -> PResult<SystemStmt> {
        let name = self.ident(parts.next().expect("coordinate name"));
        let init = self.expr(parts.next().expect("initial value"))?;
        let (mut rate, mut limits) = (None, None);
        for o in parts {
            let ospan = self.span(o.as_span());
            let is_rate = o.as_rule() == Rule::coord_rate;
            let mut q = o.into_inner();
            q.next(); // keyword
            let a = self.expr(q.next().expect("value"))?;
            if is_rate {
                rate = Some(a);
            } else {
                let b = self.expr(q.next().expect("upper limit"))?;
                limits = Some((a, b, ospan));
            }
        }
        Ok(SystemStmt::Coord {
            name,
            init,
            rate,
            limits,
            span: sspan,
        })
    }

    /// `(X, Z)`.
    fn vec2(&self, p: Pair<Rule>) -> PResult<Vec2Ast> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        let x = self.expr(it.next().expect("x"))?;
        let z = self.expr(it.next().expect("z"))?;
        Ok(Vec2Ast { x, z, span })
    }

    /// A `link` from the parts after its keyword.
    fn link(&self, span: Span, mut it: pest::iterators::Pairs<Rule>) -> PResult<LinkDef> {
        let name = self.ident(it.next().expect("link name"));
        let j = it.next().expect("joint kind");
        let joint_span = self.span(j.as_span());
        let joint = if j.as_str().starts_with("revolute") {
            JointKind::Revolute
        } else {
            JointKind::Prismatic
        };
        let coord = self.ident(it.next().expect("coordinate"));
        let mut l = LinkDef {
            name,
            joint,
            joint_span,
            coord,
            parent: None,
            at: None,
            axis: None,
            props: Vec::new(),
            span,
        };
        for o in it {
            let rule = o.as_rule();
            let mut q = o.into_inner();
            match rule {
                Rule::link_on => {
                    q.next();
                    l.parent = Some(self.ident(q.next().expect("parent")));
                }
                Rule::link_at => {
                    q.next();
                    l.at = Some(self.vec2(q.next().expect("position"))?);
                }
                Rule::link_axis => {
                    q.next();
                    let mut v = q.next().expect("axis");
                    let world = v.as_rule() == Rule::kw_world;
                    if world {
                        v = q.next().expect("axis");
                    }
                    l.axis = Some((self.vec2(v)?, world));
                }
                Rule::link_prop => {
                    let n = self.ident(q.next().expect("property"));
                    l.props.push((n, self.expr(q.next().expect("value"))?));
                }
                r => unreachable!("link part {r:?}"),
            }
        }
        Ok(l)
    }

    fn index_list(&self, p: Pair<Rule>) -> PResult<Vec<IndexItem>> {
        p.into_inner()
            .map(|i| match i.as_rule() {
                Rule::integer => self.int(i).map(IndexItem::One),
                _ => {
                    let span = self.span(i.as_span());
                    let mut r = i.into_inner();
                    let a = self.int(r.next().expect("lo"))?;
                    let b = self.int(r.next().expect("hi"))?;
                    Ok(IndexItem::Range(a, b, span))
                }
            })
            .collect()
    }

    pub(super) fn cell_ref(&self, p: Pair<Rule>) -> PResult<CellRef> {
        let span = self.span(p.as_span());
        let mut it = p.into_inner();
        let cell = self.ident(it.next().expect("cell"));
        let params = it
            .map(|s| {
                let mut s = s.into_inner();
                let n = self.ident(s.next().expect("name"));
                Ok((n, self.expr(s.next().expect("value"))?))
            })
            .collect::<PResult<Vec<_>>>()?;
        Ok(CellRef { cell, params, span })
    }

    fn array_stmt(&self, p: Pair<Rule>) -> PResult<ArrayStmt> {
        let span = self.span(p.as_span());
        let rule = p.as_rule();
        let mut it = p.into_inner();
        if rule == Rule::param_decl {
            return Ok(ArrayStmt::Param(self.param_decl(span, it)?));
        }
        it.next(); // keyword
        Ok(match rule {
            Rule::default_cell => {
                ArrayStmt::DefaultCell(self.cell_ref(it.next().expect("ref"))?, span)
            }
            Rule::cell_override => {
                let idx = self.index_list(it.next().expect("indices"))?;
                ArrayStmt::CellOverride(idx, self.cell_ref(it.next().expect("ref"))?, span)
            }
            Rule::default_mass => {
                ArrayStmt::DefaultMass(self.expr(it.next().expect("mass"))?, span)
            }
            Rule::mass_override => {
                let idx = self.index_list(it.next().expect("indices"))?;
                ArrayStmt::MassOverride(idx, self.expr(it.next().expect("mass"))?, span)
            }
            Rule::fingerprint_stmt => {
                ArrayStmt::Fingerprint(self.fingerprint(it.next().expect("fp")), span)
            }
            Rule::connect_stmt => {
                let cell = self.int(it.next().expect("cell"))?;
                let from = self.int(it.next().expect("from"))?;
                let to = self.int(it.next().expect("to"))?;
                ArrayStmt::Connect {
                    cell,
                    from,
                    to,
                    span,
                }
            }
            Rule::group_stmt => {
                let name = self.ident(it.next().expect("group name"));
                let mut g = GroupDef {
                    name,
                    members: Vec::new(),
                    members_span: span,
                    gain: None,
                    drives: None,
                    span,
                };
                for q in it {
                    match q.as_rule() {
                        Rule::group_members => {
                            g.members_span = self.span(q.as_span());
                            if let Some(list) = q.into_inner().next() {
                                g.members = self.index_list(list)?;
                            }
                        }
                        Rule::group_gain => {
                            let e = q.into_inner().nth(1).expect("gain");
                            g.gain = Some(self.expr(e)?);
                        }
                        Rule::group_drives => {
                            let e = q.into_inner().nth(1).expect("input");
                            g.drives = Some(self.ident(e));
                        }
                        r => unreachable!("group part {r:?}"),
                    }
                }
                ArrayStmt::Group(g)
            }
            r => unreachable!("array stmt {r:?}"),
        })
    }

    pub(super) fn fingerprint(&self, p: Pair<Rule>) -> FingerprintAst {
        let span = self.span(p.as_span());
        let mut rows = p.into_inner().map(|row| {
            row.into_inner()
                .map(|layer| LayerAst {
                    span: self.span(layer.as_span()),
                    entries: layer
                        .into_inner()
                        .map(|e| (e.as_str().to_string(), self.span(e.as_span())))
                        .collect(),
                })
                .collect::<Vec<_>>()
        });
        let front = rows.next().unwrap_or_default();
        let back = rows.next().unwrap_or_default();
        FingerprintAst { front, back, span }
    }
}
