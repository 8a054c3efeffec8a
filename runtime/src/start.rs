//! Where a run starts and whether it stays within its joint limits — the one implementation
//! every front end (`cellc simulate`, the Python package, the studio) calls:
//!
//! - [`start_state`]: named values (a state's name, or a coordinate's name for its position
//!   state) resolved into a state vector over the model's initial state, every name checked
//!   (with a suggestion when one is near), every value finite, every coordinate given within
//!   its limits;
//! - [`Posture`]: the JSON form of a state and inputs that `cellc trim --format json` writes
//!   and `cellc simulate --final-state` writes back, so that runs chain;
//! - [`LimitWatch`]: fed every sample of a run, it keeps the first time each coordinate was
//!   outside its limits, for the front end to report its own way.

use std::fmt;

use cellarray_kernel::Mechanism;

/// A value for one state, as a front end read it.
#[derive(Clone, Debug, PartialEq)]
pub struct StateValue {
    /// A state's name (`psi.rate`, `MEF.lCE`, `w[3]`) or a coordinate's (`psi`, meaning its
    /// position state `psi.q`).
    pub name: String,
    pub value: f64,
    /// The value was given in degrees (`76.4deg`): messages show limits in degrees too.
    pub degrees: bool,
}

impl StateValue {
    pub fn new(name: impl Into<String>, value: f64) -> StateValue {
        StateValue {
            name: name.into(),
            value,
            degrees: false,
        }
    }
}

/// What is wrong with a start value.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// No state or coordinate has this name; `suggestion` is a near one.
    Unknown {
        name: String,
        suggestion: Option<String>,
        /// The model's coordinates and states, for the message.
        known: String,
    },
    /// NaN or infinite.
    NotFinite { name: String, value: f64 },
    /// A coordinate's position outside its joint limits.
    OutsideLimits {
        coordinate: String,
        value: f64,
        low: f64,
        high: f64,
        degrees: bool,
    },
    /// One state given twice in one source (`psi` and `psi.q` count as the same).
    Twice { name: String, first: String },
}

/// A start value that cannot be used: where it came from (`--state`, a file, `x0`) and why.
#[derive(Clone, Debug, PartialEq)]
pub struct StartError {
    pub origin: String,
    pub model: String,
    pub problem: Problem,
}

impl StartError {
    /// The name the error is about (a state, a coordinate).
    pub fn name(&self) -> &str {
        match &self.problem {
            Problem::Unknown { name, .. }
            | Problem::NotFinite { name, .. }
            | Problem::Twice { name, .. } => name,
            Problem::OutsideLimits { coordinate, .. } => coordinate,
        }
    }
    /// Whether the name is unknown (Python raises `KeyError` for it, `ValueError` otherwise).
    pub fn is_unknown(&self) -> bool {
        matches!(self.problem, Problem::Unknown { .. })
    }
}

fn angle(v: f64, degrees: bool) -> String {
    if degrees {
        format!("{:.1}°", v.to_degrees())
    } else {
        format!("{v}")
    }
}

impl fmt::Display for StartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.origin;
        match &self.problem {
            Problem::Unknown {
                name,
                suggestion,
                known,
            } => {
                write!(f, "{o}: {} has no state or coordinate `{name}`", self.model)?;
                if let Some(s) = suggestion {
                    write!(f, "; did you mean `{s}`?")?;
                }
                write!(f, " ({known})")
            }
            Problem::NotFinite { name, value } => {
                write!(f, "{o}: `{name}` = {value} is not a finite number")
            }
            Problem::OutsideLimits {
                coordinate,
                value,
                low,
                high,
                degrees,
            } => write!(
                f,
                "{o}: `{coordinate}` = {} is outside the limits of `{coordinate}`, [{}, {}]",
                angle(*value, *degrees),
                angle(*low, *degrees),
                angle(*high, *degrees)
            ),
            Problem::Twice { name, first } if name == first => {
                write!(f, "{o}: `{name}` is given twice")
            }
            Problem::Twice { name, first } => {
                write!(
                    f,
                    "{o}: `{first}` and `{name}` set the same state; give it once"
                )
            }
        }
    }
}

impl std::error::Error for StartError {}

use cellarray_kernel::suggest;

/// `a, b, c` of at most 24 names, then how many there are.
fn listing(names: &[String]) -> String {
    const SHOWN: usize = 24;
    let mut s = names
        .iter()
        .take(SHOWN)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(", … ({} in all)", names.len()));
    }
    s
}

/// The state a name sets: a state's own name first, else a coordinate's position state.
fn lookup(states: &[String], mech: &Mechanism, name: &str) -> Option<usize> {
    states.iter().position(|s| s == name).or_else(|| {
        mech.names
            .iter()
            .position(|c| c == name)
            .map(|k| mech.coords[k].0)
    })
}

/// The initial state of a run of model `model` (states `states`, initial values `x0`,
/// mechanism `mech`) with the values of `sources` set over it, in order (a later source
/// overrides an earlier one; within one source a state may be set once). Each source is
/// `(origin, values)`, the origin naming it in errors (`--state`, `ep.json`, `x0`). Every
/// name must be a state or a coordinate, every value finite, and every coordinate whose
/// position is given must lie within its limits in the result. States not given keep their
/// value in `x0`.
pub fn start_state(
    model: &str,
    states: &[String],
    x0: &[f64],
    mech: &Mechanism,
    sources: &[(&str, &[StateValue])],
) -> Result<Vec<f64>, StartError> {
    let mut x = x0.to_vec();
    // (state, value given in degrees, origin) of every value set
    let mut given: Vec<(usize, bool, &str)> = Vec::new();
    let error = |origin: &str, problem: Problem| StartError {
        origin: origin.to_string(),
        model: model.to_string(),
        problem,
    };
    for &(origin, values) in sources {
        let mut here: Vec<(usize, &str)> = Vec::new();
        for v in values {
            let Some(s) = lookup(states, mech, &v.name) else {
                let candidates = mech.names.iter().chain(states).map(String::as_str);
                let known = match mech.names.is_empty() {
                    true => format!("its states: {}", listing(states)),
                    false => format!(
                        "its coordinates: {}; its states: {}",
                        mech.names.join(", "),
                        listing(states)
                    ),
                };
                return Err(error(
                    origin,
                    Problem::Unknown {
                        name: v.name.clone(),
                        suggestion: suggest(&v.name, candidates).map(str::to_string),
                        known,
                    },
                ));
            };
            if !v.value.is_finite() {
                return Err(error(
                    origin,
                    Problem::NotFinite {
                        name: v.name.clone(),
                        value: v.value,
                    },
                ));
            }
            if let Some(&(_, first)) = here.iter().find(|h| h.0 == s) {
                return Err(error(
                    origin,
                    Problem::Twice {
                        name: v.name.clone(),
                        first: first.to_string(),
                    },
                ));
            }
            here.push((s, &v.name));
            x[s] = v.value;
            given.retain(|g| g.0 != s);
            given.push((s, v.degrees, origin));
        }
    }
    for &(c, lo, hi) in &mech.limits {
        let q = mech.coords[c].0;
        if let Some(&(_, degrees, origin)) = given.iter().find(|g| g.0 == q) {
            if !(lo..=hi).contains(&x[q]) {
                return Err(error(
                    origin,
                    Problem::OutsideLimits {
                        coordinate: mech.names[c].clone(),
                        value: x[q],
                        low: lo,
                        high: hi,
                        degrees,
                    },
                ));
            }
        }
    }
    Ok(x)
}

/// A state and inputs by name: what `cellc trim --format json` writes (`{"model", "inputs",
/// "states", …}`, other keys ignored) and `cellc simulate --final-state` writes (`{"model",
/// "t", "inputs", "states"}`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Posture {
    pub model: Option<String>,
    /// The time it was taken at (a final state's), if the file says.
    pub t: Option<f64>,
    pub states: Vec<StateValue>,
    pub inputs: Vec<(String, f64)>,
}

impl Posture {
    /// Read the JSON text of a posture. A `null` value (what a NaN is written as) reads as
    /// NaN, for [`start_state`] to refuse by name. Errors are worded without the file's
    /// name, which the caller puts before them.
    pub fn parse(text: &str) -> Result<Posture, String> {
        let json: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| format!("{}:{}: not valid JSON: {e}", e.line(), e.column()))?;
        let serde_json::Value::Object(obj) = json else {
            return Err(
                "expected an object with \"states\" (and \"inputs\"), as `cellc trim --format \
                 json` writes it"
                    .to_string(),
            );
        };
        let values = |key: &str| -> Result<Vec<(String, f64)>, String> {
            match obj.get(key) {
                None => Ok(Vec::new()),
                Some(serde_json::Value::Object(o)) => {
                    o.iter()
                        .map(|(n, v)| match v {
                            serde_json::Value::Null => Ok((n.clone(), f64::NAN)),
                            v => v.as_f64().map(|x| (n.clone(), x)).ok_or_else(|| {
                                format!("{key}.{n}: expected a number, found `{v}`")
                            }),
                        })
                        .collect()
                }
                Some(v) => Err(format!(
                    "\"{key}\" must be an object of names and numbers, not `{v}`"
                )),
            }
        };
        if !obj.contains_key("states") {
            return Err(
                "no \"states\": expected an object with \"states\" (and \"inputs\"), as `cellc \
                 trim --format json` writes it"
                    .to_string(),
            );
        }
        let model = match obj.get("model") {
            None => None,
            Some(serde_json::Value::String(s)) => Some(s.clone()),
            Some(v) => return Err(format!("\"model\" must be a name, not `{v}`")),
        };
        let t = match obj.get("t") {
            None => None,
            Some(v) => Some(
                v.as_f64()
                    .ok_or_else(|| format!("\"t\" must be a number, not `{v}`"))?,
            ),
        };
        Ok(Posture {
            model,
            t,
            states: values("states")?
                .into_iter()
                .map(|(n, v)| StateValue::new(n, v))
                .collect(),
            inputs: values("inputs")?,
        })
    }

    /// The JSON text of a posture of `model` at time `t`: every state and input by name, in
    /// the model's order (what [`Posture::parse`] reads).
    pub fn to_json(
        model: &str,
        t: f64,
        states: &[String],
        x: &[f64],
        inputs: &[String],
        u: &[f64],
    ) -> String {
        let obj = by_name;
        let j = serde_json::json!({
            "model": model,
            "t": t,
            "inputs": obj(inputs, u),
            "states": obj(states, x),
        });
        let mut s = serde_json::to_string_pretty(&j).unwrap_or_default();
        s.push('\n');
        s
    }

    /// The inputs of the posture as `(input index, value)`, every name an input of the
    /// model and every value finite.
    pub fn input_values(&self, inputs: &[String]) -> Result<Vec<(usize, f64)>, String> {
        self.inputs
            .iter()
            .map(|(n, v)| {
                let Some(k) = inputs.iter().position(|i| i == n) else {
                    let hint = suggest(n, inputs.iter().map(String::as_str))
                        .map(|s| format!("; did you mean `{s}`?"))
                        .unwrap_or_default();
                    return Err(format!(
                        "inputs: no input `{n}`{hint} (its inputs: {})",
                        listing(inputs)
                    ));
                };
                if !v.is_finite() {
                    return Err(format!("inputs: `{n}` = {v} is not a finite number"));
                }
                Ok((k, *v))
            })
            .collect()
    }
}

/// The first time a coordinate was outside its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct Crossing {
    pub coordinate: String,
    pub low: f64,
    pub high: f64,
    pub t: f64,
    pub value: f64,
}

impl fmt::Display for Crossing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.coordinate;
        write!(
            f,
            "coordinate `{c}` left its limits [{}, {}] at t = {} ({c} = {}; checked at the \
             output samples)",
            self.low, self.high, self.t, self.value
        )
    }
}

/// Joint limits watched over a run: [`LimitWatch::observe`] each sample, then
/// [`LimitWatch::crossings`] gives the first crossing of each coordinate.
#[derive(Clone, Debug)]
pub struct LimitWatch {
    mech: Mechanism,
    /// Per coordinate: `(t, value)` of its first crossing.
    first: Vec<Option<(f64, f64)>>,
}

impl LimitWatch {
    pub fn new(mech: &Mechanism) -> LimitWatch {
        LimitWatch {
            mech: mech.clone(),
            first: vec![None; mech.coords.len()],
        }
    }
    /// Look at the state `x` at time `t` (allocation-free).
    #[inline]
    pub fn observe(&mut self, t: f64, x: &[f64]) {
        if self.mech.limits.is_empty() {
            return;
        }
        for (c, q, _, _) in self.mech.limits_crossed(x) {
            self.first[c].get_or_insert((t, q));
        }
    }
    /// The first crossing of each coordinate that left its limits, in the order the limits
    /// are declared.
    pub fn crossings(&self) -> Vec<Crossing> {
        self.mech
            .limits
            .iter()
            .filter_map(|&(c, low, high)| {
                self.first[c].map(|(t, value)| Crossing {
                    coordinate: self.mech.names[c].clone(),
                    low,
                    high,
                    t,
                    value,
                })
            })
            .collect()
    }
}

/// Values by name as a JSON object, in the names' order: how a posture file writes its
/// states and inputs.
pub fn by_name(names: &[String], v: &[f64]) -> serde_json::Value {
    serde_json::Value::Object(
        names
            .iter()
            .zip(v)
            .map(|(n, x)| (n.clone(), serde_json::json!(x)))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> (Vec<String>, Mechanism) {
        let states: Vec<String> = ["psi.q", "phi.q", "psi.rate", "phi.rate", "MEF.lCE"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mech = Mechanism {
            coords: vec![(0, 2), (1, 3)],
            names: vec!["psi".into(), "phi".into()],
            limits: vec![(1, 0.0, 2.5)],
            ..Mechanism::default()
        };
        (states, mech)
    }

    fn run(sources: &[(&str, &[StateValue])]) -> Result<Vec<f64>, StartError> {
        let (states, mech) = arm();
        start_state("Arm", &states, &[0.1, 0.2, 0.0, 0.0, 0.05], &mech, sources)
    }

    #[test]
    fn names_coordinates_and_overrides() {
        let a = [
            StateValue::new("psi", 1.0),
            StateValue::new("MEF.lCE", 0.07),
        ];
        let b = [StateValue::new("psi.q", 1.5)];
        let x = run(&[("file", &a), ("--state", &b)]).unwrap();
        assert_eq!(x, vec![1.5, 0.2, 0.0, 0.0, 0.07]);
    }

    #[test]
    fn refusals_name_what_is_wrong() {
        let e = run(&[("--state", &[StateValue::new("MEF.lCF", 1.0)])]).unwrap_err();
        assert!(e.is_unknown());
        let m = e.to_string();
        assert!(
            m.contains("no state or coordinate `MEF.lCF`; did you mean `MEF.lCE`?"),
            "{m}"
        );
        let e = run(&[("x0", &[StateValue::new("phi.rate", f64::NAN)])]).unwrap_err();
        assert_eq!(e.to_string(), "x0: `phi.rate` = NaN is not a finite number");
        let mut v = StateValue::new("phi", 3.0);
        v.degrees = true;
        let e = run(&[("--state", &[v])]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--state: `phi` = 171.9° is outside the limits of `phi`, [0.0°, 143.2°]"
        );
        let twice = [StateValue::new("psi", 1.0), StateValue::new("psi.q", 1.0)];
        let e = run(&[("f", &twice)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f: `psi` and `psi.q` set the same state; give it once"
        );
        // a later source may bring a coordinate back within its limits
        let out = [StateValue::new("phi", 3.0)];
        let back = [StateValue::new("phi", 1.0)];
        assert!(run(&[("f", &out), ("--state", &back)]).is_ok());
    }

    #[test]
    fn postures_round_trip() {
        let names: Vec<String> = vec!["a".into(), "b".into()];
        let inputs: Vec<String> = vec!["u".into()];
        let text = Posture::to_json("M", 0.5, &names, &[1.0, -2.0], &inputs, &[0.25]);
        let p = Posture::parse(&text).unwrap();
        assert_eq!(p.model.as_deref(), Some("M"));
        assert_eq!(p.t, Some(0.5));
        assert_eq!(
            p.states,
            vec![StateValue::new("a", 1.0), StateValue::new("b", -2.0)]
        );
        assert_eq!(p.input_values(&inputs).unwrap(), vec![(0, 0.25)]);
        let p = Posture::parse(r#"{"states": {"a": null}, "inputs": {"v": 1}}"#).unwrap();
        assert!(p.states[0].value.is_nan());
        assert!(p
            .input_values(&inputs)
            .unwrap_err()
            .contains("no input `v`"));
        assert!(Posture::parse(r#"{"x": {}}"#)
            .unwrap_err()
            .contains("no \"states\""));
        assert!(Posture::parse(r#"{"states": {"a": "1"}}"#)
            .unwrap_err()
            .contains("states.a: expected a number"));
    }

    #[test]
    fn postures_read_back_exactly_what_was_written() {
        // serde_json's default float parsing reads this one an ulp off (76.4° in radians, as
        // `cellc trim` writes it); a chained run must start exactly where the last one ended
        let text = "1.3334315485236679";
        let p = Posture::parse(&format!("{{\"states\": {{\"psi.q\": {text}}}}}")).unwrap();
        assert_eq!(p.states[0].value, text.parse::<f64>().unwrap());
        let x = [0.1 + 0.2, 1.0 / 3.0, 76.4f64.to_radians(), 1e-300, -2.5e17];
        let names: Vec<String> = (0..x.len()).map(|k| format!("s{k}")).collect();
        let back = Posture::parse(&Posture::to_json("M", 0.0, &names, &x, &[], &[])).unwrap();
        let got: Vec<f64> = back.states.iter().map(|v| v.value).collect();
        assert_eq!(got, x);
    }

    #[test]
    fn the_watch_keeps_each_first_crossing() {
        let (_, mech) = arm();
        let mut w = LimitWatch::new(&mech);
        w.observe(0.0, &[0.0, 1.0, 0.0, 0.0, 0.0]);
        assert!(w.crossings().is_empty());
        w.observe(0.1, &[0.0, -0.5, 0.0, 0.0, 0.0]);
        w.observe(0.2, &[0.0, -0.7, 0.0, 0.0, 0.0]);
        let c = w.crossings();
        assert_eq!(c.len(), 1);
        assert_eq!((c[0].t, c[0].value), (0.1, -0.5));
        assert_eq!(
            c[0].to_string(),
            "coordinate `phi` left its limits [0, 2.5] at t = 0.1 (phi = -0.5; checked at the \
             output samples)"
        );
    }
}
