//! Pictures of a model: SVG drawings ([`draw`]), design-space plots of a topology sweep
//! ([`design`], plotters) and the self-contained HTML report ([`report`], which draws, plots,
//! analyses and simulates); with `control`, the measured-against-fitted panels of a fit
//! ([`fit_plot`]).

pub mod design;
pub mod draw;
#[cfg(feature = "control")]
pub mod fit_plot;
pub mod report;
