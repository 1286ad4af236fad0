//! `phrod identify`: fit parameters to measured data; `phrod synthesize`: make synthetic data.

use crate::output::write_json;
use crate::plot::{self, Plot, Series};
use anyhow::{bail, Context, Result};
use phrod::identify::{identify_with_hooks, FitReport, IdentifyConfig, IdentifyError, Quantity};
use phrod::scenario::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Run an identification described by `config_path`, writing the report into `out`; returns
/// the report. With `speak` false (inside `phrod reproduce`, which says one line per run) it
/// prints neither progress nor the table of results.
pub fn run(config_path: &Path, out: &Path, speak: bool) -> Result<FitReport> {
    let IdentifyConfig {
        experiments,
        parameters: params,
        settings,
    } = IdentifyConfig::load(config_path)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    clean_earlier(out)?;
    let start = Instant::now();
    let bar = if speak && crate::ui::interactive() {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} [identify] {msg} {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let next_line = std::sync::atomic::AtomicUsize::new(1);
    let progress = |sims: usize, cost: f64| {
        bar.set_message(format!("{sims} simulations, cost {cost:.6e}"));
        bar.tick();
        // off a terminal: a line at 1, 2, 4, 8, ... simulations
        let next = next_line.load(std::sync::atomic::Ordering::Relaxed);
        if speak && !crate::ui::interactive() && sims >= next {
            next_line.store(2 * next.max(sims), std::sync::atomic::Ordering::Relaxed);
            crate::ui::progress_line(&format!(
                "[identify] {sims} simulations, cost {cost:.6e}, {:.1} s",
                start.elapsed().as_secs_f64()
            ));
        }
    };
    let result = identify_with_hooks(
        &experiments,
        &params,
        &settings,
        &progress,
        Some(crate::interrupt::stop_flag()),
    );
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let report = match result {
        Err(IdentifyError::Interrupted { simulations }) => {
            write_json(
                &out.join("report.json"),
                &serde_json::json!({
                    "status": "interrupted",
                    "simulations": simulations,
                    "wall_seconds": seconds,
                }),
            )?;
            bail!(
                "identification interrupted after {simulations} simulations ({seconds:.1} s); report.json in {} says so",
                out.display()
            );
        }
        other => other?,
    };
    write_json(
        &out.join("report.json"),
        &serde_json::json!({ "status": "completed", "report": &report, "wall_seconds": seconds }),
    )?;
    std::fs::write(out.join("identified.toml"), &report.toml_fragment)?;
    write_fit_plots(&experiments, &report, out)?;
    if speak {
        print_report(&report, seconds, out);
    }
    Ok(report)
}

/// Measured against the identified model, for every experiment and signal.
fn write_fit_plots(
    experiments: &[phrod::identify::Experiment],
    report: &FitReport,
    out: &Path,
) -> Result<()> {
    // (the model's outputs at the optimum, as the report's fits computed them)
    for (e, fit) in experiments.iter().zip(&report.experiments) {
        for (sig, m) in e.data.signals.iter().zip(&fit.model) {
            plot::write(
                &Plot {
                    title: format!(
                        "{}: {} measured and identified model",
                        e.name,
                        sig.quantity.name()
                    ),
                    x_label: "time (s)".into(),
                    y_label: format!("{} (um)", sig.quantity.name()),
                    series: vec![
                        Series::line(
                            "measured",
                            e.data
                                .time
                                .iter()
                                .zip(&sig.values)
                                .map(|(t, v)| (*t, 1e6 * v))
                                .collect(),
                        ),
                        Series::line(
                            "model",
                            e.data
                                .time
                                .iter()
                                .zip(m)
                                .map(|(t, v)| (*t, 1e6 * v))
                                .collect(),
                        ),
                    ],
                    equal_axes: false,
                    log: (false, false),
                },
                &out.join(format!("{}_{}", e.name, sig.quantity.name())),
            )?;
        }
    }
    Ok(())
}

/// The identified parameters, each experiment's fit and how the fit ended, on stderr.
fn print_report(report: &FitReport, seconds: f64, out: &Path) {
    crate::ui::status(&format!(
        "{:<36} {:>14} {:>14} {:>12}  identifiable",
        "parameter", "initial", "identified", "rel. std"
    ));
    for p in &report.parameters {
        crate::ui::status(&format!(
            "{:<36} {:>14.6e} {:>14.6e} {:>12.2e}  {}",
            p.name,
            p.initial,
            p.value,
            p.relative_std_error,
            if p.identifiable {
                "yes"
            } else if p.at_bound {
                "NO (on a bound of its range)"
            } else {
                "NO (no effect on the data or correlated)"
            }
        ));
    }
    for f in &report.experiments {
        let fits: Vec<String> = f
            .fit_percent
            .iter()
            .map(|(q, v)| format!("{} {v:.1} %", q.name()))
            .collect();
        crate::ui::status(&format!("{} ({}): fit {}", f.name, f.role, fits.join(", ")));
    }
    crate::ui::status(&format!(
        "{}; {} simulations in {seconds:.1} s; report in {}",
        report.termination,
        report.simulations,
        out.display()
    ));
}

/// Remove what an earlier identification left in `out`: its report, its TOML fragment and its
/// measured-against-model plots (`<experiment>_<signal>.png/.svg`).
fn clean_earlier(out: &Path) -> Result<()> {
    crate::output::clean(out, &["report.json", "identified.toml"], &[])?;
    let signals = ["tip_x", "tip_y", "piezo_x", "piezo_y"];
    for entry in std::fs::read_dir(out)? {
        let path = entry?.path();
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        let ext = path.extension().map(|s| s.to_string_lossy().into_owned());
        if let (Some(stem), Some("png" | "svg")) = (stem, ext.as_deref()) {
            if signals.iter().any(|s| stem.ends_with(&format!("_{s}"))) {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing the earlier {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// Simulate `scenario_path` and write its `signals` with Gaussian noise (`noise` times each
/// signal's spread, seeded) as a measured-data CSV in `unit`.
pub fn synthesize(
    scenario_path: &Path,
    out: &PathBuf,
    signals: &str,
    noise: f64,
    seed: u64,
    unit: &str,
) -> Result<()> {
    let scenario = Scenario::load(scenario_path)?;
    let scale = match unit {
        "m" => 1.0,
        "mm" => 1e3,
        "um" => 1e6,
        other => bail!("--unit must be m, mm or um, got {other}"),
    };
    let quantities: Vec<Quantity> = signals
        .split(',')
        .map(|s| match s.trim() {
            "tip_x" => Ok(Quantity::TipX),
            "tip_y" => Ok(Quantity::TipY),
            "piezo_x" => Ok(Quantity::PiezoX),
            "piezo_y" => Ok(Quantity::PiezoY),
            other => Err(anyhow::anyhow!(
                "unknown signal `{other}` (tip_x, tip_y, piezo_x, piezo_y)"
            )),
        })
        .collect::<Result<_>>()?;
    let data = phrod::identify::synthesize(&scenario, &quantities, noise, seed)?;
    let mut f =
        std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let header: Vec<String> = std::iter::once("time_s".to_string())
        .chain(quantities.iter().map(|q| format!("{}_{unit}", q.name())))
        .collect();
    writeln!(f, "{}", header.join(","))?;
    for (i, t) in data.time.iter().enumerate() {
        let row: Vec<String> = std::iter::once(format!("{t:.9e}"))
            .chain(
                data.signals
                    .iter()
                    .map(|s| format!("{:.9e}", scale * s.values[i])),
            )
            .collect();
        writeln!(f, "{}", row.join(","))?;
    }
    crate::ui::status(&format!(
        "{}: {} rows of {} written to {} (synthetic: {:.1} % noise, seed {seed})",
        scenario.name(),
        data.time.len(),
        signals,
        out.display(),
        100.0 * noise
    ));
    Ok(())
}
