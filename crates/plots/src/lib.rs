//! SVG line charts over frequency (plotters' SVG backend needs no font files).

use plotters::prelude::*;

/// Why a chart could not be drawn (plotters' message).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

type Drawn<T> = Result<T, Box<dyn std::error::Error>>;

/// One named curve of (x, y) points.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

/// How a series is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    /// Markers only (measured samples).
    Points,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: Style::Line,
        }
    }

    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: Style::Points,
        }
    }
}

/// Axis scales of a chart.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// A chart description.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub series: Vec<Series>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)) {
        low = low.min(v);
        high = high.max(v);
    }
    if !low.is_finite() {
        return (if scale == Scale::Log { 0.1 } else { 0.0 }, 1.0);
    }
    match scale {
        Scale::Log => {
            let (low, high) = if high / low < 1.01 {
                (low / 2.0, high * 2.0)
            } else {
                (low, high)
            };
            (low / 1.1, high * 1.1)
        }
        Scale::Linear => {
            let pad = if high > low {
                0.05 * (high - low)
            } else {
                0.5 * high.abs().max(1.0)
            };
            (low - pad, high + pad)
        }
    }
}

/// `chart` as the text of an 800×500 SVG.
pub fn render_svg(chart: &Chart) -> Result<String, PlotError> {
    draw(chart).map_err(|e| PlotError(e.to_string()))
}

fn draw(chart: &Chart) -> Drawn<String> {
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let (x0, x1) = range(xs, chart.x_scale);
    let (y0, y1) = range(ys, chart.y_scale);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        macro_rules! draw {
            ($builder:expr) => {{
                let mut context = $builder;
                context
                    .configure_mesh()
                    .x_desc(chart.x_label)
                    .y_desc(chart.y_label)
                    .draw()?;
                for (i, s) in chart.series.iter().enumerate() {
                    let colour = COLOURS[i % COLOURS.len()];
                    let points = s.points.iter().copied().filter(|(x, y)| {
                        x.is_finite()
                            && y.is_finite()
                            && (chart.x_scale == Scale::Linear || *x > 0.0)
                            && (chart.y_scale == Scale::Linear || *y > 0.0)
                    });
                    match s.style {
                        Style::Line => {
                            context
                                .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
                                .label(s.label.clone())
                                .legend(move |(x, y)| {
                                    PathElement::new(
                                        vec![(x, y), (x + 20, y)],
                                        colour.stroke_width(2),
                                    )
                                });
                        }
                        Style::Points => {
                            context
                                .draw_series(points.map(|p| Circle::new(p, 4, colour.filled())))?
                                .label(s.label.clone())
                                .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
                        }
                    }
                }
                context
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()?;
            }};
        }
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(chart.title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65);
        match (chart.x_scale, chart.y_scale) {
            (Scale::Log, Scale::Log) => {
                draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
            }
            (Scale::Log, Scale::Linear) => {
                draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?)
            }
            (Scale::Linear, Scale::Log) => {
                draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?)
            }
            (Scale::Linear, Scale::Linear) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        }
        root.present()?;
    }
    Ok(svg)
}
