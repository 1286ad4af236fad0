//! The fiber on the piezo tube without feedback: the releases of Fig. 5, the tube step of
//! Fig. 8, the sine loops of Fig. 9 and the resonant Lissajous scan.

use super::{picture, run_named, Claim, Figure, Root};
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use phrod::rod::reference::fit_percent;
use phrod::scenario::overrides::Override;
use phrod::scenario::Scenario;
use std::path::Path;

const FIG05: [(&str, &str); 3] = [
    (
        "fig05_release_60V",
        include_str!("../../../../../examples/paper/fig05_release_60V.toml"),
    ),
    (
        "fig05_release_80V",
        include_str!("../../../../../examples/paper/fig05_release_80V.toml"),
    ),
    (
        "fig05_release_100V",
        include_str!("../../../../../examples/paper/fig05_release_100V.toml"),
    ),
];
const FIG08: &str = include_str!("../../../../../examples/paper/fig08_piezo_step_200V.toml");
const FIG09: [(&str, &str); 4] = [
    (
        "fig09_sine_0.5Hz",
        include_str!("../../../../../examples/paper/fig09_sine_0.5Hz.toml"),
    ),
    (
        "fig09_sine_1Hz",
        include_str!("../../../../../examples/paper/fig09_sine_1Hz.toml"),
    ),
    (
        "fig09_sine_2Hz",
        include_str!("../../../../../examples/paper/fig09_sine_2Hz.toml"),
    ),
    (
        "fig09_sine_5Hz",
        include_str!("../../../../../examples/paper/fig09_sine_5Hz.toml"),
    ),
];

/// One row of a figure's table: the paper's claim beside ours.
pub(super) fn fig05(root: &Root) -> Result<Figure> {
    let dir = root.join("fig05");
    let mut series = Vec::new();
    let mut amplitudes = Vec::new();
    let mut energy = Vec::new();
    let mut zeta = 0.0;
    for (name, text) in FIG05 {
        let out = run_named(root, text, name, &dir.join(name), |_| vec![])?;
        // amplitude of the free fiber swing after the piezo transient (t > 50 ms)
        let late: Vec<&phrod::simulation::Sample> =
            out.samples.iter().filter(|s| s.time > 0.05).collect();
        let amp = late.iter().map(|s| s.tip[0].abs()).fold(0.0, f64::max);
        amplitudes.push(amp);
        // logarithmic decrement of the peaks between 50 ms and the end
        let peaks: Vec<(f64, f64)> = late
            .windows(3)
            .filter(|w| {
                w[1].tip[0] > w[0].tip[0] && w[1].tip[0] >= w[2].tip[0] && w[1].tip[0] > 0.5 * amp
            })
            .map(|w| (w[1].time, w[1].tip[0]))
            .collect();
        if let (Some(a), Some(b)) = (peaks.first(), peaks.last()) {
            let cycles = (peaks.len() - 1).max(1) as f64;
            let delta = (a.1 / b.1).ln() / cycles;
            zeta =
                delta / (4.0 * std::f64::consts::PI * std::f64::consts::PI + delta * delta).sqrt();
        }
        series.push(Series::line(
            name.trim_start_matches("fig05_release_"),
            out.samples
                .iter()
                .map(|s| (s.time, 1e6 * s.tip[0]))
                .collect(),
        ));
        energy.push((name.to_string(), out.summary.energy.balance_max_rel_error));
    }
    plot::write(
        &Plot {
            title: "Fig. 5: fiber tip after release of the piezo from 60, 80, 100 V".into(),
            x_label: "time (s)".into(),
            y_label: "tip displacement x (um)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig05_release"),
    )?;
    let ratio = (amplitudes[1] / amplitudes[0], amplitudes[2] / amplitudes[0]);
    Ok(Figure {
        id: "fig05".into(),
        title: "Fig. 5: release of the piezo-driven fiber".into(),
        plots: vec![picture("fig05/fig05_release.png", "Tip of the piezo-driven fiber released from the hold voltages: the model against the measured-like releases at each voltage.")],
        claims: vec![
            Claim {
                claim: "identified model fits the measured release (5 V / 100 V)".into(),
                paper: "fit over 90 % (validation 88 %)".into(),
                ours: "no measured data here: damping is the zeta1 = 0.005 preset, to be identified from data".into(),
                agree: false,
                partly: false,
 synthetic: false,
                note: "the measurements of the paper are not public; the identification issue fits damping to user data".into(),
            },
            Claim {
                claim: "responses scale with the voltage (3 : 4 : 5 V)".into(),
                paper: "60 : 80 : 100 V".into(),
                ours: format!("late swing amplitudes 1 : {:.3} : {:.3}", ratio.0, ratio.1),
                agree: (ratio.0 - 4.0 / 3.0).abs() < 0.01 && (ratio.1 - 5.0 / 3.0).abs() < 0.01,
                partly: false,
 synthetic: false,
                note: "the model is linear at these micrometre deflections".into(),
            },
            Claim {
                claim: "free swing is weakly damped".into(),
                paper: "oscillating release responses".into(),
                ours: format!("damping ratio from the logarithmic decrement {zeta:.4} (preset 0.005)"),
                agree: (zeta - 0.005).abs() < 0.001,
                partly: false,
 synthetic: false,
                note: "the first 50 ms also ring at the piezo resonance (836 Hz, zeta = 0.027) excited by the sudden release".into(),
            },
        ],
        energy_balance_rel_error: energy,
    })
}

pub(super) fn fig08(root: &Root) -> Result<Figure> {
    let dir = root.join("fig08");
    let out = run_named(root, FIG08, "fig08_piezo_step_200V", &dir, |_| vec![])?;
    let scenario = root.scenario(FIG08, "fig08")?;
    let drive = scenario
        .drive()
        .as_ref()
        .context("the Fig. 8 scenario has a [piezo] table")?;
    let tube = drive.tube.clone();
    // the step of the scenario's voltage: its time and height
    let phrod::signal::Signal::Step {
        at_s: step_at,
        before,
        after,
    } = drive.voltage[0]
    else {
        anyhow::bail!("the Fig. 8 scenario's voltage.x is not a step");
    };
    let volts = drive.amplifier_gain * (after - before);
    let xs = volts * tube.static_gain();
    let w = 2.0 * std::f64::consts::PI * tube.natural_frequency_hz();
    let z = tube.damping_ratio();
    let wd = w * (1.0 - z * z).sqrt();
    let closed = |t: f64| {
        let t = t - step_at;
        if t <= 0.0 {
            0.0
        } else {
            xs * (1.0 - (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin()))
        }
    };
    let sim: Vec<f64> = out
        .samples
        .iter()
        .map(|s| s.piezo.map_or(0.0, |p| p[0]))
        .collect();
    let reference: Vec<f64> = out.samples.iter().map(|s| closed(s.time)).collect();
    let fit = fit_percent(&sim, &reference);
    let last = *sim.last().unwrap_or(&0.0);
    plot::write(
        &Plot {
            title: "Fig. 8: piezo step response to 200 V".into(),
            x_label: "time (s)".into(),
            y_label: "piezo displacement x (um)".into(),
            // the two curves agree to the eye: the coupled model wide and pale under the
            // closed form, so both show
            series: vec![
                Series::wide(
                    "coupled model (piezo + fiber)",
                    out.samples
                        .iter()
                        .zip(&sim)
                        .map(|(s, v)| (s.time, 1e6 * v))
                        .collect(),
                ),
                Series::line(
                    "second-order closed form (piezo alone)",
                    out.samples
                        .iter()
                        .zip(&reference)
                        .map(|(s, v)| (s.time, 1e6 * v))
                        .collect(),
                ),
            ],
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig08_piezo_step"),
    )?;
    Ok(Figure {
        id: "fig08".into(),
        title: "Fig. 8: piezo step response (Table III parameters)".into(),
        plots: vec![
            picture("fig08/fig08_piezo_step.png", "Tube displacement under the 200 V step with the Table III parameters: the coupled model (the wide pale band) and the second-order closed form of the tube alone (the line on it) agree to the eye."),
            picture("fig08/tip_displacement.png", "Fiber tip displacement under the same step (the fiber rings at its first mode on the moving tube)."),
        ],
        claims: vec![
            Claim {
                claim: "final displacement of the 200 V step".into(),
                paper: "Table III (units inconsistent in SI)".into(),
                ours: format!(
                    "{:.2} um = {:.3} um/V (datasheet: 35 um at 250 V = 0.14 um/V)",
                    1e6 * last,
                    1e6 * last / volts
                ),
                agree: (last / volts * 1e6 - 0.137).abs() < 0.003,
                partly: false,
 synthetic: false,
                note: "Table III read in g-mm-ms units (docs/model.md, Piezo tube)".into(),
            },
            Claim {
                claim: "identified second-order model describes the step".into(),
                paper: "lsqcurvefit fit (no number given)".into(),
                ours: format!("{fit:.2} % fit of the coupled model to the piezo-alone closed form"),
                agree: fit > 99.0,
                partly: false,
 synthetic: false,
                note: "the 3 mg fiber barely loads the 1 g tube".into(),
            },
        ],
        energy_balance_rel_error: vec![("fig08".into(), out.summary.energy.balance_max_rel_error)],
    })
}

pub(super) fn fig09(root: &Root) -> Result<Figure> {
    let dir = root.join("fig09");
    let mut series = Vec::new();
    let mut energy = Vec::new();
    let mut openings = Vec::new();
    let mut percents = Vec::new();
    let mut one_hz = None;
    for (name, text) in FIG09 {
        let out = run_named(root, text, name, &dir.join(name), |_| vec![])?;
        let pts = last_period(&out, text, name, |s| 1e6 * s.tip[0])?;
        let label = name.trim_start_matches("fig09_sine_").to_string();
        openings.push((label.clone(), opening_at_zero(&pts)));
        let tube = out
            .summary
            .piezo_loops
            .first()
            .map_or(f64::NAN, |l| l.hysteresis_percent);
        percents.push((label.clone(), tube));
        // the loops nearly coincide (the slip elements are rate-independent): each is drawn
        // narrower than the one before, so that all of them show
        let width = 8u32.saturating_sub(2 * series.len() as u32).max(2);
        series.push(Series {
            width,
            ..Series::line(label, pts)
        });
        energy.push((name.to_string(), out.summary.energy.balance_max_rel_error));
        if name.ends_with("_1Hz") {
            one_hz = Some((out, text));
        }
    }
    plot::write(
        &Plot {
            title: "Fig. 9: tip displacement against voltage, open-loop sines".into(),
            x_label: "applied voltage x (V)".into(),
            y_label: "tip displacement x (um)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig09_loops"),
    )?;
    let (plain, text) = one_hz.context("the 1 Hz scenario is among the Fig. 9 runs")?;
    let (before, after) = fig09_compensation(root, &dir, &plain, text, &mut energy)?;
    let join = |v: &[(String, f64)], f: &dyn Fn(f64) -> String| {
        v.iter()
            .map(|(k, x)| format!("{k}: {}", f(*x)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let all_open = percents.iter().all(|(_, p)| (10.0..=20.0).contains(p));
    Ok(Figure {
        id: "fig09".into(),
        title: "Fig. 9: open-loop sine responses, tube with hysteresis and creep".into(),
        plots: vec![
            picture("fig09/fig09_loops.png", "Tip displacement against the applied voltage over the last period of each sine (0.5 to 5 Hz), tube with hysteresis and creep; the loops nearly coincide, so each is drawn narrower than the one before (0.5 Hz widest)."),
            picture("fig09/fig09_compensation.png", "The 1 Hz loop of the tube against the commanded voltage, without and with the inverse-model feedforward."),
        ],
        claims: vec![
            Claim {
                claim: "the interconnected model reproduces the hysteresis loops at low frequency (< 1 Hz)".into(),
                paper: "loops of several um at 0.5 to 5 Hz (measured)".into(),
                ours: format!(
                    "tube loop width / range at mid-range voltage {}; tip loop opening at 0 V {}",
                    join(&percents, &|p| format!("{p:.1} %")),
                    join(&openings, &|o| format!("{o:.2} um"))
                ),
                agree: all_open,
                partly: false,
 synthetic: false,
                note: "with LITERATURE-TYPICAL hysteresis and creep (six Maxwell-slip elements of total stiffness 0.5 K, widths up to 0.45 of the stroke; creep of 2 % per decade), not parameters fitted to the paper's tube, which it models as linear (Table III). The Maxwell-slip set is rate-independent in the slow limit, so the loop hardly changes from 0.5 to 5 Hz; the linear tube alone draws closed lines (0.006 % at 1 Hz)".into(),
            },
            Claim {
                claim: "(beyond the paper) an inverse-model feedforward closes the loop".into(),
                paper: "(future work; the group's Prandtl-Ishlinskii compensation of a piezotube: 23 % to under 2.5 %)".into(),
                ours: format!("1 Hz: {before:.1} % without, {after:.2} % with the feedforward (stop operators and the creep chain of the exact model)"),
                agree: after < 2.5,
                partly: false,
 synthetic: false,
                note: "what remains is the slip elements' viscoplastic lag (tau_s times the velocity) and the tube's own dynamics, which the quasi-static inverse leaves alone".into(),
            },
        ],
        energy_balance_rel_error: energy,
    })
}

/// The 1 Hz loop of the tube with and without the inverse-model feedforward (`plain`: the run
/// of `text` without it), plotted against the commanded voltage; the runs' energy errors go
/// to `energy`. Returns the loop widths, percent, before and after.
fn fig09_compensation(
    root: &Root,
    dir: &Path,
    plain: &crate::commands::run::RunOutput,
    text: &str,
    energy: &mut Vec<(String, f64)>,
) -> Result<(f64, f64)> {
    let name = "fig09_sine_1Hz_compensated";
    let compensated = run_named(root, text, name, &dir.join(name), |_| {
        vec![
            Override::new("compensation.hysteresis", "plant"),
            Override::new("compensation.creep", "plant"),
        ]
    })?;
    energy.push((
        name.to_string(),
        compensated.summary.energy.balance_max_rel_error,
    ));
    // against the commanded (applied) voltage: with the feedforward, the tube sees another
    let scenario = root.scenario(text, "fig09_sine_1Hz")?;
    let drive = scenario
        .drive()
        .as_ref()
        .context("Fig. 9 drives the tube")?;
    let tube_loop = |o: &crate::commands::run::RunOutput| {
        let t_end = o.samples.last().map_or(0.0, |s| s.time);
        o.samples
            .iter()
            .filter(|s| s.time >= t_end - 1.0)
            .map(|s| {
                (
                    drive.applied(s.time)[0],
                    1e6 * s.piezo.map_or(0.0, |p| p[0]),
                )
            })
            .collect::<Vec<_>>()
    };
    let percent = |o: &crate::commands::run::RunOutput| {
        o.summary
            .piezo_loops
            .first()
            .map_or(f64::NAN, |l| l.hysteresis_percent)
    };
    let (before, after) = (percent(plain), percent(&compensated));
    plot::write(
        &Plot {
            title: "Fig. 9 at 1 Hz: tube position against the commanded voltage".into(),
            x_label: "commanded voltage x (V)".into(),
            y_label: "tube position x (um)".into(),
            series: vec![
                Series::line(
                    format!("hysteresis and creep ({before:.1} %)"),
                    tube_loop(plain),
                ),
                Series::line(
                    format!("compensated ({after:.2} %)"),
                    tube_loop(&compensated),
                ),
            ],
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig09_compensation"),
    )?;
    Ok((before, after))
}

/// The samples of the last drive period of `out` as (applied voltage x, `value`).
fn last_period(
    out: &crate::commands::run::RunOutput,
    text: &str,
    name: &str,
    value: impl Fn(&phrod::simulation::Sample) -> f64,
) -> Result<Vec<(f64, f64)>> {
    let scenario = Scenario::from_toml(text, name)?;
    let period = match &scenario.drive() {
        Some(d) => match d.voltage[0] {
            phrod::signal::Signal::Sine { frequency_hz, .. } => 1.0 / frequency_hz,
            _ => scenario.duration(),
        },
        None => scenario.duration(),
    };
    let t_end = out.samples.last().map_or(0.0, |s| s.time);
    let first = out
        .samples
        .iter()
        .position(|s| s.time >= t_end - period)
        .unwrap_or(0);
    Ok(out.samples[first..]
        .iter()
        .map(|s| (s.voltage.map_or(0.0, |v| v[0]), value(s)))
        .collect())
}

/// The loop's opening where the voltage crosses zero: the rising branch minus the falling
/// one (linear interpolation between samples).
fn opening_at_zero(pts: &[(f64, f64)]) -> f64 {
    let crossing = |rising: bool| -> Option<f64> {
        pts.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            let crosses = if rising {
                a.0 < 0.0 && b.0 >= 0.0
            } else {
                a.0 > 0.0 && b.0 <= 0.0
            };
            crosses.then(|| a.1 + (b.1 - a.1) * (0.0 - a.0) / (b.0 - a.0))
        })
    };
    match (crossing(true), crossing(false)) {
        (Some(up), Some(down)) => (up - down).abs(),
        _ => f64::NAN,
    }
}

const FIG10: &str = include_str!("../../../../../examples/paper/fig10_creep_hold.toml");

/// Fig. 10 protocol: the creep of a held large step, against the creep chain's sum of
/// exponentials.
pub(super) fn fig10(root: &Root) -> Result<Figure> {
    let dir = root.join("fig10");
    let name = "fig10_creep_hold";
    let out = run_named(root, FIG10, name, &dir, |_| vec![])?;
    let scenario = root.scenario(FIG10, name)?;
    let d = scenario
        .drive()
        .as_ref()
        .context("Fig. 10 drives the tube")?;
    let (at, volts) = match d.voltage[0] {
        phrod::signal::Signal::Step { at_s, after, .. } => (at_s, after),
        _ => anyhow::bail!("Fig. 10 holds a step"),
    };
    let tube = &d.tube;
    // the creep chain alone (the sliders' force after the step's ringing depends on its
    // history): the same protocol without the slip elements against the closed form
    let creep_name = "fig10_creep_only";
    let creep_text = phrod::scenario::overrides::without(FIG10, &["piezo.hysteresis"])?;
    let creep_only = run_named(
        root,
        &creep_text,
        creep_name,
        &dir.join(creep_name),
        |_| vec![],
    )?;
    let force = tube.axis1.force_factor * volts;
    let k = tube.axis1.stiffness;
    let predicted = |t: f64| force / k + tube.creep.step_creep(force, t - at);
    let after_step = |o: &'_ crate::commands::run::RunOutput| -> Vec<phrod::simulation::Sample> {
        o.samples
            .iter()
            .filter(|s| s.time >= at + 0.05)
            .cloned()
            .collect()
    };
    let held = after_step(&out);
    let position = |s: &phrod::simulation::Sample| s.piezo.map_or(0.0, |p| p[0]);
    // from 0.4 s: the fiber's 85 Hz ringing (decay time 0.37 s at zeta = 0.005) loads the
    // tube until then
    let worst = after_step(&creep_only)
        .iter()
        .filter(|s| s.time >= at + 0.4)
        .map(|s| (position(s) - predicted(s.time)).abs())
        .fold(0.0, f64::max)
        / (force / k);
    let at_time = |t: f64| {
        held.iter()
            .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
            .map_or(f64::NAN, position)
    };
    let (early, late) = (at_time(at + 0.1), at_time(scenario.duration()));
    let creep = 100.0 * (late / early - 1.0);
    let decades = ((scenario.duration() - at) / 0.1).log10();
    fig10_plots(&dir, volts, at, &held, &after_step(&creep_only), &predicted)?;
    Ok(Figure {
        id: "fig10".into(),
        title: format!("Fig. 10: creep of a held large deflection ({volts:.0} V step, {:.0} s)", scenario.duration() - at),
        plots: vec![
            picture("fig10/fig10_creep.png", "The tube's position after the held step (log time): the creep-only model (wide) under its closed form, and the tube with hysteresis and creep; the creep is the few-percent rise over the decades."),
            picture("fig10/fig10_tip.png", "The fiber tip after the same step: it rings at its first mode (85 Hz, decaying in about 0.4 s) around the tube and then follows it."),
        ],
        claims: vec![
            Claim {
                claim: "a held large deflection creeps on".into(),
                paper: "creep of the held deflection (measured)".into(),
                ours: format!(
                    "the tube creeps by {creep:.1} % from 0.1 s to {:.0} s after the step ({:.1} % per decade of time)",
                    scenario.duration() - at,
                    creep / decades
                ),
                agree: creep > 1.0,
                partly: false,
 synthetic: false,
                note: "LITERATURE-TYPICAL creep (2 % per decade from 0.1 to 100 s, four Kelvin-Voigt elements in series with the stiffness), not fitted to the paper's tube, which it models as linear".into(),
            },
            Claim {
                claim: "(beyond the paper) the creep is the chain's sum of exponentials".into(),
                paper: "(future work)".into(),
                ours: format!("the same protocol without the slip elements: largest deviation from k_f V (1/K + sum (1 - exp(-t/tau_j))/k_j) from 0.4 s after the step {:.2e} of the step", worst),
                agree: worst < 1e-4,
                partly: false,
 synthetic: false,
                note: "the fiber's 85 Hz ringing (decay time 0.37 s) loads the tube until about 0.4 s; with the slip elements the force they hold after the step's ringing depends on its history, so the closed form is checked on the chain alone".into(),
            },
        ],
        energy_balance_rel_error: vec![
            (name.into(), out.summary.energy.balance_max_rel_error),
            (creep_name.into(), creep_only.summary.energy.balance_max_rel_error),
        ],
    })
}

const LISSAJOUS: &str = include_str!("../../../../../examples/lissajous_scan.toml");

/// Fig. 10's two plots: the tube's creep on its own axis (the fiber's ringing, 40 um peak to
/// peak, would flatten it) and the tip over the tube. `held` and `creep` are the samples after
/// the step of the run with hysteresis and creep and of the creep-only run.
fn fig10_plots(
    dir: &Path,
    volts: f64,
    at: f64,
    held: &[phrod::simulation::Sample],
    creep: &[phrod::simulation::Sample],
    predicted: &dyn Fn(f64) -> f64,
) -> Result<()> {
    let position = |s: &phrod::simulation::Sample| s.piezo.map_or(0.0, |p| p[0]);
    let series = |f: &dyn Fn(&phrod::simulation::Sample) -> f64, label: &str| {
        Series::line(
            label,
            held.iter().map(|s| (s.time - at, 1e6 * f(s))).collect(),
        )
    };
    plot::write(
        &Plot {
            title: format!("Fig. 10: creep of the tube after a held {volts:.0} V step"),
            x_label: "time since the step (s)".into(),
            y_label: "tube position x (um)".into(),
            series: vec![
                // wide and first: the closed form runs on it
                Series::wide(
                    "tube, creep only",
                    creep
                        .iter()
                        .map(|s| (s.time - at, 1e6 * position(s)))
                        .collect(),
                ),
                series(&|s| predicted(s.time), "creep only, closed form"),
                series(&position, "tube, hysteresis and creep"),
            ],
            equal_axes: false,
            log: (true, false),
        },
        &dir.join("fig10_creep"),
    )?;
    plot::write(
        &Plot {
            title: format!("Fig. 10: fiber tip after the held {volts:.0} V step"),
            x_label: "time since the step (s)".into(),
            y_label: "tip position x (um)".into(),
            series: vec![
                series(&|s| s.tip[0], "tip, hysteresis and creep"),
                series(&position, "tube, hysteresis and creep"),
            ],
            equal_axes: false,
            log: (true, false),
        },
        &dir.join("fig10_tip"),
    )?;
    Ok(())
}

/// Beyond the paper: the resonant Lissajous scan of scanning fiber endoscopes.
pub(super) fn lissajous(root: &Root) -> Result<Figure> {
    let dir = root.join("lissajous_scan");
    let o = run_named(root, LISSAJOUS, "lissajous_scan", &dir, |_| vec![])?;
    let late: Vec<&phrod::simulation::Sample> = o.samples.iter().filter(|s| s.time > 0.5).collect();
    let ax = late.iter().map(|s| s.tip[0].abs()).fold(0.0, f64::max);
    let ay = late.iter().map(|s| s.tip[1].abs()).fold(0.0, f64::max);
    let gain = 2.0 * phrod::actuator::PiezoTube::paper().static_gain();
    Ok(Figure {
        id: "lissajous_scan".into(),
        title: "Beyond the paper: resonant Lissajous scan (84 Hz x, 85.5 Hz y, 2 V)".into(),
        plots: vec![picture(
            "lissajous_scan/tip_path.png",
            "Tip path of the open-loop Lissajous scan (equal axes).",
        )],
        claims: vec![Claim {
            claim: "a resonant drive amplifies the tube's motion by the fiber's mechanical gain"
                .into(),
            paper: "(future work: imaging)".into(),
            ours: format!(
                "tip amplitude x {:.1} um, y {:.1} um from a static tube stroke of {:.3} um",
                1e6 * ax,
                1e6 * ay,
                1e6 * gain
            ),
            agree: ax > 20.0 * gain,
            partly: false,
            synthetic: false,
            note:
                "the gain at resonance is about 1 / (2 zeta1) = 100 with the zeta1 = 0.005 preset"
                    .into(),
        }],
        energy_balance_rel_error: vec![(
            "lissajous_scan".into(),
            o.summary.energy.balance_max_rel_error,
        )],
    })
}
