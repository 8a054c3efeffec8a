//! Code generation: a stamped model → flat, allocation-free Rust, C, or an FMI 2.0 source
//! FMU. Handlebars templates under `templates/` give each file its shape; the numeric body
//! (matrix products, kernels) is written by [`body`]. Output is deterministic: the same
//! model gives the same bytes.

pub mod body;
pub mod c;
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
    /// `None`: choose by size.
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

/// Render a template that ships with the compiler (a failure is a bug, not a user error).
pub(crate) fn render(template: &str, data: &serde_json::Value) -> String {
    let mut hb = handlebars::Handlebars::new();
    hb.set_strict_mode(true);
    hb.register_escape_fn(handlebars::no_escape);
    hb.render_template(template, data)
        .expect("built-in templates render")
}
