//! Pictures of a model: SVG drawings ([`draw`]), design-space plots of a topology sweep
//! ([`design`], plotters), the plot of a similarity study ([`similarity`]) and the
//! self-contained HTML report ([`report`], which draws, plots, analyses and simulates).

pub mod design;
pub mod draw;
pub mod report;
pub mod similarity;
