//! `cellarray-studio`: what is built on a model beyond compiling and running it, as a library
//! the `cellc` CLI, the Python package and any other front end call. Three parts, by what
//! they are:
//!
//! - [`studies`]: studies that need both the compiler and the runtime — the static,
//!   stochastic and robustness analysis of an array or a two-port system
//!   ([`studies::analysis`]), every topology of N cells analysed ([`studies::sweep`]) and the
//!   moment arms of a mechanism over a posture range ([`studies::moment_arms`]). Always
//!   built.
//! - [`pictures`] (feature `pictures`): SVG drawings of arrays, systems, fingerprints and
//!   linkages ([`pictures::draw`]), plots of a topology sweep's design space
//!   ([`pictures::design`]) and one self-contained HTML page for a model
//!   ([`pictures::report`]); brings plotters and csv.
//! - [`control`] (feature `control`): equilibrium postures ([`control::trim`],
//!   [`control::trim_request`]), equilibrium-point commands and movements
//!   ([`control::ep_control`]) and morphological computation across a control hierarchy
//!   ([`control::hierarchy`]); brings nalgebra, and the runtime's implicit integrators and MC.
//!
//! Both features are on by default; `default-features = false` builds the studies alone.

pub mod studies;

#[cfg(feature = "pictures")]
pub mod pictures;

#[cfg(feature = "control")]
pub mod control;
