//! The FMI 2.0 source FMU target: `modelDescription.xml` and one C source (the model of
//! the C target plus the `fmi2…` functions for Model Exchange and Co-Simulation), zipped.
//! Variables keep the model's names; the `ModelStructure` dependencies come from the
//! stamped sparsity (A/B, C/D and the remainders' reads).

use std::io::Write;

use cellarray_kernel::StateSpace;

use super::body::Strategy;
use super::names::xml_escape;
use super::{c, render, Options};

/// A deterministic GUID: a 128-bit FNV-1a hash of the model's stamped form.
fn guid(ss: &StateSpace, opts: &Options) -> String {
    let mut text = format!(
        "{}|{}|{}",
        ss.to_json(),
        opts.cs_step,
        env!("CARGO_PKG_VERSION")
    );
    if !ss.mechanism.is_empty() {
        // the matrices do not show the mechanism's equations
        text.push_str(&format!("|{:?}", ss.mechanism));
    }
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

fn real(start: Option<f64>, derivative: Option<usize>) -> String {
    let mut a = String::new();
    if let Some(s) = start {
        a.push_str(&format!(" start=\"{}\"", super::body::num(s)));
    }
    if let Some(d) = derivative {
        a.push_str(&format!(" derivative=\"{d}\""));
    }
    format!("<Real{a}/>")
}

/// `modelDescription.xml`.
pub fn model_description(ss: &StateSpace, opts: &Options) -> String {
    let v = model_variables(ss);
    let st = model_structure(ss);
    let data = serde_json::json!({
        "model": xml_escape(&ss.model),
        "version": env!("CARGO_PKG_VERSION"),
        "source": xml_escape(&opts.source),
        "guid": guid(ss, opts),
        "id": c::prefix(ss),
        "cs_step": super::body::num(opts.cs_step),
        "variables": v,
        "structure": st,
    });
    render(
        include_str!("../../templates/fmu/modelDescription.xml.hbs"),
        &data,
    )
}

/// The `ScalarVariable`s of `ModelVariables`: states, their derivatives, inputs, outputs,
/// then the tunable params.
fn model_variables(ss: &StateSpace) -> String {
    let (nx, nu, ny) = (ss.states.len(), ss.inputs.len(), ss.outputs.len());
    let mut v = String::new();
    let mut var = |name: &str, vr: usize, attrs: &str, real_el: String, desc: &str| {
        v.push_str(&format!(
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" {attrs}>\n      {real_el}\n    </ScalarVariable>\n",
            xml_escape(name),
            xml_escape(desc)
        ));
    };
    for (k, s) in ss.states.iter().enumerate() {
        var(
            s,
            k,
            "causality=\"local\" variability=\"continuous\" initial=\"exact\"",
            real(Some(ss.x0[k]), None),
            "state",
        );
    }
    for (k, s) in ss.states.iter().enumerate() {
        var(
            &format!("der({s})"),
            nx + k,
            "causality=\"local\" variability=\"continuous\" initial=\"calculated\"",
            real(None, Some(k + 1)),
            "state derivative",
        );
    }
    let first_control = nu - ss.n_controls;
    for (k, s) in ss.inputs.iter().enumerate() {
        let desc = if k < first_control {
            "prescribed position or velocity"
        } else {
            "control input"
        };
        var(
            s,
            2 * nx + k,
            "causality=\"input\" variability=\"continuous\"",
            real(Some(0.0), None),
            desc,
        );
    }
    for (k, s) in ss.outputs.iter().enumerate() {
        var(
            s,
            2 * nx + nu + k,
            "causality=\"output\" variability=\"continuous\" initial=\"calculated\"",
            real(None, None),
            "output",
        );
    }
    // tunable params last, so that adding one moves no other value reference
    for (k, (name, default)) in ss.params.iter().enumerate() {
        var(
            name,
            2 * nx + nu + ny + k,
            "causality=\"parameter\" variability=\"tunable\" initial=\"exact\"",
            real(Some(*default), None),
            "tunable param",
        );
    }
    v
}

/// The `ModelStructure`'s contents: the outputs' and derivatives' dependencies and the
/// initial unknowns.
fn model_structure(ss: &StateSpace) -> String {
    let (nx, nu, ny) = (ss.states.len(), ss.inputs.len(), ss.outputs.len());
    // 1-based indices in ModelVariables: states, derivatives, inputs, outputs
    let state_index = |j: usize| j + 1;
    let input_index = |j: usize| 2 * nx + j + 1;
    let unknown = |index: usize, deps: &(Vec<usize>, Vec<usize>)| {
        let list: Vec<String> = deps
            .0
            .iter()
            .map(|&j| state_index(j))
            .chain(deps.1.iter().map(|&j| input_index(j)))
            .map(|i| i.to_string())
            .collect();
        let kinds = vec!["dependent"; list.len()].join(" ");
        format!(
            "      <Unknown index=\"{index}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>\n",
            list.join(" ")
        )
    };
    let mut st = String::new();
    if ny > 0 {
        st.push_str("    <Outputs>\n");
        for (k, d) in ss.dependencies(true).iter().enumerate() {
            st.push_str(&unknown(2 * nx + nu + k + 1, d));
        }
        st.push_str("    </Outputs>\n");
    }
    if nx > 0 {
        st.push_str("    <Derivatives>\n");
        for (k, d) in ss.dependencies(false).iter().enumerate() {
            st.push_str(&unknown(nx + k + 1, d));
        }
        st.push_str("    </Derivatives>\n");
    }
    if nx + ny > 0 {
        st.push_str("    <InitialUnknowns>\n");
        for k in 0..nx {
            st.push_str(&format!("      <Unknown index=\"{}\"/>\n", nx + k + 1));
        }
        for k in 0..ny {
            st.push_str(&format!(
                "      <Unknown index=\"{}\"/>\n",
                2 * nx + nu + k + 1
            ));
        }
        st.push_str("    </InitialUnknowns>\n");
    }
    st
}

/// The FMU's one C source: the model followed by the FMI functions.
pub fn source(ss: &StateSpace, opts: &Options, strategy: Strategy) -> String {
    let d = c::data(ss, opts, strategy, None);
    let header = render(include_str!("../../templates/c/model.h.hbs"), &d);
    let model = render(include_str!("../../templates/c/model.c.hbs"), &d);
    let (nx, nu, ny) = (ss.states.len(), ss.inputs.len(), ss.outputs.len());
    let np = ss.params.len();
    // joint limits: each coordinate's first crossing is logged (fmi2Warning)
    let mech = &ss.mechanism;
    let limits: Vec<serde_json::Value> = mech
        .limits
        .iter()
        .map(|&(c, lo, hi)| {
            serde_json::json!({
                "x": mech.coords[c].0,
                "lo": super::body::num(lo),
                "hi": super::body::num(hi),
                "name": mech.names[c],
            })
        })
        .collect();
    let glue = render(
        include_str!("../../templates/fmu/fmi2.c.hbs"),
        &serde_json::json!({
            "model": ss.model,
            "version": env!("CARGO_PKG_VERSION"),
            "p": c::prefix(ss),
            "guid": guid(ss, opts),
            "nx": nx, "nu": nu, "ny": ny,
            "nx1": nx.max(1), "ny1": ny.max(1),
            "nx_m1": nx as i64 - 1,
            "d_last": 2 * nx as i64 - 1,
            "u_first": 2 * nx, "u_last": (2 * nx + nu) as i64 - 1,
            "y_first": 2 * nx + nu, "y_last": (2 * nx + nu + ny) as i64 - 1,
            "vr_end": 2 * nx + nu + ny + np,
            "np": np,
            "p_first": 2 * nx + nu + ny,
            "p_last": (2 * nx + nu + ny + np) as i64 - 1,
            "p_arg": if ss.has_params_or_delays() { "i->m.p, " } else { "" },
            "nd": ss.delays.len(),
            "nl": limits.len(),
            "limits": limits,
            "cs_step": super::body::num(opts.cs_step),
        }),
    );
    format!("{header}\n{model}\n{glue}")
}

/// The `.fmu` archive (deterministic: fixed order and timestamps).
pub fn emit(ss: &StateSpace, opts: &Options, strategy: Strategy) -> Vec<u8> {
    let id = c::prefix(ss);
    let files = [
        ("modelDescription.xml".to_string(), model_description(ss, opts)),
        (format!("sources/{id}.c"), source(ss, opts, strategy)),
        (
            "documentation/index.html".to_string(),
            format!(
                "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{m}</title></head><body>\n<h1>{m}</h1>\n<p>A cellular actuator array model generated by cellc {v} from {s}: {nx} states, {nu} inputs ({inputs}), {ny} outputs ({outputs}).</p>\n</body></html>\n",
                m = xml_escape(&ss.model),
                v = env!("CARGO_PKG_VERSION"),
                s = xml_escape(&opts.source),
                nx = ss.states.len(),
                nu = ss.inputs.len(),
                ny = ss.outputs.len(),
                inputs = xml_escape(&ss.inputs.join(", ")),
                outputs = xml_escape(&ss.outputs.join(", "))
            ),
        ),
    ];
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut buf);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        for (name, text) in &files {
            zip.start_file(name.as_str(), options)
                .expect("in-memory zip");
            zip.write_all(text.as_bytes()).expect("in-memory zip");
        }
        zip.finish().expect("in-memory zip");
    }
    buf.into_inner()
}
