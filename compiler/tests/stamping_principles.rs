//! Stamping from first principles: for every layered topology of 1–7 cells, hundreds of random
//! `connect` topologies that are not layered, and nonlinear and offset cells, the state space
//! that `cellc::stamp::stamp` builds is compared with one assembled here, independently, from
//! Newton's law on each inner mass and each cell's own equations (thesis eqs 17–19, 71; docs/method.md §8.2).
//!
//! The reference reads only the IR's equations (`ir::Expr::eval`, `CellType::eval_params`);
//! the topology, masses, param settings and controls come from this file's own record of the
//! generated `.cell` text. As the linear cells are affine, column j of A is
//! `f(x = e_j, u = 0) − f(0, 0)` for the first-principles right-hand side f; likewise B with
//! unit inputs and C, D with the outputs.

mod common;

use cellc::ir::{CellType, Expr, Forces, Module, Var};
use cellc::stamp::{stamp, StateSpace};
use cellc::topology::Fingerprint;

/// Every cell type the tests use. Linear: `DampedHill` (1 state, a derived param), `Spring`
/// (0 states), `Two` (2 states, 2 inputs, nested lets), `Ends` (`force_left`/`force_right`,
/// not a tension). Nonlinear: `Stiff`, `NlEnds`. Constant offsets: `Offset`, `OffsetW`.
const CELLS: &str = "
cell DampedHill {
    param kpe = 2.0; param kse = 3.0; param kae = 5.0; param bde = 7.0;
    param tau = bde / (kse + kae);
    input theta;
    state w = 0.01*kse;
    let ext = xR - xL;
    force = kpe*ext + kae*w + theta;
    der(w) = (kse*ext - theta)/bde - w/tau + (vR - vL);
}
cell Spring { param k = 1.7; input theta; force = k*(xR - xL) + theta; }
cell Two {
    param k = 2.3; param c = 1.9; param a1 = 3.1; param a2 = 4.3; param b = 0.7;
    input u1, u2;
    state w1 = 0.2; state w2 = -0.1*a2;
    let s = xR - xL;
    let r = vR - vL;
    let e = s + w1/k;
    force = k*e + c*w2 + u1;
    der(w1) = -a1*w1 + w2 + b*r - u2;
    der(w2) = -a2*w2 - k*e + b*vL + 2*u1 - c*vR;
}
cell Ends {
    param k = 3.7; param c = 1.3; param d = 2.9;
    input u;
    force_left = k*(xR - xL) + c*vR + u;
    force_right = -k*(xR - xL) + d*vL - 2*u;
}
cell Stiff {
    param k = 2.0; param knl = 3.0; param g = 4.0;
    input theta;
    state w = 0.5;
    let s = xR - xL;
    force = k*s + knl*s^3 + theta + g*w;
    der(w) = -w/g + s*vR + sin(w) + 0.5*cos(t)*theta;
}
cell NlEnds {
    param k = 2.0; param c = 3.0; param d = 1.5;
    input u;
    state z = 0.0;
    let s = xR - xL;
    force_left = k*tanh(s) + c*vR*vL + max(u, 0) + z;
    force_right = -k*s + d*exp(0.1*vL) - d + if(s > 0, s^2, -s) - z*z;
    der(z) = -d*z + abs(vR) - sqrt(1 + s*s) + t*u;
}
cell Offset { param k = 2.5; input theta; force = k*(xR - xL - 0.1) + theta; }
cell OffsetW {
    param kpe = 1.5; param bde = 6.0;
    input theta;
    state w = 0.0;
    force = kpe*(xR - xL - 0.1) + w + theta;
    der(w) = 0.3 - w/bde + (vR - vL) - 0.2*theta;
}
";

const LINEAR: [&str; 4] = ["DampedHill", "Spring", "Two", "Ends"];

// ------------------------------------------------------------------ a small PRNG

/// SplitMix64: deterministic, good enough to pick numbers and shapes.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A "nothing cancels" value in 1.3..9.7, rounded to 4 decimals so that the text is short.
    fn value(&mut self) -> f64 {
        (self.range(1.3, 9.7) * 1e4).round() / 1e4
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
}

// ------------------------------------------------------------------ generated arrays

/// A control group as written: cells (0-based), `drives`, `gain`.
struct Group {
    name: String,
    cells: Vec<usize>,
    drives: Option<&'static str>,
    gain: Option<f64>,
}

enum Shape {
    Fingerprint(String),
    /// (cell, from, to), 0-based.
    Connect(Vec<(usize, usize, usize)>),
}

/// A cell's type and its param settings, as written.
type CellSetting = (&'static str, Vec<(String, f64)>);

/// This file's own record of one generated array.
struct Spec {
    name: String,
    shape: Shape,
    masses: usize,
    left: Vec<usize>,
    right: Vec<usize>,
    /// Type of each cell and its param settings (`None`: the default `cell = DampedHill;`).
    cells: Vec<Option<CellSetting>>,
    default_mass: f64,
    /// Mass overrides (0-based inner masses).
    mass_overrides: Vec<(usize, f64)>,
    /// `None`: no `group` statement, one control per cell input.
    groups: Option<Vec<Group>>,
}

impl Spec {
    fn type_name(&self, n: usize) -> &'static str {
        self.cells[n].as_ref().map_or("DampedHill", |c| c.0)
    }

    fn mass(&self, m: usize) -> f64 {
        self.mass_overrides
            .iter()
            .find(|o| o.0 == m)
            .map_or(self.default_mass, |o| o.1)
    }

    fn text(&self) -> String {
        let mut s = format!(
            "array {} {{\n  cell = DampedHill;\n  mass = {};\n",
            self.name, self.default_mass
        );
        match &self.shape {
            Shape::Fingerprint(f) => s += &format!("  fingerprint = {f};\n"),
            Shape::Connect(lines) => {
                for &(n, a, b) in lines {
                    s += &format!("  connect {}: {} -> {};\n", n + 1, a + 1, b + 1);
                }
            }
        }
        for (n, c) in self.cells.iter().enumerate() {
            if let Some((ty, params)) = c {
                let p: Vec<String> = params.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                s += &format!("  cell {} = {ty}({});\n", n + 1, p.join(", "));
            }
        }
        for &(m, v) in &self.mass_overrides {
            s += &format!("  mass {} = {v};\n", m + 1);
        }
        for g in self.groups.iter().flatten() {
            let members: Vec<String> = g.cells.iter().map(|n| (n + 1).to_string()).collect();
            s += &format!("  group {} = [{}]", g.name, members.join(", "));
            if let Some(d) = g.drives {
                s += &format!(" drives {d}");
            }
            if let Some(k) = g.gain {
                s += &format!(" gain {k}");
            }
            s += ";\n";
        }
        s + "}\n"
    }
}

/// Left and right mass of every cell of a fingerprint, read off its layers directly: masses
/// and cells are numbered layer by layer; a mass's front mask lists cells of the previous
/// layer (they end on it), its back count the cells it sends on.
fn fingerprint_topology(fp: &Fingerprint) -> (usize, Vec<usize>, Vec<usize>) {
    let (mut left, mut right) = (Vec::new(), Vec::new());
    let mut mass = 0;
    let mut prev: Vec<usize> = Vec::new();
    for layer in &fp.layers {
        let mut this = Vec::new();
        for m in layer {
            for &i in m.front.iter().flatten() {
                right[prev[i]] = mass;
            }
            for _ in 0..m.back.unwrap_or(0) {
                left.push(mass);
                right.push(usize::MAX);
                this.push(left.len() - 1);
            }
            mass += 1;
        }
        prev = this;
    }
    assert!(
        right.iter().all(|&r| r != usize::MAX),
        "{fp}: a cell ends nowhere"
    );
    (mass, left, right)
}

/// Random cells (types from `pool`, random param subsets), masses and groups for a topology.
fn dress(
    rng: &mut Rng,
    model: &Module,
    pool: &[&'static str],
    name: String,
    shape: Shape,
    (masses, left, right): (usize, Vec<usize>, Vec<usize>),
) -> Spec {
    let n = left.len();
    let cells = (0..n)
        .map(|_| {
            if rng.chance(0.12) {
                return None;
            }
            let ty = pool[rng.below(pool.len())];
            let ct = model.cell(ty).expect("cell type");
            let mut params: Vec<(String, f64)> = Vec::new();
            for p in &ct.params {
                // a derived param (`tau`) is mostly left to be derived
                let odds = if matches!(p.value, Expr::Const(_)) {
                    0.75
                } else {
                    0.2
                };
                if rng.chance(odds) {
                    params.push((p.name.clone(), rng.value()));
                }
            }
            rng.shuffle(&mut params);
            Some((ty, params))
        })
        .collect();
    let mut mass_overrides = Vec::new();
    for m in 1..masses.saturating_sub(1) {
        if rng.chance(0.6) {
            mass_overrides.push((m, rng.value()));
        }
    }
    let mut spec = Spec {
        name,
        shape,
        masses,
        left,
        right,
        cells,
        default_mass: rng.value(),
        mass_overrides,
        groups: None,
    };
    spec.groups = random_groups(rng, model, &spec);
    spec
}

fn random_gain(rng: &mut Rng) -> Option<f64> {
    if rng.chance(0.35) {
        None
    } else if rng.chance(0.25) {
        Some(-rng.value())
    } else {
        Some(rng.value())
    }
}

/// Groups over the one-input cells (no `drives`) and, for `Two` cells, groups that say which
/// input they drive; `None` about a third of the time (then every cell input is a control).
fn random_groups(rng: &mut Rng, model: &Module, spec: &Spec) -> Option<Vec<Group>> {
    if rng.chance(0.35) {
        return None;
    }
    let n = spec.cells.len();
    let inputs = |c: usize| model.cell(spec.type_name(c)).unwrap().inputs.len();
    let k = 1 + rng.below(3);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); k];
    for c in (0..n).filter(|&c| inputs(c) == 1) {
        let g = rng.below(k + 1);
        if g < k {
            members[g].push(c);
        }
    }
    let mut groups: Vec<Group> = Vec::new();
    for (i, mut cells) in members.into_iter().enumerate() {
        if cells.is_empty() {
            continue;
        }
        rng.shuffle(&mut cells);
        groups.push(Group {
            name: format!("g{}", i + 1),
            cells,
            drives: None,
            gain: random_gain(rng),
        });
    }
    for input in ["u1", "u2"] {
        if !rng.chance(0.6) {
            continue;
        }
        let mut cells: Vec<usize> = (0..n)
            .filter(|&c| spec.type_name(c) == "Two" && rng.chance(0.7))
            .collect();
        if cells.is_empty() {
            continue;
        }
        rng.shuffle(&mut cells);
        groups.push(Group {
            name: format!("drive_{input}"),
            cells,
            drives: Some(input),
            gain: random_gain(rng),
        });
    }
    // Groups in a random order: the controls follow the order they are written in.
    rng.shuffle(&mut groups);
    (!groups.is_empty()).then_some(groups)
}

/// A random topology written with `connect`: inner masses get a random rank, each is fed
/// from a lower-ranked mass and feeds a higher-ranked one (so it lies on a path from mass 1
/// to mass M), then a few extra cells go anywhere — parallel, skipping, backwards, into the
/// left end or out of the right end. Cells are numbered in random order.
fn random_connects(rng: &mut Rng) -> (usize, Vec<usize>, Vec<usize>) {
    let m = 3 + rng.below(5);
    let mut rank: Vec<usize> = (1..m - 1).collect();
    rng.shuffle(&mut rank);
    rank.insert(0, 0);
    rank.push(m - 1);
    let by_rank = |r: usize| rank.iter().position(|&x| x == r).unwrap();
    let mut cells: Vec<(usize, usize)> = Vec::new();
    for (mass, &r) in rank.iter().enumerate().take(m - 1).skip(1) {
        cells.push((by_rank(rng.below(r)), mass));
        cells.push((mass, by_rank(r + 1 + rng.below(m - 1 - r))));
    }
    for _ in 0..rng.below(5) {
        let a = rng.below(m);
        let b = (a + 1 + rng.below(m - 1)) % m;
        if rng.chance(0.7) && rank[a] > rank[b] {
            cells.push((b, a));
        } else {
            cells.push((a, b));
        }
    }
    rng.shuffle(&mut cells);
    (
        m,
        cells.iter().map(|c| c.0).collect(),
        cells.iter().map(|c| c.1).collect(),
    )
}

fn connect_shape(rng: &mut Rng, left: &[usize], right: &[usize]) -> Shape {
    let mut lines: Vec<(usize, usize, usize)> =
        (0..left.len()).map(|n| (n, left[n], right[n])).collect();
    rng.shuffle(&mut lines);
    Shape::Connect(lines)
}

// ------------------------------------------------------------------ first principles

/// The array's equations of motion, assembled from the spec and the cells' IR equations.
struct Reference<'m> {
    masses: usize,
    left: Vec<usize>,
    right: Vec<usize>,
    types: Vec<&'m CellType>,
    params: Vec<Vec<f64>>,
    mass: Vec<f64>,
    /// Per control: the (cell, input) it drives and its gain.
    controls: Vec<(Vec<(usize, usize)>, f64)>,
    /// State slot of each state of each cell.
    slots: Vec<Vec<usize>>,
    states: Vec<String>,
    inputs: Vec<String>,
}

/// The values a cell's equations read.
struct Env<'a> {
    xl: f64,
    xr: f64,
    vl: f64,
    vr: f64,
    t: f64,
    w: Vec<f64>,
    input: &'a [f64],
    params: &'a [f64],
}

fn eval(ct: &CellType, env: &Env, e: &Expr) -> f64 {
    e.eval(&|v| match v {
        Var::XL => env.xl,
        Var::XR => env.xr,
        Var::VL => env.vl,
        Var::VR => env.vr,
        Var::T => env.t,
        Var::State(q) => env.w[q],
        Var::Input(i) => env.input[i],
        Var::Param(p) => env.params[p],
        Var::Mech(_) => f64::NAN,
        Var::Let(l) => eval(ct, env, &ct.lets[l].value),
    })
}

impl<'m> Reference<'m> {
    fn new(model: &'m Module, spec: &Spec) -> Reference<'m> {
        let n = spec.cells.len();
        let m = spec.masses;
        let types: Vec<&CellType> = (0..n)
            .map(|c| model.cell(spec.type_name(c)).unwrap())
            .collect();
        let params = (0..n)
            .map(|c| {
                let ct = types[c];
                let overrides: Vec<(usize, f64)> = spec.cells[c]
                    .iter()
                    .flat_map(|(_, ps)| ps)
                    .map(|(name, v)| (ct.params.iter().position(|p| &p.name == name).unwrap(), *v))
                    .collect();
                ct.eval_params(&overrides)
            })
            .collect();
        let mass = (0..m).map(|k| spec.mass(k)).collect();
        // states: p2..p(M-1), v2..v(M-1), then state q of every cell that has one
        let mut states: Vec<String> = (2..m).map(|k| format!("p{k}")).collect();
        states.extend((2..m).map(|k| format!("v{k}")));
        let mut slots: Vec<Vec<usize>> = vec![Vec::new(); n];
        let qmax = types.iter().map(|t| t.states.len()).max().unwrap_or(0);
        for q in 0..qmax {
            for c in 0..n {
                if let Some(s) = types[c].states.get(q) {
                    slots[c].push(states.len());
                    states.push(format!("{}[{}]", s.name, c + 1));
                }
            }
        }
        // inputs: zL zR vL vR, then the controls
        let mut inputs: Vec<String> = ["zL", "zR", "vL", "vR"].map(String::from).to_vec();
        let mut controls = Vec::new();
        match &spec.groups {
            None => {
                for (c, ty) in types.iter().enumerate() {
                    for (i, inp) in ty.inputs.iter().enumerate() {
                        inputs.push(format!("{}[{}]", inp.name, c + 1));
                        controls.push((vec![(c, i)], 1.0));
                    }
                }
            }
            Some(groups) => {
                for g in groups {
                    inputs.push(g.name.clone());
                    let targets = g
                        .cells
                        .iter()
                        .map(|&c| {
                            let i = g.drives.map_or(0, |d| {
                                types[c].inputs.iter().position(|x| x.name == d).unwrap()
                            });
                            (c, i)
                        })
                        .collect();
                    controls.push((targets, g.gain.unwrap_or(1.0)));
                }
            }
        }
        Reference {
            masses: m,
            left: spec.left.clone(),
            right: spec.right.clone(),
            types,
            params,
            mass,
            controls,
            slots,
            states,
            inputs,
        }
    }

    fn nx(&self) -> usize {
        self.states.len()
    }
    fn nu(&self) -> usize {
        self.inputs.len()
    }

    /// Initial state: masses at rest in place, cell states at their declared values.
    fn x0(&self) -> Vec<f64> {
        let mut x0 = vec![0.0; self.nx()];
        for (c, ct) in self.types.iter().enumerate() {
            for (q, s) in ct.states.iter().enumerate() {
                x0[self.slots[c][q]] = s.value.eval(&|v| match v {
                    Var::Param(p) => self.params[c][p],
                    _ => f64::NAN,
                });
            }
        }
        x0
    }

    /// `(dX/dt, Y)` at (t, x, u), from Newton's law and each cell's own equations.
    fn rhs(&self, t: f64, x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let m = self.masses;
        let inner = m - 2;
        let pos = |k: usize| match k {
            0 => u[0],
            k if k == m - 1 => u[1],
            k => x[k - 1],
        };
        let vel = |k: usize| match k {
            0 => u[2],
            k if k == m - 1 => u[3],
            k => x[inner + k - 1],
        };
        let mut cell_inputs: Vec<Vec<f64>> = self
            .types
            .iter()
            .map(|t| vec![0.0; t.inputs.len()])
            .collect();
        for (k, (targets, gain)) in self.controls.iter().enumerate() {
            for &(c, i) in targets {
                cell_inputs[c][i] += gain * u[4 + k];
            }
        }
        let mut dx = vec![0.0; self.nx()];
        // net force of the cells on each mass
        let mut force = vec![0.0; m];
        for k in 1..m - 1 {
            dx[k - 1] = vel(k);
        }
        for (c, ct) in self.types.iter().enumerate() {
            let (l, r) = (self.left[c], self.right[c]);
            let env = Env {
                xl: pos(l),
                xr: pos(r),
                vl: vel(l),
                vr: vel(r),
                t,
                w: self.slots[c].iter().map(|&s| x[s]).collect(),
                input: &cell_inputs[c],
                params: &self.params[c],
            };
            let (el, er) = match &ct.forces {
                Forces::Tension(e) => {
                    let tension = eval(ct, &env, e);
                    (tension, -tension)
                }
                Forces::Ends { left, right } => (eval(ct, &env, left), eval(ct, &env, right)),
            };
            force[l] += el;
            force[r] += er;
            for (q, d) in ct.der.iter().enumerate() {
                dx[self.slots[c][q]] = eval(ct, &env, d);
            }
        }
        for k in 1..m - 1 {
            dx[inner + k - 1] = force[k] / self.mass[k];
        }
        (dx, vec![force[0], force[m - 1]])
    }

    /// Dense A, B, C, D by unit perturbations of the affine right-hand side.
    fn matrices(&self) -> [Vec<Vec<f64>>; 4] {
        let (nx, nu) = (self.nx(), self.nu());
        let (zx, zu) = (vec![0.0; nx], vec![0.0; nu]);
        let (f0, g0) = self.rhs(0.0, &zx, &zu);
        let mut a = vec![vec![0.0; nx]; nx];
        let mut b = vec![vec![0.0; nu]; nx];
        let mut c = vec![vec![0.0; nx]; 2];
        let mut d = vec![vec![0.0; nu]; 2];
        for j in 0..nx + nu {
            let (mut x, mut u) = (zx.clone(), zu.clone());
            if j < nx {
                x[j] = 1.0;
            } else {
                u[j - nx] = 1.0;
            }
            let (f, g) = self.rhs(0.0, &x, &u);
            let (fm, gm) = if j < nx {
                (&mut a, &mut c)
            } else {
                (&mut b, &mut d)
            };
            let col = if j < nx { j } else { j - nx };
            for i in 0..nx {
                fm[i][col] = f[i] - f0[i];
            }
            for i in 0..2 {
                gm[i][col] = g[i] - g0[i];
            }
        }
        [a, b, c, d]
    }
}

// ------------------------------------------------------------------ comparison

fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-12 * want.abs().max(1.0)
}

fn assert_matrix(ctx: &str, what: &str, got: &[Vec<f64>], want: &[Vec<f64>]) {
    assert_eq!(got.len(), want.len(), "{ctx}: rows of {what}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.len(), w.len(), "{ctx}: columns of {what}");
        for (j, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                close(*a, *b),
                "{ctx}: {what}[{i}][{j}] = {a}, first principles give {b}"
            );
        }
    }
}

fn assert_vector(ctx: &str, what: &str, got: &[f64], want: &[f64]) {
    assert_matrix(ctx, what, &[got.to_vec()], &[want.to_vec()]);
}

fn compile(specs: &[Spec]) -> Module {
    let mut src = CELLS.to_string();
    for s in specs {
        src += &s.text();
    }
    let c = cellc::compile_str("principles.cell", &src);
    assert!(!c.has_errors(), "{}\n{src}", c.render(false));
    c.module.expect("a model")
}

/// Stamp `spec` and check its names, topology, x0 and (for affine cells) A, B, C, D.
fn check_spec<'m>(model: &'m Module, spec: &Spec, affine: bool) -> (Reference<'m>, StateSpace) {
    let ctx = format!("{}\n{}", spec.name, spec.text());
    let array = model.array(&spec.name).expect("the array");
    assert_eq!(array.topology.masses, spec.masses, "{ctx}");
    assert_eq!(array.topology.left, spec.left, "{ctx}: left masses");
    assert_eq!(array.topology.right, spec.right, "{ctx}: right masses");
    let r = Reference::new(model, spec);
    let s = stamp(model, &spec.name).unwrap_or_else(|e| panic!("{ctx}: {e}"));
    assert_eq!(s.states, r.states, "{ctx}: state names");
    assert_eq!(s.inputs, r.inputs, "{ctx}: input names");
    assert_eq!(s.outputs, ["F_L", "F_R"], "{ctx}: output names");
    assert_vector(&ctx, "x0", &s.x0, &r.x0());
    if affine {
        let [a, b, c, d] = r.matrices();
        assert_matrix(&ctx, "A", &s.a.to_dense(), &a);
        assert_matrix(&ctx, "B", &s.b.to_dense(), &b);
        assert_matrix(&ctx, "C", &s.c.to_dense(), &c);
        assert_matrix(&ctx, "D", &s.d.to_dense(), &d);
    }
    (r, s)
}

/// `derivatives` and `output` against the reference at `points` random (t, x, u).
fn check_points(rng: &mut Rng, spec: &Spec, r: &Reference, s: &StateSpace, points: usize) {
    for p in 0..points {
        let t = rng.range(0.0, 3.0);
        let x: Vec<f64> = (0..r.nx()).map(|_| rng.range(-1.0, 1.0)).collect();
        let u: Vec<f64> = (0..r.nu()).map(|_| rng.range(-1.0, 1.0)).collect();
        let (dx, y) = r.rhs(t, &x, &u);
        let ctx = format!(
            "{} at point {p}: t = {t}, x = {x:?}, u = {u:?}\n{}",
            spec.name,
            spec.text()
        );
        assert_vector(&ctx, "dX/dt", &s.derivatives(t, &x, &u), &dx);
        assert_vector(&ctx, "Y", &s.output(t, &x, &u), &y);
    }
}

/// The model that only supplies the cell types' IR to `dress`.
fn cell_types() -> Module {
    compile(&[])
}

// ------------------------------------------------------------------ tests

#[test]
fn every_layered_topology_up_to_7_cells() {
    let counts: Vec<usize> = (1..=7).map(|n| common::all_fingerprints(n).len()).collect();
    assert_eq!(counts, [1, 2, 4, 9, 23, 65, 199]);
    let types = cell_types();
    let mut rng = Rng(0x5eed_0001);
    let mut specs = Vec::new();
    for n in 1..=7 {
        for (i, fp) in common::all_fingerprint_layers(n).iter().enumerate() {
            let topo = fingerprint_topology(fp);
            assert_eq!(topo.1.len(), n);
            let shape = Shape::Fingerprint(fp.to_string());
            specs.push(dress(
                &mut rng,
                &types,
                &LINEAR,
                format!("L{n}_{i}"),
                shape,
                topo,
            ));
        }
    }
    assert_eq!(specs.len(), 303);
    let (mut grouped, mut ungrouped) = (0, 0);
    for chunk in specs.chunks(60) {
        let model = compile(chunk);
        for spec in chunk {
            assert!(model.array(&spec.name).unwrap().fingerprint.is_some());
            let (r, s) = check_spec(&model, spec, true);
            assert!(
                s.nonlinear.is_empty(),
                "{}: linear cells leave no remainder",
                spec.name
            );
            check_points(&mut rng, spec, &r, &s, 1);
            if spec.groups.is_some() {
                grouped += 1;
            } else {
                ungrouped += 1;
            }
        }
    }
    assert!(
        grouped > 100 && ungrouped > 50,
        "{grouped} grouped, {ungrouped} not"
    );
}

#[test]
fn random_connect_topologies_that_are_not_layered() {
    let types = cell_types();
    let mut rng = Rng(0x5eed_0002);
    let (mut non_layered, mut layered, mut into_left, mut out_of_right) = (0, 0, 0, 0);
    let mut batch = 0;
    while non_layered < 320 {
        let specs: Vec<Spec> = (0..60)
            .map(|i| {
                let topo = random_connects(&mut rng);
                let shape = connect_shape(&mut rng, &topo.1, &topo.2);
                dress(
                    &mut rng,
                    &types,
                    &LINEAR,
                    format!("C{batch}_{i}"),
                    shape,
                    topo,
                )
            })
            .collect();
        let model = compile(&specs);
        for spec in &specs {
            if model.array(&spec.name).unwrap().fingerprint.is_some() {
                layered += 1;
            } else {
                non_layered += 1;
            }
            into_left += usize::from(spec.right.contains(&0));
            out_of_right += usize::from(spec.left.contains(&(spec.masses - 1)));
            let (r, s) = check_spec(&model, spec, true);
            assert!(
                s.nonlinear.is_empty(),
                "{}: linear cells leave no remainder",
                spec.name
            );
            check_points(&mut rng, spec, &r, &s, 1);
        }
        batch += 1;
    }
    assert!(
        into_left > 10 && out_of_right > 10,
        "{into_left} {out_of_right}"
    );
    eprintln!("{non_layered} non-layered and {layered} layered `connect` arrays");
}

/// Arrays mixing `pool`'s cells: half from random fingerprints, half from `connect`s; the
/// first two cells are forced to `first` types.
fn mixed_specs(
    rng: &mut Rng,
    types: &Module,
    pool: &[&'static str],
    first: [&'static str; 2],
) -> Vec<Spec> {
    let fps: Vec<Fingerprint> = (3..=6).flat_map(common::all_fingerprint_layers).collect();
    (0..8)
        .map(|i| {
            let (shape, topo) = if i % 2 == 0 {
                let fp = &fps[rng.below(fps.len())];
                (Shape::Fingerprint(fp.to_string()), fingerprint_topology(fp))
            } else {
                let topo = random_connects(rng);
                (connect_shape(rng, &topo.1, &topo.2), topo)
            };
            let mut spec = dress(rng, types, pool, format!("M{i}"), shape, topo);
            for (c, ty) in first.iter().enumerate() {
                let ct = types.cell(ty).unwrap();
                let params = ct
                    .params
                    .iter()
                    .map(|p| (p.name.clone(), rng.value()))
                    .collect();
                spec.cells[c] = Some((ty, params));
            }
            spec.groups = random_groups(rng, types, &spec);
            spec
        })
        .collect()
}

#[test]
fn nonlinear_cells_at_random_points() {
    let types = cell_types();
    let mut rng = Rng(0x5eed_0003);
    let pool = ["Stiff", "NlEnds", "DampedHill", "Spring", "Two", "Ends"];
    let specs = mixed_specs(&mut rng, &types, &pool, ["Stiff", "NlEnds"]);
    let model = compile(&specs);
    for spec in &specs {
        let (r, s) = check_spec(&model, spec, false);
        assert!(
            !s.nonlinear.is_empty(),
            "{}: the nonlinear cells need a remainder",
            spec.name
        );
        check_points(&mut rng, spec, &r, &s, 50);
    }
}

#[test]
fn constant_offsets_at_random_points() {
    let types = cell_types();
    let mut rng = Rng(0x5eed_0004);
    let pool = ["Offset", "OffsetW", "DampedHill", "Spring", "Two", "Ends"];
    let specs = mixed_specs(&mut rng, &types, &pool, ["Offset", "OffsetW"]);
    let model = compile(&specs);
    for spec in &specs {
        // affine: A, B, C, D are the linear part; the constants must show in dX/dt and Y
        let (r, s) = check_spec(&model, spec, true);
        let (f0, g0) = r.rhs(0.0, &vec![0.0; r.nx()], &vec![0.0; r.nu()]);
        assert!(
            g0.iter().chain(&f0).any(|v| v.abs() > 0.01),
            "{}: no offset",
            spec.name
        );
        check_points(&mut rng, spec, &r, &s, 50);
    }
}
