//! Presentation: SVG plots.

pub mod plots;
