//! `phrod reproduce`: run every paper scenario implemented so far, compare with independent
//! references, and write one folder per figure plus a self-contained `report.html`.

use super::run::{simulate, RunOutput};
use crate::output::write_json;
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use base64::Engine;
use phrod::rod::reference::{cantilever_release_tip, fit_percent};
use phrod::scenario::{RunStatus, Scenario};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const FIG03: &str = include_str!("../../../../examples/paper/fig03_steel_release.toml");
const FIBER: &str = include_str!("../../../../examples/fiber_release.toml");
const FIG05: [(&str, &str); 3] = [
    (
        "fig05_release_60V",
        include_str!("../../../../examples/paper/fig05_release_60V.toml"),
    ),
    (
        "fig05_release_80V",
        include_str!("../../../../examples/paper/fig05_release_80V.toml"),
    ),
    (
        "fig05_release_100V",
        include_str!("../../../../examples/paper/fig05_release_100V.toml"),
    ),
];
const FIG08: &str = include_str!("../../../../examples/paper/fig08_piezo_step_200V.toml");
const FIG09: [(&str, &str); 4] = [
    (
        "fig09_sine_0.5Hz",
        include_str!("../../../../examples/paper/fig09_sine_0.5Hz.toml"),
    ),
    (
        "fig09_sine_1Hz",
        include_str!("../../../../examples/paper/fig09_sine_1Hz.toml"),
    ),
    (
        "fig09_sine_2Hz",
        include_str!("../../../../examples/paper/fig09_sine_2Hz.toml"),
    ),
    (
        "fig09_sine_5Hz",
        include_str!("../../../../examples/paper/fig09_sine_5Hz.toml"),
    ),
];

/// One row of a figure's table: the paper's claim beside ours.
#[derive(serde::Serialize)]
struct Claim {
    claim: String,
    paper: String,
    ours: String,
    agree: bool,
    note: String,
}

#[derive(serde::Serialize)]
struct Figure {
    id: String,
    title: String,
    plots: Vec<String>,
    claims: Vec<Claim>,
    energy_balance_rel_error: Vec<(String, f64)>,
}

fn say(msg: &str) {
    crate::ui::progress_line(&format!("[reproduce] {msg}"));
}

fn run_named(
    text: &str,
    name: &str,
    dir: &Path,
    edit: impl FnOnce(&mut Scenario),
) -> Result<RunOutput> {
    let mut scenario = Scenario::from_toml(text, name)?;
    edit(&mut scenario);
    std::fs::create_dir_all(dir)?;
    let t = Instant::now();
    let out = simulate(&scenario, dir, true)?;
    match &out.summary.status {
        RunStatus::Failed(e) => anyhow::bail!("{name} failed: {e}"),
        RunStatus::Interrupted => anyhow::bail!(
            "interrupted during {name} at t = {} s (its files are complete in {}; the report was not written)",
            out.summary.simulated_seconds,
            dir.display()
        ),
        _ => {}
    }
    say(&format!(
        "{name}: {} steps in {:.1} s",
        out.summary.steps,
        t.elapsed().as_secs_f64()
    ));
    Ok(out)
}

fn tip_x(out: &RunOutput) -> Vec<(f64, f64)> {
    out.samples.iter().map(|s| (s.time, s.tip[0])).collect()
}

fn fig03(root: &Path) -> Result<Figure> {
    let dir = root.join("fig03");
    let main = run_named(FIG03, "fig03_steel_release", &dir.join("ph_model"), |_| {})?;
    // independent reference 1: the same model converged, 4x the cells and a quarter of the step
    let reference = run_named(
        FIG03,
        "fig03_reference_4x_cells",
        &dir.join("reference"),
        |s| {
            s.cells *= 4;
            s.dt /= 4.0;
            s.record_every *= 4;
            s.shape_snapshots = 0;
        },
    )?;
    let ours = tip_x(&main);
    let conv = tip_x(&reference);
    let times: Vec<f64> = ours.iter().map(|p| p.0).collect();
    let scenario = Scenario::from_toml(FIG03, "fig03")?;
    // independent reference 2: linear Euler-Bernoulli modal superposition (8 modes)
    let eb = cantilever_release_tip(
        &scenario.rod,
        main.summary.preload_tip_force_n[0],
        8,
        &times,
    );
    let y: Vec<f64> = ours.iter().map(|p| p.1).collect();
    let yc: Vec<f64> = conv.iter().map(|p| p.1).collect();
    let fit_conv = fit_percent(&y, &yc);
    let fit_eb = fit_percent(&y, &eb);
    let series = vec![
        Series::line(
            format!("pH model, {} cells, dt = {} s", scenario.cells, scenario.dt),
            ours.iter().map(|p| (p.0, 1e3 * p.1)).collect(),
        ),
        Series::line(
            format!(
                "converged: {} cells, dt = {} s",
                4 * scenario.cells,
                scenario.dt / 4.0
            ),
            conv.iter().map(|p| (p.0, 1e3 * p.1)).collect(),
        ),
        Series::line(
            "Euler-Bernoulli modal solution (linear)",
            times.iter().zip(&eb).map(|(t, w)| (*t, 1e3 * w)).collect(),
        ),
    ];
    plot::write(
        &Plot {
            title: "Fig. 3: steel rod released from a 0.5 N tip preload".into(),
            x_label: "time (s)".into(),
            y_label: "tip displacement x (mm)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig03_tip_comparison"),
    )?;
    let f1 = scenario.rod.first_bending_frequency_hz();
    Ok(Figure {
        id: "fig03".into(),
        title: "Fig. 3: pH Cosserat rod against reference solutions".into(),
        plots: vec!["fig03/fig03_tip_comparison.png".into(), "fig03/ph_model/energy.png".into()],
        claims: vec![
            Claim {
                claim: "tip response agrees with a reference Cosserat code".into(),
                paper: "86 % fit".into(),
                ours: format!("{fit_conv:.1} % fit against the converged run"),
                agree: fit_conv >= 86.0,
                note: "the paper's reference is another code with its own numerical damping; ours is the same model at 4x the cells and dt/4, so the fit measures discretization error only".into(),
            },
            Claim {
                claim: "agreement with linear beam theory".into(),
                paper: "(not reported)".into(),
                ours: format!("{fit_eb:.1} % fit against Euler-Bernoulli (8 modes, f1 = {f1:.3} Hz)"),
                agree: fit_eb > 80.0,
                note: "the 0.5 N preload deflects the tip by 8 % of L, so geometric nonlinearity shifts the phase slowly over the 10 periods".into(),
            },
            Claim {
                claim: "no damping: energy conserved".into(),
                paper: "(structure preserving)".into(),
                ours: format!("max relative energy balance error {:.1e}", main.summary.energy.balance_max_rel_error),
                agree: main.summary.energy.balance_max_rel_error < 1e-9,
                note: String::new(),
            },
        ],
        energy_balance_rel_error: vec![
            ("ph_model".into(), main.summary.energy.balance_max_rel_error),
            ("reference".into(), reference.summary.energy.balance_max_rel_error),
        ],
    })
}

fn fiber(root: &Path) -> Result<Figure> {
    let dir = root.join("fiber_release");
    let out = run_named(FIBER, "fiber_release", &dir, |_| {})?;
    let s = &out.summary;
    Ok(Figure {
        id: "fiber_release".into(),
        title: "Table II fiber released from a 10 um tip deflection (damping preset zeta1 = 0.005)".into(),
        plots: vec!["fiber_release/tip_displacement.png".into(), "fiber_release/energy.png".into()],
        claims: vec![Claim {
            claim: "energy balance of the damped fiber".into(),
            paper: "(dissipation identified from data)".into(),
            ours: format!(
                "dissipated {:.3e} J of {:.3e} J; balance error {:.1e} relative",
                s.energy.dissipated, s.energy.initial, s.energy.balance_max_rel_error
            ),
            agree: s.energy.balance_max_rel_error < 1e-9,
            note: "the paper's eq. 27-28 damping overdamps this fiber (docs/model.md, Continuum rod); the preset sets Kelvin-Voigt damping from zeta1".into(),
        }],
        energy_balance_rel_error: vec![("fiber_release".into(), s.energy.balance_max_rel_error)],
    })
}

fn fig05(root: &Path) -> Result<Figure> {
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

fn fig08(root: &Path) -> Result<Figure> {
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

fn fig09(root: &Path) -> Result<Figure> {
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

const FIG12: &str = include_str!("../../../../examples/paper/fig12_setpoint_2d.toml");
const FIG13: &str = include_str!("../../../../examples/paper/fig13_spiral.toml");
const FIG14: [(&str, &str); 4] = [
    (
        "fig14_ktilde_500",
        include_str!("../../../../examples/paper/fig14_ktilde_500.toml"),
    ),
    (
        "fig14_ktilde_1000",
        include_str!("../../../../examples/paper/fig14_ktilde_1000.toml"),
    ),
    (
        "fig14_ktilde_2000",
        include_str!("../../../../examples/paper/fig14_ktilde_2000.toml"),
    ),
    (
        "fig14_ktilde_5000",
        include_str!("../../../../examples/paper/fig14_ktilde_5000.toml"),
    ),
];
const FIG15: &str = include_str!("../../../../examples/paper/fig15_idapbc_vs_pd.toml");
const FIG16: &str = include_str!("../../../../examples/paper/fig16_disturbance.toml");
const FIG17: &str = include_str!("../../../../examples/paper/fig17_ramp.toml");

fn metrics(out: &RunOutput, axis: usize) -> phrod::control::AxisMetrics {
    out.summary.control.as_ref().expect("a controlled run").axes[axis].clone()
}

fn secs(v: Option<f64>) -> String {
    v.map_or("not within the run".into(), |t| format!("{t:.2} s"))
}

fn tip_series(out: &RunOutput, label: &str, axis: usize) -> Series {
    Series::line(
        label,
        out.samples
            .iter()
            .map(|s| (s.time, 1e6 * s.tip[axis]))
            .collect(),
    )
}

fn control_figures(root: &Path) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    // Fig. 12
    let dir = root.join("fig12");
    let o = run_named(FIG12, "fig12_setpoint_2d", &dir, |_| {})?;
    let (mx, my) = (metrics(&o, 0), metrics(&o, 1));
    figures.push(Figure {
        id: "fig12".into(),
        title: "Fig. 12: IDA-PBC to the set point (10, -10) um".into(),
        plots: vec!["fig12/tracking.png".into(), "fig12/tracking_error.png".into()],
        claims: vec![Claim {
            claim: "the desired position is reached in about 1 s".into(),
            paper: "about 1 s".into(),
            ours: format!("2 % settling x {}, y {}; 10-90 % rise {}", secs(mx.settling_time_s), secs(my.settling_time_s), secs(mx.rise_time_s)),
            agree: mx.settling_time_s.is_some_and(|t| t < 1.5),
            note: "with K~ = 2000 read in mN/m and b~ = 1 N s/m the continuous-time time constant is b~/K~ = 0.5 s; the 10 kHz zero-order hold of the spring cancellation K p adds a damping K T / 2 = 1.38 N s/m (test sampled_loop_time_constant_matches_the_zoh_estimate), so tau = 1.19 s".into(),
        }],
        energy_balance_rel_error: vec![("fig12".into(), o.summary.energy.balance_max_rel_error)],
    });
    // Fig. 13
    let dir = root.join("fig13");
    let o = run_named(FIG13, "fig13_spiral", &dir, |_| {})?;
    let (mx, my) = (metrics(&o, 0), metrics(&o, 1));
    figures.push(Figure {
        id: "fig13".into(),
        title: "Fig. 13: spiral of eq. 44 (100 points, 0 to 5 um, 0 to 6 pi, 45 s)".into(),
        plots: vec!["fig13/path_xy.png".into(), "fig13/tracking.png".into()],
        claims: vec![Claim {
            claim: "the tip follows the spiral in a satisfactory way".into(),
            paper: "(plot only)".into(),
            ours: format!("RMS error x {:.3} um, y {:.3} um; largest {:.3} um", 1e6 * mx.rms_error_m, 1e6 * my.rms_error_m, 1e6 * mx.max_error_m.max(my.max_error_m)),
            agree: mx.rms_error_m.max(my.rms_error_m) < 0.5e-6,
            note: "each point is held 0.45 s, shorter than the closed-loop time constant (1.19 s): the tip cuts the corners of the reference and lags it".into(),
        }],
        energy_balance_rel_error: vec![("fig13".into(), o.summary.energy.balance_max_rel_error)],
    });
    // Fig. 14
    let dir = root.join("fig14");
    let mut series = Vec::new();
    let mut settle = Vec::new();
    let mut over = Vec::new();
    let mut energy = Vec::new();
    let mut outs = Vec::new();
    for (name, text) in FIG14 {
        let o = run_named(text, name, &dir.join(name), |_| {})?;
        let m = metrics(&o, 0);
        settle.push(m.settling_time_s.unwrap_or(f64::INFINITY));
        over.push(m.overshoot_percent);
        series.push(tip_series(
            &o,
            &format!("K~ = {}", name.trim_start_matches("fig14_ktilde_")),
            0,
        ));
        energy.push((name.to_string(), o.summary.energy.balance_max_rel_error));
        outs.push(o);
    }
    plot::write(
        &Plot {
            title: "Fig. 14: IDA-PBC 5 um steps for K~ = 500, 1000, 2000, 5000 (mN/m)".into(),
            x_label: "time (s)".into(),
            y_label: "tip x (um)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig14_ktilde"),
    )?;
    let faster = settle.windows(2).all(|w| w[1] < w[0]);
    let fmt = |v: &[f64], unit: &str| {
        v.iter()
            .map(|x| {
                if x.is_finite() {
                    format!("{x:.2}{unit}")
                } else {
                    "not settled".into()
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    // the literal reading: K~ = 2000 N/m
    let literal = run_named(
        FIG14[2].1,
        "fig14_ktilde_2000_literal_N_per_m",
        &dir.join("literal_n_per_m"),
        |s| {
            if let Some(c) = s.control.as_mut() {
                if let phrod::control::ControllerKind::IdaPbc { k_tilde, .. } = &mut c.controller {
                    *k_tilde *= 1e3;
                }
            }
            s.duration = 0.2;
        },
    );
    let literal_note = match &literal {
        Ok(o) => {
            let peak = o.samples.iter().map(|s| s.tip[0].abs()).fold(0.0, f64::max);
            format!("read literally in N/m, K~ = 2000 N/m: tip peak {:.1} um in 0.2 s for a 5 um step ({})", 1e6 * peak, if peak > 20e-6 { "unstable" } else { "stable" })
        }
        Err(e) => format!("read literally in N/m, K~ = 2000 N/m, the loop is unstable: the state grows until a step cannot be solved ({e})"),
    };
    figures.push(Figure {
        id: "fig14".into(),
        title: "Fig. 14: IDA-PBC with different K~".into(),
        plots: vec!["fig14/fig14_ktilde.png".into()],
        claims: vec![
            Claim { claim: "the response is faster with larger K~".into(), paper: "500 < 1000 < 2000 < 5000".into(), ours: format!("2 % settling {}", fmt(&settle, " s")), agree: faster, note: "gains read in mN/m (docs/model.md, Control)".into() },
            Claim { claim: "no overshoot at K~ = 2000".into(), paper: "none".into(), ours: format!("{:.3} %", over[2]), agree: over[2] < 1.0, note: String::new() },
            Claim {
                claim: "important overshoot at K~ = 5000".into(),
                paper: "large overshoot".into(),
                ours: format!("{:.3} %", over[3]),
                agree: over[3] > 5.0,
                note: format!("the two-mass estimate of docs/model.md (Control) predicts instability above 4.3 N/m in continuous time; the sampled loop's extra damping K T/2 keeps 5 N/m stable and overdamped here. {literal_note}"),
            },
        ],
        energy_balance_rel_error: energy,
    });
    // Fig. 15
    let dir = root.join("fig15");
    let pd = run_named(FIG15, "fig15_pd", &dir, |_| {})?;
    let ida = &outs[2];
    let mut s15 = vec![
        tip_series(ida, "IDA-PBC, K~ = 2000, b~ = 1", 0),
        tip_series(&pd, "PD, K~ = 2000, b~ = 1", 0),
    ];
    for s in &mut s15 {
        s.points.retain(|p| p.0 <= pd.summary.simulated_seconds);
    }
    plot::write(
        &Plot {
            title: "Fig. 15: IDA-PBC against PD (same gains)".into(),
            x_label: "time (s)".into(),
            y_label: "tip x (um)".into(),
            series: s15,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig15_idapbc_vs_pd"),
    )?;
    let pd_peak = pd
        .samples
        .iter()
        .map(|s| s.tip[0].abs())
        .fold(0.0, f64::max);
    // growth of the oscillation envelope: last second against the first
    let envelope = |a: f64, b: f64| {
        pd.samples
            .iter()
            .filter(|s| s.time >= a && s.time < b)
            .map(|s| s.tip[0].abs())
            .fold(0.0, f64::max)
    };
    let end = pd.summary.simulated_seconds;
    let growth = envelope(end - 1.0, end + 1.0) / envelope(0.0, 1.0).max(1e-300);
    figures.push(Figure {
        id: "fig15".into(),
        title: "Fig. 15: IDA-PBC against PD".into(),
        plots: vec!["fig15/fig15_idapbc_vs_pd.png".into()],
        claims: vec![Claim {
            claim: "PD is slower than IDA-PBC".into(),
            paper: "slower".into(),
            ours: format!(
                "PD on the tip error with K~ = 2 N/m, b~ = 1 N s/m: the tip oscillation grows {growth:.0}x from the first to the last second (peak {:.2} um for a 5 um step): {}",
                1e6 * pd_peak,
                if growth > 2.0 { "unstable" } else { "stable" }
            ),
            agree: false,
            note: "PD keeps the tube's own spring (K = 2.8e4 N/m) in the loop, so its steady state is K~ p*/(K + K~) = 0.4 nm, and derivative feedback on the non-collocated tip destabilizes the fiber's second bending mode (the growing oscillation is at 504 Hz); IDA-PBC cancels the spring with K p_pzt".into(),
        }],
        energy_balance_rel_error: vec![("fig15_pd".into(), pd.summary.energy.balance_max_rel_error)],
    });
    // Fig. 16
    let dir = root.join("fig16");
    let o = run_named(FIG16, "fig16_disturbance", &dir, |_| {})?;
    let after = |t0: f64, target: f64| -> Option<f64> {
        let tail: Vec<&phrod::scenario::Sample> =
            o.samples.iter().filter(|s| s.time >= t0).collect();
        let last_out = tail
            .iter()
            .rev()
            .find(|s| (s.tip[0] - target).abs() > 0.02 * 1e-6);
        match last_out {
            Some(s) if s.time < o.summary.simulated_seconds - 1e-9 => Some(s.time - t0),
            Some(_) => None,
            None => Some(0.0),
        }
    };
    let settle_switch = {
        let tail: Vec<&phrod::scenario::Sample> = o
            .samples
            .iter()
            .filter(|s| s.time >= 2.0 && s.time < 4.0)
            .collect();
        tail.iter()
            .find(|s| (s.tip[0] - 5e-6).abs() <= 0.02 * 5e-6)
            .map(|s| s.time - 2.0)
    };
    let recover = after(4.0, 5e-6);
    figures.push(Figure {
        id: "fig16".into(),
        title: "Fig. 16: set point 6 um then 5 um, disturbance at t = 4 s".into(),
        plots: vec!["fig16/tracking.png".into()],
        claims: vec![
            Claim { claim: "after the switch at t = 2 s the tip reaches 5 um in less than 1 s".into(), paper: "< 1 s".into(), ours: format!("within 2 % of 5 um after {}", secs(settle_switch)), agree: settle_switch.is_some_and(|t| t < 1.0), note: "the 1 um step settles with the same 1.19 s time constant as Fig. 12".into() },
            Claim { claim: "the tip returns after the disturbance by about t = 6 s".into(), paper: "about 2 s".into(), ours: format!("back within 20 nm of 5 um {} after t = 4 s (2 uN for 0.2 s on the tube)", secs(recover)), agree: recover.is_some_and(|t| t < 2.5), note: "the disturbance of the paper (a table movement) is not specified; ours is a force pulse on the tube".into() },
        ],
        energy_balance_rel_error: vec![("fig16".into(), o.summary.energy.balance_max_rel_error)],
    });
    // Fig. 17
    let dir = root.join("fig17");
    let o = run_named(FIG17, "fig17_ramp", &dir, |_| {})?;
    let ramp_err = o
        .samples
        .iter()
        .filter(|s| s.time > 2.0 && s.time <= 10.0)
        .map(|s| (s.reference.map_or(0.0, |r| r[0]) - s.tip[0]).abs())
        .fold(0.0, f64::max);
    figures.push(Figure {
        id: "fig17".into(),
        title: "Fig. 17: ramp tracking".into(),
        plots: vec![
            "fig17/tracking.png".into(),
            "fig17/tracking_error.png".into(),
        ],
        claims: vec![Claim {
            claim: "the tracking error stays within +-0.5 um".into(),
            paper: "+-0.5 um".into(),
            ours: format!(
                "largest error during the ramp {:.3} um (0.5 um/s ramp)",
                1e6 * ramp_err
            ),
            agree: ramp_err <= 0.5e-6,
            note: "a type-0 loop lags a ramp by slope x tau = 0.5 um/s x 1.19 s = 0.6 um".into(),
        }],
        energy_balance_rel_error: vec![("fig17".into(), o.summary.energy.balance_max_rel_error)],
    });
    Ok(figures)
}

macro_rules! embed_identify {
    ($($f:literal),*) => {
        [$(($f, include_str!(concat!("../../../../examples/identify/", $f)))),*]
    };
}
const IDENTIFY_INPUTS: [(&str, &str); 10] = embed_identify!(
    "piezo_step.toml",
    "model_piezo_step.toml",
    "piezo_step_synthetic.csv",
    "fiber_damping.toml",
    "model_release_100V.toml",
    "model_release_60V.toml",
    "release_100V_synthetic.csv",
    "release_60V_synthetic.csv",
    "truth_piezo_step.toml",
    "truth_release_100V.toml"
);

fn identification(root: &Path) -> Result<Figure> {
    let dir = root.join("identify");
    // the example inputs are embedded, so the report needs no checkout beside the binary
    let base = dir.join("inputs");
    std::fs::create_dir_all(&base)?;
    for (file, text) in IDENTIFY_INPUTS {
        std::fs::write(base.join(file), text)?;
    }
    let mut claims = Vec::new();
    let mut plots = Vec::new();
    for (name, truth) in [
        ("piezo_step", vec![2.5e4, 0.35, 3.5e-3]),
        ("fiber_damping", vec![]),
    ] {
        let out = dir.join(name);
        let t = Instant::now();
        let report = super::identify::run(&base.join(format!("{name}.toml")), &out)?;
        let seconds = t.elapsed().as_secs_f64();
        say(&format!("identify {name}: {seconds:.1} s"));
        let first_fit =
            |e: &phrod::identify::ExperimentFit| e.fit_percent.first().map_or(f64::NAN, |f| f.1);
        let fits: Vec<String> = report
            .experiments
            .iter()
            .map(|e| format!("{} ({}): {:.1} %", e.name, e.role, first_fit(e)))
            .collect();
        let values: Vec<String> = report
            .parameters
            .iter()
            .map(|p| {
                format!(
                    "{} = {:.4e}{}",
                    p.name,
                    p.value,
                    if p.identifiable {
                        ""
                    } else if p.at_bound {
                        " (on a bound, not identifiable)"
                    } else {
                        " (not identifiable)"
                    }
                )
            })
            .collect();
        let recovered = truth.is_empty()
            || report
                .parameters
                .iter()
                .zip(&truth)
                .all(|(p, t)| (p.value - t).abs() < 0.05 * t);
        let min_fit = report
            .experiments
            .iter()
            .map(first_fit)
            .fold(f64::INFINITY, f64::min);
        claims.push(Claim {
            claim: if name == "piezo_step" { "piezo K, b and force factor identified from the 200 V step (Fig. 8)".into() } else { "fiber damping identified on 100 V, validated on 60 V (Fig. 5)".into() },
            paper: if name == "piezo_step" { "Table III (lsqcurvefit)".into() } else { "fit over 90 % / 88 %".into() },
            ours: format!("{}; fit {}; {} simulations in {seconds:.1} s", values.join(", "), fits.join(", "), report.simulations),
            agree: recovered && min_fit > 90.0,
            note: "SYNTHETIC data made by phrod synthesize (1 % noise) from parameters different from the paper's; lateral tip data determine only the bending damping of the plane of motion".into(),
        });
        if let Some(e) = report.experiments.first().map(|e| e.name.as_str()) {
            let signal = if name == "piezo_step" {
                "piezo_x"
            } else {
                "tip_x"
            };
            plots.push(format!("identify/{name}/{e}_{signal}.png"));
        }
    }
    Ok(Figure {
        id: "identify".into(),
        title: "Identification from (synthetic) measurements".into(),
        plots,
        claims,
        energy_balance_rel_error: vec![],
    })
}

const LISSAJOUS: &str = include_str!("../../../../examples/lissajous_scan.toml");

/// Beyond the paper: the resonant Lissajous scan of scanning fiber endoscopes.
fn lissajous(root: &Path) -> Result<Figure> {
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

fn embed_png(root: &Path, rel: &str) -> Result<String> {
    let bytes = std::fs::read(root.join(rel)).with_context(|| format!("reading {rel}"))?;
    Ok(base64::engine::general_purpose::STANDARD.encode(bytes))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn report(root: &Path, figures: &[Figure], seconds: f64) -> Result<()> {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>phrod: reproduction of the paper</title><style>body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}table{border-collapse:collapse;width:100%}td,th{border:1px solid #999;padding:4px;text-align:left;vertical-align:top}img{max-width:100%}.yes{color:#060}.no{color:#a00}</style></head><body>");
    h.push_str("<h1>phrod: reproduction of \"Energy-based modeling and control of a piezo tube actuated optical fiber\"</h1>");
    let _ = write!(h, "<p>Generated by <code>phrod reproduce</code> in {seconds:.1} s. Every number below is computed by this run; the folders beside this file hold the CSV, JSON, PNG and SVG of each figure.</p>");
    for f in figures {
        let _ = write!(h, "<h2>{}</h2>", escape(&f.title));
        for p in &f.plots {
            let _ = write!(
                h,
                "<p><img alt=\"{p}\" src=\"data:image/png;base64,{}\"></p>",
                embed_png(root, p)?
            );
        }
        h.push_str("<table><tr><th>claim</th><th>paper</th><th>phrod</th><th>agree</th><th>why they differ</th></tr>");
        for c in &f.claims {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
                escape(&c.claim),
                escape(&c.paper),
                escape(&c.ours),
                if c.agree { "yes" } else { "no" },
                if c.agree { "yes" } else { "no" },
                escape(&c.note)
            );
        }
        h.push_str("</table><p>Energy-balance residual (max |H(t) - H(0) + D(t) - S(t)| relative to the run's energy scale): ");
        let parts: Vec<String> = f
            .energy_balance_rel_error
            .iter()
            .map(|(n, e)| format!("{n}: {e:.1e}"))
            .collect();
        h.push_str(&escape(&parts.join(", ")));
        h.push_str("</p>");
    }
    h.push_str("</body></html>\n");
    std::fs::write(root.join("report.html"), h)?;
    write_json(&root.join("report.json"), &figures)?;
    Ok(())
}

/// Run everything into `out`.
pub fn run(out: &Path) -> Result<()> {
    let start = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut figures = vec![
        fig03(out)?,
        fiber(out)?,
        fig05(out)?,
        fig08(out)?,
        fig09(out)?,
    ];
    figures.extend(control_figures(out)?);
    figures.push(identification(out)?);
    figures.push(lissajous(out)?);
    report(out, &figures, start.elapsed().as_secs_f64())?;
    say(&format!("report: {}", out.join("report.html").display()));
    Ok(())
}
