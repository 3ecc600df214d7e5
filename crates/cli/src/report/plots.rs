//! SVG charts written to files: the drawing is `shareguard_plots`'.

use std::path::Path;

use anyhow::{Context, Result};
pub use shareguard_plots::{render_svg, Chart, Scale, Series};

/// Writes `chart` to `path` as an 800×500 SVG, atomically (see [`crate::files::write_atomic`]).
pub fn write_svg(path: &Path, chart: &Chart) -> Result<()> {
    let svg = render_svg(chart).with_context(|| format!("cannot draw {}", path.display()))?;
    crate::files::write_atomic(path, svg.as_bytes())
        .map_err(|e| anyhow::anyhow!(e.message().to_string()))
}
