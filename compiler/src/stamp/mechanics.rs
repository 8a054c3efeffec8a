//! A system's mechanism → [`Mechanism`]: the planar linkage's kinematics, the lengths of
//! paths with conditional via points, Lagrange's equations derived symbolically, and the
//! geometric outputs, as one tape over the states.
//!
//! Kinematics: a link's frame is its parent's turned by its joint angle (revolute) or moved
//! along its axis (prismatic); a point `(x, z)` of a link is at `origin + R(θ)(x, z)` in the
//! world (x forward, z up), `R(θ)` the counter-clockwise rotation. Velocities are
//! `Σ_j ∂p/∂q_j q̇_j`, differentiated symbolically.
//!
//! Dynamics: `T = Σ ½ m |v_com|² + ½ I θ̇²` (plus a user's `kinetic`), `V = Σ m g z_com`
//! (times each body's gravity factor, plus a user's `potential`). With `p_i = ∂T/∂q̇_i`:
//! `M_ij = ∂p_i/∂q̇_j` and `c_i = Σ_k ∂p_i/∂q_k q̇_k − ∂T/∂q_i` (the Coriolis and centrifugal
//! terms `Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k` of a kinetic energy quadratic in the
//! rates), and the bias is `h = −c − ∂V/∂q`.
//!
//! Paths: the polyline from the origin through the used via points to the insertion. A
//! conditional via point `P` wrapping joint `J` is used iff the straight line from the last
//! used point `A` to the insertion `B` passes between `P` and `J`, with `J`'s side of that
//! line taken **in the zero configuration** (every coordinate 0), not at the current
//! posture: `P` is used iff `s(P) · s⁰(J) < 0`, `s(X) = (B − A) × (X − A)` and `s⁰` the same
//! cross product at q = 0, a constant of the model. The switch then happens where the line
//! passes through `P`, where both candidate lengths are equal, so the length is continuous
//! (comparing with `J`'s current side switches where `J` crosses the line, and the length
//! jumps). A joint on the line in the zero configuration has no side: an error (E0404).
//! With k conditional points the length is a tree of `if`s with at most 2^k leaves.

use cellarray_kernel::{CmpOp, Func, Mechanism};

use super::flat::{Flat, OutputRef};
use super::StampError;
use crate::diagnostics::Diagnostic;
use crate::ir::{self, Expr, Joint, MVar, Var};
use crate::symbolic::{Id, Pool};

/// Build the mechanism of `flat`'s system.
pub(super) fn build(mech: &ir::Mechanism, flat: &Flat) -> Result<Mechanism, StampError> {
    let mut g = Geometry::new(mech, &flat.coords)?;
    // kinematic nodes: position l − ref, velocity dl/dt, and ∂l/∂q_j
    let mut aux_x = Vec::new();
    let mut aux_v = Vec::new();
    let mut jac = Vec::new();
    let mut jac_ids = Vec::new();
    for (k, &(path, reference)) in flat.aux.iter().enumerate() {
        let l = g.lengths[path];
        let r = g.pool.constant(reference);
        aux_x.push(g.pool.sub(l, r));
        aux_v.push(g.rate(l));
        for c in 0..mech.coords.len() {
            let d = g.dq(l, c);
            if g.pool.as_const(d) != Some(0.0) {
                jac.push((k, c));
                jac_ids.push(d);
            }
        }
    }
    let (mass, bias) = g.lagrange(mech)?;
    let mut outputs = Vec::new();
    let mut out_ids = Vec::new();
    let mut moments = Vec::new();
    for (row, out) in flat.outputs.iter().enumerate() {
        match out {
            OutputRef::Mech(k) => {
                let e = flat.mech_outputs[*k];
                out_ids.push(g.expr(e));
                outputs.push(row);
            }
            OutputRef::Moment { node, coord, .. } => {
                if let Some(a) = flat.nodes[*node].aux() {
                    if let Some(e) = jac.iter().position(|&j| j == (a, *coord)) {
                        moments.push((row, e));
                    }
                }
            }
            _ => {}
        }
    }
    let mut roots = aux_x;
    roots.extend(aux_v);
    roots.extend(jac_ids);
    roots.extend(mass);
    roots.extend(bias);
    roots.extend(out_ids);
    let limits = mech
        .coords
        .iter()
        .enumerate()
        .filter_map(|(c, co)| co.value.limits.map(|(lo, hi)| (c, lo, hi)))
        .collect();
    let m = Mechanism {
        coords: flat.coords.clone(),
        names: mech.coords.iter().map(|c| c.name.clone()).collect(),
        tape: g.pool.tape(&roots),
        n_aux: flat.aux.len(),
        aux_info: flat
            .aux
            .iter()
            .zip(&flat.aux_elements)
            .map(|(&(p, reference), e)| cellarray_kernel::AuxInfo {
                element: e.clone(),
                path: mech.paths[p].name.clone(),
                reference,
            })
            .collect(),
        jac,
        outputs,
        moments,
        limits,
    };
    check_initial(mech, &m, &flat.x0)?;
    Ok(m)
}

/// The mass matrix must be positive definite, and the geometry finite, where the run starts.
fn check_initial(mech: &ir::Mechanism, m: &Mechanism, x0: &[f64]) -> Result<(), StampError> {
    let mut work = vec![0.0; m.work_len().0];
    m.eval(x0, &[], &mut work);
    let posture = m.posture(x0);
    let lay = m.layout();
    if let Some(k) = (0..lay.outputs).find(|&k| !m.value(&work, k).is_finite()) {
        let what = if k < lay.jac {
            "the length or rate of a path"
        } else if k < lay.mass {
            "a path's derivative (two consecutive path points coincide?)"
        } else if k < lay.bias {
            "the mass matrix"
        } else {
            "the Coriolis or gravity terms"
        };
        let message = format!(
            "the mechanism cannot be evaluated at the initial posture ({posture}): {what} is \
             not finite"
        );
        return Err(located(
            "E0403",
            message,
            mech,
            0,
            "give the path points distinct positions at this posture",
        ));
    }
    let n = m.n();
    let mut l: Vec<f64> = (0..n * (n + 1) / 2)
        .map(|k| m.value(&work, lay.mass + k))
        .collect();
    let mut b = vec![0.0; n];
    if let Err(e) = cellarray_kernel::mechanism::cholesky_solve(n, &mut l, &mut b) {
        let names: Vec<String> = m.names[..=e.coordinate]
            .iter()
            .map(|s| format!("`{s}`"))
            .collect();
        let message = format!(
            "the mass matrix is not positive definite at the initial posture ({posture}): \
             no inertia is left for coordinate `{}` once {} are accounted for (pivot {:e})",
            m.names[e.coordinate],
            names.join(", "),
            e.pivot
        );
        return Err(located(
            "E0402",
            message,
            mech,
            e.coordinate,
            "give the link this coordinate moves a mass or an inertia, or add a `kinetic` \
             term in its rate",
        ));
    }
    Ok(())
}

fn located(
    code: &'static str,
    message: String,
    mech: &ir::Mechanism,
    coord: usize,
    help: &str,
) -> StampError {
    let diagnostic = mech.coords.get(coord).map(|c| {
        Diagnostic::error(code, message.clone())
            .at(c.span, "coordinate declared here")
            .help(help.to_string())
    });
    StampError {
        message: format!("{message}; {help}"),
        diagnostic: diagnostic.map(Box::new),
    }
}

/// A point of a path during the walk: its position, its number, and for a conditional via
/// point the link whose joint it wraps and that joint's position.
#[derive(Clone, Copy)]
struct Stop {
    at: [Id; 2],
    point: usize,
    joint: Option<(usize, [Id; 2])>,
}

/// E0404: the joint a via point wraps lies on the line it is tested against in the zero
/// configuration, so the joint has no side there and the rule cannot say when to use it.
fn on_the_line(
    mech: &ir::Mechanism,
    path: &ir::Named<ir::Path>,
    from: usize,
    via: usize,
    link: usize,
) -> StampError {
    let name = |p: usize| mech.points.get(p).map_or("?", |n| n.name.as_str());
    let end = path.value.points.last().map_or(0, |pp| pp.point);
    let link_name = mech.links.get(link).map_or("?", |l| l.name.as_str());
    let message = format!(
        "in path `{}`, the joint of `{link_name}` that via point `{}` wraps lies on the line \
         from `{}` to `{}` in the zero configuration (every coordinate 0), so it has no side \
         of that line and the wrapping rule cannot tell when `{}` is used",
        path.name,
        name(via),
        name(from),
        name(end),
        name(via),
    );
    let help = format!(
        "move `{}` or `{}` (or the joint) off that line: the rule uses `{}` while the line \
         passes on the other side of it than the joint does at q = 0",
        name(from),
        name(end),
        name(via)
    );
    let diagnostic = Diagnostic::error("E0404", message.clone())
        .at(path.span, "this path")
        .note(
            "a conditional via point is used while the straight line from the last used point \
             to the insertion passes between it and its joint, the joint's side being taken in \
             the zero configuration",
        )
        .help(help.clone());
    StampError {
        message: format!("{message}; {help}"),
        diagnostic: Some(Box::new(diagnostic)),
    }
}

/// A link's frame in the world: its angle and origin.
#[derive(Clone, Copy)]
struct Frame {
    theta: Id,
    origin: [Id; 2],
}

/// The symbolic geometry of a mechanism: symbol j of the pool is state j.
struct Geometry {
    pool: Pool,
    /// Each coordinate's position and rate, as symbols.
    q: Vec<Id>,
    qd: Vec<Id>,
    q_sym: Vec<u32>,
    qd_sym: Vec<u32>,
    frames: Vec<Frame>,
    points: Vec<[Id; 2]>,
    lengths: Vec<Id>,
}

impl Geometry {
    fn new(mech: &ir::Mechanism, coords: &[(usize, usize)]) -> Result<Geometry, StampError> {
        let mut pool = Pool::new();
        let q = coords.iter().map(|&(x, _)| pool.sym(x as u32)).collect();
        let qd = coords.iter().map(|&(_, v)| pool.sym(v as u32)).collect();
        let q_sym = coords.iter().map(|&(x, _)| x as u32).collect();
        let qd_sym = coords.iter().map(|&(_, v)| v as u32).collect();
        let mut g = Geometry {
            pool,
            q,
            qd,
            q_sym,
            qd_sym,
            frames: Vec::new(),
            points: Vec::new(),
            lengths: Vec::new(),
        };
        let mut frames: Vec<Option<Frame>> = vec![None; mech.links.len()];
        for l in 0..mech.links.len() {
            g.frame(mech, l, &mut frames, 0);
        }
        g.frames = frames
            .into_iter()
            .map(|f| f.unwrap_or_else(|| g.ground()))
            .collect();
        g.points = mech
            .points
            .iter()
            .map(|p| g.point(p.value.link, p.value.at))
            .collect();
        for path in &mech.paths {
            let l = g.path_length(mech, path)?;
            g.lengths.push(l);
        }
        Ok(g)
    }

    fn ground(&mut self) -> Frame {
        let zero = self.pool.constant(0.0);
        Frame {
            theta: zero,
            origin: [zero, zero],
        }
    }

    fn frame_of(&mut self, link: Option<usize>) -> Frame {
        match link {
            Some(l) => self.frames[l],
            None => self.ground(),
        }
    }

    /// The frame of link `l`, its parents first (sema rules out loops; `depth` only bounds
    /// a bug's recursion).
    fn frame(
        &mut self,
        mech: &ir::Mechanism,
        l: usize,
        frames: &mut [Option<Frame>],
        depth: usize,
    ) -> Frame {
        if let Some(f) = frames[l] {
            return f;
        }
        let link = &mech.links[l].value;
        let parent = match link.parent {
            Some(p) if depth < mech.links.len() => self.frame(mech, p, frames, depth + 1),
            _ => self.ground(),
        };
        let f = match link.joint {
            Joint::Revolute { coord, at } => Frame {
                theta: self.pool.add(parent.theta, self.q[coord]),
                origin: self.in_frame(parent, at),
            },
            Joint::Prismatic {
                coord,
                at,
                axis,
                world,
            } => {
                let base = self.in_frame(parent, at);
                let (theta, dir) = if world {
                    (self.pool.constant(0.0), self.constant_vec(axis))
                } else {
                    (parent.theta, self.rotate(parent.theta, axis))
                };
                let s = self.q[coord];
                let dx = self.pool.mul(s, dir[0]);
                let dz = self.pool.mul(s, dir[1]);
                Frame {
                    theta,
                    origin: [self.pool.add(base[0], dx), self.pool.add(base[1], dz)],
                }
            }
        };
        frames[l] = Some(f);
        f
    }

    fn constant_vec(&mut self, v: ir::Vec2) -> [Id; 2] {
        [self.pool.constant(v[0]), self.pool.constant(v[1])]
    }

    /// `R(θ) v` for a constant `v`.
    fn rotate(&mut self, theta: Id, v: ir::Vec2) -> [Id; 2] {
        let c = self.pool.call(Func::Cos, &[theta]);
        let s = self.pool.call(Func::Sin, &[theta]);
        let xc = self.pool.scale(c, v[0]);
        let zs = self.pool.scale(s, v[1]);
        let xs = self.pool.scale(s, v[0]);
        let zc = self.pool.scale(c, v[1]);
        [self.pool.sub(xc, zs), self.pool.add(xs, zc)]
    }

    fn in_frame(&mut self, f: Frame, at: ir::Vec2) -> [Id; 2] {
        let r = self.rotate(f.theta, at);
        [
            self.pool.add(f.origin[0], r[0]),
            self.pool.add(f.origin[1], r[1]),
        ]
    }

    fn point(&mut self, link: Option<usize>, at: ir::Vec2) -> [Id; 2] {
        let f = self.frame_of(link);
        self.in_frame(f, at)
    }

    /// `∂e/∂q_c`.
    fn dq(&mut self, e: Id, c: usize) -> Id {
        self.pool.diff(e, self.q_sym[c])
    }

    /// `de/dt = Σ_c ∂e/∂q_c q̇_c` for an expression of the coordinates.
    fn rate(&mut self, e: Id) -> Id {
        let mut acc = self.pool.constant(0.0);
        for c in 0..self.q.len() {
            let d = self.dq(e, c);
            let t = self.pool.mul(d, self.qd[c]);
            acc = self.pool.add(acc, t);
        }
        acc
    }

    fn distance(&mut self, a: [Id; 2], b: [Id; 2]) -> Id {
        let dx = self.pool.sub(b[0], a[0]);
        let dz = self.pool.sub(b[1], a[1]);
        let dx2 = self.pool.powf(dx, 2.0);
        let dz2 = self.pool.powf(dz, 2.0);
        let s = self.pool.add(dx2, dz2);
        self.pool.call(Func::Sqrt, &[s])
    }

    /// Which side of the line from `a` to `b` the point `p` is on (the sign of the cross
    /// product `(b − a) × (p − a)`).
    fn side(&mut self, a: [Id; 2], b: [Id; 2], p: [Id; 2]) -> Id {
        let bx = self.pool.sub(b[0], a[0]);
        let bz = self.pool.sub(b[1], a[1]);
        let px = self.pool.sub(p[0], a[0]);
        let pz = self.pool.sub(p[1], a[1]);
        let l = self.pool.mul(bx, pz);
        let r = self.pool.mul(bz, px);
        self.pool.sub(l, r)
    }

    fn path_length(
        &mut self,
        mech: &ir::Mechanism,
        path: &ir::Named<ir::Path>,
    ) -> Result<Id, StampError> {
        let pts: Vec<Stop> = path
            .value
            .points
            .iter()
            .map(|pp| Stop {
                at: self.points[pp.point],
                point: pp.point,
                joint: pp.wraps.map(|l| (l, self.frames[l].origin)),
            })
            .collect();
        match pts.split_first() {
            Some((first, rest)) if !rest.is_empty() => {
                self.rest_length(mech, path, first.point, first.at, rest)
            }
            _ => Ok(self.pool.constant(0.0)),
        }
    }

    /// The value of an expression of the coordinates in the zero configuration.
    fn at_zero(&self, e: Id) -> f64 {
        self.pool.eval(e, &|_| 0.0)
    }

    /// The length from `from` (the last used point, number `from_point`) through `rest`
    /// (its last is the insertion).
    fn rest_length(
        &mut self,
        mech: &ir::Mechanism,
        path: &ir::Named<ir::Path>,
        from_point: usize,
        from: [Id; 2],
        rest: &[Stop],
    ) -> Result<Id, StampError> {
        let end = rest[rest.len() - 1].at;
        let Some((stop, more)) = rest.split_first().filter(|_| rest.len() > 1) else {
            return Ok(self.distance(from, end));
        };
        let via = {
            let d = self.distance(from, stop.at);
            let tail = self.rest_length(mech, path, stop.point, stop.at, more)?;
            self.pool.add(d, tail)
        };
        let Some((link, j)) = stop.joint else {
            return Ok(via);
        };
        let skip = self.rest_length(mech, path, from_point, from, more)?;
        let sp = self.side(from, end, stop.at);
        let sj = self.side(from, end, j);
        // J's side in the zero configuration, relative to the line's length and J's distance
        let s0 = self.at_zero(sj);
        let line = self.distance(from, end);
        let reach = self.distance(from, j);
        let scale = self.at_zero(line) * self.at_zero(reach);
        if !s0.is_finite() || s0.abs() <= 1e-9 * scale {
            return Err(on_the_line(mech, path, from_point, stop.point, link));
        }
        let zero = self.pool.constant(0.0);
        let op = if s0 > 0.0 { CmpOp::Lt } else { CmpOp::Gt };
        Ok(self.pool.if_(op, sp, zero, via, skip))
    }

    /// A mechanism expression (params folded by sema) over the geometry.
    fn expr(&mut self, e: &Expr) -> Id {
        match e {
            Expr::Const(c) => self.pool.constant(*c),
            Expr::Var(Var::Mech(v)) => self.mvar(*v),
            // sema gives mechanism expressions no other variables
            Expr::Var(_) => self.pool.constant(f64::NAN),
            Expr::Neg(a) => {
                let a = self.expr(a);
                self.pool.neg(a)
            }
            Expr::Bin(op, a, b) => {
                let (a, b) = (self.expr(a), self.expr(b));
                use crate::ast::BinOp::*;
                match op {
                    Add => self.pool.add(a, b),
                    Sub => self.pool.sub(a, b),
                    Mul => self.pool.mul(a, b),
                    Div => self.pool.div(a, b),
                    Pow => self.pool.pow(a, b),
                }
            }
            Expr::Call(f, args) => {
                let ids: Vec<Id> = args.iter().map(|a| self.expr(a)).collect();
                self.pool.call(*f, &ids)
            }
            Expr::If(op, parts) => {
                let [a, b, t, el] = &**parts;
                let (a, b, t, el) = (self.expr(a), self.expr(b), self.expr(t), self.expr(el));
                self.pool.if_(*op, a, b, t, el)
            }
            Expr::Delay(parts) => self.expr(&parts[0]),
        }
    }

    fn mvar(&mut self, v: MVar) -> Id {
        match v {
            MVar::Coord(c) => self.q[c],
            MVar::Rate(c) => self.qd[c],
            MVar::PointX(p) => self.points[p][0],
            MVar::PointZ(p) => self.points[p][1],
            MVar::PointVX(p) => self.rate(self.points[p][0]),
            MVar::PointVZ(p) => self.rate(self.points[p][1]),
            MVar::Length(p) => self.lengths[p],
            MVar::LengthRate(p) => self.rate(self.lengths[p]),
            MVar::MomentArm(p, c) => {
                let d = self.dq(self.lengths[p], c);
                self.pool.neg(d)
            }
        }
    }

    /// The kinetic and potential energy of the links and the user's terms.
    fn energies(&mut self, mech: &ir::Mechanism) -> (Id, Id) {
        let mut t = self.pool.constant(0.0);
        let mut v = self.pool.constant(0.0);
        for (l, link) in mech.links.iter().enumerate() {
            let link = &link.value;
            let f = self.frames[l];
            let com = self.in_frame(f, [0.0, -link.com]);
            let vx = self.rate(com[0]);
            let vz = self.rate(com[1]);
            let w = self.rate(f.theta);
            let vx2 = self.pool.powf(vx, 2.0);
            let vz2 = self.pool.powf(vz, 2.0);
            let w2 = self.pool.powf(w, 2.0);
            let v2 = self.pool.add(vx2, vz2);
            let lin = self.pool.scale(v2, 0.5 * link.mass);
            let rot = self.pool.scale(w2, 0.5 * link.inertia);
            t = self.pool.add(t, lin);
            t = self.pool.add(t, rot);
            let pe = self
                .pool
                .scale(com[1], link.mass * mech.gravity * link.gravity);
            v = self.pool.add(v, pe);
        }
        if let Some(k) = &mech.kinetic {
            let e = self.expr(&k.value);
            t = self.pool.add(t, e);
        }
        if let Some(p) = &mech.potential {
            let e = self.expr(&p.value);
            v = self.pool.add(v, e);
        }
        (t, v)
    }

    /// `M`'s lower triangle (row by row) and the bias `h = −c − ∂V/∂q`.
    fn lagrange(&mut self, mech: &ir::Mechanism) -> Result<(Vec<Id>, Vec<Id>), StampError> {
        let (t, v) = self.energies(mech);
        self.check_quadratic(mech, t)?;
        let rate_sym = self.qd_sym.clone();
        // p_i = ∂T/∂q̇_i
        let p: Vec<Id> = rate_sym.iter().map(|&r| self.pool.diff(t, r)).collect();
        let mut mass = Vec::with_capacity(p.len() * (p.len() + 1) / 2);
        for (i, &pi) in p.iter().enumerate() {
            for &r in &rate_sym[..=i] {
                mass.push(self.pool.diff(pi, r));
            }
        }
        let mut bias = Vec::with_capacity(p.len());
        for (i, &pi) in p.iter().enumerate() {
            let mut c = self.rate(pi);
            let dt = self.dq(t, i);
            c = self.pool.sub(c, dt);
            let dv = self.dq(v, i);
            let s = self.pool.add(c, dv);
            bias.push(self.pool.neg(s));
        }
        Ok((mass, bias))
    }

    /// A kinetic energy must be a quadratic form in the rates: `T(q, s q̇) = s² T(q, q̇)`,
    /// checked at a few deterministic postures and rates.
    fn check_quadratic(&mut self, mech: &ir::Mechanism, t: Id) -> Result<(), StampError> {
        let Some(kinetic) = &mech.kinetic else {
            return Ok(());
        };
        let n = self.q.len();
        let syms: Vec<(u32, u32)> = (0..n).map(|c| (self.q_sym[c], self.qd_sym[c])).collect();
        for trial in 0..4 {
            let value = |k: usize| ((trial * 7 + k * 3) as f64 * 0.618_033_988_75).fract() - 0.5;
            let at = |scale: f64| {
                let syms = syms.clone();
                move |s: u32| {
                    for (c, &(q, v)) in syms.iter().enumerate() {
                        if s == q {
                            return 2.0 * value(2 * c);
                        }
                        if s == v {
                            return scale * (1.0 + value(2 * c + 1));
                        }
                    }
                    0.0
                }
            };
            let t1 = self.pool.eval(t, &at(1.0));
            let t2 = self.pool.eval(t, &at(2.0));
            let t0 = self.pool.eval(t, &at(0.0));
            let tm = self.pool.eval(t, &at(-1.0));
            let tol = 1e-9 * t1.abs().max(1e-300);
            let quadratic =
                t0.abs() <= tol && (t2 - 4.0 * t1).abs() <= 4.0 * tol && (tm - t1).abs() <= tol;
            if !quadratic {
                let message =
                    "the kinetic energy is not a quadratic form in the coordinates' rates \
                               (T(q, s·q̇) ≠ s²·T(q, q̇)): Lagrange's equations here need \
                               T = ½ q̇ᵀ M(q) q̇"
                        .to_string();
                let diagnostic = Diagnostic::error("E0401", message.clone())
                    .at(kinetic.span, "this kinetic energy")
                    .note(format!(
                        "at one posture: T(q̇) = {t1:e}, T(2q̇) = {t2:e}, T(0) = {t0:e}, T(−q̇) = {tm:e}"
                    ))
                    .help(
                        "write every term as a product of two rates (or a squared velocity); \
                         put terms without rates in `potential`",
                    );
                return Err(StampError {
                    message,
                    diagnostic: Some(Box::new(diagnostic)),
                });
            }
        }
        Ok(())
    }
}
