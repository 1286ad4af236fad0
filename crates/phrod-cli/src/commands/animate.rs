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

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

/// Write `out` (GIF) from the run folder `dir`; `exaggeration` scales the lateral motion in
/// the side views (None: so that the largest deflection shows as a tenth of the length).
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
        None if lateral > 0.0 => (0.1 * length / lateral).max(1.0),
        None => 1.0,
    };
    let tip_span = tip
        .iter()
        .map(|p| p.1.abs().max(p.2.abs()))
        .fold(0.0, f64::max)
        .max(1e-12);
    let (tk, tu) = crate::plot::length_unit(tip_span);
    crate::plot::register_font();
    let root = BitMapBackend::gif(out, (1080, 380), delay_ms)
        .map_err(err)
        .with_context(|| format!("creating {}", out.display()))?
        .into_drawing_area();
    let half = 0.15 * length;
    for s in &shapes {
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((1, 3));
        for (v, panel) in panels.iter().take(2).enumerate() {
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{} view, lateral x{k:.3e}", ["x-z", "y-z"][v]),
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
                .x_desc(format!("{} times {k:.3} (mm)", ["x", "y"][v]))
                .y_desc("z (mm)")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|p| (1e3 * k * p[v], 1e3 * p[2])),
                    ShapeStyle::from(&RGBColor(31, 119, 180)).stroke_width(3),
                ))
                .map_err(err)?;
        }
        let mut path = ChartBuilder::on(&panels[2])
            .caption(format!("tip path, t = {:.4} s", s.time), ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(
                -1.1 * tip_span * tk..1.1 * tip_span * tk,
                -1.1 * tip_span * tk..1.1 * tip_span * tk,
            )
            .map_err(err)?;
        path.configure_mesh()
            .x_desc(format!("tip x ({tu})"))
            .y_desc(format!("tip y ({tu})"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        path.draw_series(LineSeries::new(
            tip.iter()
                .take_while(|p| p.0 <= s.time)
                .map(|p| (tk * p.1, tk * p.2)),
            ShapeStyle::from(&RGBColor(214, 39, 40)).stroke_width(2),
        ))
        .map_err(err)?;
        root.present().map_err(err)?;
    }
    crate::ui::status(&format!(
        "{} frames ({} ms each, lateral motion x{k:.3e}) written to {}",
        shapes.len(),
        delay_ms,
        out.display()
    ));
    Ok(())
}
