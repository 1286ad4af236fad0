//! The plots of a sweep, one per metric: against the parameter (one axis, or zipped axes),
//! a heat map (a grid of two axes), histogram and empirical CDF (random draws). Points that
//! failed or hold no number for a metric are left out of its plot.

use crate::heatmap::{self, HeatMap};
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use phrod::sweep::spec::{Combine, Spacing};
use phrod::sweep::{PointStatus, Record, Sweep};
use std::path::Path;

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A file stem for a metric path.
fn stem(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect::<String>()
        .trim_matches('_')
        .to_string()
}

/// Write the plots into `dir` (created; earlier plots there removed).
pub fn write(sweep: &Sweep, records: &[Record], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for entry in std::fs::read_dir(dir)?.flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "png" || e == "svg") {
            std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    let ok: Vec<(&Record, Vec<Option<f64>>)> = records
        .iter()
        .filter(|r| r.status == PointStatus::Ok)
        .filter_map(|r| {
            let p = sweep.parameters(r.index).ok()?;
            Some((r, p.iter().map(number).collect()))
        })
        .collect();
    let columns = sweep.parameter_columns();
    let spec = &sweep.spec;
    for (m, metric) in sweep.metric_columns().iter().enumerate() {
        let value = |r: &Record| r.metrics[m].as_f64().filter(|x| x.is_finite());
        let name = stem(metric);
        if spec.random.is_some() {
            let mut v: Vec<f64> = ok.iter().filter_map(|(r, _)| value(r)).collect();
            if v.len() < 2 {
                continue;
            }
            v.sort_by(f64::total_cmp);
            distribution(
                sweep,
                metric,
                &v,
                &dir.join(format!("{name}_histogram")),
                &dir.join(format!("{name}_cdf")),
            )?;
            continue;
        }
        let log_x = spec.axes[0].spacing == Spacing::Log;
        // joined in the order of the parameter (the records come in the order the points
        // finished); a point without a number (failed, or no value for this metric) breaks the
        // line there
        let against = |others: &dyn Fn(&[Option<f64>]) -> bool| -> Vec<(f64, f64)> {
            let mut pts: Vec<(f64, f64)> = records
                .iter()
                .filter_map(|r| {
                    let p = sweep.parameters(r.index).ok()?;
                    let p: Vec<Option<f64>> = p.iter().map(number).collect();
                    if !others(&p) {
                        return None;
                    }
                    let y = if r.status == PointStatus::Ok {
                        value(r).unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    };
                    Some((p[0]?, y))
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            pts
        };
        if spec.axes.len() == 1 || spec.combine == Combine::Zip {
            let pts = against(&|_| true);
            let marked: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
            line_plot(
                sweep,
                metric,
                &columns[0],
                vec![
                    Series::line(metric.clone(), pts),
                    Series {
                        markers: true,
                        ..Series::line("points", marked)
                    },
                ],
                log_x,
                &dir.join(&name),
            )?;
        } else if spec.axes.len() == 2 {
            let xs: Vec<f64> = spec.axes[0].values.iter().filter_map(number).collect();
            let ys: Vec<f64> = spec.axes[1].values.iter().filter_map(number).collect();
            if xs.len() == spec.axes[0].values.len() && ys.len() == spec.axes[1].values.len() {
                let mut z = vec![vec![None; xs.len()]; ys.len()];
                for (r, _) in &ok {
                    let idx = spec.axis_indices(r.index / spec.samples());
                    z[idx[1]][idx[0]] = value(r);
                }
                heatmap::write(
                    &HeatMap {
                        title: format!("{}: {metric}", spec.name),
                        x_label: columns[0].clone(),
                        y_label: columns[1].clone(),
                        z_label: metric.clone(),
                        xs,
                        ys: ys.clone(),
                        z,
                    },
                    &dir.join(format!("{name}_map")),
                )?;
                if ys.len() <= 6 {
                    let series = ys
                        .iter()
                        .map(|y| {
                            Series::line(
                                format!("{} = {}", columns[1], heatmap::short(*y)),
                                against(&|p| p[1] == Some(*y)),
                            )
                        })
                        .collect();
                    line_plot(sweep, metric, &columns[0], series, log_x, &dir.join(&name))?;
                }
            }
        }
    }
    Ok(())
}

fn line_plot(
    sweep: &Sweep,
    metric: &str,
    x_label: &str,
    series: Vec<Series>,
    log_x: bool,
    stem: &Path,
) -> Result<()> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Ok(());
    }
    plot::write(
        &Plot {
            title: format!("{}: {metric}", sweep.spec.name),
            x_label: x_label.to_string(),
            y_label: metric.to_string(),
            series,
            equal_axes: false,
            log: (log_x, false),
        },
        stem,
    )
}

/// Histogram and empirical distribution function of the sorted values `v`.
fn distribution(sweep: &Sweep, metric: &str, v: &[f64], hist: &Path, cdf: &Path) -> Result<()> {
    let n = v.len();
    let (lo, hi) = (v[0], v[n - 1]);
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 40);
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0usize; bins];
    for x in v {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    // a staircase outline of the bars
    let mut outline = vec![(lo, 0.0)];
    for (b, c) in counts.iter().enumerate() {
        let (a, e) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        outline.extend([(a, *c as f64), (e, *c as f64)]);
    }
    outline.push((lo + bins as f64 * width, 0.0));
    plot::write(
        &Plot {
            title: format!("{}: {metric}, {n} points", sweep.spec.name),
            x_label: metric.to_string(),
            y_label: "points per bin".into(),
            series: vec![Series::line("histogram", outline)],
            equal_axes: false,
            log: (false, false),
        },
        hist,
    )?;
    let mut steps = Vec::with_capacity(2 * n);
    for (i, x) in v.iter().enumerate() {
        steps.push((*x, i as f64 / n as f64));
        steps.push((*x, (i + 1) as f64 / n as f64));
    }
    plot::write(
        &Plot {
            title: format!(
                "{}: {metric}, empirical distribution ({n} points)",
                sweep.spec.name
            ),
            x_label: metric.to_string(),
            y_label: "share of points at or below".into(),
            series: vec![Series::line("empirical CDF", steps)],
            equal_axes: false,
            log: (false, false),
        },
        cdf,
    )
}
