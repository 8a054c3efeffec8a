//! The Rust target: one self-contained module that needs only the `cellarray` runtime and
//! implements its `Model` trait. The `cellarray!` macro emits exactly this text. Its writer
//! spells the planned [`Body`] in Rust (tables as `static`s inside the functions that read
//! them).

use cellarray_kernel::{Func, Op, StateSpace, Tape};

use super::body::{Body, CellLoops, CellStmt, Form, Linear, MatVec, Strategy, Table, Values};
use super::body::{MechPlan, Vector, Which};
use super::names::{mangle, mangle_all, string_literal};
use super::text::{self, indent_lines, list, num};
use super::{render, Options};

/// The Rust type name of a model: its mangled name.
pub fn type_name(ss: &StateSpace) -> String {
    mangle(&ss.model)
}

fn names(v: &[String]) -> String {
    v.iter()
        .map(|n| string_literal(n))
        .collect::<Vec<_>>()
        .join(", ")
}

fn indent(s: &str, by: &str) -> String {
    s.lines()
        .map(|l| {
            if l.is_empty() {
                "\n".to_string()
            } else {
                format!("{by}{l}\n")
            }
        })
        .collect::<String>()
        .trim_end()
        .to_string()
}

fn triplets(m: &cellarray_kernel::Sparse) -> String {
    m.entries
        .iter()
        .map(|&(i, j, v)| format!("({i}, {j}, {})", num(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The module text, naming the runtime `::cellarray`.
pub fn emit(ss: &StateSpace, opts: &Options, strategy: Strategy) -> String {
    emit_with_runtime(ss, opts, strategy, "::cellarray")
}

/// The module text, naming the runtime by `runtime` (the macro passes a placeholder that
/// it replaces with `$crate`, so a renamed dependency works).
pub fn emit_with_runtime(
    ss: &StateSpace,
    opts: &Options,
    strategy: Strategy,
    runtime: &str,
) -> String {
    let ty = type_name(ss);
    let fprefix = format!("__{}_", ty.to_lowercase());
    let plan = Body::plan(ss, strategy);
    let b = Writer::new(&fprefix).body(&plan);
    // the delay lines' inputs may read the kinematic nodes: evaluate the mechanism first
    let (delay_mech, mech_args) = match &plan.mechanism {
        Some(m) => (
            format!(
                "let mut mv = [0.0f64; {}];\n        let mut fa = [0.0f64; {}];\n        {fprefix}mechanism(&self.p, x, &mut mv);\n        ",
                m.values, m.forces
            ),
            "&mv, &mut fa, ",
        ),
        None => (String::new(), ""),
    };
    let mut accessors = String::new();
    // typed accessors `set_<input>` must not collide with the fixed methods
    let fixed = ["input", "rk4", "trapezoid", "param"];
    let inputs: Vec<String> = mangle_all(&ss.inputs)
        .into_iter()
        .map(|m| {
            if fixed.contains(&m.as_str()) {
                format!("{m}_")
            } else {
                m
            }
        })
        .collect();
    for (i, m) in inputs.iter().enumerate() {
        accessors.push_str(&format!(
            "\n    /// Set input `{}`.\n    pub fn set_{m}(&mut self, value: f64) {{\n        self.u[{i}] = value;\n    }}\n",
            ss.inputs[i]
        ));
    }
    let nd = ss.delays.len();
    let has_p = ss.has_params_or_delays();
    let p_self = if has_p { "&self.p, " } else { "" };
    // a model with delay lines sets their current values into `p[np..]` before it evaluates
    let sync = if nd > 0 {
        "Self::sync_delays(&mut self.delays, &mut self.p, self.t);\n        "
    } else {
        ""
    };
    for (i, m) in mangle_all(&ss.outputs).iter().enumerate() {
        accessors.push_str(&format!(
            "\n    /// Output `{}` at the current time, state and inputs.\n    pub fn output_{m}(&mut self) -> f64 {{\n        {sync}Self::eval_outputs({p_self}self.t, &self.x, &self.u, &mut self.y);\n        self.y[{i}]\n    }}\n",
            ss.outputs[i]
        ));
    }
    let param_names: Vec<String> = ss.params.iter().map(|p| p.0.clone()).collect();
    for (i, m) in mangle_all(&param_names).iter().enumerate() {
        let m = if fixed.contains(&m.as_str()) || inputs.contains(m) {
            format!("{m}_")
        } else {
            m.clone()
        };
        accessors.push_str(&format!(
            "\n    /// Set tunable param `{}`.\n    pub fn set_{m}(&mut self, value: f64) {{\n        self.p[{i}] = value;\n    }}\n",
            param_names[i]
        ));
    }
    let pattern = ss.jacobian_pattern();
    let data = serde_json::json!({
        "model": ss.model,
        "version": env!("CARGO_PKG_VERSION"),
        "source": opts.source,
        "ty": ty,
        "nx": ss.states.len(),
        "nu": ss.inputs.len(),
        "ny": ss.outputs.len(),
        "linear": ss.is_linear(),
        "delay_mech": delay_mech,
        "mech_args": mech_args,
        "np": ss.params.len(),
        "nd": nd,
        "npd": ss.n_params_and_delays(),
        "tau": ss.delays.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
        "fprefix": fprefix,
        "param_names": names(&param_names),
        "param_defaults": ss.params.iter().map(|p| num(p.1)).collect::<Vec<_>>().join(", "),
        "p_decl": if has_p { "p: &[f64], " } else { "" },
        "p_self": p_self,
        "state_names": names(&ss.states),
        "input_names": names(&ss.inputs),
        "output_names": names(&ss.outputs),
        "x0": ss.x0.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
        "a_nnz": ss.a.nnz(),
        "b_nnz": ss.b.nnz(),
        "a_triplets": triplets(&ss.a),
        "b_triplets": triplets(&ss.b),
        "pattern_len": pattern.len(),
        "pattern": pattern.iter().map(|(i, j)| format!("({i}, {j})")).collect::<Vec<_>>().join(", "),
        "derivatives": indent(&b.derivatives, "    "),
        "outputs": indent(&b.outputs, "    "),
        "accessors": accessors,
        "remainders": b.remainders,
        "which_delay": Which::Delay.code(),
        "delay_times": delay_times(ss),
    });
    let text = render(include_str!("../../templates/rust/model.rs.hbs"), &data);
    if runtime == "::cellarray" {
        text
    } else {
        text.replace("::cellarray::", &format!("{runtime}::"))
    }
}

/// The Rust text of a planned body.
struct Text {
    /// The remainder functions, the dispatcher and the inverse masses.
    remainders: String,
    derivatives: String,
    outputs: String,
}

/// Writes a [`Body`] in Rust; `prefix` namespaces the module-level functions
/// (`__thesis6_`, tables `__THESIS6_…`).
struct Writer {
    prefix: String,
    upper: String,
}

const IND: &str = "    ";

impl Writer {
    fn new(prefix: &str) -> Writer {
        Writer {
            prefix: prefix.to_string(),
            upper: prefix.to_uppercase(),
        }
    }

    fn body(&self, b: &Body) -> Text {
        let mut deriv = match &b.derivative {
            Linear::Matrices(ms) => ms.iter().map(|m| self.matvec(m)).collect(),
            Linear::Cells(loops) => self.cell_loops(loops),
        };
        let mut outs: String = b.outputs.iter().map(|m| self.matvec(m)).collect();
        let mut remainders = String::new();
        if let Some(d) = &b.dispatch {
            for (k, tape) in b.remainders.iter().enumerate() {
                remainders.push_str(&self.tape_fn(&format!("{}remainder_{k}", self.prefix), tape));
            }
            let tables = indent_lines(&self.tables(&d.tables), IND);
            let mech = b.mechanism.is_some();
            let data = text::dispatch_data(d, &self.prefix, &self.upper, b.reads_p, mech, &tables);
            remainders.push_str(&render(
                include_str!("../../templates/rust/remainders.rs.hbs"),
                &data,
            ));
            let args = if mech { "&mv, &mut fa, " } else { "" };
            if b.derivative_dispatches() {
                let call =
                    text::dispatch_call(&self.prefix, b.reads_p, args, Vector::Dx, Which::Deriv);
                deriv.push_str(&call);
            }
            outs.push_str(&text::dispatch_call(
                &self.prefix,
                b.reads_p,
                args,
                Vector::Y,
                Which::Output,
            ));
        }
        if let Some((tape, rows)) = b.mass_scales {
            // velocity rows of nodes with a tunable mass: the forces times 1/mass(p)
            remainders.push_str(&self.tape_fn(&format!("{}inv_mass", self.prefix), tape));
            deriv.push_str(&format!(
                "    let mut im = [0.0f64; {}];\n    {}inv_mass(p, &mut im);\n",
                rows.len(),
                self.prefix
            ));
            for (k, r) in rows.iter().enumerate() {
                deriv.push_str(&format!("    dx[{r}] *= im[{k}];\n"));
            }
        }
        if let Some(m) = &b.mechanism {
            remainders.push_str(&self.mechanism_fns(m, b.reads_p));
            // the tape at x first (kinematic nodes for the remainders), the finish last
            let p = if b.reads_p { "p, " } else { "" };
            let mv = format!(
                "    let mut mv = [0.0f64; {}];\n    {}mechanism({p}x, &mut mv);\n",
                m.values, self.prefix
            );
            // the remainders add to the forces; without remainders they stay 0
            let fa_mut = if b.dispatch.is_some() { "mut " } else { "" };
            let fa = format!("    let {fa_mut}fa = [0.0f64; {}];\n", m.forces);
            deriv = format!(
                "{mv}{fa}{deriv}    {}mech_finish(&mv, &fa, dx);\n",
                self.prefix
            );
            let fa = if b.dispatch.is_some() || !m.moments.is_empty() {
                fa
            } else {
                String::new()
            };
            outs = format!("{mv}{fa}{outs}{}", text::mech_outputs(m, IND));
        }
        let unused = if b.reads_p {
            "    let _ = (&p, t, &x, &u);\n"
        } else {
            "    let _ = (t, &x, &u);\n"
        };
        Text {
            remainders,
            // a model without states (or without outputs) writes nothing into dx (y)
            derivatives: format!("{unused}    let _ = &dx;\n{deriv}"),
            outputs: format!("{unused}    let _ = &y;\n{outs}"),
        }
    }

    fn tables(&self, tables: &[Table]) -> String {
        tables.iter().map(|t| self.table(t)).collect()
    }

    fn table(&self, t: &Table) -> String {
        let name = format!("{}{}", self.upper, t.name);
        let (ty, n, body) = match &t.values {
            Values::Index(v) => ("usize", v.len(), list(v, 16)),
            Values::Kind(v) => ("u8", v.len(), list(v, 24)),
            // an empty table holds one placeholder, which must have the table's type
            Values::Real(v) if v.is_empty() => ("f64", 0, "0.0".to_string()),
            Values::Real(v) => ("f64", v.len(), list(v.iter().map(|x| num(*x)), 6)),
            Values::Rows(rows) => {
                let k = rows.first().map_or(1, |r| r.len()).max(1);
                let body = rows
                    .iter()
                    .map(|r| format!("[{}]", list(r, 64)))
                    .collect::<Vec<_>>()
                    .join(",\n    ");
                return format!(
                    "static {name}: [[usize; {k}]; {}] = [\n    {body}\n];\n",
                    rows.len()
                );
            }
        };
        format!("static {name}: [{ty}; {}] = [\n    {body}\n];\n", n.max(1))
    }

    /// `out = M v` (`+=` when adding) as statements, a CSR loop after its tables.
    fn matvec(&self, m: &MatVec) -> String {
        let (v, out) = (m.v.name(), m.out.name());
        match &m.form {
            Form::Inline(rows) => text::inline_rows(rows, v, out, m.add),
            Form::Csr(tables) => {
                let p = format!("{}{}", self.upper, m.name);
                let op = if m.add { "+=" } else { "=" };
                format!(
                    "{tables}{IND}for i in 0..{rows} {{\n{IND}    let mut s = 0.0;\n{IND}    for k in {p}_PTR[i]..{p}_PTR[i + 1] {{\n{IND}        s += {p}_VAL[k] * {v}[{p}_IDX[k]];\n{IND}    }}\n{IND}    {out}[i] {op} s;\n{IND}}}\n",
                    rows = m.rows,
                    tables = indent_lines(&self.tables(tables), IND)
                )
            }
        }
    }

    /// The per-variant loops, each after its tables.
    fn cell_loops(&self, loops: &CellLoops) -> String {
        let up = &self.upper;
        let mut code = String::new();
        if let Some(free) = &loops.free {
            code.push_str(&indent_lines(&self.table(free), IND));
            code.push_str(&format!("{IND}for r in {up}FREE.iter() {{\n{IND}    dx[r[0]] = x[r[1]];\n{IND}    dx[r[1]] = 0.0;\n{IND}}}\n"));
        }
        for g in &loops.groups {
            let (outer, inner) = ("        ", "            ");
            let mut pre = String::new();
            let mut body = String::new();
            for s in &g.body {
                let run_wide = g.per_run(s);
                let ind = if g.runs.is_some() && !run_wide {
                    inner
                } else {
                    outer
                };
                let text = match s {
                    CellStmt::Sym { sym, value } => format!(
                        "{ind}let s{sym}: f64 = {};\n",
                        text::cell_value(value, up, g)
                    ),
                    CellStmt::Eq {
                        eq,
                        terms,
                        accumulates,
                    } => {
                        let m = if *accumulates { "mut " } else { "" };
                        format!("{ind}let {m}e{eq}: f64 = {};\n", text::affine(terms))
                    }
                    CellStmt::Neg { eq, of } => format!("{ind}let e{eq}: f64 = -e{of};\n"),
                    CellStmt::Remainder {
                        remainder,
                        nsyms,
                        nout,
                    } => {
                        let syms: Vec<String> = (0..*nsyms).map(|k| format!("s{k}")).collect();
                        format!(
                            "{ind}let sv: [f64; {nsyms}] = [{}];\n{ind}let mut o = [0.0f64; {nout}];\n{ind}{}remainder_{remainder}(&sv, &mut o);\n",
                            syms.join(", "),
                            self.prefix
                        )
                    }
                    s => text::cell_stmt(s, up, ind, g).expect("not a declaration"),
                };
                if run_wide {
                    pre.push_str(&text);
                } else {
                    body.push_str(&text);
                }
            }
            if let Some(cols) = &g.runs {
                // a run: the shared reads and force sums, then its cells
                let summed = g.summed();
                for col in &summed {
                    pre.push_str(&format!("{outer}let mut a{col}: f64 = dx[r[{col}]];\n"));
                }
                let mut post = String::new();
                for col in &summed {
                    post.push_str(&format!("{outer}dx[r[{col}]] = a{col};\n"));
                }
                body = format!(
                    "{pre}{outer}for j in 0..r[{len}] {{\n{body}{outer}}}\n{post}",
                    len = cols.len()
                );
            }
            code.push_str(&indent_lines(&self.tables(&g.tables), IND));
            code.push_str(&format!(
                "{IND}for c in 0..{n} {{\n{IND}    let r = &{up}{idx}[c];\n{body}{IND}}}\n",
                n = g.cells,
                idx = g.idx_table()
            ));
        }
        code
    }

    /// A tape as a straight-line function `name(s, o)`.
    fn tape_fn(&self, name: &str, tape: &Tape) -> String {
        let body = tape_body(tape, &|s| format!("s[{s}]"));
        format!("#[allow(clippy::all, unused_parens)]\nfn {name}(s: &[f64], o: &mut [f64]) {{\n    let _ = s;\n{body}}}\n")
    }

    /// The mechanism's functions: its tape `<prefix>mechanism(p, x, mv)` and the finish
    /// `<prefix>mech_finish(mv, fa, dx)`, which solves with the runtime's
    /// `cholesky_solve` (`cellarray_kernel`'s, as the runtime runs it).
    fn mechanism_fns(&self, m: &MechPlan, reads_p: bool) -> String {
        let pre = &self.prefix;
        let nx = m.nx;
        let body = tape_body(m.tape, &|s| text::mech_sym(s, nx));
        let (p_decl, p_unused) = if reads_p {
            ("p: &[f64], ", "    let _ = p;\n")
        } else {
            ("", "")
        };
        let mut f = format!(
            "/// The mechanism at `x`: kinematic nodes, Jacobian, mass matrix, bias, geometric outputs.\n#[allow(clippy::all, unused_parens)]\nfn {pre}mechanism({p_decl}x: &[f64], o: &mut [f64]) {{\n{p_unused}    let _ = x;\n{body}}}\n"
        );
        let (n, nl) = (m.n(), m.n_lower());
        let mut solve = text::mech_scatter(m, IND);
        solve.push_str(&format!("{IND}let mut b = [0.0f64; {n}];\n"));
        for (i, r) in m.rows.iter().enumerate() {
            solve.push_str(&format!("{IND}b[{i}] = dx[{r}] + mv[{}];\n", m.bias + i));
        }
        solve.push_str(&format!(
            "{IND}let mut l = [0.0f64; {nl}];\n{IND}l.copy_from_slice(&mv[{mass}..{end}]);\n{IND}let ok = ::cellarray::__private::cholesky_solve({n}, &mut l, &mut b).is_ok();\n",
            mass = m.mass,
            end = m.mass + nl
        ));
        for (i, r) in m.rows.iter().enumerate() {
            solve.push_str(&format!(
                "{IND}dx[{r}] = if ok {{ b[{i}] }} else {{ f64::NAN }};\n"
            ));
        }
        f.push_str(&format!(
            "/// The coordinates' velocity rows of `dx` (the generalized forces applied directly)\n/// become accelerations: the kinematic nodes' forces through the Jacobian, the bias, `M⁻¹`.\n/// A mass matrix that is not positive definite leaves NaN.\n#[allow(clippy::all)]\nfn {pre}mech_finish(mv: &[f64], fa: &[f64], dx: &mut [f64]) {{\n{solve}}}\n"
        ));
        f
    }
}

/// The statements of a straight-line tape function: one `let v<i>: f64` per operation
/// (symbols spelled by `sym`), then the outputs `o[j]`.
/// The body of `fn delay_times(p, tau)` (an associated function): every delay line's time
/// at the params `p`, the constants and then the lines computed from tunable params (with
/// the tape as the associated `fn delay_tape`, after it).
fn delay_times(ss: &StateSpace) -> String {
    let dt = &ss.delay_times;
    let mut body = String::from("        tau.copy_from_slice(&Self::TAU);\n");
    if dt.is_empty() {
        body.push_str("        let _ = p;\n    }\n");
        return body;
    }
    body.push_str(&format!(
        "        let mut o = [0.0f64; {}];\n        Self::delay_tape(p, &mut o);\n",
        dt.rows.len()
    ));
    for (k, l) in dt.rows.iter().enumerate() {
        body.push_str(&format!("        tau[{l}] = o[{k}];\n"));
    }
    let tape = tape_body(&dt.tape, &|s| format!("s[{s}]"));
    body.push_str(&format!(
        "    }}\n\n    #[allow(clippy::all, unused_parens)]\n    fn delay_tape(s: &[f64], o: &mut [f64]) {{\n{}    }}\n",
        indent(&tape, "    ")
    ));
    body
}

fn tape_body(tape: &Tape, sym: &dyn Fn(u32) -> String) -> String {
    let mut body = String::new();
    for (i, op) in tape.ops.iter().enumerate() {
        let e = match op {
            Op::Sym(s) => sym(*s),
            op => expr(op),
        };
        body.push_str(&format!("    let v{i}: f64 = {e};\n"));
    }
    for (j, &slot) in tape.outputs.iter().enumerate() {
        body.push_str(&format!("    o[{j}] = v{slot};\n"));
    }
    body
}

/// One tape operation as a Rust expression over the slots `v<i>` and the symbols `s[i]`.
fn expr(op: &Op) -> String {
    match op {
        Op::Const(c) => num(*c),
        Op::Sym(s) => format!("s[{s}]"),
        Op::Sum(c, terms) => text::sum(*c, terms),
        Op::Product(fs) => text::product(fs, |v, e| {
            text::simple_power(v, e).unwrap_or_else(|| {
                if e.fract() == 0.0 && e.abs() <= 16.0 {
                    format!("{v}.powi({})", e as i32)
                } else {
                    format!("{v}.powf({})", num(e))
                }
            })
        }),
        Op::Pow(a, b) => format!("v{a}.powf(v{b})"),
        Op::Call(f, a, b) => {
            let (a, b) = (format!("v{a}"), text::second_arg(*b));
            match f {
                Func::Exp => format!("{a}.exp()"),
                Func::Ln => format!("{a}.ln()"),
                Func::Sqrt => format!("{a}.sqrt()"),
                Func::Sin => format!("{a}.sin()"),
                Func::Cos => format!("{a}.cos()"),
                Func::Tan => format!("{a}.tan()"),
                Func::Tanh => format!("{a}.tanh()"),
                Func::Abs => format!("{a}.abs()"),
                Func::Min => format!("{a}.min({b})"),
                Func::Max => format!("{a}.max({b})"),
            }
        }
        Op::If(op, [a, b, t, e]) => {
            format!("if v{a} {} v{b} {{ v{t} }} else {{ v{e} }}", op.text())
        }
    }
}
