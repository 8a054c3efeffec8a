//! The Rust target: one self-contained module that needs only the `cellarray` runtime and
//! implements its `Model` trait. The `cellarray!` macro emits exactly this text.

use cellarray_kernel::StateSpace;

use super::body::{body, num, Lang, Strategy};
use super::names::{mangle, mangle_all, string_literal};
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
    let kprefix = format!("__{}_", ty.to_lowercase());
    let b = body(ss, Lang::Rust, strategy, &kprefix);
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
    let (np, nd) = (ss.params.len(), ss.delays.len());
    let has_p = np + nd > 0;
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
        "np": ss.params.len(),
        "nd": nd,
        "npd": np + nd,
        "tau": ss.delays.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
        "kprefix": kprefix,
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
        "kernels": b.kernels,
    });
    let text = render(include_str!("../../../templates/rust/model.rs.hbs"), &data);
    if runtime == "::cellarray" {
        text
    } else {
        text.replace("::cellarray::", &format!("{runtime}::"))
    }
}
