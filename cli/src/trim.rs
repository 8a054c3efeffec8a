//! `cellc trim`: an equilibrium posture — the free inputs nearest a desired level, within
//! their bounds, that hold the named coordinates (or states) at rest — as text or JSON.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use crate::common::{compile_with_sources, stamp, Failure, Format, Outcome};
use cellarray_studio::trim::{trim, TrimError, TrimProblem};

pub const HELP: &str = "Examples:
  cellc trim examples/arm26.cell --model Arm26 --hold psi=76.4deg --hold phi=61.1deg \\
      --free '*.u' --u-des 0.1
  cellc trim examples/arm26.cell --model Arm26 --hold psi=40.8deg --hold phi=69.2deg \\
      --free '*.u' --u-des 0.1 --format json > ep.json

--hold NAME=VALUE (several joined by commas) holds a coordinate of the mechanism at VALUE (a number, or degrees with
`deg`) and its rate at 0; any state may be held by its name (`tip.x=0.01`). Every other state
is an unknown, and every state derivative must vanish. --free names the inputs the solve
chooses (names, comma lists, or `*.u`-style patterns: `*` matches any prefix), each within
--bounds (default 0,1); the other inputs keep --input values (default 0). Among the rest
points it returns the one nearest --u-des: min Σ (u_i − u_des)² over the free inputs. The
delayed values of `delay(…)` are taken at rest (the delay line's input now). Output: every
input and state (a muscle's CE length at rest is its λ for an equilibrium-point controller),
the largest remaining derivative and the objective. Exit 1 when no inputs in the bounds hold
the posture, naming the coordinate whose moment cannot be balanced.";

#[derive(Args)]
pub struct TrimArgs {
    /// The `.cell` file.
    pub file: PathBuf,
    /// The model.
    #[arg(long)]
    pub model: String,
    /// Hold a coordinate (its rate at 0) or a state: NAME=VALUE[deg] (repeatable).
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub hold: Vec<String>,
    /// The inputs the solve chooses: names, comma lists or `*.u` patterns (repeatable).
    #[arg(long, value_name = "INPUTS")]
    pub free: Vec<String>,
    /// Bounds of the free inputs: LOW,HIGH.
    #[arg(long, default_value = "0,1", allow_hyphen_values = true)]
    pub bounds: String,
    /// The desired level of the free inputs.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub u_des: f64,
    /// A fixed input: NAME=VALUE (repeatable; inputs not named are 0).
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub input: Vec<String>,
    /// A tunable param: NAME=VALUE (repeatable).
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub param: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn user(msg: String) -> Failure {
    eprintln!("error: {msg}");
    Failure::User
}

/// `NAME=VALUE` with VALUE a finite number.
fn assignment(s: &str, what: &str) -> Result<(String, f64), Failure> {
    let Some((name, v)) = s.split_once('=') else {
        return Err(user(format!("{what} `{s}`: expected NAME=VALUE")));
    };
    match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok((name.trim().to_string(), x)),
        _ => Err(user(format!(
            "{what} `{s}`: `{}` is not a finite number",
            v.trim()
        ))),
    }
}

fn matches(pattern: &str, name: &str) -> bool {
    match pattern.strip_prefix('*') {
        Some(suffix) => name.ends_with(suffix),
        None => pattern == name,
    }
}

pub fn run(args: TrimArgs) -> Outcome {
    let c = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &c, &args.model)?;
    let mech = &ss.mechanism;
    // held states
    let mut held: Vec<(usize, f64)> = Vec::new();
    let mut hold = |s: usize, v: f64, what: &str| {
        if held.iter().any(|h| h.0 == s) {
            return Err(user(format!("--hold: `{what}` is held twice")));
        }
        held.push((s, v));
        Ok(())
    };
    for (name, v) in crate::moment_arms::postures("--hold", &args.hold, 1.0)? {
        let h = format!("{name}={v}");
        // limits are shown in degrees where the posture was given in degrees
        let deg = args.hold.iter().flat_map(|w| w.split(',')).any(|a| {
            a.trim_start().starts_with(&format!("{name}=")) && a.trim_end().ends_with("deg")
        });
        if let Some(k) = mech.names.iter().position(|n| *n == name) {
            if let Some(&(_, lo, hi)) = mech.limits.iter().find(|l| l.0 == k) {
                if v < lo || v > hi {
                    let show = |x: f64| {
                        if deg {
                            format!("{:.1}°", x.to_degrees())
                        } else {
                            format!("{x}")
                        }
                    };
                    return Err(user(format!(
                        "--hold `{name}`: outside the limits of `{name}`, [{}, {}]",
                        show(lo),
                        show(hi)
                    )));
                }
            }
            let (q, rate) = mech.coords[k];
            hold(q, v, &name)?;
            hold(rate, 0.0, &format!("{name}.rate"))?;
        } else if let Some(s) = ss.states.iter().position(|n| *n == name) {
            hold(s, v, &name)?;
        } else {
            let coords = if mech.names.is_empty() {
                String::new()
            } else {
                format!("coordinates {}; ", mech.names.join(", "))
            };
            return Err(user(format!(
                "--hold `{h}`: {} has no coordinate or state `{name}` ({coords}states {})",
                ss.model,
                ss.states.join(", ")
            )));
        }
    }
    if held.is_empty() {
        return Err(user(
            "nothing to hold: give the posture with --hold NAME=VALUE".to_string(),
        ));
    }
    // bounds and free inputs
    let parts: Vec<&str> = args.bounds.split(',').collect();
    let (lo, hi) = match parts[..] {
        [a, b] => match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
            (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() && a <= b => (a, b),
            _ => {
                return Err(user(format!(
                    "--bounds `{}`: expected LOW,HIGH with finite LOW <= HIGH",
                    args.bounds
                )))
            }
        },
        _ => {
            return Err(user(format!(
                "--bounds `{}`: expected LOW,HIGH, e.g. 0,1",
                args.bounds
            )))
        }
    };
    let mut free: Vec<(usize, f64, f64)> = Vec::new();
    for pat in args.free.iter().flat_map(|f| f.split(',')) {
        let pat = pat.trim();
        let hits: Vec<usize> = (0..ss.inputs.len())
            .filter(|&i| matches(pat, &ss.inputs[i]))
            .collect();
        if hits.is_empty() {
            return Err(user(format!(
                "--free `{pat}`: matches no input of {} (its inputs: {})",
                ss.model,
                ss.inputs.join(", ")
            )));
        }
        for i in hits {
            if !free.iter().any(|f| f.0 == i) {
                free.push((i, lo, hi));
            }
        }
    }
    if free.is_empty() {
        return Err(user(
            "no free inputs: name the inputs the solve may choose with --free".to_string(),
        ));
    }
    if !args.u_des.is_finite() {
        return Err(user("--u-des must be a finite number".to_string()));
    }
    let mut u = vec![0.0; ss.inputs.len()];
    for a in &args.input {
        let (name, v) = assignment(a, "--input")?;
        let Some(i) = ss.inputs.iter().position(|n| *n == name) else {
            return Err(user(format!(
                "--input `{a}`: {} has no input `{name}` (its inputs: {})",
                ss.model,
                ss.inputs.join(", ")
            )));
        };
        if free.iter().any(|f| f.0 == i) {
            return Err(user(format!(
                "--input `{a}`: `{name}` is also --free; give it one role"
            )));
        }
        u[i] = v;
    }
    let mut params = ss.param_defaults();
    for a in &args.param {
        let (name, v) = assignment(a, "--param")?;
        let Some(i) = ss.params.iter().position(|p| p.0 == name) else {
            let names: Vec<&str> = ss.params.iter().map(|p| p.0.as_str()).collect();
            return Err(user(format!(
                "--param `{a}`: {} has no tunable param `{name}` (its params: {})",
                ss.model,
                names.join(", ")
            )));
        };
        params[i] = v;
    }
    let problem = TrimProblem {
        held,
        free,
        u,
        u_des: args.u_des,
        params,
    };
    let t = match trim(&ss, &problem) {
        Ok(t) => t,
        Err(TrimError::Infeasible { state, residual, u }) => {
            let what = match mech.coords.iter().position(|c| c.1 == state) {
                Some(k) => format!(
                    "the generalized force about `{}` cannot be balanced",
                    mech.names[k]
                ),
                None => format!(
                    "the derivative of `{}` cannot be made zero",
                    ss.states[state]
                ),
            };
            eprintln!(
                "error: no inputs in [{lo}, {hi}] hold {} at rest: {what} (it stays {residual:.3e})",
                ss.model
            );
            let best: Vec<String> = problem
                .free
                .iter()
                .map(|&(i, _, _)| format!("{} = {:.4}", ss.inputs[i], u[i]))
                .collect();
            eprintln!("  = note: the nearest point found: {}", best.join(", "));
            eprintln!("  = help: a posture nearer the middle of the range, or wider --bounds");
            return Err(Failure::User);
        }
        Err(TrimError::NotFinite { state }) => {
            return Err(user(format!(
                "the derivative of `{}` is not finite at the posture or along the solve",
                ss.states[state]
            )))
        }
    };
    let mut out = String::new();
    match args.format {
        Format::Json => {
            let obj = |names: &[String], v: &[f64]| {
                serde_json::Value::Object(
                    names
                        .iter()
                        .zip(v)
                        .map(|(n, x)| (n.clone(), serde_json::json!(x)))
                        .collect(),
                )
            };
            let free: Vec<&String> = problem.free.iter().map(|f| &ss.inputs[f.0]).collect();
            let at: Vec<&String> = t.at_bounds.iter().map(|&k| free[k]).collect();
            let j = serde_json::json!({
                "model": ss.model,
                "inputs": obj(&ss.inputs, &t.u),
                "states": obj(&ss.states, &t.x),
                "free": free,
                "at_bounds": at,
                "u_des": args.u_des,
                "objective": t.objective,
                "residual": t.residual,
                "residual_state": ss.states[t.residual_state],
                "iterations": t.iterations,
            });
            out.push_str(&serde_json::to_string_pretty(&j).unwrap_or_default());
            out.push('\n');
        }
        Format::Text => {
            let _ = writeln!(
                out,
                "{}: at rest, largest derivative {:.2e} (`{}`), Σ (u − {})² = {:.6}, {} iterations",
                ss.model,
                t.residual,
                ss.states[t.residual_state],
                args.u_des,
                t.objective,
                t.iterations
            );
            let _ = writeln!(out, "inputs:");
            for (i, n) in ss.inputs.iter().enumerate() {
                let role = match problem.free.iter().position(|f| f.0 == i) {
                    Some(k) if t.at_bounds.contains(&k) => "  (free, at its bound)",
                    Some(_) => "  (free)",
                    None => "",
                };
                let _ = writeln!(out, "  {n} = {}{role}", t.u[i]);
            }
            let _ = writeln!(out, "states:");
            for (s, n) in ss.states.iter().enumerate() {
                let _ = writeln!(out, "  {n} = {}", t.x[s]);
            }
        }
    }
    // a closed pipe (`| head`) is not an error
    let _ = std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes());
    Ok(())
}
