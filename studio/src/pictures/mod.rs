//! Pictures of a model: SVG drawings ([`draw`]), design-space plots of a topology sweep
//! ([`design`], plotters), the plot of a similarity study ([`similarity`]), the
//! self-contained HTML report ([`report`], which draws, plots, analyses and simulates) and,
//! with `control`, the measured-against-fitted panels of a fit ([`fit_plot`]).

pub mod design;
pub mod draw;
#[cfg(feature = "control")]
pub mod fit_plot;
pub mod report;
pub mod similarity;
