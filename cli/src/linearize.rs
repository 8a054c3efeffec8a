//! `cellc linearize`: the A/B/C/D of a model's linearisation at an operating point (the
//! initial state, or one read from JSON), from the remainders' symbolic Jacobians.

use cellc::diagnostics::plural;
use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;

use crate::common::{compile_with_sources, print_state_space, stamp, Failure, Format, Outcome};

pub const HELP: &str = "Examples:
  cellc linearize examples/tour.cell --model Bridge
  cellc linearize examples/tour.cell --model Bridge --at op.json --input zR=0.01 --format text

The operating point is the model's initial state with all inputs 0, unless given:
  --at FILE.json   {\"x\": {\"<state>\": value, …}, \"u\": {\"<input>\": value, …}, \"t\": time}
                   (states and inputs not named keep their initial value / 0; a bare object
                   {\"<state>\": value, …} or an array of every state's value also work)
  --input NAME=V   an input's value at the operating point (repeatable; overrides --at)
Output: the JSON of `cellc matrices` for d(δx) = A δx + B δu, δy = C δx + D δu, plus
\"operating_point\": {\"t\", \"x\", \"u\", \"dx\", \"y\"} (dx = f at the point: not 0 unless it is an
equilibrium). A linear model linearises to its own matrices.";

#[derive(Args)]
pub struct LinearizeArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The array or system to linearise.
    #[arg(long)]
    pub model: String,
    /// The operating point (JSON); default: the initial state, inputs 0, t = 0.
    #[arg(long, value_name = "STATE.json")]
    pub at: Option<PathBuf>,
    /// An input's value at the operating point: NAME=VALUE (repeatable).
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub inputs: Vec<String>,
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
}

fn user(msg: String) -> Failure {
    eprintln!("error: {msg}");
    Failure::User
}

/// Assign `value` to the entry called `name` of `names`; `at` says where the name came from.
fn set_named(
    names: &[String],
    values: &mut [f64],
    name: &str,
    value: f64,
    what: &str,
    at: &str,
) -> Result<(), Failure> {
    match names.iter().position(|n| n == name) {
        Some(i) => {
            values[i] = value;
            Ok(())
        }
        None if names.is_empty() => Err(user(format!(
            "{at}: the model has no {what}s, so it has no {what} `{name}`"
        ))),
        None => Err(user(format!(
            "{at}: the model has no {what} `{name}`; its {what}s are: {}",
            names.join(", ")
        ))),
    }
}

fn number(v: &serde_json::Value, at: &str) -> Result<f64, Failure> {
    v.as_f64()
        .ok_or_else(|| user(format!("{at}: expected a number, found `{v}`")))
}

/// Read the operating point file into `t`, `x`, `u`.
fn read_point(
    path: &std::path::Path,
    ss: &cellc::stamp::StateSpace,
    t: &mut f64,
    x: &mut [f64],
    u: &mut [f64],
) -> Result<(), Failure> {
    let text = crate::common::read_text(path, "a posture file")?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        user(format!(
            "{}:{}:{}: not valid JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })?;
    let p = path.display();
    let states = |obj: &serde_json::Map<String, serde_json::Value>, x: &mut [f64]| {
        for (name, v) in obj {
            set_named(
                &ss.states,
                x,
                name,
                number(v, &format!("{p}: x.{name}"))?,
                "state",
                &p.to_string(),
            )?;
        }
        Ok::<(), Failure>(())
    };
    match &json {
        serde_json::Value::Array(vals) => {
            if vals.len() != x.len() {
                return Err(user(format!(
                    "{p}: an array operating point needs all {} states, found {} values",
                    x.len(),
                    vals.len()
                )));
            }
            for (i, v) in vals.iter().enumerate() {
                x[i] = number(v, &format!("{p}: [{i}]"))?;
            }
        }
        serde_json::Value::Object(obj) if obj.keys().any(|k| k == "x" || k == "u" || k == "t") => {
            for (key, v) in obj {
                match (key.as_str(), v) {
                    ("t", v) => *t = number(v, &format!("{p}: t"))?,
                    ("x", serde_json::Value::Object(o)) => states(o, x)?,
                    ("u", serde_json::Value::Object(o)) => {
                        for (name, v) in o {
                            let val = number(v, &format!("{p}: u.{name}"))?;
                            set_named(&ss.inputs, u, name, val, "input", &p.to_string())?;
                        }
                    }
                    ("x" | "u", _) => {
                        return Err(user(format!(
                            "{p}: `{key}` must be an object of names and values"
                        )))
                    }
                    _ => {
                        return Err(user(format!(
                            "{p}: unknown key `{key}`; expected `t`, `x` and `u`"
                        )))
                    }
                }
            }
        }
        serde_json::Value::Object(obj) => states(obj, x)?,
        _ => {
            return Err(user(format!(
                "{p}: expected an object {{\"x\": {{…}}, \"u\": {{…}}}} or an array of state values"
            )))
        }
    }
    Ok(())
}

pub fn run(args: LinearizeArgs) -> Outcome {
    let compiled = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &compiled, &args.model)?;
    let mut t = 0.0;
    let mut x = ss.x0.clone();
    let mut u = vec![0.0; ss.inputs.len()];
    if let Some(at) = &args.at {
        read_point(at, &ss, &mut t, &mut x, &mut u)?;
    }
    let mut seen: Vec<&str> = Vec::new();
    for spec in &args.inputs {
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| user(format!("--input `{spec}`: expected NAME=VALUE")))?;
        if seen.contains(&name.trim()) {
            return Err(user(format!(
                "--input `{spec}`: `{}` is set twice; give each input once",
                name.trim()
            )));
        }
        seen.push(name.trim());
        let value: f64 = match value.trim().parse() {
            Ok(v) if f64::is_finite(v) => v,
            _ => {
                return Err(user(format!(
                    "--input `{spec}`: `{}` is not a finite number",
                    value.trim()
                )))
            }
        };
        set_named(
            &ss.inputs,
            &mut u,
            name.trim(),
            value,
            "input",
            &format!("--input `{spec}`"),
        )?;
    }
    if !ss.delays.is_empty() {
        let n = ss.delays.len();
        eprintln!(
            "warning: {} has {n} delay line{} (`delay(…)`); the linearisation takes each delayed \
             value at its steady state (its input now, as if tau = 0): the delays' lag is not in \
             A, B, C, D",
            ss.model,
            plural(n)
        );
    }
    let cellc::stamp::Linearized { dx, y, model: lin } = ss
        .linearize_at(t, &x, &u)
        .map_err(|e| user(e.to_string()))?;
    let named = |names: &[String], v: &[f64]| {
        names
            .iter()
            .cloned()
            .zip(v.iter().copied())
            .collect::<BTreeMap<String, f64>>()
    };
    let mut json = lin.to_json();
    json["operating_point"] = serde_json::json!({
        "t": t,
        "x": named(&ss.states, &x),
        "u": named(&ss.inputs, &u),
        "dx": dx,
        "y": y,
    });
    print_state_space(&lin, json, args.format);
    Ok(())
}
