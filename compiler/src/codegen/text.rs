//! Spellings C and Rust share: float literals, the line-wrapped lists of static tables, and
//! the arithmetic and indexing both languages write alike (`a * x[r[0]] + …`), so that each
//! writer holds only what differs.

use super::body::{CellStmt, CellValue, Coef, Dispatch, Group, MechPlan, SymKind, Vector, Which};

/// An exactly round-tripping float literal valid in C and Rust.
pub fn num(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// `items` separated by `, `, `per_line` to a line (continuation lines indented four
/// spaces); `0` when empty (a table of none holds one placeholder).
pub fn list<T: std::fmt::Display>(items: impl IntoIterator<Item = T>, per_line: usize) -> String {
    let v: Vec<String> = items.into_iter().map(|x| x.to_string()).collect();
    if v.is_empty() {
        return "0".into();
    }
    v.chunks(per_line)
        .map(|c| c.join(", "))
        .collect::<Vec<_>>()
        .join(",\n    ")
}

/// `lines` with `by` before each.
pub fn indent_lines(lines: &str, by: &str) -> String {
    lines.lines().map(|l| format!("{by}{l}\n")).collect()
}

/// The statements `out[i] = Σ coef · v[j]` (`+=` when `add`) of inline rows: a ±1
/// coefficient is left out, a row without terms is 0 (or nothing, when adding).
pub fn inline_rows(rows: &[Vec<(usize, f64)>], v: &str, out: &str, add: bool) -> String {
    let ind = "    ";
    let mut s = String::new();
    for (i, row) in rows.iter().enumerate() {
        let r: Vec<String> = row
            .iter()
            .map(|&(j, val)| match val {
                // ±1 exactly: multiplying by it changes nothing, so leave it out
                1.0 => format!("{v}[{j}]"),
                -1.0 => format!("-{v}[{j}]"),
                _ => format!("{} * {v}[{j}]", num(val)),
            })
            .collect();
        if add {
            if !r.is_empty() {
                let e = if r.len() == 1 {
                    r[0].clone()
                } else {
                    format!("({})", r.join(" + "))
                };
                s.push_str(&format!("{ind}{out}[{i}] += {e};\n"));
            }
        } else {
            let e = if r.is_empty() {
                "0.0".into()
            } else {
                r.join(" + ")
            };
            s.push_str(&format!("{ind}{out}[{i}] = {e};\n"));
        }
    }
    s
}

/// A tape's `Sum`: `c + k · v<t> + …`.
pub fn sum(c: f64, terms: &[(usize, f64)]) -> String {
    let mut e = num(c);
    for &(t, k) in terms {
        e = format!("{e} + {} * v{t}", num(k));
    }
    e
}

/// A tape's `Product`: `1.0 · v<t>^e · …`, each power spelled by `power`.
pub fn product(factors: &[(usize, f64)], power: impl Fn(&str, f64) -> String) -> String {
    let mut e = "1.0".to_string();
    for &(t, ex) in factors {
        e = format!("{e} * {}", power(&format!("v{t}"), ex));
    }
    e
}

/// The power `v^e` both languages write alike (exponent 1, 2, −1 or −2, as the runtime's
/// `powf` computes them), else `None`.
pub fn simple_power(v: &str, e: f64) -> Option<String> {
    if e == 1.0 {
        Some(v.to_string())
    } else if e == 2.0 {
        Some(format!("({v} * {v})"))
    } else if e == -1.0 {
        Some(format!("(1.0 / {v})"))
    } else if e == -2.0 {
        Some(format!("(1.0 / ({v} * {v}))"))
    } else {
        None
    }
}

/// The second argument of a tape's `Call` (a one-argument function has none: 0).
pub fn second_arg(b: usize) -> String {
    if b == usize::MAX {
        "0.0".into()
    } else {
        format!("v{b}")
    }
}

/// A per-cell factor of a loop: the constant, or the cell's entry of the table.
pub fn coef(c: &Coef, upper: &str) -> String {
    match c {
        Coef::Const(v) => num(*v),
        Coef::Table(name) => format!("{upper}{name}[c]"),
    }
}

/// The value of a local symbol in a per-variant loop of `g`.
pub fn cell_value(v: &CellValue, upper: &str, g: &Group) -> String {
    match v {
        CellValue::Zero => "0.0".into(),
        CellValue::Time => "t".into(),
        CellValue::Read(vec, col) => format!("{}[{}]", vec.name(), g.at(*col)),
        CellValue::Input { col, gain: None } => format!("u[{}]", g.at(*col)),
        CellValue::Input { col, gain: Some(c) } => {
            format!("{} * u[{}]", coef(c, upper), g.at(*col))
        }
    }
}

/// `Σ coef · s<sym>` of an equation of a per-variant loop (0 without terms).
pub fn affine(terms: &[(u32, f64)]) -> String {
    if terms.is_empty() {
        return "0.0".into();
    }
    terms
        .iter()
        .map(|&(sym, c)| format!("{} * s{sym}", num(c)))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// A statement of a per-variant loop both languages write alike (not a declaration), with
/// its indentation and newline.
/// In runs (see [`Group::runs`]) a force is added to the run's local `a<col>`.
pub fn cell_stmt(s: &CellStmt, upper: &str, ind: &str, g: &Group) -> Option<String> {
    Some(match s {
        CellStmt::AddOutput { eq, out } => format!("{ind}e{eq} += o[{out}];\n"),
        CellStmt::Force { col, eq, inv_mass } if g.runs.is_some() => {
            format!("{ind}a{col} += e{eq} * {};\n", coef(inv_mass, upper))
        }
        CellStmt::Force { col, eq, inv_mass } => {
            format!("{ind}dx[r[{col}]] += e{eq} * {};\n", coef(inv_mass, upper))
        }
        CellStmt::Rate { col, eq } => format!("{ind}dx[{}] = e{eq};\n", g.at(*col)),
        _ => return None,
    })
}

/// The call of the remainder dispatcher that adds to `out`; `mech` is the language's spelling
/// of the mechanism's arguments (`mv, fa, `), empty without one.
pub fn dispatch_call(prefix: &str, reads_p: bool, mech: &str, out: Vector, which: Which) -> String {
    let p = if reads_p { "p, " } else { "" };
    format!(
        "    {prefix}remainders({p}t, x, u, {mech}{}, {});\n",
        out.name(),
        which.code()
    )
}

/// The template data of the remainder dispatcher.
pub fn dispatch_data(
    d: &Dispatch,
    prefix: &str,
    upper: &str,
    reads_p: bool,
    mech: bool,
    tables: &str,
) -> serde_json::Value {
    serde_json::json!({
        "prefix": prefix,
        "P": upper,
        "reads_p": reads_p,
        "mech": mech,
        "aux": SymKind::Aux.code(),
        "aux_target": Which::Aux.code(),
        "tables": tables,
        "instances": d.instances,
        "max_syms": d.max_syms,
        "max_out": d.max_out,
        "remainders": (0..d.remainders).collect::<Vec<_>>(),
        "state": SymKind::State.code(),
        "inputs": SymKind::Inputs.code(),
        "time": SymKind::Time.code(),
        "p": SymKind::P.code(),
        "deriv": Which::Deriv.code(),
        "output": Which::Output.code(),
        "delay": Which::Delay.code(),
    })
}

/// The reads of a mechanism tape's symbols: state j as `x[j]`, param i (symbol nx + i) as
/// `p[i]`.
pub fn mech_sym(s: u32, nx: usize) -> String {
    let s = s as usize;
    if s < nx {
        format!("x[{s}]")
    } else {
        format!("p[{}]", s - nx)
    }
}

/// The generalized forces of the kinematic nodes' forces, `dx[row] += fa[node] * mv[e];`,
/// in the runtime's order.
pub fn mech_scatter(m: &MechPlan, ind: &str) -> String {
    m.scatter
        .iter()
        .map(|&(row, node, e)| format!("{ind}dx[{row}] += fa[{node}] * mv[{e}];\n"))
        .collect()
}

/// The outputs a mechanism adds after the remainders': geometric outputs, then moments.
pub fn mech_outputs(m: &MechPlan, ind: &str) -> String {
    let mut s: String = m
        .outputs
        .iter()
        .map(|&(row, k)| format!("{ind}y[{row}] += mv[{k}];\n"))
        .collect();
    for &(row, node, e) in &m.moments {
        s.push_str(&format!("{ind}y[{row}] += fa[{node}] * mv[{e}];\n"));
    }
    s
}
