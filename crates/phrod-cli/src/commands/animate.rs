//! `phrod animate`: the fiber's centerline over time from a run's folder, as an animated GIF —
//! the side views x-z and y-z with the lateral motion exaggerated (the factor written on the
//! frame) and a time stamp, and the tip's path in the x-y plane drawn as it goes.

use anyhow::{bail, Context, Result};
use plotters::prelude::*;
use std::path::Path;

/// One snapshot: time and the centerline points (s, x, y, z), m.
struct Snapshot {
    time: f64,
    points: Vec<[f64; 3]>,
}

fn read_shapes(path: &Path) -> Result<Vec<Snapshot>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out: Vec<Snapshot> = Vec::new();
    for (i, row) in r.records().enumerate() {
        let row = row.with_context(|| format!("{} row {}", path.display(), i + 2))?;
        let num = |k: usize| -> Result<f64> {
            row.get(k)
                .and_then(|v| v.trim().parse().ok())
                .with_context(|| {
                    format!(
                        "{} row {}: column {} is not a number",
                        path.display(),
                        i + 2,
                        k + 1
                    )
                })
        };
        let (t, x, y, z) = (num(0)?, num(3)?, num(4)?, num(5)?);
        match out.last_mut() {
            Some(s) if s.time == t => s.points.push([x, y, z]),
            _ => out.push(Snapshot {
                time: t,
                points: vec![[x, y, z]],
            }),
        }
    }
    Ok(out)
}

/// The tip path: (time, x, y), m.
fn read_tip(path: &Path) -> Result<Vec<(f64, f64, f64)>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header = r.headers()?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{} has no column {name}", path.display()))
    };
    let (t, x, y) = (col("time_s")?, col("tip_x_m")?, col("tip_y_m")?);
    let mut out = Vec::new();
    for row in r.records() {
        let row = row?;
        let get = |k: usize| row.get(k).and_then(|v| v.trim().parse::<f64>().ok());
        if let (Some(a), Some(b), Some(c)) = (get(t), get(x), get(y)) {
            out.push((a, b, c));
        }
    }
    Ok(out)
}

/// Side of the frame, pixels.
const FRAME: (u32, u32) = (1080, 380);

/// The exaggeration that shows the largest deflection as about a tenth of the length, rounded
/// down to 1, 2 or 5 times a power of ten (a factor a reader can say).
fn round_factor(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 1.0) {
        return 1.0;
    }
    let decade = 10f64.powf(raw.log10().floor());
    let m = raw / decade;
    decade
        * if m >= 5.0 {
            5.0
        } else if m >= 2.0 {
            2.0
        } else {
            1.0
        }
}

/// The dominant frequency of the tip's swing from its zero crossings about the mean of x (Hz;
/// None if it crosses fewer than twice).
fn swing_hz(tip: &[(f64, f64, f64)]) -> Option<f64> {
    let mean = tip.iter().map(|p| p.1).sum::<f64>() / tip.len().max(1) as f64;
    let ups: Vec<f64> = tip
        .windows(2)
        .filter(|w| w[0].1 < mean && w[1].1 >= mean)
        .map(|w| w[1].0)
        .collect();
    (ups.len() >= 2).then(|| (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]))
}

/// The 256 colours of every frame: the 6 x 6 x 6 cube and 40 greys (anti-aliased text and
/// lines are grey on white).
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for r in 0..6u32 {
        for g in 0..6u32 {
            for b in 0..6u32 {
                p.extend([r, g, b].map(|c| (c * 51) as u8));
            }
        }
    }
    for k in 0..40u32 {
        let v = (k * 255 / 39) as u8;
        p.extend([v, v, v]);
    }
    p
}

/// An RGB frame as indices into [`palette`]: near-greys to the grey ramp, others to the cube.
fn indexed(rgb: &[u8]) -> Vec<u8> {
    let q = |c: u8| ((c as u32 * 5 + 127) / 255) as u8;
    rgb.chunks_exact(3)
        .map(|c| {
            let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            if hi - lo < 12 {
                216 + ((c[0] as u32 + c[1] as u32 + c[2] as u32) * 39 / (3 * 255)) as u8
            } else {
                36 * q(c[0]) + 6 * q(c[1]) + q(c[2])
            }
        })
        .collect()
}

/// Write `out` (GIF) from the run folder `dir`; `exaggeration` scales the lateral motion in
/// the side views (None: so that the largest deflection shows as about a tenth of the length,
/// rounded to 1, 2 or 5 times a power of ten).
pub fn run(dir: &Path, out: &Path, exaggeration: Option<f64>, delay_ms: u32) -> Result<()> {
    let shapes = read_shapes(&dir.join("shapes.csv"))?;
    if shapes.len() < 2 {
        bail!(
            "{}: {} centerline snapshot(s); an animation needs at least 2: rerun with [output] shape_snapshots = 100 (or more)",
            dir.join("shapes.csv").display(),
            shapes.len()
        );
    }
    if shapes.len() < 20 {
        crate::ui::warn(&format!(
            "only {} snapshots in {}: the animation will be jerky (set [output] shape_snapshots = 100 or more)",
            shapes.len(),
            dir.display()
        ));
    }
    let tip = read_tip(&dir.join("trajectory.csv"))?;
    warn_if_aliased(&shapes, &tip);
    let length = shapes[0]
        .points
        .iter()
        .map(|p| p[2])
        .fold(0.0, f64::max)
        .max(1e-12);
    let lateral = shapes
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p[0].abs().max(p[1].abs())))
        .fold(0.0, f64::max);
    let k = match exaggeration {
        Some(k) if k.is_finite() && k > 0.0 => k,
        Some(k) => bail!("--exaggeration {k}: expected a factor > 0"),
        None if lateral > 0.0 => round_factor(0.1 * length / lateral),
        None => 1.0,
    };
    crate::plot::register_font();
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let writing = || format!("writing {}", out.display());
    let mut encoder = gif::Encoder::new(
        std::io::BufWriter::new(file),
        FRAME.0 as u16,
        FRAME.1 as u16,
        &palette(),
    )
    .with_context(writing)?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .with_context(writing)?;
    let view = View::new(&tip, length, k);
    let mut rgb = vec![0u8; (FRAME.0 * FRAME.1 * 3) as usize];
    for s in &shapes {
        draw_frame(
            BitMapBackend::with_buffer(&mut rgb, FRAME).into_drawing_area(),
            s,
            &view,
        )?;
        let mut frame =
            gif::Frame::from_indexed_pixels(FRAME.0 as u16, FRAME.1 as u16, &indexed(&rgb), None);
        frame.delay = (delay_ms / 10).max(1) as u16;
        encoder.write_frame(&frame).with_context(writing)?;
    }
    drop(encoder);
    crate::ui::status(&format!(
        "{} frames ({} ms each, lateral motion x{}) written to {}",
        shapes.len(),
        delay_ms,
        crate::heatmap::short(k),
        out.display()
    ));
    Ok(())
}

/// Warn when the snapshots are too far apart for the tip's swing: a motion sampled at fewer
/// than four frames per period strobes (it seems slower, still or backwards).
fn warn_if_aliased(shapes: &[Snapshot], tip: &[(f64, f64, f64)]) {
    let Some(f) = swing_hz(tip) else { return };
    let span = shapes[shapes.len() - 1].time - shapes[0].time;
    let step = span / (shapes.len() - 1) as f64;
    let periods = step * f;
    if periods > 0.25 {
        let needed = (4.0 * span * f).ceil() as usize + 1;
        crate::ui::warn(&format!(
            "the snapshots are {periods:.2} periods of the tip's {f:.1} Hz swing apart: the animation strobes it; rerun with [output] shape_snapshots = {needed} (four per period) or shorten the run"
        ));
    }
}

/// What every frame shares: the tip's path, its axes and the side views' scale.
struct View<'a> {
    tip: &'a [(f64, f64, f64)],
    length: f64,
    k: f64,
    span: f64,
    unit: (f64, &'static str),
}

impl<'a> View<'a> {
    fn new(tip: &'a [(f64, f64, f64)], length: f64, k: f64) -> Self {
        let span = tip
            .iter()
            .map(|p| p.1.abs().max(p.2.abs()))
            .fold(0.0, f64::max)
            .max(1e-12);
        View {
            tip,
            length,
            k,
            span,
            unit: crate::plot::length_unit(span),
        }
    }
}

/// One frame into `rgb`: the two side views with the tip marked, and the tip's path so far
/// with a marker where the tip is.
fn draw_frame<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    s: &Snapshot,
    view: &View,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = crate::plot::drawing_error;
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((1, 3));
    let (length, k) = (view.length, view.k);
    let half = 0.15 * length;
    // a round factor (1, 2 or 5 times a power of ten) in its shortest form: 200, 5e6
    let factor = if k < 1e6 {
        format!("{k}")
    } else {
        format!("{k:e}")
    };
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    for (v, panel) in panels.iter().take(2).enumerate() {
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{} view, lateral x{factor}", ["x-z", "y-z"][v]),
                ("sans-serif", 16),
            )
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(
                -half * 1e3..half * 1e3,
                -0.02 * length * 1e3..1.05 * length * 1e3,
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(format!("{} times {factor} (mm)", ["x", "y"][v]))
            .y_desc("z (mm)")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let points = s.points.iter().map(|p| (1e3 * k * p[v], 1e3 * p[2]));
        chart
            .draw_series(LineSeries::new(
                points,
                ShapeStyle::from(&blue).stroke_width(3),
            ))
            .map_err(err)?;
        if let Some(end) = s.points.last() {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (1e3 * k * end[v], 1e3 * end[2]),
                    5,
                    red.filled(),
                )))
                .map_err(err)?;
        }
    }
    let (tk, tu) = view.unit;
    let r = 1.1 * view.span * tk;
    let mut path = ChartBuilder::on(&panels[2])
        .caption(format!("tip path, t = {:.4} s", s.time), ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(err)?;
    // a third of the frame wide: five labels, as many digits as their spacing needs
    let label = |v: &f64| crate::plot::tick_label(*v, 2.0 * r);
    path.configure_mesh()
        .x_desc(format!("tip x ({tu})"))
        .y_desc(format!("tip y ({tu})"))
        .x_labels(5)
        .y_labels(7)
        .x_label_formatter(&label)
        .y_label_formatter(&label)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    let so_far: Vec<(f64, f64)> = view
        .tip
        .iter()
        .take_while(|p| p.0 <= s.time)
        .map(|p| (tk * p.1, tk * p.2))
        .collect();
    path.draw_series(LineSeries::new(
        so_far.iter().copied(),
        ShapeStyle::from(&red).stroke_width(2),
    ))
    .map_err(err)?;
    if let Some(now) = so_far.last() {
        path.draw_series(std::iter::once(Circle::new(*now, 5, blue.filled())))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_are_round_and_swings_are_counted() {
        assert_eq!(round_factor(109.205), 100.0);
        assert_eq!(round_factor(2.7), 2.0);
        assert_eq!(round_factor(0.3), 1.0);
        assert_eq!(round_factor(58_000.0), 50_000.0);
        let tip: Vec<(f64, f64, f64)> = (0..10_000)
            .map(|i| {
                let t = i as f64 * 1e-5;
                (t, (2.0 * std::f64::consts::PI * 84.0 * t).sin(), 0.0)
            })
            .collect();
        assert!((swing_hz(&tip).unwrap() - 84.0).abs() < 0.5);
        // every palette index is in range, white stays white
        let idx = indexed(&[255, 255, 255, 31, 119, 180, 128, 128, 128]);
        let p = palette();
        assert_eq!(
            &p[3 * idx[0] as usize..3 * idx[0] as usize + 3],
            &[255, 255, 255]
        );
        assert!(idx.iter().all(|i| (*i as usize) < p.len() / 3));
    }

    /// A frame of the fiber's swing (tens of um at the tip of a 30 mm fiber, and a tip path
    /// of nm and of mm) renders readable labels in each of its three panels
    /// (`plot::tests::assert_readable`).
    #[test]
    fn rendered_frame_labels_are_distinct_and_apart() {
        use crate::plot::tests::{assert_readable, svg_texts, Label};
        crate::plot::register_font();
        let dir = std::env::temp_dir().join(format!("phrod-frame-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for amplitude in [2e-9, 20e-6, 3e-3] {
            let length = 0.03;
            let tip: Vec<(f64, f64, f64)> = (0..400)
                .map(|i| {
                    let t = i as f64 * 1e-4;
                    let w = 2.0 * std::f64::consts::PI * 84.0 * t;
                    (t, amplitude * w.cos(), 0.6 * amplitude * w.sin())
                })
                .collect();
            let points = (0..=20)
                .map(|j| {
                    let z = length * j as f64 / 20.0;
                    let shape = (z / length).powi(2);
                    [amplitude * shape, 0.6 * amplitude * shape, z]
                })
                .collect();
            let snapshot = Snapshot { time: 0.02, points };
            let k = round_factor(0.1 * length / amplitude);
            let view = View::new(&tip, length, k);
            let svg = dir.join(format!("frame{amplitude:e}.svg"));
            draw_frame(
                SVGBackend::new(&svg, FRAME).into_drawing_area(),
                &snapshot,
                &view,
            )
            .unwrap();
            let texts = svg_texts(&std::fs::read_to_string(&svg).unwrap());
            let small = texts.iter().map(|t| t.4).fold(f64::INFINITY, f64::min);
            let width = FRAME.0 as f64 / 3.0;
            for panel in 0..3 {
                // (the axis descriptions carry their unit in parentheses)
                let inside = |t: &&(f64, f64, &str, String, f64)| {
                    t.4 == small
                        && !t.3.is_empty()
                        && !t.3.contains(" (")
                        && (panel as f64 * width..(panel + 1) as f64 * width).contains(&t.0)
                };
                let row = texts
                    .iter()
                    .filter(|t| inside(t) && t.2 == "middle")
                    .map(|t| t.1)
                    .fold(0.0, f64::max);
                let x: Vec<Label> = texts
                    .iter()
                    .filter(|t| inside(t) && t.2 == "middle" && t.1 == row)
                    .map(|t| (t.0, t.3.clone(), t.4))
                    .collect();
                let y: Vec<Label> = texts
                    .iter()
                    .filter(|t| inside(t) && t.2 == "end")
                    .map(|t| (t.1, t.3.clone(), t.4))
                    .collect();
                let name = format!("frame of {amplitude:e} m, panel {panel}");
                assert_readable(&name, "x", &x);
                assert_readable(&name, "y", &y);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
