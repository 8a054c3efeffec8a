//! Pictures of a model: SVG drawings ([`draw`]), design-space plots of a topology sweep
//! ([`design`], plotters) and the self-contained HTML report ([`report`], which draws, plots,
//! analyses and simulates).

pub mod design;
pub mod draw;
pub mod report;
