//! Code generation: a stamped model → flat, allocation-free Rust, C, or an FMI 2.0 source
//! FMU. Handlebars templates under `compiler/templates/` give each file its shape; the numeric body
//! (matrix products, remainders) is planned once by [`body`], in no language, and written out
//! by [`c`] and [`rust`] (the FMU reuses the C writer). Output is deterministic: the same
//! model gives the same bytes. The FMU writer (and its zip) comes with the `fmu` feature.

pub mod body;
pub mod c;
#[cfg(feature = "fmu")]
pub mod fmu;
pub mod names;
pub mod rust;
mod text;

pub use body::Strategy;

use cellarray_kernel::StateSpace;

/// What every target needs to know besides the model.
#[derive(Clone, Debug)]
pub struct Options {
    /// Shown in the generated files' headers (the `.cell` file).
    pub source: String,
    /// `None`: choose by the model ([`Strategy::auto`]).
    pub strategy: Option<Strategy>,
    /// The fixed internal RK4 step of an FMU's co-simulation `DoStep`, s.
    pub cs_step: f64,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            source: "<model>".into(),
            strategy: None,
            cs_step: 1e-4,
        }
    }
}

impl Options {
    pub fn strategy_for(&self, ss: &StateSpace) -> Strategy {
        self.strategy.unwrap_or_else(|| Strategy::auto(ss))
    }
}

/// The strategy names that `cellc emit --strategy` and `cellarray!(strategy = "…")` take,
/// `auto` (choose by the model) first.
pub const STRATEGY_NAMES: [&str; 4] = ["auto", "inline", "csr", "cells"];

/// A strategy by its name; `auto` is `None` (choose by the model, [`Strategy::auto`]).
pub fn parse_strategy(name: &str) -> Result<Option<Strategy>, UnknownStrategy> {
    match name {
        "auto" => Ok(None),
        other => other.parse().map(Some),
    }
}

impl std::str::FromStr for Strategy {
    type Err = UnknownStrategy;
    /// `inline`, `csr` or `cells` (not `auto`: see [`parse_strategy`]).
    fn from_str(s: &str) -> Result<Strategy, UnknownStrategy> {
        match s {
            "inline" => Ok(Strategy::Inline),
            "csr" => Ok(Strategy::Csr),
            "cells" => Ok(Strategy::Cells),
            other => Err(UnknownStrategy(other.to_string())),
        }
    }
}

/// A strategy name that is none of [`STRATEGY_NAMES`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownStrategy(pub String);

impl std::fmt::Display for UnknownStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = STRATEGY_NAMES.iter().map(|n| format!("\"{n}\"")).collect();
        let (last, rest) = names.split_last().expect("several names");
        write!(
            f,
            "unknown strategy `{}`; use {} or {last}",
            self.0,
            rest.join(", ")
        )
    }
}

impl std::error::Error for UnknownStrategy {}

/// Render a template that ships with the compiler (a failure is a bug, not a user error).
pub(crate) fn render(template: &str, data: &serde_json::Value) -> String {
    let mut hb = handlebars::Handlebars::new();
    hb.set_strict_mode(true);
    hb.register_escape_fn(handlebars::no_escape);
    hb.render_template(template, data)
        .expect("built-in templates render")
}
