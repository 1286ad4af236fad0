//! `phrod margins`: the sampled loop linearized — closed-loop eigenvalues, gain and phase
//! margins, sensitivity peak, the K~ where the loop loses stability and the eigenvalues
//! against K~.

use crate::output::write_json;
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use phrod::margins::SampledLoop;
use phrod::robustness::{DesignCheck, RobustnessReport, StableRegion};
use phrod::scenario::Scenario;
use std::path::Path;

/// K~ values of the locus (six per decade over four decades).
const LOCUS_POINTS: usize = 25;

/// Cells per side of the stable-region plot.
const REGION_POINTS: usize = 21;

/// Print the margins (or `json`), and with `out` write margins.json and the locus plots;
/// with `check`, the design check over the uncertainty box too (and its stable region).
pub fn run(
    scenario: &Scenario,
    json: bool,
    out: Option<&Path>,
    check: Option<&DesignCheck>,
) -> Result<()> {
    // the eigenvalue problems are a few hundred wide: faer's threads only wait on each other
    // (1.34 s of wall against 0.86 s of CPU at 20 cells); one thread is faster
    faer::set_global_parallelism(faer::Par::Seq);
    let lin = SampledLoop::new(scenario)?;
    let k = lin.k_tilde();
    let report = lin.report(k)?;
    // the locus: K~ over two decades either side of the scenario's (or 1 N/m for 0)
    let center = if k > 0.0 { k } else { 1.0 };
    let ks: Vec<f64> = (0..LOCUS_POINTS)
        .map(|i| center * 10f64.powf(-2.0 + 4.0 * i as f64 / (LOCUS_POINTS - 1) as f64))
        .collect();
    let locus = lin.locus(&ks)?;
    let radii: Vec<(f64, f64)> = locus
        .iter()
        .map(|(k, v)| (*k, v.first().map_or(0.0, |z| z.norm())))
        .collect();
    // the first change of stability along the locus, refined
    let limit = match radii.windows(2).find(|w| (w[0].1 < 1.0) != (w[1].1 < 1.0)) {
        Some(w) => lin.stability_limit(w[0].0, w[1].0)?,
        None => None,
    };
    let robustness = check.map(|c| robustness(c, out.is_some())).transpose()?;
    let mut summary = serde_json::json!({
        "scenario": scenario.name(),
        "loop": report,
        "stability_limit_k_tilde_n_per_m": limit,
        "locus": radii.iter().map(|(k, r)| serde_json::json!({"k_tilde_n_per_m": k, "spectral_radius": r})).collect::<Vec<_>>(),
        "convention": "loop broken at each axis' commanded voltage with the other axis open, L = -K P; K~ in N/m",
    });
    if let Some((r, region)) = &robustness {
        summary["uncertainty"] = serde_json::json!({
            "box": scenario.control().as_ref().and_then(|c| c.uncertainty.as_ref()),
            "report": r,
            "stable_region": region,
            "convention": "the plant perturbed, the controller on the nominal model; deviations relative (value / nominal - 1)",
        });
    }
    if json {
        crate::ui::outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_margins(scenario, &report, k, limit, &ks);
        if let Some((r, _)) = &robustness {
            print_robustness(r);
        }
    }
    if let Some(dir) = out {
        write_files(dir, scenario, &summary, k, &ks, &radii, &locus)?;
        if let Some((_, Some(region))) = &robustness {
            write_region(scenario.name(), region, &dir.join("stable_region"))?;
        }
    }
    Ok(())
}

/// The design check over the box, and its stable region if `region`; progress on stderr.
fn robustness(
    check: &DesignCheck,
    region: bool,
) -> Result<(RobustnessReport, Option<StableRegion>)> {
    let total = check.points().len()
        + if region {
            REGION_POINTS * REGION_POINTS
        } else {
            0
        };
    let bar = if crate::ui::interactive() {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} loops [uncertainty] {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tenths = std::sync::Mutex::new(crate::ui::Tenths::default());
    let tick = || {
        bar.inc(1);
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Ok(mut t) = tenths.lock() {
            t.update("uncertainty", d, total, "of the loops linearized");
        }
    };
    let report = check.run(&tick)?;
    let region = region
        .then(|| check.stable_region(REGION_POINTS, &tick))
        .transpose()?;
    bar.finish_and_clear();
    Ok((report, region))
}

/// The design check in a few lines.
fn print_robustness(r: &RobustnessReport) {
    let count = |kind: &str| r.points.iter().filter(|p| p.point.kind == kind).count();
    let worst = &r.points[r.worst];
    crate::ui::outln!(
        "  over [control.uncertainty] ({} points: the nominal, {} vertices, {} random): {:.1} % stable{}",
        r.points.len(),
        count("vertex"),
        count("random"),
        100.0 * r.stable_fraction,
        if r.robustly_stable { " (robustly stable)" } else { "" }
    );
    crate::ui::outln!(
        "  worst point: spectral radius {:.6} ({}) at {}",
        worst.spectral_radius,
        if worst.stable { "stable" } else { "unstable" },
        worst.point.describe()
    );
    let opt =
        |v: Option<f64>, unit: &str| v.map_or("none".to_string(), |x| format!("{x:.4} {unit}"));
    crate::ui::outln!(
        "  over the stable points: smallest gain margin {}, phase margin of smallest magnitude {}",
        opt(r.worst_gain_margin_db, "dB"),
        opt(r.worst_phase_margin_deg, "deg")
    );
}

/// The picture of a stable region at `stem` (.png and .svg): the spectral radius over the
/// stiffness and force-factor errors, unstable cells gray, titled `name`.
pub(crate) fn write_region(name: &str, region: &StableRegion, stem: &Path) -> Result<()> {
    let unstable = region
        .spectral_radius
        .iter()
        .flatten()
        .filter(|v| **v >= 1.0)
        .count();
    crate::heatmap::write(
        &crate::heatmap::HeatMap {
            title: format!(
                "{name}: loop under plant errors (gray: unstable, {unstable} of {} cells)",
                region.stiffness.len() * region.force_factor.len(),
            ),
            x_label: "tube stiffness error dK/K (%)".into(),
            y_label: "force-factor error dk_f/k_f (%)".into(),
            z_label: "spectral radius (1)".into(),
            xs: region.stiffness.iter().map(|v| 100.0 * v).collect(),
            ys: region.force_factor.iter().map(|v| 100.0 * v).collect(),
            z: region
                .spectral_radius
                .iter()
                .map(|row| row.iter().map(|v| (*v < 1.0).then_some(*v)).collect())
                .collect(),
        },
        stem,
    )
}

/// The loop's margins on stdout, a line per axis, and where it changes stability.
fn print_margins(
    scenario: &Scenario,
    report: &phrod::margins::LoopReport,
    k: f64,
    limit: Option<f64>,
    ks: &[f64],
) {
    crate::ui::outln!(
        "{}: sampled loop at {} Hz, K~ = {k} N/m: spectral radius {:.6} ({})",
        scenario.name(),
        1.0 / report.period_s,
        report.spectral_radius,
        if report.stable { "stable" } else { "unstable" }
    );
    for (a, m) in report.axes.iter().enumerate() {
        let opt =
            |v: Option<f64>, unit: &str| v.map_or("none".to_string(), |x| format!("{x:.4} {unit}"));
        crate::ui::outln!(
            "  axis {}: gain margin {} at {}, phase margin {} at {}, sensitivity peak {:.3} at {:.3} Hz",
            ["x", "y"][a],
            opt(m.gain_margin_db, "dB"),
            opt(m.gain_margin_hz, "Hz"),
            opt(m.phase_margin_deg, "deg"),
            opt(m.phase_margin_hz, "Hz"),
            m.sensitivity_peak,
            m.sensitivity_peak_hz
        );
    }
    if report.stable
        && report
            .axes
            .iter()
            .any(|m| m.phase_margin_deg.is_some_and(|p| p < 0.0))
    {
        crate::ui::outln!(
            "  (a negative phase margin on a stable loop: |L| crosses 1 at several frequencies and the nearest crossing lies past -1 without encircling it; stability is the eigenvalues')"
        );
    }
    match limit {
        Some(l) => crate::ui::outln!(
            "  the loop changes stability at K~ = {l:.6} N/m ({:.1} mN/m)",
            1e3 * l
        ),
        None => crate::ui::outln!(
            "  no change of stability for K~ from {:.3e} to {:.3e} N/m",
            ks[0],
            ks[ks.len() - 1]
        ),
    }
}

/// margins.json and the plots of the spectral radius and of the eigenvalues against K~.
fn write_files(
    dir: &Path,
    scenario: &Scenario,
    summary: &serde_json::Value,
    k: f64,
    ks: &[f64],
    radii: &[(f64, f64)],
    locus: &[(f64, Vec<faer::c64>)],
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    crate::output::clean(
        dir,
        &["margins.json"],
        &["spectral_radius", "eigenvalues", "stable_region"],
    )?;
    write_json(&dir.join("margins.json"), summary)?;
    let mut series = vec![
        Series {
            markers: true,
            ..Series::line("spectral radius", radii.to_vec())
        },
        Series::line(
            "stability limit (1)",
            vec![(ks[0], 1.0), (ks[ks.len() - 1], 1.0)],
        ),
    ];
    if k > 0.0 {
        series.push(Series::line(
            "scenario's K~",
            vec![
                (k, radii.iter().map(|r| r.1).fold(f64::INFINITY, f64::min)),
                (k, radii.iter().map(|r| r.1).fold(0.0, f64::max)),
            ],
        ));
    }
    plot::write(
        &Plot {
            title: format!(
                "{}: largest closed-loop eigenvalue modulus against K~",
                scenario.name()
            ),
            x_label: "K~ (N/m)".into(),
            y_label: "spectral radius (1)".into(),
            series,
            equal_axes: false,
            log: (true, false),
        },
        &dir.join("spectral_radius"),
    )?;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|d| {
            let t = (d as f64).to_radians();
            (t.cos(), t.sin())
        })
        .collect();
    let mut pts = Vec::new();
    for (_, vals) in locus {
        pts.extend(vals.iter().take(12).map(|z| (z.re, z.im)));
    }
    plot::write(
        &Plot {
            title: format!(
                "{}: dominant closed-loop eigenvalues, K~ from {:.2e} to {:.2e} N/m",
                scenario.name(),
                ks[0],
                ks[ks.len() - 1]
            ),
            x_label: "Re z".into(),
            y_label: "Im z".into(),
            series: vec![
                Series::line("unit circle", circle),
                Series {
                    markers: true,
                    ..Series::line("eigenvalues", pts)
                },
            ],
            equal_axes: true,
            log: (false, false),
        },
        &dir.join("eigenvalues"),
    )?;
    Ok(())
}
