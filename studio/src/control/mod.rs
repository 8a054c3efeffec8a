//! Control of a mechanism on the runtime: equilibrium postures ([`trim`], nalgebra's dense
//! solves), the request `cellc trim` and Python's `Model.trim` share ([`trim_request`]),
//! equilibrium-point commands and movements ([`ep_control`]) and an EP schedule fitted to a
//! target trajectory ([`ep_fit`]), morphological computation
//! across a control hierarchy ([`hierarchy`]) and fitting a model to measurements ([`fit`],
//! with its data [`fit_data`], minimisers [`fit_solve`], sensitivities [`fit_sensitivity`]
//! and statistics [`fit_report`]).

pub mod ep_control;
pub mod ep_fit;
pub mod fit;
pub mod fit_data;
pub mod fit_report;
pub mod fit_sensitivity;
pub mod fit_solve;
pub mod hierarchy;
pub mod trim;
pub mod trim_request;
