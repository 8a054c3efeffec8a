//! The C99 target: a header and a source, re-entrant, no globals, no allocation. Its
//! writer spells the planned [`Body`] in C (tables at file scope, `static` functions); the
//! FMU target reuses it.

use cellarray_kernel::{Func, Op, StateSpace, Tape};

use super::body::{Body, CellLoops, CellStmt, Form, Linear, MatVec, Strategy, Table, Values};
use super::body::{MechPlan, Vector, Which};
use super::names::{mangle, string_literal};
use super::text::{self, list, num};
use super::{render, Options};

/// The C-file prefix of a model: its mangled name in lower case (`thesis6`).
pub fn prefix(ss: &StateSpace) -> String {
    mangle(&ss.model).to_lowercase()
}

fn names(v: &[String]) -> String {
    if v.is_empty() {
        return "\"\"".into();
    }
    v.iter()
        .map(|n| string_literal(n))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Template data shared by the C and FMU targets.
pub fn data(
    ss: &StateSpace,
    opts: &Options,
    strategy: Strategy,
    header: Option<&str>,
) -> serde_json::Value {
    let p = prefix(ss);
    let plan = Body::plan(ss, strategy);
    let b = Writer::new(&format!("{p}_")).body(&plan);
    // the delay lines' inputs may read the kinematic nodes: evaluate the mechanism first
    let (delay_mech, mech_args) = match &plan.mechanism {
        Some(m) => (
            format!(
                "\n    double mv[{}];\n    double fa[{}] = {{ 0.0 }};\n    {p}_mechanism({}m->x, mv);",
                m.values,
                m.forces,
                if ss.has_params_or_delays() { "m->p, " } else { "" }
            ),
            "mv, fa, ",
        ),
        None => (String::new(), ""),
    };
    serde_json::json!({
        "model": ss.model,
        "version": env!("CARGO_PKG_VERSION"),
        "source": opts.source,
        "p": p,
        "P": p.to_uppercase(),
        "guard": format!("{}_H", p.to_uppercase()),
        "header": header,
        "nx": ss.states.len(),
        "nu": ss.inputs.len(),
        "ny": ss.outputs.len(),
        "nx1": ss.states.len().max(1),
        "nu1": ss.inputs.len().max(1),
        "ny1": ss.outputs.len().max(1),
        "state_names": names(&ss.states),
        "input_names": names(&ss.inputs),
        "output_names": names(&ss.outputs),
        "np": ss.params.len(),
        "nd": ss.delays.len(),
        "npd": ss.n_params_and_delays(),
        "tau": ss.delays.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
        "param_names": names(&ss.params.iter().map(|p| p.0.clone()).collect::<Vec<_>>()),
        "param_defaults": ss.params.iter().map(|p| num(p.1)).collect::<Vec<_>>().join(", "),
        "p_decl": if ss.has_params_or_delays() { "const double *p, " } else { "" },
        "p_arg": if ss.has_params_or_delays() { "m->p, " } else { "" },
        "x0": if ss.x0.is_empty() { "0.0".to_string() } else { ss.x0.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ") },
        "tables": b.tables,
        "remainders": b.remainders,
        "derivatives": b.derivatives.trim_end(),
        "outputs": b.outputs.trim_end(),
        "which_delay": Which::Delay.code(),
        "delay_mech": delay_mech,
        "mech_args": mech_args,
        "delay_times": Writer::new(&format!("{p}_")).delay_times(ss),
    })
}

/// `(file name, contents)` of the header and the source.
pub fn emit(ss: &StateSpace, opts: &Options, strategy: Strategy) -> Vec<(String, String)> {
    let p = prefix(ss);
    let h = format!("{p}.h");
    let d = data(ss, opts, strategy, Some(&h));
    vec![
        (h, render(include_str!("../../templates/c/model.h.hbs"), &d)),
        (
            format!("{p}.c"),
            render(include_str!("../../templates/c/model.c.hbs"), &d),
        ),
    ]
}

/// The C text of a planned body.
pub(crate) struct Text {
    /// File-scope tables.
    pub tables: String,
    /// The remainder functions, the dispatcher and the inverse masses.
    pub remainders: String,
    pub derivatives: String,
    pub outputs: String,
}

/// Writes a [`Body`] in C; `prefix` namespaces file-scope names (`thesis6_`, tables
/// `THESIS6_…`).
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
        let mut tables = String::new();
        let mut deriv = match &b.derivative {
            Linear::Matrices(ms) => ms
                .iter()
                .map(|m| {
                    tables.push_str(&self.tables(m.tables()));
                    self.matvec(m)
                })
                .collect(),
            Linear::Cells(loops) => {
                let (t, code) = self.cell_loops(loops);
                tables.push_str(&t);
                code
            }
        };
        let mut outs: String = b
            .outputs
            .iter()
            .map(|m| {
                tables.push_str(&self.tables(m.tables()));
                self.matvec(m)
            })
            .collect();
        let mut remainders = String::new();
        if let Some(d) = &b.dispatch {
            for (k, tape) in b.remainders.iter().enumerate() {
                remainders.push_str(&self.tape_fn(&format!("{}remainder_{k}", self.prefix), tape));
            }
            tables.push_str(&self.tables(&d.tables));
            let mech = b.mechanism.is_some();
            let data = text::dispatch_data(d, &self.prefix, &self.upper, b.reads_p, mech, "");
            remainders.push_str(&render(
                include_str!("../../templates/c/remainders.c.hbs"),
                &data,
            ));
            let args = if mech { "mv, fa, " } else { "" };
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
                "    {{\n        double im[{}];\n        {}inv_mass(p, im);\n",
                rows.len(),
                self.prefix
            ));
            for (k, r) in rows.iter().enumerate() {
                deriv.push_str(&format!("        dx[{r}] *= im[{k}];\n"));
            }
            deriv.push_str("    }\n");
        }
        if let Some(m) = &b.mechanism {
            remainders.push_str(&self.mechanism_fns(m, b.reads_p));
            // the tape at x first (kinematic nodes for the remainders), the finish last
            let p = if b.reads_p { "p, " } else { "" };
            let start = format!(
                "    double mv[{}];\n    double fa[{}] = {{ 0.0 }};\n    {}mechanism({p}x, mv);\n",
                m.values, m.forces, self.prefix
            );
            deriv = format!(
                "{start}{deriv}    {}mech_finish(mv, fa, dx);\n",
                self.prefix
            );
            let out_start = if b.dispatch.is_some() || !m.moments.is_empty() {
                start
            } else {
                format!(
                    "    double mv[{}];\n    {}mechanism({p}x, mv);\n",
                    m.values, self.prefix
                )
            };
            outs = format!("{out_start}{outs}{}", text::mech_outputs(m, IND));
        }
        let unused = if b.reads_p {
            "    (void)p;\n    (void)t;\n    (void)x;\n    (void)u;\n"
        } else {
            "    (void)t;\n    (void)x;\n    (void)u;\n"
        };
        Text {
            tables,
            remainders,
            // a model without states (or without outputs) writes nothing into dx (y)
            derivatives: format!("{unused}    (void)dx;\n{deriv}"),
            outputs: format!("{unused}    (void)y;\n{outs}"),
        }
    }

    fn tables(&self, tables: &[Table]) -> String {
        tables.iter().map(|t| self.table(t)).collect()
    }

    fn table(&self, t: &Table) -> String {
        let name = format!("{}{}", self.upper, t.name);
        let (ty, n, body) = match &t.values {
            Values::Index(v) => ("int", v.len(), list(v, 16)),
            Values::Kind(v) => ("unsigned char", v.len(), list(v, 24)),
            // an empty table holds one placeholder, which must have the table's type
            Values::Real(v) if v.is_empty() => ("double", 0, "0.0".to_string()),
            Values::Real(v) => ("double", v.len(), list(v.iter().map(|x| num(*x)), 6)),
            Values::Rows(rows) => {
                let k = rows.first().map_or(1, |r| r.len()).max(1);
                let body = rows
                    .iter()
                    .map(|r| format!("{{ {} }}", list(r, 64)))
                    .collect::<Vec<_>>()
                    .join(",\n    ");
                return format!(
                    "static const int {name}[{}][{k}] = {{\n    {body}\n}};\n",
                    rows.len().max(1)
                );
            }
        };
        format!(
            "static const {ty} {name}[{}] = {{\n    {body}\n}};\n",
            n.max(1)
        )
    }

    /// `out = M v` (`+=` when adding) as statements.
    fn matvec(&self, m: &MatVec) -> String {
        let (v, out) = (m.v.name(), m.out.name());
        match &m.form {
            Form::Inline(rows) => text::inline_rows(rows, v, out, m.add),
            Form::Csr(_) => {
                let p = format!("{}{}", self.upper, m.name);
                let op = if m.add { "+=" } else { "=" };
                format!(
                    "{IND}{{\n{IND}    int i, k;\n{IND}    for (i = 0; i < {rows}; i++) {{\n{IND}        double s = 0.0;\n{IND}        for (k = {p}_PTR[i]; k < {p}_PTR[i + 1]; k++) s += {p}_VAL[k] * {v}[{p}_IDX[k]];\n{IND}        {out}[i] {op} s;\n{IND}    }}\n{IND}}}\n",
                    rows = m.rows
                )
            }
        }
    }

    /// The per-variant loops: `(file-scope tables, statements)`.
    fn cell_loops(&self, loops: &CellLoops) -> (String, String) {
        let up = &self.upper;
        let mut tables = String::new();
        let mut code = String::new();
        if let Some(free) = &loops.free {
            tables.push_str(&self.table(free));
            let n = loops.free_nodes;
            code.push_str(&format!("{IND}{{\n{IND}    int k;\n{IND}    for (k = 0; k < {n}; k++) {{\n{IND}        dx[{up}FREE[k][0]] = x[{up}FREE[k][1]];\n{IND}        dx[{up}FREE[k][1]] = 0.0;\n{IND}    }}\n{IND}}}\n"));
        }
        for g in &loops.groups {
            tables.push_str(&self.tables(&g.tables));
            let (outer, inner) = ("            ", "                ");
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
                        "{ind}const double s{sym} = {};\n",
                        text::cell_value(value, up, g)
                    ),
                    CellStmt::Eq { eq, terms, .. } => {
                        format!("{ind}double e{eq} = {};\n", text::affine(terms))
                    }
                    CellStmt::Neg { eq, of } => format!("{ind}double e{eq} = -e{of};\n"),
                    CellStmt::Remainder {
                        remainder,
                        nsyms,
                        nout,
                    } => {
                        let syms: Vec<String> = (0..*nsyms).map(|k| format!("s{k}")).collect();
                        format!(
                            "{ind}const double sv[{nsyms}] = {{ {} }};\n{ind}double o[{nout}];\n{ind}{}remainder_{remainder}(sv, o);\n",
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
                    pre.push_str(&format!("{outer}double a{col} = dx[r[{col}]];\n"));
                }
                let mut post = String::new();
                for col in &summed {
                    post.push_str(&format!("{outer}dx[r[{col}]] = a{col};\n"));
                }
                body = format!(
                    "{pre}{outer}for (j = 0; j < r[{len}]; j++) {{\n{body}{outer}}}\n{post}",
                    len = cols.len()
                );
            }
            let j = if g.runs.is_some() { ", j" } else { "" };
            code.push_str(&format!(
                "{IND}{{\n{IND}    int c{j};\n{IND}    for (c = 0; c < {n}; c++) {{\n{IND}        const int *r = {up}{idx}[c];\n{body}{IND}    }}\n{IND}}}\n",
                n = g.cells,
                idx = g.idx_table()
            ));
        }
        (tables, code)
    }

    /// `<p>delay_times(p, tau)`: every delay line's time at the params `p` (the constants,
    /// then the lines whose time is computed from tunable params).
    fn delay_times(&self, ss: &StateSpace) -> String {
        let pre = &self.prefix;
        let dt = &ss.delay_times;
        let mut f = String::new();
        let mut body = String::new();
        if !dt.is_empty() {
            f.push_str(&self.tape_fn(&format!("{pre}delay_tape"), &dt.tape));
            body.push_str(&format!(
                "    {{\n        double o[{}];\n        {pre}delay_tape(p, o);\n",
                dt.rows.len()
            ));
            for (k, l) in dt.rows.iter().enumerate() {
                body.push_str(&format!("        tau[{l}] = o[{k}];\n"));
            }
            body.push_str("    }\n");
        }
        f.push_str(&format!(
            "/* The time of each delay line at the params p, s. */\nstatic void {pre}delay_times(const double *p, double *tau)\n{{\n    int l;\n    (void)p;\n    for (l = 0; l < {}N_DELAYS; l++) tau[l] = {pre}tau[l];\n{body}}}\n",
            self.upper
        ));
        f
    }

    /// A tape as a straight-line function `name(s, o)`.
    fn tape_fn(&self, name: &str, tape: &Tape) -> String {
        let body = tape_body(tape, &|s| format!("s[{s}]"));
        format!("static void {name}(const double *s, double *o)\n{{\n    (void)s;\n{body}}}\n")
    }

    /// The mechanism's functions: its tape `<p>_mechanism(p, x, mv)`, the Cholesky solve
    /// `<p>_cholesky(l, b)` (1 when the factorisation succeeded) and the finish
    /// `<p>_mech_finish(mv, fa, dx)`.
    fn mechanism_fns(&self, m: &MechPlan, reads_p: bool) -> String {
        let pre = &self.prefix;
        let nx = m.nx;
        let body = tape_body(m.tape, &|s| text::mech_sym(s, nx));
        let (p_decl, p_void) = if reads_p {
            ("const double *p, ", "    (void)p;\n")
        } else {
            ("", "")
        };
        let mut f = format!(
            "/* The mechanism at x: kinematic nodes, Jacobian, mass matrix, bias, geometric outputs. */\nstatic void {pre}mechanism({p_decl}const double *x, double *o)\n{{\n{p_void}    (void)x;\n{body}}}\n"
        );
        let n = m.n();
        // the arithmetic of cellarray_kernel::mechanism::cholesky_solve, operation by operation
        f.push_str(&format!(
            r#"/* Solve L L^T y = b in place (l: the lower triangle of M, row by row, overwritten by the
   factor; b becomes y). 0 when a pivot is not positive and finite (M not positive definite). */
static int {pre}cholesky(double *l, double *b)
{{
    int i, j, k;
    for (j = 0; j < {n}; j++) {{
        const int jj = j * (j + 1) / 2;
        double d = l[jj + j];
        for (k = 0; k < j; k++) d -= l[jj + k] * l[jj + k];
        if (!(isfinite(d) && d > 1e-12 * fabs(l[jj + j]))) return 0;
        d = sqrt(d);
        l[jj + j] = d;
        for (i = j + 1; i < {n}; i++) {{
            const int ii = i * (i + 1) / 2;
            double s = l[ii + j];
            for (k = 0; k < j; k++) s -= l[ii + k] * l[jj + k];
            l[ii + j] = s / d;
        }}
    }}
    for (i = 0; i < {n}; i++) {{
        const int ii = i * (i + 1) / 2;
        double s = b[i];
        for (k = 0; k < i; k++) s -= l[ii + k] * b[k];
        b[i] = s / l[ii + i];
    }}
    for (i = {n} - 1; i >= 0; i--) {{
        double s = b[i];
        for (k = i + 1; k < {n}; k++) s -= l[k * (k + 1) / 2 + i] * b[k];
        b[i] = s / l[i * (i + 1) / 2 + i];
    }}
    return 1;
}}
"#
        ));
        let mut solve = text::mech_scatter(m, IND);
        if m.scatter.is_empty() {
            // no element along a path: the kinematic nodes' forces are not read
            solve.push_str(&format!("{IND}(void)fa;\n"));
        }
        for (i, r) in m.rows.iter().enumerate() {
            solve.push_str(&format!("{IND}b[{i}] = dx[{r}] + mv[{}];\n", m.bias + i));
        }
        solve.push_str(&format!(
            "{IND}for (k = 0; k < {nl}; k++) l[k] = mv[{mass} + k];\n{IND}ok = {pre}cholesky(l, b);\n",
            nl = m.n_lower(),
            mass = m.mass
        ));
        for (i, r) in m.rows.iter().enumerate() {
            solve.push_str(&format!("{IND}dx[{r}] = ok ? b[{i}] : NAN;\n"));
        }
        f.push_str(&format!(
            "/* The coordinates' velocity rows of dx (the generalized forces applied directly) become\n   accelerations: the kinematic nodes' forces through the Jacobian, the bias, M^-1. A mass\n   matrix that is not positive definite leaves NaN. */\nstatic void {pre}mech_finish(const double *mv, const double *fa, double *dx)\n{{\n{IND}double l[{nl}], b[{n}];\n{IND}int k, ok;\n{solve}}}\n",
            nl = m.n_lower(),
        ));
        f
    }
}

/// The statements of a straight-line tape function: one `const double v<i>` per operation
/// (symbols spelled by `sym`), then the outputs `o[j]`.
fn tape_body(tape: &Tape, sym: &dyn Fn(u32) -> String) -> String {
    let mut body = String::new();
    for (i, op) in tape.ops.iter().enumerate() {
        let e = match op {
            Op::Sym(s) => sym(*s),
            op => expr(op),
        };
        body.push_str(&format!("    const double v{i} = {e};\n"));
    }
    for (j, &slot) in tape.outputs.iter().enumerate() {
        body.push_str(&format!("    o[{j}] = v{slot};\n"));
    }
    body
}

/// One tape operation as a C expression over the slots `v<i>` and the symbols `s[i]`
/// (a symbol of the mechanism's tape is spelled by [`tape_body`]).
fn expr(op: &Op) -> String {
    match op {
        Op::Const(c) => num(*c),
        Op::Sym(s) => format!("s[{s}]"),
        Op::Sum(c, terms) => text::sum(*c, terms),
        Op::Product(fs) => text::product(fs, |v, e| {
            text::simple_power(v, e).unwrap_or_else(|| format!("pow({v}, {})", num(e)))
        }),
        Op::Pow(a, b) => format!("pow(v{a}, v{b})"),
        Op::Call(f, a, b) => {
            let (a, b) = (format!("v{a}"), text::second_arg(*b));
            match f {
                Func::Exp => format!("exp({a})"),
                Func::Ln => format!("log({a})"),
                Func::Sqrt => format!("sqrt({a})"),
                Func::Sin => format!("sin({a})"),
                Func::Cos => format!("cos({a})"),
                Func::Tan => format!("tan({a})"),
                Func::Tanh => format!("tanh({a})"),
                Func::Abs => format!("fabs({a})"),
                Func::Min => format!("fmin({a}, {b})"),
                Func::Max => format!("fmax({a}, {b})"),
            }
        }
        Op::If(op, [a, b, t, e]) => format!("(v{a} {} v{b}) ? v{t} : v{e}", op.text()),
    }
}
