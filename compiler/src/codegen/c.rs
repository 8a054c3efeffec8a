//! The C99 target: a header and a source, re-entrant, no globals, no allocation.

use cellarray_kernel::StateSpace;

use super::body::{body, num, Lang, Strategy};
use super::names::{mangle, string_literal};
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
    let b = body(ss, Lang::C, strategy, &format!("{p}_"));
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
        "npd": ss.params.len() + ss.delays.len(),
        "tau": ss.delays.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", "),
        "param_names": names(&ss.params.iter().map(|p| p.0.clone()).collect::<Vec<_>>()),
        "param_defaults": ss.params.iter().map(|p| num(p.1)).collect::<Vec<_>>().join(", "),
        "p_decl": if ss.params.len() + ss.delays.len() == 0 { "" } else { "const double *p, " },
        "p_arg": if ss.params.len() + ss.delays.len() == 0 { "" } else { "m->p, " },
        "x0": if ss.x0.is_empty() { "0.0".to_string() } else { ss.x0.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ") },
        "tables": b.tables,
        "kernels": b.kernels,
        "derivatives": b.derivatives.trim_end(),
        "outputs": b.outputs.trim_end(),
    })
}

/// `(file name, contents)` of the header and the source.
pub fn emit(ss: &StateSpace, opts: &Options, strategy: Strategy) -> Vec<(String, String)> {
    let p = prefix(ss);
    let h = format!("{p}.h");
    let d = data(ss, opts, strategy, Some(&h));
    vec![
        (
            h,
            render(include_str!("../../../templates/c/model.h.hbs"), &d),
        ),
        (
            format!("{p}.c"),
            render(include_str!("../../../templates/c/model.c.hbs"), &d),
        ),
    ]
}
