//! The numeric body of generated code, for C and Rust alike: the linear part as
//! straight-line statements or as static CSR tables with a loop, and the nonlinear kernels
//! as straight-line functions driven by static instance tables. The evaluation order
//! matches the runtime's (`A x`, then `+ B u`, then the kernels, then the tunable masses'
//! row scales) so results agree to rounding.
//!
//! A model with tunable params reads them from `p` (an argument of the derivative and
//! output functions, which the C and Rust models keep in their instance): kernels read
//! `p[i]` where the runtime reads `Source::Param(i)`.

use cellarray_kernel::{Func, Op, Source, Sparse, StateSpace, Tape, Target};

/// Which language to write.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Lang {
    C,
    Rust,
}

/// How to write the linear part.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Strategy {
    /// One statement per row with the coefficients inline: small models.
    Inline,
    /// Static CSR arrays and a loop: large models stay small in source and fast to compile.
    Csr,
    /// One loop per cell variant (identical cells share their constants, which sit in the
    /// code), over index tables of the cells' masses, states and inputs: the derivative
    /// costs what a hand-written loop over cells costs. Outputs use CSR.
    Cells,
}

impl Strategy {
    /// Inline up to 2,000 nonzeros; beyond, per-variant loops when every cell input has at
    /// most one driver, else CSR.
    pub fn auto(ss: &StateSpace) -> Strategy {
        if ss.a.nnz() + ss.b.nnz() + ss.c.nnz() + ss.d.nnz() <= 2000 {
            Strategy::Inline
        } else if cells_supported(ss) {
            Strategy::Cells
        } else {
            Strategy::Csr
        }
    }
}

/// An exactly round-tripping float literal valid in C and Rust.
pub fn num(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn list<T: std::fmt::Display>(items: impl IntoIterator<Item = T>, per_line: usize) -> String {
    let v: Vec<String> = items.into_iter().map(|x| x.to_string()).collect();
    if v.is_empty() {
        return "0".into();
    }
    v.chunks(per_line)
        .map(|c| c.join(", "))
        .collect::<Vec<_>>()
        .join(",\n    ")
}

/// `(ptr, idx, val)` of a sparse matrix in CSR.
fn csr(m: &Sparse) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let mut ptr = vec![0usize; m.rows + 1];
    for &(i, _, _) in &m.entries {
        ptr[i + 1] += 1;
    }
    for i in 0..m.rows {
        ptr[i + 1] += ptr[i];
    }
    (
        ptr,
        m.entries.iter().map(|e| e.1).collect(),
        m.entries.iter().map(|e| e.2).collect(),
    )
}

pub struct Body {
    /// File-scope tables (C) — empty for Rust, whose tables live inside functions.
    pub tables: String,
    /// Kernel functions and the instance loop.
    pub kernels: String,
    pub derivatives: String,
    pub outputs: String,
}

fn static_array(lang: Lang, name: &str, ty_c: &str, ty_rs: &str, n: usize, body: &str) -> String {
    // an empty table holds one placeholder, which must have the table's type
    let body = if body == "0" && ty_rs == "f64" {
        "0.0"
    } else {
        body
    };
    match lang {
        Lang::C => format!(
            "static const {ty_c} {name}[{}] = {{\n    {body}\n}};\n",
            n.max(1)
        ),
        Lang::Rust => format!(
            "static {name}: [{ty_rs}; {}] = [\n    {body}\n];\n",
            n.max(1)
        ),
    }
}

/// `out = M v` (+ `out` when `add`), as statements.
#[allow(clippy::too_many_arguments)]
fn linear(
    lang: Lang,
    strategy: Strategy,
    m: &Sparse,
    name: &str,
    v: &str,
    out: &str,
    add: bool,
    prefix: &str,
) -> (String, String) {
    let ind = "    ";
    match strategy {
        Strategy::Inline => {
            let mut rows: Vec<Vec<String>> = vec![Vec::new(); m.rows];
            for &(i, j, val) in &m.entries {
                // ±1 exactly: multiplying by it changes nothing, so leave it out
                rows[i].push(match val {
                    1.0 => format!("{v}[{j}]"),
                    -1.0 => format!("-{v}[{j}]"),
                    _ => format!("{} * {v}[{j}]", num(val)),
                });
            }
            let mut s = String::new();
            for (i, r) in rows.iter().enumerate() {
                if add {
                    if !r.is_empty() {
                        s.push_str(&format!(
                            "{ind}{out}[{i}] += {};\n",
                            if r.len() == 1 {
                                r[0].clone()
                            } else {
                                format!("({})", r.join(" + "))
                            }
                        ));
                    }
                } else {
                    s.push_str(&format!(
                        "{ind}{out}[{i}] = {};\n",
                        if r.is_empty() {
                            "0.0".into()
                        } else {
                            r.join(" + ")
                        }
                    ));
                }
            }
            (String::new(), s)
        }
        Strategy::Csr | Strategy::Cells => {
            let (ptr, idx, val) = csr(m);
            let p = format!("{prefix}{name}");
            let tables = static_array(
                lang,
                &format!("{p}_PTR"),
                "int",
                "usize",
                ptr.len(),
                &list(&ptr, 16),
            ) + &static_array(
                lang,
                &format!("{p}_IDX"),
                "int",
                "usize",
                idx.len(),
                &list(&idx, 16),
            ) + &static_array(
                lang,
                &format!("{p}_VAL"),
                "double",
                "f64",
                val.len(),
                &list(val.iter().map(|v| num(*v)), 6),
            );
            let op = if add { "+=" } else { "=" };
            let code = match lang {
                Lang::C => format!(
                    "{ind}{{\n{ind}    int i, k;\n{ind}    for (i = 0; i < {rows}; i++) {{\n{ind}        double s = 0.0;\n{ind}        for (k = {p}_PTR[i]; k < {p}_PTR[i + 1]; k++) s += {p}_VAL[k] * {v}[{p}_IDX[k]];\n{ind}        {out}[i] {op} s;\n{ind}    }}\n{ind}}}\n",
                    rows = m.rows
                ),
                Lang::Rust => format!(
                    "{tables}{ind}for i in 0..{rows} {{\n{ind}    let mut s = 0.0;\n{ind}    for k in {p}_PTR[i]..{p}_PTR[i + 1] {{\n{ind}        s += {p}_VAL[k] * {v}[{p}_IDX[k]];\n{ind}    }}\n{ind}    {out}[i] {op} s;\n{ind}}}\n",
                    rows = m.rows,
                    tables = tables.lines().map(|l| format!("{ind}{l}\n")).collect::<String>()
                ),
            };
            match lang {
                Lang::C => (tables, code),
                Lang::Rust => (String::new(), code),
            }
        }
    }
}

fn power(lang: Lang, v: &str, e: f64) -> String {
    if e == 1.0 {
        v.to_string()
    } else if e == 2.0 {
        format!("({v} * {v})")
    } else if e == -1.0 {
        format!("(1.0 / {v})")
    } else if e.fract() == 0.0 && e.abs() <= 16.0 {
        match lang {
            Lang::C => format!("pow({v}, {})", num(e)),
            Lang::Rust => format!("{v}.powi({})", e as i32),
        }
    } else {
        match lang {
            Lang::C => format!("pow({v}, {})", num(e)),
            Lang::Rust => format!("{v}.powf({})", num(e)),
        }
    }
}

fn call(lang: Lang, f: Func, a: &str, b: &str) -> String {
    match lang {
        Lang::C => match f {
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
        },
        Lang::Rust => match f {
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
        },
    }
}

/// One kernel as a straight-line function `(s: symbols) → o: outputs`.
fn kernel_fn(lang: Lang, prefix: &str, k: usize, tape: &Tape) -> String {
    named_tape_fn(lang, &format!("{prefix}kernel_{k}"), tape)
}

/// A tape as a straight-line function `name(s, o)`.
fn named_tape_fn(lang: Lang, name: &str, tape: &Tape) -> String {
    let mut body = String::new();
    let decl = |i: usize, e: String| match lang {
        Lang::C => format!("    const double v{i} = {e};\n"),
        Lang::Rust => format!("    let v{i}: f64 = {e};\n"),
    };
    for (i, op) in tape.ops.iter().enumerate() {
        let e = match op {
            Op::Const(c) => num(*c),
            Op::Sym(s) => format!("s[{s}]"),
            Op::Sum(c, terms) => {
                let mut e = num(*c);
                for &(t, kk) in terms {
                    e = format!("{e} + {} * v{t}", num(kk));
                }
                e
            }
            Op::Product(fs) => {
                let mut e = "1.0".to_string();
                for &(t, ex) in fs {
                    e = format!("{e} * {}", power(lang, &format!("v{t}"), ex));
                }
                e
            }
            Op::Pow(a, b) => match lang {
                Lang::C => format!("pow(v{a}, v{b})"),
                Lang::Rust => format!("v{a}.powf(v{b})"),
            },
            Op::Call(f, a, b) => call(
                lang,
                *f,
                &format!("v{a}"),
                &if *b == usize::MAX {
                    "0.0".into()
                } else {
                    format!("v{b}")
                },
            ),
            Op::If(op, [a, b, t, e]) => match lang {
                Lang::C => format!("(v{a} {} v{b}) ? v{t} : v{e}", op.text()),
                Lang::Rust => format!("if v{a} {} v{b} {{ v{t} }} else {{ v{e} }}", op.text()),
            },
        };
        body.push_str(&decl(i, e));
    }
    for (j, &slot) in tape.outputs.iter().enumerate() {
        body.push_str(&format!("    o[{j}] = v{slot};\n"));
    }
    match lang {
        Lang::C => format!("static void {name}(const double *s, double *o)\n{{\n    (void)s;\n{body}}}\n"),
        Lang::Rust => format!("#[allow(clippy::all, unused_parens)]\nfn {name}(s: &[f64], o: &mut [f64]) {{\n    let _ = s;\n{body}}}\n"),
    }
}

/// Whether the per-variant loops can express the model: every cell input has at most one
/// driving model input, and the structure is present.
pub fn cells_supported(ss: &StateSpace) -> bool {
    // tunable params and delay lines are read by the kernels and the mass scales, which the
    // loops lack
    ss.params.is_empty()
        && ss.delays.is_empty()
        && !ss.structure.cells.is_empty()
        && ss
            .structure
            .cells
            .iter()
            .all(|c| c.inputs.iter().all(|d| d.len() <= 1))
}

/// How one cell reads a symbol: from the state, from an input, or 0 (with the table of
/// indices it needs).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum Read {
    X,
    U,
    Zero,
}

fn read_of(s: cellarray_kernel::Slot) -> (Read, usize) {
    match s {
        cellarray_kernel::Slot::X(j) => (Read::X, j),
        cellarray_kernel::Slot::U(j) => (Read::U, j),
        cellarray_kernel::Slot::Zero => (Read::Zero, 0),
    }
}

/// The derivative as per-variant loops: `(file-scope tables, statements)`.
///
/// Cells are grouped by variant and by how they read their ends and inputs (state, input or
/// nothing; free or prescribed ends). Each group is one loop whose body holds the variant's
/// constants inline and reads one packed row of indices per cell (`[[usize; K]; N]`, so a
/// row read needs no bounds check in Rust).
fn cells_derivatives(ss: &StateSpace, lang: Lang, prefix: &str) -> (String, String) {
    use cellarray_kernel::Slot;
    let st = &ss.structure;
    let p_up = prefix.to_uppercase();
    let ind = "    ";
    let mut tables = String::new();
    let mut code = String::new();
    let packed = |name: &str, rows: &[Vec<usize>]| -> String {
        let k = rows.first().map_or(1, |r| r.len()).max(1);
        let body = rows
            .iter()
            .map(|r| match lang {
                Lang::C => format!(
                    "{{ {} }}",
                    if r.is_empty() {
                        "0".into()
                    } else {
                        list(r, 64)
                    }
                ),
                Lang::Rust => format!(
                    "[{}]",
                    if r.is_empty() {
                        "0".into()
                    } else {
                        list(r, 64)
                    }
                ),
            })
            .collect::<Vec<_>>()
            .join(",\n    ");
        match lang {
            Lang::C => format!(
                "static const int {p_up}{name}[{}][{k}] = {{\n    {body}\n}};\n",
                rows.len().max(1)
            ),
            Lang::Rust => format!(
                "static {p_up}{name}: [[usize; {k}]; {}] = [\n    {body}\n];\n",
                rows.len()
            ),
        }
    };
    let floats = |name: &str, v: &[f64]| {
        static_array(
            lang,
            &format!("{p_up}{name}"),
            "double",
            "f64",
            v.len(),
            &list(v.iter().map(|x| num(*x)), 6),
        )
    };
    // free nodes: dp = v, dv starts at 0
    let free: Vec<Vec<usize>> = st
        .nodes
        .iter()
        .filter_map(|n| match (n.x, n.v, n.inv_mass) {
            (Slot::X(x), Slot::X(v), Some(_)) => Some(vec![x, v]),
            _ => None,
        })
        .collect();
    if !free.is_empty() {
        tables.push_str(&packed("FREE", &free));
        let n = free.len();
        code.push_str(&match lang {
            Lang::C => format!("{ind}{{\n{ind}    int k;\n{ind}    for (k = 0; k < {n}; k++) {{\n{ind}        dx[{p_up}FREE[k][0]] = x[{p_up}FREE[k][1]];\n{ind}        dx[{p_up}FREE[k][1]] = 0.0;\n{ind}    }}\n{ind}}}\n"),
            Lang::Rust => format!("{ind}for r in {p_up}FREE.iter() {{\n{ind}    dx[r[0]] = x[r[1]];\n{ind}    dx[r[1]] = 0.0;\n{ind}}}\n"),
        });
    }
    type Sig = (usize, [Read; 4], bool, bool, Vec<Read>);
    let mut groups: Vec<(Sig, Vec<usize>)> = Vec::new();
    for (ci, c) in st.cells.iter().enumerate() {
        let (l, r) = (&st.nodes[c.left], &st.nodes[c.right]);
        let reads = [
            read_of(l.x).0,
            read_of(r.x).0,
            read_of(l.v).0,
            read_of(r.v).0,
        ];
        let ins: Vec<Read> = c
            .inputs
            .iter()
            .map(|d| if d.is_empty() { Read::Zero } else { Read::U })
            .collect();
        let sig: Sig = (
            c.variant,
            reads,
            l.inv_mass.is_some(),
            r.inv_mass.is_some(),
            ins,
        );
        match groups.iter_mut().find(|g| g.0 == sig) {
            Some(g) => g.1.push(ci),
            None => groups.push((sig, vec![ci])),
        }
    }
    for (gi, ((vi, reads, lfree, rfree, ins), cells)) in groups.iter().enumerate() {
        let var = &st.variants[*vi];
        let n = cells.len();
        let g = format!("G{gi}_");
        let mut cols: Vec<Vec<usize>> = Vec::new(); // one per packed column
        let mut col = |values: Vec<usize>| {
            cols.push(values);
            format!("r[{}]", cols.len() - 1)
        };
        let mut float_tables = String::new();
        let mut body = String::new();
        let decl = |name: &str, e: String| match lang {
            Lang::C => format!("{ind}    const double {name} = {e};\n"),
            Lang::Rust => format!("{ind}    let {name}: f64 = {e};\n"),
        };
        let nsyms = 5 + var.states + var.inputs;
        // equations whose value goes somewhere: forces on free ends, every state's derivative
        let needed = |k: usize| k >= 2 || (k == 0 && *lfree) || (k == 1 && *rfree);
        if !(0..var.eqs.len()).any(needed) {
            continue; // a stateless cell between prescribed nodes moves nothing
        }
        let kernel_needed = var
            .kernel
            .as_ref()
            .is_some_and(|(_, w)| w.iter().any(|&k| needed(k)));
        let mut used = vec![kernel_needed; nsyms];
        for (k, eq) in var.eqs.iter().enumerate() {
            if needed(k) {
                for &(sym, _) in eq {
                    used[sym as usize] = true;
                }
            }
        }
        let slot_of = |ci: usize, k: usize| {
            let c = &st.cells[ci];
            let node = &st.nodes[if k.is_multiple_of(2) { c.left } else { c.right }];
            if k < 2 {
                node.x
            } else {
                node.v
            }
        };
        for k in 0..4 {
            if !used[k] {
                continue;
            }
            let e = match reads[k] {
                Read::Zero => "0.0".to_string(),
                src => {
                    let r = col(cells.iter().map(|&ci| read_of(slot_of(ci, k)).1).collect());
                    format!("{}[{r}]", if src == Read::X { "x" } else { "u" })
                }
            };
            body.push_str(&decl(&format!("s{k}"), e));
        }
        if used[4] {
            body.push_str(&decl("s4", "t".into()));
        }
        let mut state_cols = Vec::new();
        for q in 0..var.states {
            let r = col(cells.iter().map(|&ci| st.cells[ci].states[q]).collect());
            if used[5 + q] {
                body.push_str(&decl(&format!("s{}", 5 + q), format!("x[{r}]")));
            }
            state_cols.push(r);
        }
        for (i, rd) in ins.iter().enumerate() {
            let sym = 5 + var.states + i;
            if !used[sym] {
                continue;
            }
            let e = match rd {
                Read::U => {
                    let r = col(cells
                        .iter()
                        .map(|&ci| st.cells[ci].inputs[i][0].0)
                        .collect());
                    let gains: Vec<f64> = cells
                        .iter()
                        .map(|&ci| st.cells[ci].inputs[i][0].1)
                        .collect();
                    if gains.iter().all(|&v| v == gains[0]) {
                        if gains[0] == 1.0 {
                            format!("u[{r}]")
                        } else {
                            format!("{} * u[{r}]", num(gains[0]))
                        }
                    } else {
                        float_tables.push_str(&floats(&format!("{g}GAIN{i}"), &gains));
                        format!("{p_up}{g}GAIN{i}[c] * u[{r}]")
                    }
                }
                _ => "0.0".to_string(),
            };
            body.push_str(&decl(&format!("s{sym}"), e));
        }
        for (k, eq) in var.eqs.iter().enumerate() {
            if !needed(k) {
                continue;
            }
            let mut e = String::new();
            for &(sym, coef) in eq {
                let term = format!("{} * s{sym}", num(coef));
                e = if e.is_empty() {
                    term
                } else {
                    format!("{e} + {term}")
                };
            }
            if e.is_empty() {
                e = "0.0".into();
            }
            let adds = var.kernel.as_ref().is_some_and(|(_, w)| w.contains(&k));
            body.push_str(&match (lang, adds) {
                (Lang::C, _) => format!("{ind}    double e{k} = {e};\n"),
                (Lang::Rust, true) => format!("{ind}    let mut e{k}: f64 = {e};\n"),
                (Lang::Rust, false) => format!("{ind}    let e{k}: f64 = {e};\n"),
            });
        }
        if let Some((kernel, which)) = var.kernel.as_ref().filter(|_| kernel_needed) {
            let syms: Vec<String> = (0..nsyms).map(|k| format!("s{k}")).collect();
            let nout = which.len().max(1);
            body.push_str(&match lang {
                Lang::C => format!("{ind}    const double sv[{nsyms}] = {{ {} }};\n{ind}    double o[{nout}];\n{ind}    {prefix}kernel_{kernel}(sv, o);\n", syms.join(", ")),
                Lang::Rust => format!("{ind}    let sv: [f64; {nsyms}] = [{}];\n{ind}    let mut o = [0.0f64; {nout}];\n{ind}    {prefix}kernel_{kernel}(&sv, &mut o);\n", syms.join(", ")),
            });
            for (j, &k) in which.iter().enumerate() {
                if needed(k) {
                    body.push_str(&format!("{ind}    e{k} += o[{j}];\n"));
                }
            }
        }
        for (k, free_end) in [(0usize, *lfree), (1usize, *rfree)] {
            if !free_end {
                continue;
            }
            let side = if k == 0 { "L" } else { "R" };
            let (rows, invm): (Vec<usize>, Vec<f64>) = cells
                .iter()
                .map(|&ci| {
                    let c = &st.cells[ci];
                    let node = &st.nodes[if k == 0 { c.left } else { c.right }];
                    let v = match node.v {
                        Slot::X(j) => j,
                        _ => unreachable!("free nodes have velocity states"),
                    };
                    (v, node.inv_mass.unwrap_or(0.0))
                })
                .unzip();
            let r = col(rows);
            if invm.iter().all(|&m| m == invm[0]) {
                body.push_str(&format!("{ind}    dx[{r}] += e{k} * {};\n", num(invm[0])));
            } else {
                float_tables.push_str(&floats(&format!("{g}INVM{side}"), &invm));
                body.push_str(&format!(
                    "{ind}    dx[{r}] += e{k} * {p_up}{g}INVM{side}[c];\n"
                ));
            }
        }
        for (q, r) in state_cols.iter().enumerate() {
            body.push_str(&format!("{ind}    dx[{r}] = e{};\n", 2 + q));
        }
        // the packed index rows of this group
        let rows: Vec<Vec<usize>> = (0..n)
            .map(|c| cols.iter().map(|col| col[c]).collect())
            .collect();
        let table = packed(&format!("{g}IDX"), &rows) + &float_tables;
        match lang {
            Lang::C => {
                tables.push_str(&table);
                let body: String = body.lines().map(|l| format!("    {l}\n")).collect();
                code.push_str(&format!(
                    "{ind}{{\n{ind}    int c;\n{ind}    for (c = 0; c < {n}; c++) {{\n{ind}        const int *r = {p_up}{g}IDX[c];\n{body}{ind}    }}\n{ind}}}\n"
                ));
            }
            Lang::Rust => {
                let table: String = table.lines().map(|l| format!("{ind}{l}\n")).collect();
                code.push_str(&format!("{table}{ind}for c in 0..{n} {{\n{ind}    let r = &{p_up}{g}IDX[c];\n{body}{ind}}}\n"));
            }
        }
    }
    let code = match lang {
        Lang::C => code,
        Lang::Rust => {
            let free_table: String = if free.is_empty() {
                String::new()
            } else {
                packed("FREE", &free)
                    .lines()
                    .map(|l| format!("{ind}{l}\n"))
                    .collect()
            };
            format!("{free_table}{code}")
        }
    };
    let tables = match lang {
        Lang::C => tables,
        Lang::Rust => String::new(),
    };
    (tables, code)
}

/// Generate the numeric body. `prefix` namespaces C file-scope names (`thesis6_`).
pub fn body(ss: &StateSpace, lang: Lang, strategy: Strategy, prefix: &str) -> Body {
    let p_up = prefix.to_uppercase();
    let (strategy, out_strategy) = match strategy {
        Strategy::Cells if !cells_supported(ss) => (Strategy::Csr, Strategy::Csr),
        Strategy::Cells => (Strategy::Cells, Strategy::Csr),
        s => (s, s),
    };
    let use_cells = strategy == Strategy::Cells;
    let (t_a, mut deriv) = if use_cells {
        cells_derivatives(ss, lang, prefix)
    } else {
        let (t_a, mut deriv) = linear(lang, strategy, &ss.a, "A", "x", "dx", false, &p_up);
        let (t_b, d2) = linear(lang, strategy, &ss.b, "B", "u", "dx", true, &p_up);
        deriv.push_str(&d2);
        (t_a + &t_b, deriv)
    };
    let strategy = out_strategy;
    let (t_c, mut outs) = linear(lang, strategy, &ss.c, "C", "x", "y", false, &p_up);
    let (t_d, o2) = linear(lang, strategy, &ss.d, "D", "u", "y", true, &p_up);
    outs.push_str(&o2);
    let mut tables = t_a + &t_c + &t_d;
    let mut kernels = String::new();
    let nl = &ss.nonlinear;
    // delay lines' current values travel after the tunable params, in `p[np + l]`
    let np = ss.params.len();
    let has_p = np + ss.delays.len() > 0;
    let unused = match (lang, has_p) {
        (Lang::C, false) => "    (void)t;\n    (void)x;\n    (void)u;\n",
        (Lang::C, true) => "    (void)p;\n    (void)t;\n    (void)x;\n    (void)u;\n",
        (Lang::Rust, false) => "    let _ = (t, &x, &u);\n",
        (Lang::Rust, true) => "    let _ = (&p, t, &x, &u);\n",
    };
    // the kernels' extra argument and how they are called
    let (p_param_c, p_param_rs, p_arg) = if has_p {
        ("const double *p, ", "p: &[f64], ", "p, ")
    } else {
        ("", "", "")
    };
    // a model without states (or without outputs) writes nothing into dx (y)
    let (unused_d, unused_o) = match lang {
        Lang::C => ("    (void)dx;\n", "    (void)y;\n"),
        Lang::Rust => ("    let _ = &dx;\n", "    let _ = &y;\n"),
    };
    if !nl.is_empty() {
        for (k, tape) in nl.kernels.iter().enumerate() {
            kernels.push_str(&kernel_fn(lang, prefix, k, tape));
        }
        // instance tables
        let mut inst_kernel = Vec::new();
        let (mut sym_off, mut sym_kind, mut sym_idx) = (vec![0usize], Vec::new(), Vec::new());
        let (mut combo_off, mut combo_col, mut combo_gain) = (vec![0usize], Vec::new(), Vec::new());
        let (mut out_off, mut tgt_off) = (vec![0usize], vec![0usize]);
        let (mut tgt_kind, mut tgt_row, mut tgt_scale) = (Vec::new(), Vec::new(), Vec::new());
        for inst in &nl.instances {
            inst_kernel.push(inst.kernel);
            for s in &inst.syms {
                match s {
                    Source::State(j) => {
                        sym_kind.push(0);
                        sym_idx.push(*j);
                    }
                    Source::Inputs(cols) => {
                        sym_kind.push(1);
                        sym_idx.push(combo_off.len() - 1);
                        for &(c, g) in cols {
                            combo_col.push(c);
                            combo_gain.push(g);
                        }
                        combo_off.push(combo_col.len());
                    }
                    Source::Zero => {
                        sym_kind.push(2);
                        sym_idx.push(0);
                    }
                    Source::Time => {
                        sym_kind.push(3);
                        sym_idx.push(0);
                    }
                    Source::Param(i) => {
                        sym_kind.push(4);
                        sym_idx.push(*i);
                    }
                    Source::Delay(l) => {
                        sym_kind.push(4);
                        sym_idx.push(np + *l);
                    }
                }
            }
            sym_off.push(sym_kind.len());
            for targets in &inst.targets {
                for &(t, scale) in targets {
                    let (kind, row) = match t {
                        Target::Deriv(r) => (0, r),
                        Target::Output(r) => (1, r),
                        Target::Delay(l) => (2, l),
                    };
                    tgt_kind.push(kind);
                    tgt_row.push(row);
                    tgt_scale.push(scale);
                }
                tgt_off.push(tgt_kind.len());
            }
            out_off.push(tgt_off.len() - 1);
        }
        let ni = nl.instances.len();
        let max_syms = nl
            .instances
            .iter()
            .map(|i| i.syms.len())
            .max()
            .unwrap_or(1)
            .max(1);
        let max_out = nl
            .kernels
            .iter()
            .map(|t| t.outputs.len())
            .max()
            .unwrap_or(1)
            .max(1);
        let arr = |name: &str, ty_c: &str, ty_rs: &str, n: usize, body: String| {
            static_array(lang, &format!("{p_up}{name}"), ty_c, ty_rs, n, &body)
        };
        let inst_tables = arr("INST_KERNEL", "int", "usize", ni, list(&inst_kernel, 16))
            + &arr("SYM_OFF", "int", "usize", sym_off.len(), list(&sym_off, 16))
            + &arr(
                "SYM_KIND",
                "unsigned char",
                "u8",
                sym_kind.len(),
                list(&sym_kind, 24),
            )
            + &arr("SYM_IDX", "int", "usize", sym_idx.len(), list(&sym_idx, 16))
            + &arr(
                "COMBO_OFF",
                "int",
                "usize",
                combo_off.len(),
                list(&combo_off, 16),
            )
            + &arr(
                "COMBO_COL",
                "int",
                "usize",
                combo_col.len(),
                list(&combo_col, 16),
            )
            + &arr(
                "COMBO_GAIN",
                "double",
                "f64",
                combo_gain.len(),
                list(combo_gain.iter().map(|v| num(*v)), 6),
            )
            + &arr("OUT_OFF", "int", "usize", out_off.len(), list(&out_off, 16))
            + &arr("TGT_OFF", "int", "usize", tgt_off.len(), list(&tgt_off, 16))
            + &arr(
                "TGT_KIND",
                "unsigned char",
                "u8",
                tgt_kind.len(),
                list(&tgt_kind, 24),
            )
            + &arr("TGT_ROW", "int", "usize", tgt_row.len(), list(&tgt_row, 16))
            + &arr(
                "TGT_SCALE",
                "double",
                "f64",
                tgt_scale.len(),
                list(tgt_scale.iter().map(|v| num(*v)), 6),
            );
        let (p_case_c, p_case_rs) = if has_p {
            (
                format!("\n            case 4: v = p[{p_up}SYM_IDX[j]]; break;"),
                format!("\n                4 => p[{p_up}SYM_IDX[j]],"),
            )
        } else {
            (String::new(), String::new())
        };
        let dispatch_c: String = (0..nl.kernels.len())
            .map(|k| format!("        case {k}: {prefix}kernel_{k}(s, o); break;\n"))
            .collect();
        let dispatch_rs: String = (0..nl.kernels.len())
            .map(|k| format!("            {k} => {prefix}kernel_{k}(&s, &mut o),\n"))
            .collect();
        match lang {
            Lang::C => {
                tables.push_str(&inst_tables);
                kernels.push_str(&format!(
                    "/* Add the kernels' contributions: to dx (which = 0), to y (which = 1), or to the
   delay lines' inputs (which = 2). */
static void {prefix}kernels({p_param_c}double t, const double *x, const double *u, double *out, int which)
{{
    double s[{max_syms}], o[{max_out}];
    int i, j, c, k, g;
    for (i = 0; i < {ni}; i++) {{
        for (j = {p_up}SYM_OFF[i]; j < {p_up}SYM_OFF[i + 1]; j++) {{
            double v = 0.0;
            switch ({p_up}SYM_KIND[j]) {{
            case 0: v = x[{p_up}SYM_IDX[j]]; break;
            case 1:
                for (c = {p_up}COMBO_OFF[{p_up}SYM_IDX[j]]; c < {p_up}COMBO_OFF[{p_up}SYM_IDX[j] + 1]; c++) v += {p_up}COMBO_GAIN[c] * u[{p_up}COMBO_COL[c]];
                break;
            case 3: v = t; break;{p_case_c}
            default: break;
            }}
            s[j - {p_up}SYM_OFF[i]] = v;
        }}
        switch ({p_up}INST_KERNEL[i]) {{
{dispatch_c}        default: break;
        }}
        for (k = {p_up}OUT_OFF[i]; k < {p_up}OUT_OFF[i + 1]; k++) {{
            for (g = {p_up}TGT_OFF[k]; g < {p_up}TGT_OFF[k + 1]; g++) {{
                if ({p_up}TGT_KIND[g] == which) out[{p_up}TGT_ROW[g]] += {p_up}TGT_SCALE[g] * o[k - {p_up}OUT_OFF[i]];
            }}
        }}
    }}
}}
"
                ));
            }
            Lang::Rust => {
                let tables_rs: String = inst_tables.lines().map(|l| format!("    {l}\n")).collect();
                kernels.push_str(&format!(
                    "/// Add the kernels' contributions: to dx (`which` = 0), to y (`which` = 1), or to the
/// delay lines' inputs (`which` = 2).
#[allow(clippy::all)]
fn {prefix}kernels({p_param_rs}t: f64, x: &[f64], u: &[f64], out: &mut [f64], which: u8) {{
{tables_rs}    let mut s = [0.0f64; {max_syms}];
    let mut o = [0.0f64; {max_out}];
    for i in 0..{ni} {{
        for j in {p_up}SYM_OFF[i]..{p_up}SYM_OFF[i + 1] {{
            let v = match {p_up}SYM_KIND[j] {{
                0 => x[{p_up}SYM_IDX[j]],
                1 => {{
                    let mut v = 0.0;
                    for c in {p_up}COMBO_OFF[{p_up}SYM_IDX[j]]..{p_up}COMBO_OFF[{p_up}SYM_IDX[j] + 1] {{
                        v += {p_up}COMBO_GAIN[c] * u[{p_up}COMBO_COL[c]];
                    }}
                    v
                }}
                3 => t,{p_case_rs}
                _ => 0.0,
            }};
            s[j - {p_up}SYM_OFF[i]] = v;
        }}
        match {p_up}INST_KERNEL[i] {{
{dispatch_rs}            _ => {{}}
        }}
        for k in {p_up}OUT_OFF[i]..{p_up}OUT_OFF[i + 1] {{
            for g in {p_up}TGT_OFF[k]..{p_up}TGT_OFF[k + 1] {{
                if {p_up}TGT_KIND[g] == which {{
                    out[{p_up}TGT_ROW[g]] += {p_up}TGT_SCALE[g] * o[k - {p_up}OUT_OFF[i]];
                }}
            }}
        }}
    }}
}}
"
                ));
            }
        }
        let (cd, co) = (
            format!("    {prefix}kernels({p_arg}t, x, u, dx, 0);\n"),
            format!("    {prefix}kernels({p_arg}t, x, u, y, 1);\n"),
        );
        if !use_cells {
            // the per-variant loops evaluate each cell's kernel in place
            deriv.push_str(&cd);
        }
        outs.push_str(&co);
    }
    let ms = &ss.mass_scales;
    if !ms.is_empty() {
        // velocity rows of nodes with a tunable mass: the forces times 1/mass(p)
        kernels.push_str(&named_tape_fn(lang, &format!("{prefix}inv_mass"), &ms.tape));
        let n = ms.rows.len();
        let scales: String = ms
            .rows
            .iter()
            .enumerate()
            .map(|(k, r)| format!("    dx[{r}] *= im[{k}];\n"))
            .collect();
        deriv.push_str(&match lang {
            Lang::C => format!(
                "    {{\n        double im[{n}];\n        {prefix}inv_mass(p, im);\n    {}    }}\n",
                scales.replace("\n    dx", "\n        dx")
            ),
            Lang::Rust => format!(
                "    let mut im = [0.0f64; {n}];\n    {prefix}inv_mass(p, &mut im);\n{scales}"
            ),
        });
    }
    Body {
        tables,
        kernels,
        derivatives: format!("{unused}{unused_d}{deriv}"),
        outputs: format!("{unused}{unused_o}{outs}"),
    }
}
