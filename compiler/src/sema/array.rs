//! Checking one `array` definition: its topology (fingerprint or `connect`s), cell types and
//! param overrides per cell, masses, and control groups.

use std::collections::HashMap;

use super::params::{self, Scope, Setting, Value};
use super::suggest;
use crate::ast::{self, ArrayStmt, IndexItem};
use crate::diagnostics::{agree, plural, Diagnostic, Span};
use crate::ir::{self, CellVariant, Control, ControlTarget};
use crate::topology::{Fingerprint, Topology, TopologyError};

pub(crate) struct Context<'a> {
    pub cells: &'a [ir::CellType],
    /// Cell types that exist but failed their own checks.
    pub broken: &'a [String],
    /// The expanded size of the items checked so far, and the limit.
    pub sizes: &'a super::size::Sizes,
}

/// Names the array's control inputs may not take: they name the end inputs.
const END_INPUTS: [&str; 4] = ["zL", "zR", "vL", "vR"];

/// The array, its expanded size (cells and masses) and its warnings.
type Checked = (ir::Array, u64, Vec<Diagnostic>);
/// A cell's type, its param overrides and where they were set.
type TypeSetting = (usize, Vec<Setting>, Span);

pub(crate) fn check_array(cx: &Context, a: &ast::ArrayDef) -> Result<Checked, Vec<Diagnostic>> {
    let mut ck = Checker {
        cx,
        a,
        name: &a.name.name,
        errs: Vec::new(),
        warnings: Vec::new(),
    };
    let (scope, tunables) = ck.params();
    let topo = ck.topology();
    // Without a topology the other statements are still checked, but not their numbers.
    let counts = topo.as_ref().map(|(t, _)| (t.cells(), t.masses));
    let sizes = Sizes {
        cells: counts.map_or(0, |c| c.0),
        masses: counts.map_or(0, |c| c.1),
        known: counts.is_some(),
    };
    let cells = ck.cell_types(&scope, sizes);
    // refused before the controls of a huge expansion are listed
    let size = ck.size(&cells, sizes).map_err(|d| vec![d])?;
    let masses = ck.masses(&scope, sizes);
    let controls = ck.groups(&scope, &cells, sizes);

    let Some((topology, fp)) = topo else {
        return Err(ck.errs);
    };
    if !ck.errs.is_empty() {
        return Err(ck.errs);
    }
    let Some((variants, cell_variant)) = ck.variants(&cells) else {
        return Err(ck.errs);
    };
    let (mass, mass_tunable) = masses.values(sizes.masses);
    Ok((
        ir::Array {
            name: ck.name.clone(),
            span: a.name.span,
            topology,
            fingerprint: fp,
            variants,
            cell_variant,
            mass,
            controls,
            params: tunables,
            mass_tunable,
        },
        size,
        ck.warnings,
    ))
}

/// How many cells and masses the array has (both 0 when its topology is broken, and then
/// `known` is false: cell and mass numbers are not checked).
#[derive(Clone, Copy)]
struct Sizes {
    cells: usize,
    masses: usize,
    known: bool,
}

impl Sizes {
    fn cell_count(self) -> Option<usize> {
        self.known.then_some(self.cells)
    }
    fn mass_count(self) -> Option<usize> {
        self.known.then_some(self.masses)
    }
}

/// The cell type of every cell: set one by one (`cell N = …;`) or by the default.
struct CellTypes {
    cell_of: Vec<Option<TypeSetting>>,
    default: Option<TypeSetting>,
}

impl CellTypes {
    /// The setting that gives cell `n` its type.
    fn of(&self, n: usize) -> Option<&TypeSetting> {
        self.cell_of[n].as_ref().or(self.default.as_ref())
    }
}

/// The mass values: set one by one (`mass N = …;`) or by the default.
struct Masses {
    default: Option<(Value, Span)>,
    mass: Vec<Option<(Value, Span)>>,
}

impl Masses {
    /// Each mass's value (`None` at the two ends) and the tunable ones' expressions.
    fn values(&self, n_masses: usize) -> (Vec<Option<f64>>, Vec<(usize, ir::Expr)>) {
        let value_of = |m: usize| {
            self.mass[m]
                .as_ref()
                .map(|x| &x.0)
                .or(self.default.as_ref().map(|x| &x.0))
        };
        let inner = 1..n_masses.saturating_sub(1);
        let mass_tunable = inner
            .clone()
            .filter_map(|m| value_of(m).and_then(|v| v.tunable.clone()).map(|e| (m, e)))
            .collect();
        let mass = (0..n_masses)
            .map(|m| {
                if inner.contains(&m) {
                    value_of(m).map(|v| v.value)
                } else {
                    None
                }
            })
            .collect();
        (mass, mass_tunable)
    }
}

/// The checks of one array, one method per part, collecting errors and warnings in order.
struct Checker<'a> {
    cx: &'a Context<'a>,
    a: &'a ast::ArrayDef,
    name: &'a String,
    errs: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    /// The array's params; a tunable one may not take the name of a model variable.
    fn params(&mut self) -> (Scope, ir::TunableParams) {
        let (a, name) = (self.a, self.name);
        let decls: Vec<&ast::ModelParam> = a
            .stmts
            .iter()
            .filter_map(|s| match s {
                ArrayStmt::Param(p) => Some(p),
                _ => None,
            })
            .collect();
        let (scope, tunables) = Scope::declare(format!("array `{name}`"), &decls, &mut self.errs);
        for p in &tunables {
            let clash = END_INPUTS.contains(&p.name.as_str())
                || ["F_L", "F_R"].contains(&p.name.as_str())
                || a.stmts
                    .iter()
                    .any(|s| matches!(s, ArrayStmt::Group(g) if g.name.name == p.name))
                || is_mass_state(&p.name);
            if clash {
                self.errs.push(
                    Diagnostic::error(
                        "E0243",
                        format!("tunable param `{}` has the name of a variable of array `{name}`", p.name),
                    )
                    .at(p.span, "also an input, output or state name")
                    .note("a tunable param is a variable of the compiled model (an FMU parameter): its name must differ from the inputs (`zL`, `zR`, `vL`, `vR`, groups), outputs (`F_L`, `F_R`) and states (`p2`, `v2`, …)")
                    .help("rename the param"),
                );
            }
        }
        (scope, tunables)
    }

    /// The topology, from the fingerprint or the `connect` lines (exactly one of the two),
    /// and the fingerprint (given, or found for the `connect`s if they are layered).
    fn topology(&mut self) -> Option<(Topology, Option<Fingerprint>)> {
        let (a, name) = (self.a, self.name);
        let errs = &mut self.errs;
        let mut fingerprint: Option<(&ast::FingerprintAst, Span)> = None;
        let mut connects: Vec<(&ast::Int, &ast::Int, &ast::Int, Span)> = Vec::new();
        for s in &a.stmts {
            match s {
                ArrayStmt::Fingerprint(f, span) => {
                    if let Some((_, first)) = fingerprint {
                        errs.push(
                            Diagnostic::error(
                                "E0203",
                                format!("array `{name}` has two fingerprints"),
                            )
                            .at(*span, "second fingerprint")
                            .also(first, "first fingerprint"),
                        );
                    } else {
                        fingerprint = Some((f, *span));
                    }
                }
                ArrayStmt::Connect {
                    cell,
                    from,
                    to,
                    span,
                } => connects.push((cell, from, to, *span)),
                _ => {}
            }
        }
        match (fingerprint, connects.is_empty()) {
            (None, true) => {
                errs.push(
                    Diagnostic::error("E0201", format!("array `{name}` has no topology"))
                        .at(a.name.span, "neither a fingerprint nor `connect` lines")
                        .help(
                            "add `fingerprint = [# | 1 ; 1 | #];` or lines like `connect 1: 1 -> 2;`",
                        ),
                );
                None
            }
            (Some((_, span)), false) => {
                errs.push(
                    Diagnostic::error("E0202", format!("array `{name}` has both a fingerprint and `connect` lines"))
                        .at(span, "fingerprint")
                        .also(connects[0].3, "connect")
                        .help("describe the topology one way: a fingerprint for layered arrays, `connect` for any"),
                );
                None
            }
            (Some((f, _)), true) => match Fingerprint::from_ast(f) {
                Ok(fp) => Some((fp.to_topology(), Some(fp))),
                Err(mut d) => {
                    errs.append(&mut d);
                    None
                }
            },
            (None, false) => match topology_from_connects(a, &connects) {
                Ok(t) => {
                    let fp = Fingerprint::from_topology(&t).map(|l| l.fingerprint);
                    Some((t, fp))
                }
                Err(mut d) => {
                    errs.append(&mut d);
                    None
                }
            },
        }
    }

    /// A cell reference `Type(p = v, …)`: the type's index and the param overrides, or
    /// `None` (reported) when the type is unknown or a setting is wrong.
    fn resolve_ref(&mut self, scope: &Scope, r: &ast::CellRef) -> Option<(usize, Vec<Setting>)> {
        let (cx, errs) = (self.cx, &mut self.errs);
        let Some(ti) = cx.cells.iter().position(|c| c.name == r.cell.name) else {
            if !cx.broken.contains(&r.cell.name) {
                let mut d =
                    Diagnostic::error("E0204", format!("unknown cell type `{}`", r.cell.name))
                        .at(r.cell.span, "no cell of this name");
                let names = cx.cells.iter().map(|c| c.name.as_str());
                d = match suggest(&r.cell.name, names) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help(format!("define it with `cell {} {{ … }}`", r.cell.name)),
                };
                errs.push(d);
            }
            return None;
        };
        let ct = &cx.cells[ti];
        let mut overrides: Vec<Setting> = Vec::new();
        let mut ok = true;
        for (p, e) in &r.params {
            let Some(pi) = ct.params.iter().position(|q| q.name == p.name) else {
                errs.push(super::unknown_param(ct, p));
                ok = false;
                continue;
            };
            if let Some(first) = r
                .params
                .iter()
                .find(|(q, _)| q.name == p.name && q.span != p.span)
            {
                if first.0.span.lo < p.span.lo {
                    errs.push(
                        Diagnostic::error("E0102", format!("param `{}` is set twice", p.name))
                            .at(p.span, "second setting")
                            .also(first.0.span, "first setting"),
                    );
                    ok = false;
                    continue;
                }
            }
            match scope.value(e, &format!("the value of `{}`", p.name), true, errs) {
                Ok(v) => overrides.push((pi, v, p.span.to(e.span))),
                Err(()) => ok = false,
            }
        }
        ok.then_some((ti, overrides))
    }

    /// The cell type of every cell, from `cell N = …;` and the default `cell = …;`.
    fn cell_types(&mut self, scope: &Scope, sizes: Sizes) -> CellTypes {
        let (a, name) = (self.a, self.name);
        let mut default_cell: Option<(&ast::CellRef, Span)> = None;
        let mut cell_of: Vec<Option<TypeSetting>> = vec![None; sizes.cells];
        let mut any_cell_error = false;
        for s in &a.stmts {
            match s {
                ArrayStmt::DefaultCell(r, span) => {
                    if let Some((_, first)) = default_cell {
                        self.errs.push(
                            Diagnostic::error(
                                "E0214",
                                format!("array `{name}` sets its default cell twice"),
                            )
                            .at(*span, "second default")
                            .also(first, "first default"),
                        );
                    } else {
                        default_cell = Some((r, *span));
                    }
                }
                ArrayStmt::CellOverride(idx, r, span) => {
                    let resolved = self.resolve_ref(scope, r);
                    any_cell_error |= resolved.is_none();
                    for n in expand(idx, sizes.cell_count(), "cell", name, &mut self.errs) {
                        if let Some((_, _, first)) = &cell_of[n] {
                            self.errs.push(
                                Diagnostic::error(
                                    "E0214",
                                    format!("cell {} is given a type twice", n + 1),
                                )
                                .at(*span, "second setting")
                                .also(*first, "first setting"),
                            );
                        } else if let Some((ti, ov)) = &resolved {
                            cell_of[n] = Some((*ti, ov.clone(), *span));
                        }
                    }
                }
                _ => {}
            }
        }
        let default = default_cell.and_then(|(r, span)| {
            let res = self.resolve_ref(scope, r);
            any_cell_error |= res.is_none();
            res.map(|(t, o)| (t, o, span))
        });
        let missing: Vec<usize> = (0..sizes.cells).filter(|&n| cell_of[n].is_none()).collect();
        if !missing.is_empty() && default.is_none() && !any_cell_error {
            self.errs.push(
                Diagnostic::error(
                    "E0215",
                    format!(
                        "cell{} {} of array `{name}` ha{} no cell type",
                        plural(missing.len()),
                        list(&missing),
                        agree(missing.len(), "s", "ve")
                    ),
                )
                .at(a.name.span, "no default `cell = …;` in this array")
                .help(
                    "add a default like `cell = DampedHill;`, or set each cell with `cell N = …;`",
                ),
            );
        }
        CellTypes { cell_of, default }
    }

    /// The expanded size: the inner masses and each cell's size (a macro-cell's whole
    /// system), E0130 at the cell setting whose cells pass the limit.
    fn size(&self, cells: &CellTypes, sizes: Sizes) -> Result<u64, Diagnostic> {
        let own = sizes.masses.saturating_sub(2) as u64;
        let mut tally = super::size::Tally::new(self.cx.sizes, own);
        // the cells of one setting (its statement) counted together, in statement order
        let mut uses: HashMap<(Span, usize), u64> = HashMap::new();
        for n in 0..sizes.cells {
            if let Some((ti, _, span)) = cells.of(n) {
                *uses.entry((*span, *ti)).or_default() += 1;
            }
        }
        let mut uses: Vec<((Span, usize), u64)> = uses.into_iter().collect();
        uses.sort_by_key(|((span, ti), _)| (span.lo, *ti));
        let what = format!("array `{}`", self.name);
        for ((span, ti), count) in uses {
            let ct = &self.cx.cells[ti];
            tally.add(count, self.cx.sizes.cell(ct), span, &what, &ct.name)?;
        }
        Ok(tally.total())
    }

    /// The mass values, from `mass N = …;` and the default `mass = …;`.
    fn masses(&mut self, scope: &Scope, sizes: Sizes) -> Masses {
        let (a, name, n_masses) = (self.a, self.name, sizes.masses);
        let errs = &mut self.errs;
        let mut default_mass: Option<(Value, Span)> = None;
        let mut default_mass_stmt: Option<Span> = None;
        let mut mass: Vec<Option<(Value, Span)>> = vec![None; n_masses];
        for s in &a.stmts {
            match s {
                ArrayStmt::DefaultMass(e, span) => {
                    if let Some(first) = default_mass_stmt.replace(*span) {
                        errs.push(
                            Diagnostic::error(
                                "E0214",
                                format!("array `{name}` sets its default mass twice"),
                            )
                            .at(*span, "second default")
                            .also(first, "first default"),
                        );
                    } else if let Some(v) = mass_value(scope, e, errs) {
                        default_mass = Some((v, *span));
                    }
                }
                ArrayStmt::MassOverride(idx, e, span) => {
                    let v = mass_value(scope, e, errs);
                    for m in expand(idx, sizes.mass_count(), "mass", name, errs) {
                        if m == 0 || m == n_masses - 1 {
                            self.warnings.push(
                                Diagnostic::warning(
                                    "W0201",
                                    format!("mass {} is the {} end of array `{name}`: its value has no effect", m + 1, if m == 0 { "left" } else { "right" }),
                                )
                                .at(*span, "sets an end mass")
                                .about(name)
                                .note("the ends of a bare array move as its inputs prescribe; attach a load in a `system` to give an end a mass"),
                            );
                        }
                        if let Some((_, first)) = &mass[m] {
                            errs.push(
                                Diagnostic::error(
                                    "E0214",
                                    format!("mass {} is given twice", m + 1),
                                )
                                .at(*span, "second value")
                                .also(*first, "first value"),
                            );
                        } else if let Some(v) = &v {
                            mass[m] = Some((v.clone(), *span));
                        }
                    }
                }
                _ => {}
            }
        }
        let inner_missing: Vec<usize> = (1..n_masses.saturating_sub(1))
            .filter(|&m| mass[m].is_none())
            .collect();
        if !inner_missing.is_empty() && default_mass_stmt.is_none() {
            errs.push(
                Diagnostic::error(
                    "E0217",
                    format!(
                        "mass{} {} of array `{name}` ha{} no value",
                        agree(inner_missing.len(), "", "es"),
                        list(&inner_missing),
                        agree(inner_missing.len(), "s", "ve")
                    ),
                )
                .at(a.name.span, "no default `mass = …;` in this array")
                .help("add a default like `mass = 0.01;` (kg), or set each with `mass N = …;`"),
            );
        }
        Masses {
            default: default_mass,
            mass,
        }
    }

    /// The control inputs: one per `group`, or, in an array without groups, one per input
    /// of every cell.
    fn groups(&mut self, scope: &Scope, cells: &CellTypes, sizes: Sizes) -> Vec<Control> {
        let types: Vec<Option<usize>> =
            (0..sizes.cells).map(|n| cells.of(n).map(|c| c.0)).collect();
        let mut controls: Vec<Control> = Vec::new();
        let mut driven: Driven = HashMap::new();
        let mut group_names: HashMap<&str, Span> = HashMap::new();
        let mut any_group = false;
        for s in &self.a.stmts {
            let ArrayStmt::Group(g) = s else { continue };
            any_group = true;
            if let Some(c) = self.group(scope, g, &types, sizes, &mut group_names, &mut driven) {
                controls.push(c);
            }
        }
        if !any_group {
            for (n, ty) in types.iter().enumerate() {
                let Some(ti) = *ty else { continue };
                for (i, inp) in self.cx.cells[ti].inputs.iter().enumerate() {
                    controls.push(Control {
                        name: format!("{}[{}]", inp.name, n + 1),
                        span: self.a.name.span,
                        targets: vec![ControlTarget { cell: n, input: i }],
                        gain: 1.0,
                    });
                }
            }
        } else if self.errs.is_empty() {
            self.warn_idle(&types, &driven);
        }
        controls
    }

    /// One `group`: its name, gain and the cell inputs it drives.
    fn group(
        &mut self,
        scope: &Scope,
        g: &'a ast::GroupDef,
        types: &[Option<usize>],
        sizes: Sizes,
        group_names: &mut HashMap<&'a str, Span>,
        driven: &mut Driven,
    ) -> Option<Control> {
        let gname = g.name.name.as_str();
        if END_INPUTS.contains(&gname) {
            self.errs.push(
                Diagnostic::error("E0101", format!("`{gname}` is a reserved name"))
                    .at(g.name.span, "names an end input of the array")
                    .note("`zL`, `zR`, `vL`, `vR` are the end positions and velocities")
                    .help("choose another group name"),
            );
            return None;
        }
        if let Some(first) = group_names.get(gname) {
            self.errs.push(
                Diagnostic::error("E0218", format!("group `{gname}` is defined twice"))
                    .at(g.name.span, "second group of this name")
                    .also(*first, "first defined here"),
            );
            return None;
        }
        group_names.insert(gname, g.name.span);
        if g.members.is_empty() {
            self.errs.push(
                Diagnostic::error("E0223", format!("group `{gname}` drives no cells"))
                    .at(g.members_span, "empty list")
                    .help("list cell numbers, e.g. `[1, 2]` or `[3..6]`"),
            );
            return None;
        }
        let gain = match &g.gain {
            Some(e) => {
                scope
                    .value(
                        e,
                        &format!("the gain of group `{gname}`"),
                        false,
                        &mut self.errs,
                    )
                    .ok()?
                    .value
            }
            None => 1.0,
        };
        let targets = self.group_targets(g, types, sizes, driven);
        Some(Control {
            name: gname.to_string(),
            span: g.name.span,
            targets,
            gain,
        })
    }

    /// The (cell, input) pairs group `g` drives: each listed cell once, each input driven
    /// by one group only.
    fn group_targets(
        &mut self,
        g: &ast::GroupDef,
        types: &[Option<usize>],
        sizes: Sizes,
        driven: &mut Driven,
    ) -> Vec<ControlTarget> {
        let gname = g.name.name.as_str();
        let mut targets = Vec::new();
        let mut seen_here: HashMap<usize, ()> = HashMap::new();
        let mut said_which = false;
        for n in expand(
            &g.members,
            sizes.cell_count(),
            "cell",
            self.name,
            &mut self.errs,
        ) {
            if seen_here.insert(n, ()).is_some() {
                self.errs.push(
                    Diagnostic::error(
                        "E0219",
                        format!("group `{gname}` lists cell {} twice", n + 1),
                    )
                    .at(g.members_span, format!("cell {} appears twice", n + 1)),
                );
                continue;
            }
            let Some(ti) = types[n] else { continue };
            let ct = &self.cx.cells[ti];
            let Some(input) = self.driven_input(g, n, ct, &mut said_which) else {
                continue;
            };
            if let Some((other, first)) = driven.get(&(n, input)) {
                self.errs.push(
                    Diagnostic::error("E0219", format!("input `{}` of cell {} is driven by two groups: `{other}` and `{gname}`", ct.inputs[input].name, n + 1))
                        .at(g.members_span, format!("cell {} again", n + 1))
                        .also(*first, format!("already in group `{other}`"))
                        .help("each cell input has one control; remove the cell from one group"),
                );
                continue;
            }
            driven.insert((n, input), (gname.to_string(), g.members_span));
            targets.push(ControlTarget { cell: n, input });
        }
        targets
    }

    /// Which input of cell `n` (of type `ct`) group `g` drives: the one its `drives` names,
    /// or the cell's only one. `said_which` keeps "must say which" to once per group.
    fn driven_input(
        &mut self,
        g: &ast::GroupDef,
        n: usize,
        ct: &ir::CellType,
        said_which: &mut bool,
    ) -> Option<usize> {
        let gname = g.name.name.as_str();
        match (&g.drives, ct.inputs.len()) {
            (_, 0) => {
                self.errs.push(
                    Diagnostic::error(
                        "E0220",
                        format!("group `{gname}` drives cell {}, which has no input", n + 1),
                    )
                    .at(g.members_span, format!("cell {} is a `{}`", n + 1, ct.name))
                    .also(ct.span, format!("`{}` declares no `input`", ct.name))
                    .help("remove the cell from the group, or give its cell type an `input`"),
                );
                None
            }
            (Some(d), _) => match ct.inputs.iter().position(|i| i.name == d.name) {
                Some(i) => Some(i),
                None => {
                    self.errs.push(
                        Diagnostic::error(
                            "E0221",
                            format!("cell {} (`{}`) has no input `{}`", n + 1, ct.name, d.name),
                        )
                        .at(d.span, "no such input")
                        .note(format!(
                            "its inputs are {}",
                            ct.inputs
                                .iter()
                                .map(|i| format!("`{}`", i.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )),
                    );
                    None
                }
            },
            (None, 1) => Some(0),
            (None, _) if *said_which => None,
            (None, _) => {
                *said_which = true;
                self.errs.push(
                    Diagnostic::error("E0222", format!("cell {} (`{}`) has several inputs: group `{gname}` must say which it drives", n + 1, ct.name))
                        .at(g.span, "no `drives`")
                        .help(format!("add `drives {}` (or another input) before the `;`", ct.inputs[0].name)),
                );
                None
            }
        }
    }

    /// W0202: cells with an input that no group drives.
    fn warn_idle(&mut self, types: &[Option<usize>], driven: &Driven) {
        let name = self.name;
        let idle: Vec<usize> = (0..types.len())
            .filter(|&n| {
                types[n].is_some_and(|ti| {
                    (0..self.cx.cells[ti].inputs.len()).any(|i| !driven.contains_key(&(n, i)))
                })
            })
            .collect();
        if !idle.is_empty() {
            self.warnings.push(
                Diagnostic::warning(
                    "W0202",
                    format!(
                        "cell{} {} of array `{name}` {} in no group: {} input stays 0",
                        plural(idle.len()),
                        list(&idle),
                        agree(idle.len(), "is", "are"),
                        agree(idle.len(), "its", "their")
                    ),
                )
                .at(self.a.name.span, "some cell inputs are not driven")
                .about(name)
                .help("add the cells to a group if they should be controlled"),
            );
        }
    }

    /// The cell variants (identical cells share one) and each cell's variant; `None` once an
    /// error is reported.
    fn variants(&mut self, cells: &CellTypes) -> Option<(Vec<CellVariant>, Vec<ir::VariantId>)> {
        let mut variants: Vec<CellVariant> = Vec::new();
        let mut index: HashMap<(usize, Vec<u64>, String), ir::VariantId> = HashMap::new();
        let mut cell_variant = Vec::with_capacity(cells.cell_of.len());
        for n in 0..cells.cell_of.len() {
            // `None`: the cell's type failed its own checks; those errors are reported there.
            let (ti, ov, at) = cells.of(n).map(|(t, o, at)| (*t, o.as_slice(), *at))?;
            let ct = &self.cx.cells[ti];
            let values: Vec<(usize, f64)> = ov.iter().map(|s| (s.0, s.1.value)).collect();
            let params = ct.eval_params(&values);
            let tunable_key = format!(
                "{:?}",
                ov.iter().map(|s| (s.0, &s.1.tunable)).collect::<Vec<_>>()
            );
            let key = (
                ti,
                params.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                tunable_key,
            );
            let v = match index.get(&key) {
                Some(&v) => v,
                None => {
                    let variant = self.variant(n, ti, ov, &params, at)?;
                    let v = ir::VariantId(variants.len());
                    variants.push(variant);
                    index.insert(key, v);
                    v
                }
            };
            cell_variant.push(v);
        }
        Some((variants, cell_variant))
    }

    /// A new variant, for cell `n` of type `ti` with overrides `ov` set at `at`: its params
    /// are finite and it can start.
    fn variant(
        &mut self,
        n: usize,
        ti: usize,
        ov: &[Setting],
        params: &[f64],
        at: Span,
    ) -> Option<CellVariant> {
        let ct = &self.cx.cells[ti];
        if let Some((p, val)) = ct.params.iter().zip(params).find(|(_, v)| !v.is_finite()) {
            self.errs.push(
                Diagnostic::error(
                    "E0118",
                    format!("param `{}` of cell {} evaluates to {val}", p.name, n + 1),
                )
                .at(at, "with these settings")
                .also(p.span, "defined here"),
            );
            return None;
        }
        let variant = params::variant(ir::CellTypeId(ti), ct, ov, &mut self.errs)?;
        let start_errs = super::can_start::check(ct, &variant, at, &format!("cell {}", n + 1));
        if !start_errs.is_empty() {
            self.errs.extend(start_errs);
            return None;
        }
        Some(variant)
    }
}

/// Which group drives each (cell, input), and where.
type Driven = HashMap<(usize, usize), (String, Span)>;

/// Whether `name` is the name of an inner mass's position or velocity state (`p2`, `v10`).
fn is_mass_state(name: &str) -> bool {
    let mut c = name.chars();
    matches!(c.next(), Some('p' | 'v'))
        && c.clone().next().is_some()
        && c.all(|d| d.is_ascii_digit())
}

/// A mass: positive (at the defaults of the tunable params it may use).
pub(crate) fn mass_value(
    scope: &Scope,
    e: &ast::Expr,
    errs: &mut Vec<Diagnostic>,
) -> Option<Value> {
    match scope.value(e, "a mass", true, errs) {
        Ok(v) if v.value > 0.0 => Some(v),
        Ok(Value { value: v, .. }) => {
            errs.push(
                Diagnostic::error("E0216", format!("a mass must be positive, not {v}"))
                    .at(e.span, "not a positive mass")
                    .note("massless junctions are not supported yet: give every inner mass a small positive value (kg)"),
            );
            None
        }
        Err(()) => None,
    }
}

/// 0-based indices of an index list, reporting numbers out of `1..=count`.
/// With `count` unknown (no valid topology) nothing is expanded or range-checked.
fn expand(
    items: &[IndexItem],
    count: Option<usize>,
    what: &str,
    array: &str,
    errs: &mut Vec<Diagnostic>,
) -> Vec<usize> {
    let mut out = Vec::new();
    let Some(count) = count else {
        return out;
    };
    let check = |i: &ast::Int, errs: &mut Vec<Diagnostic>| -> bool {
        if i.value == 0 {
            errs.push(
                Diagnostic::error(
                    "E0207",
                    format!(
                        "{} are numbered from 1",
                        if what == "mass" { "masses" } else { "cells" }
                    ),
                )
                .at(i.span, format!("there is no {what} 0"))
                .help(format!("the first {what} is {what} 1")),
            );
            false
        } else if i.value as usize > count {
            let plural_what = if what == "mass" { "masses" } else { "cells" };
            errs.push(
                Diagnostic::error(
                    "E0213",
                    format!("there is no {what} {} in array `{array}`", i.value),
                )
                .at(
                    i.span,
                    format!("out of range: the array has {count} {plural_what}"),
                )
                .help(format!("{plural_what} are numbered 1 to {count}")),
            );
            false
        } else {
            true
        }
    };
    for it in items {
        match it {
            IndexItem::One(i) => {
                if check(i, errs) {
                    out.push(i.value as usize - 1);
                }
            }
            IndexItem::Range(lo, hi, span) => {
                if lo.value > hi.value {
                    errs.push(
                        Diagnostic::error(
                            "E0224",
                            format!("empty range {}..{}", lo.value, hi.value),
                        )
                        .at(*span, "the first number is larger than the last")
                        .help(format!("write `{}..{}`", hi.value, lo.value)),
                    );
                    continue;
                }
                if check(lo, errs) & check(hi, errs) {
                    out.extend(lo.value as usize - 1..hi.value as usize);
                }
            }
        }
    }
    out
}

fn topology_from_connects(
    a: &ast::ArrayDef,
    connects: &[(&ast::Int, &ast::Int, &ast::Int, Span)],
) -> Result<Topology, Vec<Diagnostic>> {
    let mut errs = Vec::new();
    let n_cells = connects
        .iter()
        .map(|c| c.0.value as usize)
        .max()
        .unwrap_or(0);
    let n_masses = connects
        .iter()
        .map(|c| c.1.value.max(c.2.value) as usize)
        .max()
        .unwrap_or(0);
    // Numbers far beyond the count of `connect` lines leave gaps: say so without
    // allocating for them.
    let absurd = |top: usize, have: usize| top > 4 * have + 64;
    if absurd(n_cells, connects.len()) || absurd(n_masses, 2 * connects.len()) {
        let (what, top, have) = if absurd(n_cells, connects.len()) {
            ("cells", n_cells, connects.len())
        } else {
            ("masses", n_masses, 2 * connects.len())
        };
        let at = connects
            .iter()
            .find(|c| c.0.value as usize == top || c.1.value.max(c.2.value) as usize == top)
            .map_or(a.name.span, |c| c.3);
        errs.push(
            Diagnostic::error(
                "E0209",
                format!("array `{}` numbers its {what} up to {top}, but its {} `connect` line{} can join at most {have}", a.name.name, connects.len(), plural(connects.len())),
            )
            .at(at, format!("{what} up to {top}"))
            .help(format!("number the {what} 1, 2, … without gaps")),
        );
        return Err(errs);
    }
    let ends = connect_ends(connects, n_cells, &mut errs);
    let unconnected: Vec<usize> = (0..n_cells).filter(|&n| ends[n].is_none()).collect();
    if !unconnected.is_empty() && errs.is_empty() {
        errs.push(
            Diagnostic::error(
                "E0209",
                format!(
                    "cell{} {} of array `{}` ha{} no left or right mass",
                    plural(unconnected.len()),
                    list(&unconnected),
                    a.name.name,
                    agree(unconnected.len(), "s", "ve")
                ),
            )
            .at(
                a.name.span,
                format!("cells are numbered 1 to {n_cells} here"),
            )
            .help("add a `connect N: from -> to;` line for each, or renumber the cells"),
        );
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let t = Topology {
        masses: n_masses,
        left: ends.iter().map(|e| e.expect("checked").0).collect(),
        right: ends.iter().map(|e| e.expect("checked").1).collect(),
    };
    errs.extend(topology_errors(a, connects, &t));
    if errs.is_empty() {
        Ok(t)
    } else {
        Err(errs)
    }
}

/// Each cell's left and right mass (0-based) and its `connect` line, from the `connect`s;
/// numbers 0, a cell on one mass and a cell connected twice go to `errs`.
fn connect_ends(
    connects: &[(&ast::Int, &ast::Int, &ast::Int, Span)],
    n_cells: usize,
    errs: &mut Vec<Diagnostic>,
) -> Vec<Option<(usize, usize, Span)>> {
    let mut ends: Vec<Option<(usize, usize, Span)>> = vec![None; n_cells];
    for &(cell, from, to, span) in connects {
        let mut ok = true;
        for (i, what) in [(cell, "cell"), (from, "mass"), (to, "mass")] {
            if i.value == 0 {
                let whats = if what == "mass" { "masses" } else { "cells" };
                errs.push(
                    Diagnostic::error("E0207", format!("{whats} are numbered from 1"))
                        .at(i.span, format!("there is no {what} 0")),
                );
                ok = false;
            }
        }
        if !ok {
            continue;
        }
        let n = cell.value as usize - 1;
        if from.value == to.value {
            errs.push(
                Diagnostic::error(
                    "E0210",
                    format!("cell {} connects mass {} to itself", cell.value, from.value),
                )
                .at(span, "both ends on one mass")
                .help("a cell joins two different masses"),
            );
            continue;
        }
        if let Some((_, _, first)) = ends[n] {
            errs.push(
                Diagnostic::error("E0208", format!("cell {} is connected twice", cell.value))
                    .at(cell.span, "second connection")
                    .also(first, "first connection")
                    .help("each cell has exactly one left and one right mass"),
            );
            continue;
        }
        ends[n] = Some((from.value as usize - 1, to.value as usize - 1, span));
    }
    ends
}

/// What [`Topology::validate`] finds wrong with the topology of `a`, as diagnostics that
/// point at the array or at a `connect` line touching the mass.
fn topology_errors(
    a: &ast::ArrayDef,
    connects: &[(&ast::Int, &ast::Int, &ast::Int, Span)],
    t: &Topology,
) -> Vec<Diagnostic> {
    let n_masses = t.masses;
    let mut errs = Vec::new();
    let touching = |m: usize| {
        connects
            .iter()
            .find(|c| c.1.value as usize == m + 1 || c.2.value as usize == m + 1)
            .map_or(a.name.span, |c| c.3)
    };
    for e in t.validate() {
        errs.push(match e {
            TopologyError::TooFewMasses | TopologyError::SelfLoop { .. } => {
                Diagnostic::error("E0210", "an array needs two distinct end masses").at(a.name.span, "here")
            }
            TopologyError::Unconnected { mass } => Diagnostic::error(
                "E0211",
                format!("mass {} of array `{}` is connected to no cell", mass + 1, a.name.name),
            )
            .at(a.name.span, format!("masses are numbered 1 to {n_masses} here"))
            .help("connect it, or renumber the masses so that they run 1, 2, …, M without gaps"),
            TopologyError::OffPath { mass } => Diagnostic::error(
                "E0212",
                format!(
                    "mass {} of array `{}` is on no path from the left end (mass 1) to the right end (mass {n_masses})",
                    mass + 1,
                    a.name.name
                ),
            )
            .at(touching(mass), format!("mass {} hangs here", mass + 1))
            .note("cells run from their left mass to their right mass; every mass must lie between the ends")
            .help("connect it onward towards the right end, or remove it"),
        });
    }
    errs
}

/// `1, 2, 5` (1-based) from 0-based indices, cut short for long lists.
fn list(idx: &[usize]) -> String {
    let mut s: Vec<String> = idx.iter().take(8).map(|i| (i + 1).to_string()).collect();
    if idx.len() > 8 {
        s.push(format!("… ({} in all)", idx.len()));
    }
    s.join(", ")
}
