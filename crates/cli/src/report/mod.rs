//! Presentation: SVG plots written to files.

pub mod plots;
