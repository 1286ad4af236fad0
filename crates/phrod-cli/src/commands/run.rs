//! `phrod run`: simulate a scenario and write its outputs.

use crate::output::{View, Watch};
use crate::plot::{self, length_unit, Plot, Series};
use anyhow::{bail, Context, Result};
use phrod::run::{RunOptions, RunStatus, RunSummary};
use phrod::scenario::Scenario;
use phrod::simulation::Sample;
use std::path::Path;

/// Run `scenario_path`, writing into `out`.
pub fn run(scenario: &Scenario, out: &Path, plots: bool) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let summary = simulate(scenario, out, plots, View::Alone)?.summary;
    crate::ui::status(&format!(
        "{}: {} steps, {:.3} s simulated in {:.3} s ({:.1} us/step, {:.2} Newton iterations/step), largest energy balance error {:.2e} J ({:.2e} of the largest energy of the run, {:.2e} J); outputs in {}",
        summary.name,
        summary.steps,
        summary.simulated_seconds,
        summary.wall_seconds,
        summary.microseconds_per_step,
        summary.newton_iterations as f64 / summary.steps.max(1) as f64,
        summary.energy.balance_max_abs_error,
        summary.energy.balance_max_rel_error,
        summary.energy.balance_reference_j,
        out.display()
    ));
    match &summary.status {
        RunStatus::Failed(msg) => {
            bail!("{msg} (results up to the failure are in {})", out.display())
        }
        RunStatus::Interrupted => bail!(
            "interrupted by {} at t = {} s after {} steps (results up to it are in {})",
            crate::interrupt::name(crate::interrupt::requested().unwrap_or(2)),
            summary.simulated_seconds,
            summary.steps,
            out.display()
        ),
        _ => {}
    }
    Ok(())
}

/// What a simulation returns besides its files.
pub struct RunOutput {
    /// The summary (also in summary.json).
    pub summary: RunSummary,
    /// The trajectory samples (also in trajectory.csv).
    pub samples: Vec<Sample>,
    /// The images of an imaged frame (also in `imaging_*.png`).
    pub images: Option<phrod::imaging::FrameImages>,
}

/// The plots `phrod run` may write, as .png and .svg.
pub const PLOTS: [&str; 10] = [
    "tip_displacement",
    "tip_vs_voltage",
    "energy",
    "energy_balance_error",
    "tip_path",
    "shapes",
    "tracking",
    "tracking_error",
    "closed_loop_energy",
    "path_xy",
];

/// Simulate and write trajectory.csv, shapes.csv, summary.json (by `phrod::run::run_to`) and
/// the plots, after removing the files of an earlier run in `out`, showing what `view` says.
pub fn simulate(scenario: &Scenario, out: &Path, plots: bool, view: View) -> Result<RunOutput> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    crate::output::clean(out, &[], &PLOTS)?;
    let mut watch = Watch::new(scenario.name(), scenario.steps(), view);
    let summary = phrod::run::run_to(out, scenario, &mut watch, &RunOptions::default());
    watch.finish();
    let summary = summary?;
    if plots && !watch.samples.is_empty() {
        write_plots(scenario, &watch, out)?;
    }
    Ok(RunOutput {
        summary,
        samples: std::mem::take(&mut watch.samples),
        images: watch.images.take(),
    })
}

fn write_plots(scenario: &Scenario, obs: &Watch, out: &Path) -> Result<()> {
    let s = &obs.samples;
    let grid = scenario.grid();
    let rest =
        phrod::rod::reconstruct::tip_position(&grid, &grid.rest_state(), &Default::default());
    let rest = [rest.x, rest.y, rest.z];
    let max = s
        .iter()
        .flat_map(|p| (0..3).map(move |c| (p.tip[c] - rest[c]).abs()))
        .fold(0.0, f64::max);
    let (k, unit) = length_unit(max);
    let comp = |c: usize| -> Vec<(f64, f64)> {
        s.iter()
            .map(|p| (p.time, k * (p.tip[c] - rest[c])))
            .collect()
    };
    let mut series = vec![Series::line("tip x", comp(0))];
    if s.iter().any(|p| p.tip[1] != rest[1]) {
        series.push(Series::line("tip y", comp(1)));
    }
    if max > 0.0 && s.iter().any(|p| (p.tip[2] - rest[2]).abs() > 1e-2 * max) {
        series.push(Series::line("tip z", comp(2)));
    }
    if s[0].piezo.is_some() {
        let piezo = |c: usize| -> Vec<(f64, f64)> {
            s.iter()
                .map(|p| (p.time, k * p.piezo.map_or(0.0, |q| q[c])))
                .collect()
        };
        series.push(Series::line("piezo x", piezo(0)));
        if s.iter().any(|p| p.piezo.is_some_and(|q| q[1] != 0.0)) {
            series.push(Series::line("piezo y", piezo(1)));
        }
        let loop_points: Vec<(f64, f64)> = s
            .iter()
            .map(|p| (p.voltage.map_or(0.0, |v| v[0]), k * (p.tip[0] - rest[0])))
            .collect();
        plot::write(
            &Plot {
                title: format!(
                    "{}: tip displacement against voltage (x axis)",
                    scenario.name()
                ),
                x_label: "applied voltage x (V)".into(),
                y_label: format!("tip displacement x ({unit})"),
                series: vec![Series::line("tip x", loop_points)],
                equal_axes: false,
                log: (false, false),
            },
            &out.join("tip_vs_voltage"),
        )?;
    }
    plot::write(
        &Plot {
            title: format!("{}: tip and piezo displacement", scenario.name()),
            x_label: "time (s)".into(),
            y_label: format!("displacement ({unit})"),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &out.join("tip_displacement"),
    )?;
    write_energy_plots(scenario, s, out)?;
    if s[0].reference.is_some() {
        write_control_plots(scenario, s, out)?;
    } else if s.iter().any(|p| p.tip[1] != rest[1]) {
        // motion in both lateral axes: the tip's path in the x-y plane
        plot::write(
            &Plot {
                title: format!("{}: tip path in the x-y plane", scenario.name()),
                x_label: format!("tip x ({unit})"),
                y_label: format!("tip y ({unit})"),
                series: vec![Series::line(
                    "tip",
                    s.iter()
                        .map(|p| (k * (p.tip[0] - rest[0]), k * (p.tip[1] - rest[1])))
                        .collect(),
                )],
                equal_axes: true,
                log: (false, false),
            },
            &out.join("tip_path"),
        )?;
    }
    if !obs.snapshots.is_empty() {
        write_shapes_plot(scenario, &obs.snapshots, out)?;
    }
    Ok(())
}

/// The energy ledger over the run and the balance error.
fn write_energy_plots(scenario: &Scenario, s: &[Sample], out: &Path) -> Result<()> {
    let top = s
        .iter()
        .map(|p| p.stored.abs().max(p.dissipated.abs()).max(p.supplied.abs()))
        .fold(0.0, f64::max);
    let (ke, eu) = plot::energy_unit(top);
    let e = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        s.iter().map(|p| (p.time, ke * f(p))).collect()
    };
    plot::write(
        &Plot {
            title: format!("{}: energy ledger", scenario.name()),
            x_label: "time (s)".into(),
            y_label: format!("energy ({eu})"),
            series: vec![
                // drawn first and wide: the stored energy, drawn on it, shows the balance
                Series::wide(
                    "H(0) + supplied - dissipated",
                    e(&|p| s[0].stored + p.supplied - p.dissipated),
                ),
                Series::line("stored H", e(&|p| p.stored)),
                Series::line("dissipated", e(&|p| p.dissipated)),
                Series::line("supplied", e(&|p| p.supplied)),
            ],
            equal_axes: false,
            log: (false, false),
        },
        &out.join("energy"),
    )?;
    let worst = s.iter().map(|p| p.balance_error.abs()).fold(0.0, f64::max);
    plot::write(
        &Plot {
            title: format!(
                "{}: energy balance error (largest {worst:.2e} J, {:.1e} of the largest energy)",
                scenario.name(),
                if top > 0.0 { worst / top } else { 0.0 }
            ),
            x_label: "time (s)".into(),
            y_label: "H(t) - H(0) + D(t) - S(t) (J)".into(),
            series: vec![Series::line(
                "balance error",
                s.iter().map(|p| (p.time, p.balance_error)).collect(),
            )],
            equal_axes: false,
            log: (false, false),
        },
        &out.join("energy_balance_error"),
    )?;
    Ok(())
}

/// The centerline snapshots (the first six), in the plane of largest motion.
fn write_shapes_plot(
    scenario: &Scenario,
    snapshots: &[(f64, Vec<[f64; 3]>)],
    out: &Path,
) -> Result<()> {
    let maxd = snapshots
        .iter()
        .flat_map(|(_, pts)| pts.iter().map(|p| p[0].abs().max(p[1].abs())))
        .fold(0.0, f64::max);
    let (kd, ud) = length_unit(maxd);
    let (kz, uz) = length_unit(scenario.rod().length);
    let series = snapshots
        .iter()
        .map(|(t, pts)| {
            // plane of largest motion: x unless y dominates
            Series::line(
                format!("t = {t:.4} s"),
                pts.iter()
                    .map(|p| (kz * p[2], kd * (p[0] + p[1])))
                    .collect(),
            )
        })
        .take(6)
        .collect();
    plot::write(
        &Plot {
            title: format!("{}: centerline snapshots", scenario.name()),
            x_label: format!("axial position z ({uz})"),
            y_label: format!("lateral displacement x + y ({ud})"),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &out.join("shapes"),
    )?;
    Ok(())
}

fn write_control_plots(scenario: &Scenario, s: &[Sample], out: &Path) -> Result<()> {
    let um = 1e6;
    let (kh, hu) = plot::energy_unit(
        s.iter()
            .map(|p| p.closed_loop_energy.unwrap_or(0.0).abs())
            .fold(0.0, f64::max),
    );
    let r = |p: &Sample, a: usize| p.reference.map_or(0.0, |r| r[a]);
    let mut series = Vec::new();
    let mut errors = Vec::new();
    for (a, name) in [(0usize, "x"), (1, "y")] {
        if s.iter().all(|p| r(p, a) == 0.0 && p.tip[a].abs() < 1e-12) {
            continue;
        }
        series.push(Series::line(
            format!("tip {name}"),
            s.iter().map(|p| (p.time, um * p.tip[a])).collect(),
        ));
        series.push(Series::line(
            format!("reference {name}"),
            s.iter().map(|p| (p.time, um * r(p, a))).collect(),
        ));
        errors.push(Series::line(
            format!("error {name}"),
            s.iter()
                .map(|p| (p.time, um * (r(p, a) - p.tip[a])))
                .collect(),
        ));
    }
    plot::write(
        &Plot {
            title: format!("{}: tip against reference", scenario.name()),
            x_label: "time (s)".into(),
            y_label: "tip position (um)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &out.join("tracking"),
    )?;
    plot::write(
        &Plot {
            title: format!("{}: tracking error", scenario.name()),
            x_label: "time (s)".into(),
            y_label: "reference - tip (um)".into(),
            series: errors,
            equal_axes: false,
            log: (false, false),
        },
        &out.join("tracking_error"),
    )?;
    plot::write(
        &Plot {
            title: format!("{}: closed-loop energy H_cl (eq. 42)", scenario.name()),
            x_label: "time (s)".into(),
            y_label: format!("H_cl ({hu})"),
            series: vec![Series::line(
                "H_cl",
                s.iter()
                    .map(|p| (p.time, kh * p.closed_loop_energy.unwrap_or(0.0)))
                    .collect(),
            )],
            equal_axes: false,
            log: (false, false),
        },
        &out.join("closed_loop_energy"),
    )?;
    let mut refs: Vec<(f64, f64)> = s.iter().map(|p| (um * r(p, 0), um * r(p, 1))).collect();
    refs.dedup();
    plot::write(
        &Plot {
            title: format!("{}: tip path in the x-y plane", scenario.name()),
            x_label: "x (um)".into(),
            y_label: "y (um)".into(),
            series: vec![
                Series::line(
                    "tip",
                    s.iter().map(|p| (um * p.tip[0], um * p.tip[1])).collect(),
                ),
                Series {
                    markers: true,
                    ..Series::line("reference", refs)
                },
            ],
            equal_axes: true,
            log: (false, false),
        },
        &out.join("path_xy"),
    )?;
    Ok(())
}
