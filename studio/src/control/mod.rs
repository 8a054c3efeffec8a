//! Control of a mechanism on the runtime: equilibrium postures ([`trim`], nalgebra's dense
//! solves), the request `cellc trim` and Python's `Model.trim` share ([`trim_request`]),
//! equilibrium-point commands and movements ([`ep_control`]) and morphological computation
//! across a control hierarchy ([`hierarchy`]).

pub mod ep_control;
pub mod hierarchy;
pub mod trim;
pub mod trim_request;
