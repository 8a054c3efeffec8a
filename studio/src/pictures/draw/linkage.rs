//! A system's linkage drawn at a posture: the ground (a hatched base at the world origin),
//! each link as a bar from its joint to its far end, revolute joints as circles, prismatic
//! joints as a rail along their axis with the body as a block, the points (dots with their
//! names), every path as a polyline through the points it uses at that posture (coloured,
//! with a legend naming the path and the elements along it), gravity as an arrow and the
//! posture as the caption.
//!
//! Every position comes from the stamped model, not from a second kinematics: the system is
//! stamped with extra geometric outputs (each point's `x`, `z`; a point at each link's joint
//! and far end, and on each rail; each path's length) and its mechanism tape is evaluated at
//! the posture. Which conditional via points a path uses is read from the stamped length:
//! of the polylines through the origin, the always-used via points, any subset of the
//! conditional ones and the insertion, the one drawn is the one whose length is the stamped
//! model's (to 1e-9), so the drawing follows the wrapping rule exactly as the simulation
//! evaluates it.
//!
//! World x is drawn to the right and z up (SVG's y points down, so it is flipped). Joint and
//! point positions are written with six decimals, and the linkage's group carries
//! `data-origin-x`, `data-origin-y` (where the world origin is) and `data-scale` (pixels per
//! metre), so the geometry can be checked from the file alone.

use std::fmt::Write as _;

use cellc::ir::{self, Expr, Joint, MVar, Module, Named, NodeKind, OutputKind, System, Var};

use super::{esc, n, DrawError, Picture};

/// Path colours (lines).
const LINES: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];
/// The larger extent of the linkage, in pixels.
const FIT: f64 = 440.0;
/// Room around the linkage (labels), pixels.
const PAD: f64 = 46.0;
/// Height of the title and caption.
const HEAD: f64 = 50.0;
/// The most conditional via points on one path whose combinations are tried.
pub(super) const MAX_CONDITIONAL: usize = 16;

type P2 = [f64; 2];

/// How a link is jointed, for the drawing.
enum LinkKind {
    Revolute,
    /// The rail: its base (the joint's point on the parent) and unit direction.
    Prismatic {
        base: P2,
        dir: P2,
    },
}

struct LinkGeo {
    name: String,
    coord: String,
    joint: P2,
    tip: P2,
    length: f64,
    kind: LinkKind,
}

struct PathGeo {
    name: String,
    elements: Vec<String>,
    /// The points in use at this posture (indices into [`Linkage::points`]), in order.
    used: Vec<usize>,
    length: f64,
}

/// A linkage evaluated at a posture, ready to be drawn at any place.
pub(crate) struct Linkage {
    system: String,
    caption: String,
    gravity: f64,
    /// The system's points: name and world position.
    points: Vec<(String, P2)>,
    /// Per point: whether it is a via point that no path uses at this posture.
    unused_via: Vec<bool>,
    links: Vec<LinkGeo>,
    paths: Vec<PathGeo>,
}

fn dist(a: P2, b: P2) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

/// A number with at most six decimals, no trailing zeros (the positions of the linkage).
fn n6(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A point fixed in `link`'s frame (None: the world's), added to `mech`; its index.
fn add_point(
    mech: &mut ir::Mechanism,
    span: cellc::diagnostics::Span,
    link: Option<usize>,
    at: P2,
) -> usize {
    mech.points.push(Named {
        name: format!("#draw{}", mech.points.len()),
        span,
        value: ir::Point { link, at },
    });
    mech.points.len() - 1
}

/// A geometric output `v` added to system `s`; its output row.
fn add_output(s: &mut System, v: MVar) -> usize {
    s.mech_outputs.push(Expr::Var(Var::Mech(v)));
    let k = s.mech_outputs.len() - 1;
    s.outputs.push(Named {
        name: format!("#draw{k}"),
        span: s.span,
        value: OutputKind::Mech(k),
    });
    s.outputs.len() - 1
}

/// The posture text of coordinate `c` at value `v`: degrees for a revolute joint's angle,
/// metres for a prismatic one's travel, the bare value otherwise.
fn posture_text(mech: &ir::Mechanism, c: usize, v: f64) -> String {
    let revolute = mech
        .links
        .iter()
        .any(|l| matches!(l.value.joint, Joint::Revolute { coord, .. } if coord == c));
    let prismatic = mech
        .links
        .iter()
        .any(|l| matches!(l.value.joint, Joint::Prismatic { coord, .. } if coord == c));
    let name = &mech.coords[c].name;
    if revolute {
        format!("{name} = {}°", n(v.to_degrees()))
    } else if prismatic {
        format!("{name} = {} m", n6(v))
    } else {
        format!("{name} = {}", n6(v))
    }
}

/// The points added for a link: its joint, its far end and, for a prismatic joint, its
/// rail (its base, a point one axis further unless the axis is the world's, and the axis).
type LinkPoints = (usize, usize, Option<(usize, Option<usize>, P2)>);

/// The geometric outputs the drawing reads, as [`add_draw_outputs`] added them.
struct DrawOutputs {
    /// How many points the system itself has (the drawing's come after them).
    n_user: usize,
    /// Per link, the points added for it.
    link_pts: Vec<LinkPoints>,
    /// Per point, the output rows of its x and z.
    rows: Vec<[usize; 2]>,
    /// Per path, the output row of its length.
    length_rows: Vec<usize>,
}

/// The posture `at` as (coordinate, value) pairs: every name a coordinate of `sys`, every
/// value finite, no coordinate twice.
fn posture_set(sys: &System, at: &[(String, f64)]) -> Result<Vec<(usize, f64)>, DrawError> {
    let mech = &sys.mechanism;
    let names: Vec<&str> = mech.coords.iter().map(|c| c.name.as_str()).collect();
    let mut set: Vec<(usize, f64)> = Vec::new();
    for (name, v) in at {
        let Some(c) = names.iter().position(|c| c == name) else {
            return Err(DrawError::NoCoordinate {
                system: sys.name.clone(),
                name: name.clone(),
                coords: names.iter().map(|c| c.to_string()).collect(),
            });
        };
        if !v.is_finite() {
            return Err(DrawError::NotFinite {
                name: name.clone(),
                value: *v,
            });
        }
        if set.iter().any(|&(k, _)| k == c) {
            return Err(DrawError::GivenTwice { name: name.clone() });
        }
        set.push((c, *v));
    }
    Ok(set)
}

/// System `s` with the geometry the drawing needs: a point at each link's joint and far
/// end and on each rail, and as outputs every point's x and z and every path's length.
fn add_draw_outputs(s: &mut System) -> DrawOutputs {
    let span = s.span;
    let n_user = s.mechanism.points.len();
    let mut link_pts = Vec::new();
    for l in 0..s.mechanism.links.len() {
        let link = s.mechanism.links[l].value.clone();
        let joint = add_point(&mut s.mechanism, span, Some(l), [0.0, 0.0]);
        let tip = add_point(&mut s.mechanism, span, Some(l), [0.0, -link.length]);
        let rail = match link.joint {
            Joint::Revolute { .. } => None,
            Joint::Prismatic {
                at, axis, world, ..
            } => {
                let base = add_point(&mut s.mechanism, span, link.parent, at);
                let along = (!world).then(|| {
                    add_point(
                        &mut s.mechanism,
                        span,
                        link.parent,
                        [at[0] + axis[0], at[1] + axis[1]],
                    )
                });
                Some((base, along, axis))
            }
        };
        link_pts.push((joint, tip, rail));
    }
    let rows: Vec<[usize; 2]> = (0..s.mechanism.points.len())
        .map(|p| {
            [
                add_output(s, MVar::PointX(p)),
                add_output(s, MVar::PointZ(p)),
            ]
        })
        .collect();
    let length_rows: Vec<usize> = (0..s.mechanism.paths.len())
        .map(|p| add_output(s, MVar::Length(p)))
        .collect();
    DrawOutputs {
        n_user,
        link_pts,
        rows,
        length_rows,
    }
}

/// Every point's world position (the system's and the drawing's), read from the outputs;
/// an error for one that is not finite.
fn world_positions(
    mech: &ir::Mechanism,
    out: &DrawOutputs,
    value: &dyn Fn(usize) -> Result<f64, DrawError>,
    posture: &str,
) -> Result<Vec<P2>, DrawError> {
    let mut world = Vec::with_capacity(out.rows.len());
    for (p, r) in out.rows.iter().enumerate() {
        let pos = [value(r[0])?, value(r[1])?];
        if !pos.iter().all(|v| v.is_finite()) {
            let name = if p < out.n_user {
                mech.points[p].name.clone()
            } else {
                "a link's joint".to_string()
            };
            return Err(DrawError::PointNotFinite {
                point: name,
                posture: posture.to_string(),
            });
        }
        world.push(pos);
    }
    Ok(world)
}

/// Every link placed: its joint, far end and coordinate, and a prismatic joint's rail.
fn link_geos(mech: &ir::Mechanism, link_pts: &[LinkPoints], world: &[P2]) -> Vec<LinkGeo> {
    mech.links
        .iter()
        .zip(link_pts)
        .map(|(l, &(joint, tip, rail))| {
            let coord = match l.value.joint {
                Joint::Revolute { coord, .. } | Joint::Prismatic { coord, .. } => coord,
            };
            let kind = match rail {
                None => LinkKind::Revolute,
                Some((b, along, axis)) => {
                    let base = world[b];
                    let d = match along {
                        Some(a) => [world[a][0] - base[0], world[a][1] - base[1]],
                        None => axis,
                    };
                    let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-300);
                    LinkKind::Prismatic {
                        base,
                        dir: [d[0] / len, d[1] / len],
                    }
                }
            };
            LinkGeo {
                name: l.name.clone(),
                coord: mech.coords[coord].name.clone(),
                joint: world[joint],
                tip: world[tip],
                length: l.value.length,
                kind,
            }
        })
        .collect()
}

/// The points `path` runs through at this posture: of the polylines through its ends, its
/// always-used via points and any subset of its conditional ones, the one whose length is
/// the `stamped` one. Its via points are marked in `via`.
fn used_points(
    path: &Named<ir::Path>,
    world: &[P2],
    stamped: f64,
    posture: &str,
    via: &mut [bool],
) -> Result<Vec<usize>, DrawError> {
    let pts = &path.value.points;
    if pts.len() < 2 {
        return Ok(pts.iter().map(|pp| pp.point).collect());
    }
    let middle = &pts[1..pts.len() - 1];
    let cond: Vec<usize> = (0..middle.len())
        .filter(|&k| middle[k].wraps.is_some())
        .collect();
    if cond.len() > MAX_CONDITIONAL {
        return Err(DrawError::TooManyConditional {
            path: path.name.clone(),
            count: cond.len(),
        });
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    for mask in 0u32..(1u32 << cond.len()) {
        let mut seq = vec![pts[0].point];
        for (k, pp) in middle.iter().enumerate() {
            let on = match cond.iter().position(|&c| c == k) {
                Some(bit) => mask & (1 << bit) != 0,
                None => true,
            };
            if on {
                seq.push(pp.point);
            }
        }
        seq.push(pts[pts.len() - 1].point);
        let l: f64 = seq.windows(2).map(|w| dist(world[w[0]], world[w[1]])).sum();
        let d = (l - stamped).abs();
        if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, seq));
        }
    }
    let (d, seq) = best.unwrap_or((f64::INFINITY, Vec::new()));
    if d.is_nan() || d > 1e-9 * (1.0 + stamped.abs()) {
        return Err(DrawError::NoPolyline {
            path: path.name.clone(),
            length: stamped,
            posture: posture.to_string(),
        });
    }
    for pp in middle {
        via[pp.point] = true;
    }
    Ok(seq)
}

/// The names of the elements of `sys` with an end on path `p`.
fn path_elements(sys: &System, p: usize) -> Vec<String> {
    sys.elements
        .iter()
        .filter(|e| {
            [e.left, e.right].iter().any(|nd| {
                matches!(sys.nodes[nd.index()].value, NodeKind::Path { path: q, .. } if q == p)
            })
        })
        .map(|e| e.name.clone())
        .collect()
}

/// Every path at this posture (its length read from the outputs, the points it uses), and
/// per point of the system whether it is a via point that no path uses.
fn path_geos(
    sys: &System,
    world: &[P2],
    out: &DrawOutputs,
    value: &dyn Fn(usize) -> Result<f64, DrawError>,
    posture: &str,
) -> Result<(Vec<PathGeo>, Vec<bool>), DrawError> {
    let mech = &sys.mechanism;
    let n_user = out.n_user;
    let mut paths = Vec::new();
    let mut used_any = vec![false; n_user];
    let mut via = vec![false; n_user];
    for (p, path) in mech.paths.iter().enumerate() {
        let stamped = value(out.length_rows[p])?;
        if !stamped.is_finite() {
            return Err(DrawError::PathNotFinite {
                path: path.name.clone(),
                posture: posture.to_string(),
            });
        }
        let used = used_points(path, world, stamped, posture, &mut via)?;
        for &k in &used {
            used_any[k] = true;
        }
        paths.push(PathGeo {
            name: path.name.clone(),
            elements: path_elements(sys, p),
            used,
            length: stamped,
        });
    }
    let unused_via = (0..n_user).map(|k| via[k] && !used_any[k]).collect();
    Ok((paths, unused_via))
}

/// Where the world is on the page: the origin's place and pixels per metre (world z up,
/// page y down).
#[derive(Clone, Copy)]
struct Frame {
    ox: f64,
    oy: f64,
    scale: f64,
}

impl Frame {
    /// A world position on the page.
    fn px(&self, p: P2) -> (f64, f64) {
        (self.ox + self.scale * p[0], self.oy - self.scale * p[1])
    }

    /// A world position on the page as text, to six decimals.
    fn xy(&self, p: P2) -> (String, String) {
        let (x, y) = self.px(p);
        (n6(x), n6(y))
    }
}

/// The ground: a hatched base above the world origin.
fn write_ground(s: &mut String, f: Frame) {
    let (gx, gy) = f.px([0.0, 0.0]);
    let _ = write!(
        s,
        "<g class=\"ground\"><path d=\"M{} {} L{} {} L{} {} Z\" fill=\"#ddd\" stroke=\"#333\"/>\
         <line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#333\" stroke-width=\"2\"/>",
        n(gx),
        n(gy),
        n(gx - 9.0),
        n(gy - 12.0),
        n(gx + 9.0),
        n(gy - 12.0),
        n(gx - 18.0),
        n(gy - 12.0),
        n(gx + 18.0),
        n(gy - 12.0)
    );
    for k in 0..6 {
        let x = gx - 16.0 + 6.0 * k as f64;
        let _ = write!(
            s,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#555\"/>",
            n(x),
            n(gy - 12.0),
            n(x + 5.0),
            n(gy - 19.0)
        );
    }
    let _ = writeln!(s, "</g>");
}

impl Linkage {
    /// The linkage of `sys` (a system of `module`) at the posture `at` (coordinates by name;
    /// the others keep their initial values).
    pub(crate) fn new(
        module: &Module,
        sys: &System,
        at: &[(String, f64)],
    ) -> Result<Linkage, DrawError> {
        let mech = &sys.mechanism;
        if mech.is_empty() {
            return Err(DrawError::NoCoordinates {
                system: sys.name.clone(),
            });
        }
        let set = posture_set(sys, at)?;
        let Some(si) = module.system_id(&sys.name) else {
            return Err(DrawError::NoSystem {
                name: sys.name.clone(),
            });
        };
        // the system again, with the geometry the drawing needs as outputs
        let mut work = module.clone();
        let out = add_draw_outputs(&mut work.systems[si.index()]);
        let ss = cellc::stamp::stamp(&work, &sys.name).map_err(DrawError::Stamp)?;
        let m = &ss.mechanism;
        let mut x = ss.x0.clone();
        for &(c, v) in &set {
            x[m.coords[c].0] = v;
        }
        let mut buf = vec![0.0; m.work_len().0];
        m.eval(&x, &ss.param_defaults(), &mut buf);
        let base = m.layout().outputs;
        let value = |row: usize| -> Result<f64, DrawError> {
            let k = m
                .outputs
                .iter()
                .position(|&r| r == row)
                .ok_or(DrawError::MissingOutput { row })?;
            Ok(m.value(&buf, base + k))
        };
        let posture = m.posture(&x);
        let world = world_positions(mech, &out, &value, &posture)?;
        let links = link_geos(mech, &out.link_pts, &world);
        let (paths, unused_via) = path_geos(sys, &world, &out, &value, &posture)?;
        let caption = (0..mech.coords.len())
            .map(|c| posture_text(mech, c, x[m.coords[c].0]))
            .collect::<Vec<_>>()
            .join(", ");
        Ok(Linkage {
            system: sys.name.clone(),
            caption,
            gravity: mech.gravity,
            points: mech
                .points
                .iter()
                .zip(&world)
                .map(|(p, &w)| (p.name.clone(), w))
                .collect(),
            unused_via,
            links,
            paths,
        })
    }
    /// The world positions the drawing must hold.
    fn extent(&self) -> (P2, P2) {
        let mut lo = [0.0f64, 0.0];
        let mut hi = [0.0f64, 0.0];
        let mut add = |p: P2| {
            for i in 0..2 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        };
        for (_, p) in &self.points {
            add(*p);
        }
        for l in &self.links {
            add(l.joint);
            add(l.tip);
            if let LinkKind::Prismatic { base, .. } = l.kind {
                add(base);
            }
        }
        (lo, hi)
    }

    /// The drawing with its top left corner at (x0, y0).
    pub(crate) fn picture(&self, x0: f64, y0: f64) -> Picture {
        let (lo, hi) = self.extent();
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let scale = if span > 1e-9 { FIT / span } else { 1000.0 };
        let f = Frame {
            ox: x0 + PAD - scale * lo[0],
            oy: y0 + HEAD + PAD + scale * hi[1],
            scale,
        };
        let draw_w = scale * (hi[0] - lo[0]) + 2.0 * PAD;
        let draw_h = scale * (hi[1] - lo[1]) + 2.0 * PAD;
        let title = format!("linkage of {}", self.system);
        let mut s = String::new();
        self.write_heading(&mut s, f, x0, y0, &title);
        write_ground(&mut s, f);
        self.write_links(&mut s, f);
        self.write_paths(&mut s, f);
        self.write_joints(&mut s, f);
        self.write_points(&mut s, f);
        let width = self.write_gravity(&mut s, x0, y0, draw_w);
        let (y, text_w) = self.write_legend(&mut s, x0, y0 + HEAD + draw_h + 6.0, &title);
        let _ = writeln!(s, "</g>");
        Picture {
            width: width.max(text_w),
            height: y - y0 + 4.0,
            body: s,
        }
    }

    /// The linkage's group opened (with the origin and scale), its title and the posture.
    fn write_heading(&self, s: &mut String, f: Frame, x0: f64, y0: f64, title: &str) {
        let _ = writeln!(
            s,
            "<g class=\"linkage\" data-system=\"{}\" data-origin-x=\"{}\" data-origin-y=\"{}\" data-scale=\"{}\">\n\
             <text x=\"{}\" y=\"{}\" font-size=\"15\" font-weight=\"bold\">{}</text>\n\
             <text x=\"{}\" y=\"{}\" class=\"posture\">{}</text>",
            esc(&self.system),
            f.ox,
            f.oy,
            f.scale,
            n(x0 + 10.0),
            n(y0 + 18.0),
            esc(title),
            n(x0 + 10.0),
            n(y0 + 34.0),
            esc(&self.caption)
        );
    }

    /// The rails of the prismatic joints and the links as bars.
    fn write_links(&self, s: &mut String, f: Frame) {
        for l in &self.links {
            if let LinkKind::Prismatic { base, dir } = l.kind {
                let reach = 28.0 / f.scale;
                let t = (l.joint[0] - base[0]) * dir[0] + (l.joint[1] - base[1]) * dir[1];
                let (a0, a1) = (t.min(0.0) - reach, t.max(0.0) + reach);
                let a = f.xy([base[0] + a0 * dir[0], base[1] + a0 * dir[1]]);
                let b = f.xy([base[0] + a1 * dir[0], base[1] + a1 * dir[1]]);
                let _ = writeln!(
                    s,
                    "<line class=\"rail\" data-link=\"{}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#666\" stroke-width=\"3\" stroke-dasharray=\"8 3\"/>",
                    esc(&l.name),
                    a.0,
                    a.1,
                    b.0,
                    b.1
                );
            }
            if l.length > 0.0 {
                let (a, b) = (f.xy(l.joint), f.xy(l.tip));
                let _ = writeln!(
                    s,
                    "<line class=\"link\" data-link=\"{}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#9aa7b4\" stroke-width=\"10\" stroke-linecap=\"round\"/>",
                    esc(&l.name),
                    a.0,
                    a.1,
                    b.0,
                    b.1
                );
            }
        }
    }

    /// Every path as a coloured polyline through the points it uses.
    fn write_paths(&self, s: &mut String, f: Frame) {
        for (k, p) in self.paths.iter().enumerate() {
            let pts: Vec<String> = p
                .used
                .iter()
                .map(|&i| {
                    let (x, y) = f.xy(self.points[i].1);
                    format!("{x},{y}")
                })
                .collect();
            let names: Vec<&str> = p.used.iter().map(|&i| self.points[i].0.as_str()).collect();
            let _ = writeln!(
                s,
                "<polyline class=\"path\" data-path=\"{}\" data-points=\"{}\" data-length=\"{}\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\" stroke-linejoin=\"round\"/>",
                esc(&p.name),
                esc(&names.join(" ")),
                p.length,
                pts.join(" "),
                LINES[k % LINES.len()]
            );
        }
    }

    /// The joints, on top of the links: revolute ones as circles, prismatic ones as blocks
    /// along their rail.
    fn write_joints(&self, s: &mut String, f: Frame) {
        for l in &self.links {
            let (x, y) = f.xy(l.joint);
            match l.kind {
                LinkKind::Revolute => {
                    let _ = writeln!(
                        s,
                        "<circle class=\"joint\" data-joint=\"{}\" data-coord=\"{}\" cx=\"{x}\" cy=\"{y}\" r=\"6\" fill=\"white\" stroke=\"#222\" stroke-width=\"2\"/>",
                        esc(&l.name),
                        esc(&l.coord)
                    );
                }
                LinkKind::Prismatic { dir, .. } => {
                    let angle = (-dir[1]).atan2(dir[0]).to_degrees();
                    let (cx, cy) = f.px(l.joint);
                    let _ = writeln!(
                        s,
                        "<g class=\"joint\" data-joint=\"{}\" data-coord=\"{}\" data-x=\"{x}\" data-y=\"{y}\"><rect x=\"{}\" y=\"{}\" width=\"28\" height=\"16\" fill=\"#f4efe4\" stroke=\"#222\" stroke-width=\"2\" transform=\"rotate({} {} {})\"/></g>",
                        esc(&l.name),
                        esc(&l.coord),
                        n(cx - 14.0),
                        n(cy - 8.0),
                        n(angle),
                        n(cx),
                        n(cy)
                    );
                }
            }
        }
    }

    /// The points as dots with their names; points drawn at one place share one label,
    /// placed clear of the others (with a leader line when it had to move away).
    fn write_points(&self, s: &mut String, f: Frame) {
        let mut labels: Vec<((f64, f64), Vec<&str>)> = Vec::new();
        for (name, p) in &self.points {
            let at = f.px(*p);
            match labels
                .iter_mut()
                .find(|(q, _)| (q.0 - at.0).abs() < 1.0 && (q.1 - at.1).abs() < 1.0)
            {
                Some((_, names)) => names.push(name),
                None => labels.push((at, vec![name])),
            }
        }
        let dots: Vec<(f64, f64)> = self.points.iter().map(|(_, p)| f.px(*p)).collect();
        let joints: Vec<(f64, f64)> = self.links.iter().map(|l| f.px(l.joint)).collect();
        let places = place_labels(&labels, &dots, &joints);
        for ((name, p), &unused) in self.points.iter().zip(&self.unused_via) {
            let (x, y) = f.xy(*p);
            let (cx, cy) = f.px(*p);
            let label = labels
                .iter()
                .position(|(_, names)| names[0] == name)
                .map(|k| (labels[k].1.join(", "), places[k]));
            let (fill, stroke) = if unused {
                ("white", "#777")
            } else {
                ("#222", "#222")
            };
            let text = match label {
                None => String::new(),
                Some((label, b)) => {
                    // a leader line when the label had to move away from its point
                    let (nx, ny) = (cx.clamp(b.x, b.x + b.w), cy.clamp(b.y, b.y + b.h));
                    let leader = if (nx - cx).hypot(ny - cy) > 9.0 {
                        format!(
                            "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{}\" stroke=\"#aaa\" stroke-width=\"0.7\"/>",
                            n(nx),
                            n(ny)
                        )
                    } else {
                        String::new()
                    };
                    format!(
                        "{leader}<text x=\"{}\" y=\"{}\" font-size=\"{LABEL_SIZE}\" fill=\"#333\">{}</text>",
                        n(b.x),
                        n(b.y + b.h - 2.0),
                        esc(&label)
                    )
                }
            };
            let _ = writeln!(
                s,
                "<g class=\"point\" data-point=\"{}\"{}><circle cx=\"{x}\" cy=\"{y}\" r=\"3\" fill=\"{fill}\" stroke=\"{stroke}\"/>\
                 {text}</g>",
                esc(name),
                if unused { " data-used=\"no\"" } else { "" },
            );
        }
    }

    /// Gravity as an arrow at the top right of the drawing area (`draw_w` wide), if there
    /// is gravity; the width with it.
    fn write_gravity(&self, s: &mut String, x0: f64, y0: f64, draw_w: f64) -> f64 {
        let mut width = draw_w;
        if self.gravity != 0.0 {
            width += 60.0;
            let gx = x0 + width - 30.0;
            let gy = y0 + HEAD + 10.0;
            let down = self.gravity > 0.0;
            let (ya, yb) = if down {
                (gy, gy + 40.0)
            } else {
                (gy + 40.0, gy)
            };
            let head = if down { -7.0 } else { 7.0 };
            let _ = writeln!(
                s,
                "<g class=\"gravity\"><line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#222\" stroke-width=\"2\"/>\
                 <path d=\"M{} {} L{x} {} L{} {}\" fill=\"none\" stroke=\"#222\" stroke-width=\"2\"/>\
                 <text x=\"{}\" y=\"{}\" text-anchor=\"end\" font-size=\"11\">g = {} m/s²</text></g>",
                n(ya),
                n(yb),
                n(gx - 5.0),
                n(yb + head),
                n(yb),
                n(gx + 5.0),
                n(yb + head),
                n(gx + 12.0),
                n(gy + 56.0),
                self.gravity.abs(),
                x = n(gx)
            );
        }
        width
    }

    /// The legend from height `y` down, one line per path (its colour, name, elements and
    /// length); the height below it and the width the text needs (title and caption too).
    fn write_legend(&self, s: &mut String, x0: f64, mut y: f64, title: &str) -> (f64, f64) {
        let mut text_w: f64 = 20.0 + 7.0 * title.len().max(self.caption.chars().count()) as f64;
        for (k, p) in self.paths.iter().enumerate() {
            let text = format!(
                "path {}{}, {} mm",
                p.name,
                if p.elements.is_empty() {
                    String::new()
                } else {
                    format!(": {}", p.elements.join(", "))
                },
                n(1000.0 * p.length)
            );
            text_w = text_w.max(50.0 + 6.6 * text.chars().count() as f64);
            let _ = writeln!(
                s,
                "<g class=\"legend\"><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"3\"/>\
                 <text x=\"{}\" y=\"{}\">{}</text></g>",
                n(x0 + 10.0),
                n(y - 4.0),
                n(x0 + 34.0),
                n(y - 4.0),
                LINES[k % LINES.len()],
                n(x0 + 40.0),
                n(y),
                esc(&text)
            );
            y += 17.0;
        }
        (y, text_w)
    }
}

/// Font size of the point labels, pixels.
const LABEL_SIZE: f64 = 9.0;

/// A label's box on the page, pixels (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LabelBox {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl LabelBox {
    /// The area this box shares with `o`.
    fn overlap(&self, o: &LabelBox) -> f64 {
        let w = (self.x + self.w).min(o.x + o.w) - self.x.max(o.x);
        let h = (self.y + self.h).min(o.y + o.h) - self.y.max(o.y);
        w.max(0.0) * h.max(0.0)
    }
}

/// Boxes for the point labels (`labels[k]`: a place and the names drawn there) such that no
/// two overlap and none covers a point or a joint where that can be had: each label tries
/// places around its point, nearest first (right above, right below, left, above, below, at
/// growing distances), and takes the first free one, else the least covered one. Labels
/// are placed in order of how crowded their point is, the most crowded first.
pub(crate) fn place_labels(
    labels: &[((f64, f64), Vec<&str>)],
    dots: &[(f64, f64)],
    joints: &[(f64, f64)],
) -> Vec<LabelBox> {
    let h = LABEL_SIZE + 2.0;
    let width = |names: &[&str]| 0.58 * LABEL_SIZE * names.join(", ").chars().count() as f64;
    let mut obstacles: Vec<LabelBox> = dots
        .iter()
        .map(|&(x, y)| LabelBox {
            x: x - 3.5,
            y: y - 3.5,
            w: 7.0,
            h: 7.0,
        })
        .chain(joints.iter().map(|&(x, y)| LabelBox {
            x: x - 7.0,
            y: y - 7.0,
            w: 14.0,
            h: 14.0,
        }))
        .collect();
    let crowd = |k: usize| {
        let (x, y) = labels[k].0;
        dots.iter()
            .filter(|&&(a, b)| (a - x).hypot(b - y) < 40.0)
            .count()
    };
    let mut order: Vec<usize> = (0..labels.len()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(crowd(k)));
    let mut out = vec![
        LabelBox {
            x: 0.0,
            y: 0.0,
            w: 0.0,
            h: 0.0
        };
        labels.len()
    ];
    for k in order {
        let ((cx, cy), names) = &labels[k];
        let w = width(names);
        let mut best: Option<(f64, LabelBox)> = None;
        'search: for r in [5.0, 12.0, 20.0, 30.0, 42.0, 56.0] {
            let candidates = [
                (cx + r, cy - r * 0.6 - h),
                (cx + r, cy + r * 0.6),
                (cx - r - w, cy - r * 0.6 - h),
                (cx - r - w, cy + r * 0.6),
                (cx - w / 2.0, cy - r - h),
                (cx - w / 2.0, cy + r),
                (cx + r, cy - h / 2.0),
                (cx - r - w, cy - h / 2.0),
            ];
            for (x, y) in candidates {
                let b = LabelBox { x, y, w, h };
                let covered: f64 = obstacles.iter().map(|o| b.overlap(o)).sum();
                // a farther place must be clearly better to be taken
                let cost = covered + 0.5 * r;
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, b));
                }
                if covered == 0.0 {
                    break 'search;
                }
            }
        }
        if let Some((_, b)) = best {
            out[k] = b;
            obstacles.push(b);
        }
    }
    out
}

/// The linkage of system `sys` of `module` at the posture `at` (coordinates by name, the
/// others at their initial values), on its own.
pub fn draw_linkage(
    module: &Module,
    sys: &System,
    at: &[(String, f64)],
) -> Result<Picture, DrawError> {
    Ok(Linkage::new(module, sys, at)?.picture(0.0, 0.0))
}
