//! The fiber on the piezo tube without feedback: the releases of Fig. 5, the tube step of
//! Fig. 8, the sine loops of Fig. 9 and the resonant Lissajous scan.

use super::{run_named, Claim, Figure};
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use phrod::rod::reference::fit_percent;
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
pub(super) fn fig05(root: &Path) -> Result<Figure> {
    let dir = root.join("fig05");
    let mut series = Vec::new();
    let mut amplitudes = Vec::new();
    let mut energy = Vec::new();
    let mut zeta = 0.0;
    for (name, text) in FIG05 {
        let out = run_named(text, name, &dir.join(name), |_| {})?;
        // amplitude of the free fiber swing after the piezo transient (t > 50 ms)
        let late: Vec<&phrod::scenario::Sample> =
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
        plots: vec!["fig05/fig05_release.png".into()],
        claims: vec![
            Claim {
                claim: "identified model fits the measured release (5 V / 100 V)".into(),
                paper: "fit over 90 % (validation 88 %)".into(),
                ours: "no measured data here: damping is the zeta1 = 0.005 preset, to be identified from data".into(),
                agree: false,
                note: "the measurements of the paper are not public; the identification issue fits damping to user data".into(),
            },
            Claim {
                claim: "responses scale with the voltage (3 : 4 : 5 V)".into(),
                paper: "60 : 80 : 100 V".into(),
                ours: format!("late swing amplitudes 1 : {:.3} : {:.3}", ratio.0, ratio.1),
                agree: (ratio.0 - 4.0 / 3.0).abs() < 0.01 && (ratio.1 - 5.0 / 3.0).abs() < 0.01,
                note: "the model is linear at these micrometre deflections".into(),
            },
            Claim {
                claim: "free swing is weakly damped".into(),
                paper: "oscillating release responses".into(),
                ours: format!("damping ratio from the logarithmic decrement {zeta:.4} (preset 0.005)"),
                agree: (zeta - 0.005).abs() < 0.001,
                note: "the first 50 ms also ring at the piezo resonance (836 Hz, zeta = 0.027) excited by the sudden release".into(),
            },
        ],
        energy_balance_rel_error: energy,
    })
}

pub(super) fn fig08(root: &Path) -> Result<Figure> {
    let dir = root.join("fig08");
    let out = run_named(FIG08, "fig08_piezo_step_200V", &dir, |_| {})?;
    let scenario = Scenario::from_toml(FIG08, "fig08")?;
    let drive = scenario
        .drive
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
            series: vec![
                Series::line(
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
            "fig08/fig08_piezo_step.png".into(),
            "fig08/tip_displacement.png".into(),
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
                note: "Table III read in g-mm-ms units (docs/model.md, Piezo tube)".into(),
            },
            Claim {
                claim: "identified second-order model describes the step".into(),
                paper: "lsqcurvefit fit (no number given)".into(),
                ours: format!("{fit:.2} % fit of the coupled model to the piezo-alone closed form"),
                agree: fit > 99.0,
                note: "the 3 mg fiber barely loads the 1 g tube".into(),
            },
        ],
        energy_balance_rel_error: vec![("fig08".into(), out.summary.energy.balance_max_rel_error)],
    })
}

pub(super) fn fig09(root: &Path) -> Result<Figure> {
    let dir = root.join("fig09");
    let mut series = Vec::new();
    let mut energy = Vec::new();
    let mut openings = Vec::new();
    for (name, text) in FIG09 {
        let out = run_named(text, name, &dir.join(name), |_| {})?;
        // the last period only (the start transient has decayed by then)
        let scenario = Scenario::from_toml(text, name)?;
        let period = match &scenario.drive {
            Some(d) => match d.voltage[0] {
                phrod::signal::Signal::Sine { frequency_hz, .. } => 1.0 / frequency_hz,
                _ => scenario.duration,
            },
            None => scenario.duration,
        };
        let t_end = out.samples.last().map_or(0.0, |s| s.time);
        let first = out
            .samples
            .iter()
            .position(|s| s.time >= t_end - period)
            .unwrap_or(0);
        let pts: Vec<(f64, f64)> = out.samples[first..]
            .iter()
            .map(|s| (s.voltage.map_or(0.0, |v| v[0]), 1e6 * s.tip[0]))
            .collect();
        // loop opening: tip on the rising branch minus tip on the falling branch where the
        // voltage crosses zero (linear interpolation between samples)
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
        let opening = match (crossing(true), crossing(false)) {
            (Some(up), Some(down)) => (up - down).abs(),
            _ => f64::NAN,
        };
        openings.push((name.trim_start_matches("fig09_sine_").to_string(), opening));
        series.push(Series::line(name.trim_start_matches("fig09_sine_"), pts));
        energy.push((name.to_string(), out.summary.energy.balance_max_rel_error));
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
    let text: Vec<String> = openings
        .iter()
        .map(|(f, o)| format!("{f}: {:.1} nm", 1e3 * o))
        .collect();
    Ok(Figure {
        id: "fig09".into(),
        title: "Fig. 9: open-loop sine responses".into(),
        plots: vec!["fig09/fig09_loops.png".into()],
        claims: vec![Claim {
            claim: "the interconnected model reproduces the hysteresis loops at low frequency (< 1 Hz)".into(),
            paper: "loops of several um at 0.5 to 5 Hz (measured)".into(),
            ours: format!("loop opening at 0 V (rising minus falling branch): {}", text.join(", ")),
            agree: false,
            note: "our model has no hysteresis: a linear, weakly damped system driven far below its 85 Hz resonance has a phase lag of almost zero, so its loops are closed lines. The paper's loops come from piezo hysteresis, which it names as future work (Bouc-Wen)".into(),
        }],
        energy_balance_rel_error: energy,
    })
}

const LISSAJOUS: &str = include_str!("../../../../../examples/lissajous_scan.toml");

/// Beyond the paper: the resonant Lissajous scan of scanning fiber endoscopes.
pub(super) fn lissajous(root: &Path) -> Result<Figure> {
    let dir = root.join("lissajous_scan");
    let o = run_named(LISSAJOUS, "lissajous_scan", &dir, |_| {})?;
    let late: Vec<&phrod::scenario::Sample> = o.samples.iter().filter(|s| s.time > 0.5).collect();
    let ax = late.iter().map(|s| s.tip[0].abs()).fold(0.0, f64::max);
    let ay = late.iter().map(|s| s.tip[1].abs()).fold(0.0, f64::max);
    let gain = 2.0 * phrod::actuator::PiezoTube::paper().static_gain();
    Ok(Figure {
        id: "lissajous_scan".into(),
        title: "Beyond the paper: resonant Lissajous scan (84 Hz x, 85.5 Hz y, 2 V)".into(),
        plots: vec!["lissajous_scan/tip_path.png".into()],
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
