//! Heat maps of a value over a grid of two parameters (PNG and SVG), with a color bar; cells
//! without a value are drawn gray.

use crate::plot::tick_label;
use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A value on a grid of two parameters.
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// Name (and unit) of the horizontal parameter.
    pub x_label: String,
    /// Name (and unit) of the vertical parameter.
    pub y_label: String,
    /// Name (and unit) of the value.
    pub z_label: String,
    /// Values of the horizontal parameter (one per column).
    pub xs: Vec<f64>,
    /// Values of the vertical parameter (one per row).
    pub ys: Vec<f64>,
    /// `z[j][i]`: the value at (xs[i], ys[j]), if any.
    pub z: Vec<Vec<Option<f64>>>,
}

/// The viridis-like color of `t` in [0, 1] (dark blue through green to yellow), linear between
/// five anchors.
fn color(t: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let t = t.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let i = (t.floor() as usize).min(ANCHORS.len() - 2);
    let f = t - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A parameter value in at most four significant digits (trailing zeros dropped).
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

use crate::plot::drawing_error as err;

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, map: &HeatMap) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(820);
    let values: Vec<f64> = map.z.iter().flatten().flatten().copied().collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (
            lo - 0.5 * lo.abs().max(1e-300),
            hi + 0.5 * hi.abs().max(1e-300),
        )
    } else {
        (0.0, 1.0)
    };
    // cell i spans [i - 1/2, i + 1/2], so the axis's integer key points are cell centres
    let (nx, ny) = (map.xs.len(), map.ys.len());
    let span_of = |n: usize| -0.5..(n.max(1) as f64 - 0.5);
    let mut chart = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(span_of(nx), span_of(ny))
        .map_err(err)?;
    // the value of the cell whose centre a key point is, blank between centres
    let label = |vals: &[f64], v: f64| -> String {
        let i = v.round();
        match vals.get(i as usize) {
            Some(x) if (v - i).abs() < 1e-9 && i >= 0.0 => short(*x),
            _ => String::new(),
        }
    };
    let xl = |v: &f64| label(&map.xs, *v);
    let yl = |v: &f64| label(&map.ys, *v);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 16))
        .x_labels(nx.clamp(2, 12))
        .y_labels(ny.clamp(2, 12))
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .draw()
        .map_err(err)?;
    for (j, row) in map.z.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            let fill = match v {
                Some(v) => color((v - lo) / (hi - lo)).filled(),
                None => RGBColor(200, 200, 200).filled(),
            };
            let (x, y) = (i as f64, j as f64);
            let cell = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
            chart
                .draw_series(std::iter::once(Rectangle::new(cell, fill)))
                .map_err(err)?;
        }
    }
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(46)
        .margin_bottom(57)
        .margin_right(12)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let span = hi - lo;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&map.z_label)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&|v| tick_label(*v, span))
        .draw()
        .map_err(err)?;
    let steps = 100;
    scale
        .draw_series((0..steps).map(|k| {
            let a = lo + span * k as f64 / steps as f64;
            let b = lo + span * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                color(k as f64 / (steps - 1) as f64).filled(),
            )
        }))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Write `map` to `stem.png` and `stem.svg`.
pub fn write(map: &HeatMap, stem: &Path) -> Result<()> {
    crate::plot::register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    const SIZE: (u32, u32) = (960, 600);
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        map,
    )
    .with_context(|| format!("drawing {}", png.display()))?;
    crate::plot::write_png(&png, SIZE, &rgb)?;
    draw(SVGBackend::new(&svg, SIZE).into_drawing_area(), map)
        .with_context(|| format!("writing {}", svg.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::tests::{assert_readable, svg_texts, Label};

    /// The heat maps phrod draws (a stable region of 3, 11 and 41 steps a side, a colour scale
    /// over a narrow range of spectral radii, one over a wide one, unstable cells included)
    /// render readable labels: under the cells, left of them and along the colour scale
    /// (`plot::tests::assert_readable`).
    #[test]
    fn rendered_labels_are_distinct_and_apart() {
        let dir = std::env::temp_dir().join(format!("phrod-heat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (n, lo, hi) in [
            (3, 0.2, 1.7),
            (11, 0.99974, 0.9999),
            (41, 0.999862, 0.999928),
        ] {
            let axis: Vec<f64> = (0..n)
                .map(|i| -10.0 + 20.0 * i as f64 / (n - 1) as f64)
                .collect();
            let z = (0..n)
                .map(|j| {
                    (0..n)
                        .map(|i| {
                            let v = lo + (hi - lo) * (i + j) as f64 / (2 * n - 2) as f64;
                            (v < 1.0).then_some(v)
                        })
                        .collect()
                })
                .collect();
            let map = HeatMap {
                title: format!("{n} x {n}"),
                x_label: "x (%)".into(),
                y_label: "y (%)".into(),
                z_label: "z (1)".into(),
                xs: axis.clone(),
                ys: axis,
                z,
            };
            let stem = dir.join(format!("map{n}"));
            write(&map, &stem).unwrap();
            let texts = svg_texts(&std::fs::read_to_string(stem.with_extension("svg")).unwrap());
            let name = format!("{n} x {n}");
            // the colour scale's labels are the smallest font, the cells' the next
            let mut sizes: Vec<f64> = texts.iter().map(|t| t.4).collect();
            sizes.sort_by(f64::total_cmp);
            sizes.dedup();
            let (small, cells) = (sizes[0], sizes[1]);
            let pick = |size: f64, anchor: &str| -> Vec<&(f64, f64, &str, String, f64)> {
                texts
                    .iter()
                    .filter(|t| t.4 == size && t.2 == anchor && !t.3.is_empty())
                    .collect()
            };
            let row = pick(cells, "middle")
                .iter()
                .map(|t| t.1)
                .fold(0.0, f64::max);
            let x: Vec<Label> = pick(cells, "middle")
                .into_iter()
                .filter(|t| t.1 == row)
                .map(|t| (t.0, t.3.clone(), t.4))
                .collect();
            let y: Vec<Label> = pick(cells, "end")
                .into_iter()
                .map(|t| (t.1, t.3.clone(), t.4))
                .collect();
            let scale: Vec<Label> = pick(small, "end")
                .into_iter()
                .map(|t| (t.1, t.3.clone(), t.4))
                .collect();
            assert_readable(&name, "x", &x);
            assert_readable(&name, "y", &y);
            assert_readable(&name, "colour scale", &scale);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
