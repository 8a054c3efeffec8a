//! `cellc trim`: an equilibrium posture — the free inputs nearest a desired level, within
//! their bounds, that hold the named coordinates (or states) at rest — as text or JSON.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use crate::common::{compile_with_sources, stamp, Failure, Format, Outcome};
use cellarray::StateSpace;
use cellarray_studio::control::trim::TrimError;
use cellarray_studio::control::trim_request::{
    trim_request, unbalanced, Hold, RequestError, TrimRequest, TrimRequestError,
};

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

/// `LOW,HIGH` as two numbers; NaN where the text is not that (the request refuses it in
/// its turn, and [`request_error`] words why).
fn bounds(text: &str) -> (f64, f64) {
    let parts: Vec<&str> = text.split(',').collect();
    match parts[..] {
        [a, b] => (
            a.trim().parse().unwrap_or(f64::NAN),
            b.trim().parse().unwrap_or(f64::NAN),
        ),
        _ => (f64::NAN, f64::NAN),
    }
}

/// The request's error in the CLI's words (`args` gives the arguments as typed).
fn request_error(e: RequestError, args: &TrimArgs, req: &TrimRequest, ss: &StateSpace) -> Failure {
    let model = &ss.model;
    let mech = &ss.mechanism;
    let msg = match e {
        RequestError::HeldTwice { name } => format!("--hold: `{name}` is held twice"),
        RequestError::OutsideLimits { k, lo, hi } => {
            let h = &req.hold[k];
            let show = |x: f64| {
                if h.degrees {
                    format!("{:.1}°", x.to_degrees())
                } else {
                    format!("{x}")
                }
            };
            format!(
                "--hold `{}`: outside the limits of `{}`, [{}, {}]",
                h.name,
                h.name,
                show(lo),
                show(hi)
            )
        }
        RequestError::UnknownHold { k } => {
            let h = &req.hold[k];
            let coords = if mech.names.is_empty() {
                String::new()
            } else {
                format!("coordinates {}; ", mech.names.join(", "))
            };
            format!(
                "--hold `{}={}`: {model} has no coordinate or state `{}` ({coords}states {})",
                h.name,
                h.value,
                h.name,
                ss.states.join(", ")
            )
        }
        RequestError::NothingHeld => {
            "nothing to hold: give the posture with --hold NAME=VALUE".to_string()
        }
        RequestError::BadBounds => format!(
            "--bounds `{}`: expected LOW,HIGH{}",
            args.bounds,
            if args.bounds.split(',').count() == 2 {
                " with finite LOW <= HIGH"
            } else {
                ", e.g. 0,1"
            }
        ),
        RequestError::NoMatch { k } => format!(
            "--free `{}`: matches no input of {model} (its inputs: {})",
            req.free[k],
            ss.inputs.join(", ")
        ),
        RequestError::NoFree => {
            "no free inputs: name the inputs the solve may choose with --free".to_string()
        }
        RequestError::BadUDes => {
            "--u-des must be a finite number near the bounds (its squared distance to them must be finite)"
                .to_string()
        }
        RequestError::UnknownInput { k } => format!(
            "--input `{}`: {model} has no input `{}` (its inputs: {})",
            args.input[k],
            req.inputs[k].0,
            ss.inputs.join(", ")
        ),
        RequestError::AlsoFree { k } => format!(
            "--input `{}`: `{}` is also --free; give it one role",
            args.input[k], req.inputs[k].0
        ),
        RequestError::UnknownParam { k } => {
            let names: Vec<&str> = ss.params.iter().map(|p| p.0.as_str()).collect();
            format!(
                "--param `{}`: {model} has no tunable param `{}` (its params: {})",
                args.param[k],
                req.params[k].0,
                names.join(", ")
            )
        }
    };
    user(msg)
}

pub fn run(args: TrimArgs) -> Outcome {
    let c = compile_with_sources(&args.file, Some(&args.model))?;
    let ss = stamp(&args.file, &c, &args.model)?;
    let mut hold = Vec::new();
    for (name, value) in crate::moment_arms::postures("--hold", &args.hold, 1.0)? {
        // limits are shown in degrees where the posture was given in degrees
        let degrees = args.hold.iter().flat_map(|w| w.split(',')).any(|a| {
            a.trim_start().starts_with(&format!("{name}=")) && a.trim_end().ends_with("deg")
        });
        hold.push(Hold {
            name,
            value,
            degrees,
        });
    }
    let inputs = args
        .input
        .iter()
        .map(|a| assignment(a, "--input"))
        .collect::<Result<Vec<_>, _>>()?;
    let params = args
        .param
        .iter()
        .map(|a| assignment(a, "--param"))
        .collect::<Result<Vec<_>, _>>()?;
    let req = TrimRequest {
        hold,
        free: args
            .free
            .iter()
            .flat_map(|f| f.split(','))
            .map(|p| p.trim().to_string())
            .collect(),
        bounds: bounds(&args.bounds),
        u_des: args.u_des,
        inputs,
        params,
    };
    let done = match trim_request(&ss, &req) {
        Ok(t) => t,
        Err(TrimRequestError::Request(e)) => return Err(request_error(e, &args, &req, &ss)),
        Err(TrimRequestError::Solve(TrimError::Infeasible { state, residual, u })) => {
            let (lo, hi) = req.bounds;
            eprintln!(
                "error: no inputs in [{lo}, {hi}] hold {} at rest: {} (it stays {residual:.3e})",
                ss.model,
                unbalanced(&ss, state)
            );
            let best: Vec<String> = req
                .problem(&ss)
                .map(|p| p.free)
                .unwrap_or_default()
                .iter()
                .map(|&(i, _, _)| format!("{} = {:.4}", ss.inputs[i], u[i]))
                .collect();
            eprintln!("  = note: the nearest point found: {}", best.join(", "));
            eprintln!("  = help: a posture nearer the middle of the range, or wider --bounds");
            return Err(Failure::User);
        }
        Err(TrimRequestError::Solve(TrimError::NotFinite { state })) => {
            return Err(user(format!(
                "the derivative of `{}` is not finite at the posture or along the solve",
                ss.states[state]
            )))
        }
    };
    let (problem, t) = (&done.problem, &done.trim);
    let mut out = String::new();
    match args.format {
        Format::Json => {
            out.push_str(&serde_json::to_string_pretty(&done.to_json(&ss)).unwrap_or_default());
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
    let _ = std::io::Write::write_all(&mut crate::stdio::stdout(), out.as_bytes());
    Ok(())
}
