//! Presentation: SVG plots, `reproduce`'s Markdown report.

pub mod markdown;
pub mod plots;
