//! Line plots written as PNG and SVG (plotters, with a bundled DejaVu Sans so that no system
//! font library is needed).

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the bundled font (once).
pub fn register_font() {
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
    /// Line width in pixels (a wide, pale line lets a curve drawn after it show on top).
    pub width: u32,
}

impl Series {
    /// A line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: false,
            width: 2,
        }
    }
    /// A wide line, for a curve that another one drawn after it may cover exactly.
    pub fn wide(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            width: 7,
            ..Self::line(label, points)
        }
    }
}

/// Canvas size, pixels.
const SIZE: (u32, u32) = (960, 600);
/// Margins of the chart, pixels: around, caption, x labels, y labels.
const MARGIN: u32 = 12;
const CAPTION: u32 = 34;
const X_LABELS: u32 = 45;
const Y_LABELS: u32 = 90;

/// Tick labels that differ from each other: as many significant digits as the tick spacing
/// (about a tenth of the span) needs, in scientific notation for very small or large values.
pub fn tick_label(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span.abs() || !v.is_finite() {
        return "0".into();
    }
    let step = (span / 10.0).abs().max(f64::MIN_POSITIVE);
    let magnitude = v.abs().max(step);
    if !(1e-3..1e5).contains(&magnitude) {
        let digits = ((magnitude / step).log10().ceil().max(0.0) as usize).min(12);
        return format!("{v:.digits$e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// A tick label on a logarithmic axis: the value's shortest form at six significant digits
/// (0.1, 1, 10, 2000; 1e-5 and 1e6 outside 1e-4..1e6).
pub fn log_tick_label(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if (1e-4..1e6).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// The ticks of a log axis over `range`: every 1..9 multiple of each decade inside it
/// (plotters' own start at the first whole decade, so an axis that begins mid-decade had none
/// before it).
fn log_key_points(range: (f64, f64)) -> Vec<f64> {
    let (lo, hi) = range;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return vec![];
    }
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (first..=last)
        .flat_map(|e| (1..=9).map(move |m| f64::from(m) * 10f64.powi(e)))
        .filter(|v| (lo..=hi).contains(v))
        .collect()
}

/// The label of a tick of a log axis over `range`: the axis offers every 1..9 multiple of a
/// decade, whose labels meet near the decade's end, so over a decade or more only the 1, 2 and
/// 5 multiples are labelled (the others stay ticks).
fn log_axis_label(v: f64, range: (f64, f64)) -> String {
    let decades = (range.1 / range.0).log10();
    let mantissa = (v / 10f64.powf(v.log10().floor())).round();
    // (10: the decade reached as ten of the one below, a second tick where the decade's is)
    if decades >= 1.0 && ![1.0, 2.0, 5.0].contains(&mantissa) {
        return String::new();
    }
    log_tick_label(v)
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
        // one metre per pixel on both axes: widen the axis whose scale is finer
        let px = f64::from(SIZE.0 - 2 * MARGIN - Y_LABELS);
        let py = f64::from(SIZE.1 - 2 * MARGIN - CAPTION - X_LABELS);
        let per_pixel = ((xr.1 - xr.0) / px).max((yr.1 - yr.0) / py);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * per_pixel * px, cx + 0.5 * per_pixel * px);
        yr = (cy - 0.5 * per_pixel * py, cy + 0.5 * per_pixel * py);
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

fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    drawing_error(e)
}

/// A drawing's error as one line. Bitmaps are drawn into memory and written by
/// [`write_png`], so the only backend errors left are the SVG writer's (an I/O error's text).
pub fn drawing_error<E: std::error::Error + Send + Sync>(
    e: DrawingAreaErrorKind<E>,
) -> anyhow::Error {
    match e {
        DrawingAreaErrorKind::BackendError(b) => anyhow::anyhow!("{b}"),
        DrawingAreaErrorKind::SharingError => anyhow::anyhow!("the drawing area is in use"),
        DrawingAreaErrorKind::LayoutError => anyhow::anyhow!("the plot's layout does not fit"),
    }
}

/// Write an RGB buffer of `size` (width, height) as an 8-bit PNG.
pub fn write_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<()> {
    let context = || format!("writing {}", path.display());
    let file = std::fs::File::create(path).with_context(context)?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().with_context(context)?;
    writer.write_image_data(rgb).with_context(context)?;
    writer.finish().with_context(context)?;
    Ok(())
}

/// The corner of the plot where the fewest points lie, for the legend.
fn legend_corner(plot: &Plot, xr: (f64, f64), yr: (f64, f64)) -> (SeriesLabelPosition, usize) {
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0, 1.0),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0),
        (SeriesLabelPosition::LowerRight, 1.0, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let unit = |v: f64, r: (f64, f64), log: bool| {
        if log {
            (v.max(r.0).ln() - r.0.ln()) / (r.1.ln() - r.0.ln())
        } else {
            (v - r.0) / (r.1 - r.0)
        }
    };
    // the cells of a 24 x 24 grid that a line or marker passes through
    const N: usize = 24;
    let mut occupied = vec![[false; N]; N];
    let cell = |u: f64| ((u * N as f64).floor().max(0.0) as usize).min(N - 1);
    for series in &plot.series {
        let pts: Vec<(f64, f64)> = series
            .points
            .iter()
            .map(|p| (unit(p.0, xr, plot.log.0), unit(p.1, yr, plot.log.1)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        for w in pts.windows(2).chain(pts.chunks(1).take(1)) {
            let (a, b) = (w[0], *w.last().unwrap_or(&w[0]));
            let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0 * N as f64).ceil() as usize;
            for k in 0..=n.min(4 * N) {
                let t = if n == 0 { 0.0 } else { k as f64 / n as f64 };
                occupied[cell(a.0 + t * (b.0 - a.0))][cell(a.1 + t * (b.1 - a.1))] = true;
            }
        }
    }
    // the legend box: about 35 % of the width and 25 % of the height in a corner
    let crowd = |cx: f64, cy: f64| {
        let xs = if cx > 0.5 {
            (N * 65 / 100)..N
        } else {
            0..(N * 35 / 100)
        };
        let ys = if cy > 0.5 {
            (N * 75 / 100)..N
        } else {
            0..(N * 25 / 100)
        };
        xs.flat_map(|i| ys.clone().map(move |j| (i, j)))
            .filter(|&(i, j)| occupied[i][j])
            .count()
    };
    corners
        .into_iter()
        .map(|(p, cx, cy)| (p, crowd(cx, cy)))
        .min_by_key(|c| c.1)
        .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

macro_rules! draw_with {
    ($root:expr, $plot:expr, $xspec:expr, $yspec:expr, $xr:expr, $yr:expr, $bitmap:expr, $scale:expr) => {{
        let plot = $plot;
        let (sx, sy) = $scale;
        let (xspan, yspan) = (($xr.1 - $xr.0) / sx, ($yr.1 - $yr.0) / sy);
        let mut chart = ChartBuilder::on(&$root)
            .caption(&plot.title, ("sans-serif", 22))
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d($xspec, $yspec)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16));
        let xf = |v: &f64| {
            if plot.log.0 {
                log_axis_label(*v, $xr)
            } else {
                tick_label(*v / sx, xspan)
            }
        };
        let yf = |v: &f64| {
            if plot.log.1 {
                log_axis_label(*v, $yr)
            } else {
                tick_label(*v / sy, yspan)
            }
        };
        mesh.x_label_formatter(&xf);
        mesh.y_label_formatter(&yf);

        mesh.draw().map_err(err)?;
        for (i, s) in plot.series.iter().enumerate() {
            let mut color = COLORS[i % COLORS.len()].to_rgba();
            if s.width > 2 {
                color = color.mix(0.35);
            }
            // thick polylines leave spikes at sharp corners in bitmaps: dense lines are drawn
            // one pixel wide there
            let width = if $bitmap && s.points.len() > 2000 && s.width <= 2 {
                1
            } else {
                s.width
            };
            let style = ShapeStyle::from(&color).stroke_width(width);
            if s.markers {
                chart
                    .draw_series(s.points.iter().map(|&p| Cross::new(p, 4, style)))
                    .map_err(err)?
                    .label(&s.label)
                    .legend(move |(x, y)| Cross::new((x + 10, y), 4, style));
            } else {
                // runs of finite points, each one polyline: a non-finite value (a failed sweep
                // point) breaks the line instead of being bridged
                let runs: Vec<Vec<(f64, f64)>> = s
                    .points
                    .split(|p| !(p.0.is_finite() && p.1.is_finite()))
                    .filter(|r| !r.is_empty())
                    .map(|r| r.to_vec())
                    .collect();
                chart
                    .draw_series(runs.into_iter().map(|p| PathElement::new(p, style)))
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
                .position(legend_corner(plot, $xr, $yr).0)
                .draw()
                .map_err(err)?;
        }
    }};
}

/// The factor that brings a linear axis's values to order 1 for drawing: plotters finds no
/// ticks on a span like 1e-22 (an energy error), so the values are drawn scaled and the
/// labels divide the factor out. 1 on a log axis.
fn drawing_scale(r: (f64, f64), log: bool) -> f64 {
    let m = r.0.abs().max(r.1.abs());
    if log || !(m > 0.0 && m.is_finite()) {
        1.0
    } else {
        10f64.powi(-(m.log10().floor() as i32))
    }
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &Plot, bitmap: bool) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (xr, mut yr) = ranges(plot);
    // no free corner for the legend: make room above the data
    if plot.series.len() > 1 && !plot.log.1 && !plot.equal_axes && legend_corner(plot, xr, yr).1 > 0
    {
        yr.1 += 0.4 * (yr.1 - yr.0);
    }
    // drawn in values of order 1 (the labels divide the factors out)
    let scale = (drawing_scale(xr, plot.log.0), drawing_scale(yr, plot.log.1));
    let scaled = Plot {
        series: plot
            .series
            .iter()
            .map(|s| Series {
                label: s.label.clone(),
                points: s
                    .points
                    .iter()
                    .map(|p| (p.0 * scale.0, p.1 * scale.1))
                    .collect(),
                ..*s
            })
            .collect(),
        title: plot.title.clone(),
        x_label: plot.x_label.clone(),
        y_label: plot.y_label.clone(),
        ..*plot
    };
    let plot = &scaled;
    let (xr, yr) = (
        (xr.0 * scale.0, xr.1 * scale.0),
        (yr.0 * scale.1, yr.1 * scale.1),
    );
    match plot.log {
        (false, false) => draw_with!(root, plot, xr.0..xr.1, yr.0..yr.1, xr, yr, bitmap, scale),
        (true, false) => draw_with!(
            root,
            plot,
            (xr.0..xr.1).log_scale().with_key_points(log_key_points(xr)),
            yr.0..yr.1,
            xr,
            yr,
            bitmap,
            scale
        ),
        (false, true) => draw_with!(
            root,
            plot,
            xr.0..xr.1,
            (yr.0..yr.1).log_scale().with_key_points(log_key_points(yr)),
            xr,
            yr,
            bitmap,
            scale
        ),
        (true, true) => draw_with!(
            root,
            plot,
            (xr.0..xr.1).log_scale().with_key_points(log_key_points(xr)),
            (yr.0..yr.1).log_scale().with_key_points(log_key_points(yr)),
            xr,
            yr,
            bitmap,
            scale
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
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        plot,
        true,
    )
    .with_context(|| format!("drawing {}", png.display()))?;
    write_png(&png, SIZE, &rgb)?;
    draw(SVGBackend::new(&svg, SIZE).into_drawing_area(), plot, false)
        .with_context(|| format!("writing {}", svg.display()))?;
    Ok(())
}

/// An energy unit that makes `max_abs` (J) read well: (factor, name).
pub fn energy_unit(max_abs: f64) -> (f64, &'static str) {
    match max_abs {
        v if v < 1e-9 => (1e12, "pJ"),
        v if v < 1e-6 => (1e9, "nJ"),
        v if v < 1e-3 => (1e6, "uJ"),
        v if v < 1.0 => (1e3, "mJ"),
        _ => (1.0, "J"),
    }
}

/// A length unit that makes `max_abs` (m) read well: (factor, name).
pub fn length_unit(max_abs: f64) -> (f64, &'static str) {
    if max_abs < 1e-6 {
        (1e9, "nm")
    } else if max_abs < 1e-3 {
        (1e6, "um")
    } else if max_abs < 1.0 {
        (1e3, "mm")
    } else {
        (1.0, "m")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Ticks a tenth of the span apart get distinct labels, whatever the scale and offset
    /// (energies of 1e-22 J, stored energies of a few pJ around an offset, volts).
    #[test]
    fn tick_labels_are_distinct() {
        for (lo, hi) in [
            (0.0, 1e-12),
            (9.3e-7, 9.4e-7),
            (-2e-25, 6e-25),
            (0.0, 0.2),
            (-30.0, 30.0),
            (1e5, 1e5 + 3.0),
            (0.0, 1e9),
            (-1.0, 1.0),
        ] {
            let span = hi - lo;
            let labels: Vec<String> = (0..=10)
                .map(|k| tick_label(lo + span * k as f64 / 10.0, span))
                .collect();
            let mut unique = labels.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), labels.len(), "{lo}..{hi}: {labels:?}");
        }
        assert_eq!(tick_label(3e-30, 1.0), "0");
    }

    /// Decade ticks read as numbers are written (no "10.0"), 1-2-5 ticks keep their digits,
    /// far decades go scientific.
    #[test]
    fn log_tick_labels_are_plain_decades() {
        let cases = [
            (0.1, "0.1"),
            (1.0, "1"),
            (10.0, "10"),
            (100.0, "100"),
            (2000.0, "2000"),
            (0.30000000000000004, "0.3"),
            (1e-5, "1e-5"),
            (1e6, "1e6"),
        ];
        for (v, want) in cases {
            assert_eq!(log_tick_label(v), want, "{v}");
        }
    }

    /// A tick label read back from an SVG: its position along the axis, text and font size.
    pub(crate) type Label = (f64, String, f64);

    /// A text of an SVG: x, y, anchor ("end" or "middle"), body, font size.
    pub(crate) type Text = (f64, f64, &'static str, String, f64);

    /// Every `<text>` of a written SVG.
    pub(crate) fn svg_texts(svg: &str) -> Vec<Text> {
        let mut texts = Vec::new();
        for chunk in svg.split("<text ").skip(1) {
            // the attributes of this text's own tag (not of the elements after it)
            let tag = format!(" {}", &chunk[..chunk.find('>').unwrap()]);
            let attr = |name: &str| -> Option<f64> {
                let at = tag.find(&format!(" {name}=\""))?;
                let rest = &tag[at..];
                let rest = &rest[rest.find('"')? + 1..];
                rest[..rest.find('"')?].parse().ok()
            };
            let body = &chunk[chunk.find('>').unwrap() + 1..chunk.find("</text>").unwrap()];
            let anchor = if tag.contains("text-anchor=\"end\"") {
                "end"
            } else {
                "middle"
            };
            texts.push((
                attr("x").unwrap(),
                attr("y").unwrap(),
                anchor,
                body.trim().to_string(),
                attr("font-size").unwrap(),
            ));
        }
        texts
    }

    /// The tick labels of a written SVG: every label in the row under the plot (x ticks) and
    /// the column left of it (y ticks), empty ones left out.
    fn ticks(svg: &str) -> (Vec<Label>, Vec<Label>) {
        let texts = svg_texts(svg);
        // tick labels are the smaller font; x ticks share the lowest row of them, y ticks are
        // right-aligned in one column
        let small = texts.iter().map(|t| t.4).fold(f64::INFINITY, f64::min);
        let row = texts
            .iter()
            .filter(|t| t.4 == small && t.2 == "middle")
            .map(|t| t.1)
            .fold(0.0, f64::max);
        let x = texts
            .iter()
            .filter(|t| t.4 == small && t.2 == "middle" && t.1 == row && !t.3.is_empty())
            .map(|t| (t.0, t.3.clone(), t.4))
            .collect();
        let y = texts
            .iter()
            .filter(|t| t.4 == small && t.2 == "end" && !t.3.is_empty())
            .map(|t| (t.1, t.3.clone(), t.4))
            .collect();
        (x, y)
    }

    /// At least three labels on an axis, all distinct, none overlapping its neighbour (a
    /// label's width taken as 0.6 of its font size per character along x; rows of y labels a
    /// font size apart).
    pub(crate) fn assert_readable(name: &str, axis: &str, labels: &[Label]) {
        let mut texts: Vec<&String> = labels.iter().map(|l| &l.1).collect();
        assert!(texts.len() >= 3, "{name}, {axis}: {texts:?}");
        texts.sort();
        texts.dedup();
        assert_eq!(
            texts.len(),
            labels.len(),
            "{name}, {axis}: repeated labels {labels:?}"
        );
        let mut sorted = labels.to_vec();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in sorted.windows(2) {
            let need = if axis == "x" {
                0.3 * w[0].2 * (w[0].1.len() + w[1].1.len()) as f64
            } else {
                w[0].2
            };
            assert!(
                w[1].0 - w[0].0 >= need,
                "{name}, {axis}: {} and {} overlap",
                w[0].1,
                w[1].1
            );
        }
    }

    /// Every kind of axis the plots use (linear over tiny, offset, signed and large values;
    /// log over part of a decade, over a decade and over four; equal axes) renders readable
    /// tick labels on each axis ([`assert_readable`]).
    #[test]
    fn rendered_tick_labels_are_distinct_and_apart() {
        let dir = std::env::temp_dir().join(format!("phrod-ticks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let curve = |x: (f64, f64), y: (f64, f64), log_x: bool| -> Vec<(f64, f64)> {
            (0..=200)
                .map(|k| {
                    let t = k as f64 / 200.0;
                    let xv = if log_x {
                        x.0 * (x.1 / x.0).powf(t)
                    } else {
                        x.0 + t * (x.1 - x.0)
                    };
                    (xv, y.0 + (y.1 - y.0) * (0.5 + 0.5 * (6.0 * t).sin()))
                })
                .collect()
        };
        // name, x range, y range, log axes, equal axes
        type Case = (&'static str, (f64, f64), (f64, f64), (bool, bool), bool);
        let cases: [Case; 8] = [
            ("tiny", (0.0, 0.2), (0.0, 1e-22), (false, false), false),
            (
                "offset",
                (0.0, 3.0),
                (9.3e-7, 9.4e-7),
                (false, false),
                false,
            ),
            (
                "signed",
                (-30.0, 30.0),
                (-2e-25, 6e-25),
                (false, false),
                false,
            ),
            ("large", (1e5, 1e5 + 3.0), (0.0, 1e9), (false, false), false),
            ("log part", (0.03, 0.09), (1.0, 5.0), (true, false), false),
            (
                "log decade",
                (0.004, 0.09),
                (0.0, 4800.0),
                (true, false),
                false,
            ),
            ("log four", (1.0, 5000.0), (1e-3, 20.0), (true, true), false),
            ("path", (-5.0, 5.0), (-3.0, 3.0), (false, false), true),
        ];
        for (name, x, y, log, equal) in cases {
            let stem = dir.join(name.replace(' ', "_"));
            write(
                &Plot {
                    title: name.into(),
                    x_label: "x (unit)".into(),
                    y_label: "y (unit)".into(),
                    series: vec![
                        Series::line("a", curve(x, y, log.0)),
                        Series::wide("b", curve(x, y, log.0)),
                    ],
                    equal_axes: equal,
                    log,
                },
                &stem,
            )
            .unwrap();
            let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
            let (xs, ys) = ticks(&svg);
            assert_readable(name, "x", &xs);
            assert_readable(name, "y", &ys);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
