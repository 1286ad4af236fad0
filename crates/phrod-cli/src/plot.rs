//! Line plots written as PNG and SVG (plotters, with a bundled DejaVu Sans so that no system
//! font library is needed).

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // the bundled font is valid; a failure here would only lose text
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One line of a plot.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw as markers instead of a line.
    pub markers: bool,
}

impl Series {
    /// A line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: false,
        }
    }
}

/// A plot: title, axis labels (with units) and series.
pub struct Plot {
    /// Title (name the figure it reproduces).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Same scale on both axes (paths in a plane).
    pub equal_axes: bool,
    /// Logarithmic axes (x, y).
    pub log: (bool, bool),
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-300_f64.max(1e-12 * hi.abs()) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn ranges(plot: &Plot) -> ((f64, f64), (f64, f64)) {
    let positive = |v: f64| v > 0.0;
    let xs = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let mut xr = if plot.log.0 {
        log_range(xs.filter(|v| positive(*v)))
    } else {
        range(xs)
    };
    let mut yr = if plot.log.1 {
        log_range(ys.filter(|v| positive(*v)))
    } else {
        range(ys)
    };
    if plot.equal_axes {
        let half = 0.5 * (xr.1 - xr.0).max(yr.1 - yr.0);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - half, cx + half);
        yr = (cy - half, cy + half);
    }
    (xr, yr)
}

fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() || hi <= 0.0 {
        return (1.0, 10.0);
    }
    (lo / 1.2, hi * 1.2)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

macro_rules! draw_with {
    ($root:expr, $plot:expr, $xspec:expr, $yspec:expr) => {{
        let plot = $plot;
        let mut chart = ChartBuilder::on(&$root)
            .caption(&plot.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d($xspec, $yspec)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        for (i, s) in plot.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let style = ShapeStyle::from(&color).stroke_width(2);
            if s.markers {
                chart
                    .draw_series(s.points.iter().map(|&p| Cross::new(p, 4, style)))
                    .map_err(err)?
                    .label(&s.label)
                    .legend(move |(x, y)| Cross::new((x + 10, y), 4, style));
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), style))
                    .map_err(err)?
                    .label(&s.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        if plot.series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
    }};
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &Plot) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (xr, yr) = ranges(plot);
    match plot.log {
        (false, false) => draw_with!(root, plot, xr.0..xr.1, yr.0..yr.1),
        (true, false) => draw_with!(root, plot, (xr.0..xr.1).log_scale(), yr.0..yr.1),
        (false, true) => draw_with!(root, plot, xr.0..xr.1, (yr.0..yr.1).log_scale()),
        (true, true) => draw_with!(
            root,
            plot,
            (xr.0..xr.1).log_scale(),
            (yr.0..yr.1).log_scale()
        ),
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Write `plot` to `stem.png` and `stem.svg`.
pub fn write(plot: &Plot, stem: &Path) -> Result<()> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw(
        BitMapBackend::new(&png, (960, 600)).into_drawing_area(),
        plot,
    )
    .with_context(|| format!("writing {}", png.display()))?;
    draw(SVGBackend::new(&svg, (960, 600)).into_drawing_area(), plot)
        .with_context(|| format!("writing {}", svg.display()))?;
    Ok(())
}

/// A length unit that makes `max_abs` (m) read well: (factor, name).
pub fn length_unit(max_abs: f64) -> (f64, &'static str) {
    if max_abs < 1e-3 {
        (1e6, "um")
    } else if max_abs < 1.0 {
        (1e3, "mm")
    } else {
        (1.0, "m")
    }
}
