//! The controlled scanner: Figs. 12 to 17 (set points, spiral, gains, IDA-PBC against PD,
//! disturbance, ramp).

use super::{picture, run_named, Claim, Figure, Root};
use crate::commands::run::RunOutput;
use crate::plot::{self, Plot, Series};
use anyhow::Result;
use phrod::scenario::overrides::Override;

const FIG12: &str = include_str!("../../../../../examples/paper/fig12_setpoint_2d.toml");
const FIG13: &str = include_str!("../../../../../examples/paper/fig13_spiral.toml");
const FIG09_1HZ: &str = include_str!("../../../../../examples/paper/fig09_sine_1Hz.toml");
const FIG14: [(&str, &str); 4] = [
    (
        "fig14_ktilde_500",
        include_str!("../../../../../examples/paper/fig14_ktilde_500.toml"),
    ),
    (
        "fig14_ktilde_1000",
        include_str!("../../../../../examples/paper/fig14_ktilde_1000.toml"),
    ),
    (
        "fig14_ktilde_2000",
        include_str!("../../../../../examples/paper/fig14_ktilde_2000.toml"),
    ),
    (
        "fig14_ktilde_5000",
        include_str!("../../../../../examples/paper/fig14_ktilde_5000.toml"),
    ),
];
const FIG15: &str = include_str!("../../../../../examples/paper/fig15_idapbc_vs_pd.toml");
const FIG16: &str = include_str!("../../../../../examples/paper/fig16_disturbance.toml");
const FIG17: &str = include_str!("../../../../../examples/paper/fig17_ramp.toml");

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

pub(super) fn control_figures(root: &Root) -> Result<Vec<Figure>> {
    let (fig14, ida) = fig14(root)?;
    Ok(vec![
        fig12(root)?,
        fig13(root)?,
        fig14,
        fig15(root, &ida)?,
        fig16(root)?,
        fig17(root)?,
    ])
}

/// Fig. 12: IDA-PBC to a 2D set point, settling time.
fn fig12(root: &Root) -> Result<Figure> {
    let dir = root.join("fig12");
    let o = run_named(root, FIG12, "fig12_setpoint_2d", &dir, |_| vec![])?;
    let (mx, my) = (metrics(&o, 0), metrics(&o, 1));
    Ok(Figure {
        id: "fig12".into(),
        title: "Fig. 12: IDA-PBC to the set point (10, -10) um".into(),
        plots: vec![picture("fig12/tracking.png", "Tip x and y against the references of the 2D set point under the IDA-PBC law."), picture("fig12/tracking_error.png", "Tracking error of the 2D set point on each axis.")],
        claims: vec![Claim {
            claim: "the desired position is reached in about 1 s".into(),
            paper: "about 1 s".into(),
            ours: format!("2 % settling x {}, y {}; 10-90 % rise {}", secs(mx.settling_time_s), secs(my.settling_time_s), secs(mx.rise_time_s)),
            agree: mx.settling_time_s.is_some_and(|t| t < 1.5),
            partly: false,
 synthetic: false,
            note: "with K~ = 2000 read in mN/m and b~ = 1 N s/m the continuous-time time constant is b~/K~ = 0.5 s; the 10 kHz zero-order hold of the spring cancellation K p adds a damping K T / 2 = 1.38 N s/m (test sampled_loop_time_constant_matches_the_zoh_estimate), so tau = 1.19 s".into(),
        }],
        energy_balance_rel_error: vec![("fig12".into(), o.summary.energy.balance_max_rel_error)],
    })
}

/// Fig. 13: the spiral of eq. 44, and the same with hysteresis and creep in the tube, present and compensated.
fn fig13(root: &Root) -> Result<Figure> {
    let dir = root.join("fig13");
    let o = run_named(root, FIG13, "fig13_spiral", &dir, |_| vec![])?;
    let (mx, my) = (metrics(&o, 0), metrics(&o, 1));
    // the same spiral with the literature-typical hysteresis and creep of the Fig. 9 runs in
    // the tube: present, and compensated by the inverse-model feedforward after the controller
    let fig09 = root.scenario(FIG09_1HZ, "fig09_sine_1Hz")?;
    // its slip and creep elements, by the keys that write them, and the feedforward that
    // inverts the plant's own
    use phrod::identify::ParameterKind as K;
    let elements = phrod::identify::written(&[K::HysteresisStiffness, K::CreepTime], &fig09);
    anyhow::ensure!(!elements.is_empty(), "the Fig. 9 scenario drives the tube");
    let with_tube = |compensate: bool| {
        let mut changes = elements.clone();
        if compensate {
            changes.push(Override::new("compensation.hysteresis", "plant"));
            changes.push(Override::new("compensation.creep", "plant"));
        }
        move |_: &phrod::scenario::Scenario| changes
    };
    let present = run_named(
        root,
        FIG13,
        "fig13_spiral_hysteresis",
        &dir.join("hysteresis"),
        with_tube(false),
    )?;
    let compensated = run_named(
        root,
        FIG13,
        "fig13_spiral_compensated",
        &dir.join("compensated"),
        with_tube(true),
    )?;
    let rms = |o: &RunOutput| {
        let (x, y) = (metrics(o, 0), metrics(o, 1));
        (1e6 * x.rms_error_m, 1e6 * y.rms_error_m)
    };
    let (absent_rms, present_rms, compensated_rms) = (rms(&o), rms(&present), rms(&compensated));
    let stuck_nm = present
        .samples
        .iter()
        .map(|s| 1e9 * s.tip[0].hypot(s.tip[1]))
        .fold(0.0, f64::max);
    let path = |o: &RunOutput, label: &str| {
        Series::line(
            label,
            o.samples
                .iter()
                .map(|s| (1e6 * s.tip[0], 1e6 * s.tip[1]))
                .collect(),
        )
    };
    plot::write(
        &Plot {
            title: "Fig. 13 with hysteresis and creep in the tube: tip paths".into(),
            x_label: "tip x (um)".into(),
            y_label: "tip y (um)".into(),
            // the stuck tip's path is a speck at the centre: drawn last, as markers
            series: vec![
                path(&o, "linear tube"),
                path(&compensated, "compensated"),
                Series {
                    markers: true,
                    ..path(&present, "hysteresis and creep")
                },
            ],
            equal_axes: true,
            log: (false, false),
        },
        &dir.join("path_xy_hysteresis"),
    )?;
    Ok(Figure {
        id: "fig13".into(),
        title: "Fig. 13: spiral of eq. 44 (100 points, 0 to 5 um, 0 to 6 pi, 45 s)".into(),
        plots: vec![
            picture("fig13/path_xy.png", "Tip path in the plane (equal axes) against the spiral of eq. 44."),
            picture("fig13/tracking.png", "Tip x and y against the spiral's references over time."),
            picture("fig13/path_xy_hysteresis.png", format!("The same spiral with hysteresis and creep in the tube: present (the markers at the centre: the tip stays within {stuck_nm:.1} nm of it, the slip elements never yield to the energy-shaping force), and compensated by the feedforward.")),
        ],
        claims: vec![Claim {
            claim: "the tip follows the spiral in a satisfactory way".into(),
            paper: "(plot only)".into(),
            ours: format!("RMS error x {:.3} um, y {:.3} um; largest {:.3} um", 1e6 * mx.rms_error_m, 1e6 * my.rms_error_m, 1e6 * mx.max_error_m.max(my.max_error_m)),
            agree: mx.rms_error_m.max(my.rms_error_m) < 0.5e-6,
            partly: false,
 synthetic: false,
            note: "each point is held 0.45 s, shorter than the closed-loop time constant (1.19 s): the tip cuts the corners of the reference and lags it".into(),
        }, Claim {
            claim: "(beyond the paper) hysteresis in the tube defeats the energy shaping; the feedforward restores it".into(),
            paper: "(future work)".into(),
            ours: format!(
                "RMS error x / y: linear tube {:.3} / {:.3} um, hysteresis and creep present {:.3} / {:.3} um, compensated {:.3} / {:.3} um",
                absent_rms.0, absent_rms.1, present_rms.0, present_rms.1, compensated_rms.0, compensated_rms.1
            ),
            agree: compensated_rms.0.max(compensated_rms.1) < present_rms.0.min(present_rms.1),
            partly: false,
 synthetic: false,
            note: "the law cancels the tube's spring K p and puts K~ = 2 N/m in its place; stuck slip elements add 0.5 K = 13.8 kN/m that it does not cancel, so the tip hardly leaves the centre. The feedforward (aimed at the linear tube's position k_f V / K) cancels them; LITERATURE-TYPICAL parameters of the Fig. 9 runs".into(),
        }],
        energy_balance_rel_error: vec![
            ("fig13".into(), o.summary.energy.balance_max_rel_error),
            ("fig13_hysteresis".into(), present.summary.energy.balance_max_rel_error),
            ("fig13_compensated".into(), compensated.summary.energy.balance_max_rel_error),
        ],
    })
}

/// Fig. 14: 5 um steps at four K~, and K~ = 2000 read literally in N/m; also the K~ = 2000 run, which Fig. 15 compares against.
fn fig14(root: &Root) -> Result<(Figure, RunOutput)> {
    let dir = root.join("fig14");
    let mut series = Vec::new();
    let mut settle = Vec::new();
    let mut over = Vec::new();
    let mut energy = Vec::new();
    let mut outs = Vec::new();
    for (name, text) in FIG14 {
        let o = run_named(root, text, name, &dir.join(name), |_| vec![])?;
        let m = metrics(&o, 0);
        settle.push(m.settling_time_s.unwrap_or(f64::INFINITY));
        over.push(m.overshoot_percent);
        series.push(tip_series(
            &o,
            &format!("K~ = {} mN/m", name.trim_start_matches("fig14_ktilde_")),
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
    let literal = super::run_to_its_end(
        root,
        FIG14[2].1,
        "fig14_ktilde_2000_literal_N_per_m",
        &dir.join("literal_n_per_m"),
        |_| {
            vec![
                Override::new("control.k_tilde_unit", "N/m"),
                Override::new("time.duration_s", 0.2),
            ]
        },
    )?;
    let peak = literal
        .samples
        .iter()
        .map(|s| s.tip[0].abs())
        .fold(0.0, f64::max);
    let diverged = literal
        .summary
        .control
        .as_ref()
        .is_some_and(|c| c.diverging.is_some());
    let literal_note = match &literal.summary.status {
        phrod::run::RunStatus::Failed(_) if diverged => format!(
            "read literally in N/m, K~ = 2000 N/m, the loop is unstable: the tip swings up to {:.1} um and the run stops at t = {:.4} s, where the growing state leaves the implicit step without a solution",
            1e6 * peak,
            literal.summary.simulated_seconds
        ),
        phrod::run::RunStatus::Failed(e) => anyhow::bail!("fig14_ktilde_2000_literal_N_per_m failed: {e}"),
        _ => format!(
            "read literally in N/m, K~ = 2000 N/m: tip peak {:.1} um in 0.2 s for a 5 um step ({})",
            1e6 * peak,
            if peak > 20e-6 { "unstable" } else { "stable" }
        ),
    };
    let figure = Figure {
        id: "fig14".into(),
        title: "Fig. 14: IDA-PBC with different K~".into(),
        plots: vec![picture("fig14/fig14_ktilde.png", "The 5 um step under the IDA-PBC for several K~ (mN/m): rise, overshoot and settling as K~ grows.")],
        claims: vec![
            Claim { claim: "the response is faster with larger K~".into(), paper: "500 < 1000 < 2000 < 5000".into(), ours: format!("2 % settling {}", fmt(&settle, " s")), agree: faster, partly: false,
 synthetic: false, note: "gains read in mN/m (docs/model.md, Control)".into() },
            Claim { claim: "no overshoot at K~ = 2000".into(), paper: "none".into(), ours: format!("{:.3} %", over[2]), agree: over[2] < 1.0, partly: false,
 synthetic: false, note: String::new() },
            Claim {
                claim: "important overshoot at K~ = 5000".into(),
                paper: "large overshoot".into(),
                ours: format!("{:.3} %", over[3]),
                agree: over[3] > 5.0,
                partly: false,
 synthetic: false,
                note: format!("the two-mass estimate of docs/model.md (Control) predicts instability above 4.3 N/m in continuous time; the sampled loop's extra damping K T/2 keeps 5 N/m stable and overdamped here. {literal_note}"),
            },
        ],
        energy_balance_rel_error: energy,
    };
    let ida = outs.swap_remove(2);
    Ok((figure, ida))
}

/// Fig. 15: PD against IDA-PBC (`ida`, the K~ = 2000 run of Fig. 14) with the same gains.
fn fig15(root: &Root, ida: &RunOutput) -> Result<Figure> {
    let dir = root.join("fig15");
    let pd = run_named(root, FIG15, "fig15_pd", &dir, |_| vec![])?;
    let mut s15 = vec![
        tip_series(ida, "IDA-PBC, K~ = 2000 mN/m, b~ = 1 N s/m", 0),
        tip_series(&pd, "PD, K~ = 2000 mN/m, b~ = 1 N s/m", 0),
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
    Ok(Figure {
        id: "fig15".into(),
        title: "Fig. 15: IDA-PBC against PD".into(),
        plots: vec![picture("fig15/fig15_idapbc_vs_pd.png", "The 5 um step under the IDA-PBC and under the PD law with the same gains.")],
        claims: vec![Claim {
            claim: "PD is slower than IDA-PBC".into(),
            paper: "slower".into(),
            ours: format!(
                "PD on the tip error with K~ = 2 N/m, b~ = 1 N s/m: the tip oscillation grows {growth:.0}x from the first to the last second (peak {:.2} um for a 5 um step): {}",
                1e6 * pd_peak,
                if growth > 2.0 { "unstable" } else { "stable" }
            ),
            agree: false,
            partly: false,
 synthetic: false,
            note: "PD keeps the tube's own spring (K = 2.8e4 N/m) in the loop, so its steady state is K~ p*/(K + K~) = 0.4 nm, and derivative feedback on the non-collocated tip destabilizes the fiber's second bending mode (the growing oscillation is at 504 Hz); IDA-PBC cancels the spring with K p_pzt".into(),
        }],
        energy_balance_rel_error: vec![("fig15_pd".into(), pd.summary.energy.balance_max_rel_error)],
    })
}

/// Fig. 16: a set point switch and a disturbance on the tube.
fn fig16(root: &Root) -> Result<Figure> {
    let dir = root.join("fig16");
    let o = run_named(root, FIG16, "fig16_disturbance", &dir, |_| vec![])?;
    let after = |t0: f64, target: f64| -> Option<f64> {
        let tail: Vec<&phrod::simulation::Sample> =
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
        let tail: Vec<&phrod::simulation::Sample> = o
            .samples
            .iter()
            .filter(|s| s.time >= 2.0 && s.time < 4.0)
            .collect();
        tail.iter()
            .find(|s| (s.tip[0] - 5e-6).abs() <= 0.02 * 5e-6)
            .map(|s| s.time - 2.0)
    };
    let recover = after(4.0, 5e-6);
    Ok(Figure {
        id: "fig16".into(),
        title: "Fig. 16: set point 6 um then 5 um, disturbance at t = 4 s".into(),
        plots: vec![picture("fig16/tracking.png", "Tip x under a disturbance force during the set point: the loop's rejection.")],
        claims: vec![
            Claim { claim: "after the switch at t = 2 s the tip reaches 5 um in less than 1 s".into(), paper: "< 1 s".into(), ours: format!("within 2 % of 5 um after {}", secs(settle_switch)), agree: settle_switch.is_some_and(|t| t < 1.0), partly: false,
 synthetic: false, note: "the 1 um step settles with the same 1.19 s time constant as Fig. 12".into() },
            Claim { claim: "the tip returns after the disturbance by about t = 6 s".into(), paper: "about 2 s".into(), ours: format!("back within 20 nm of 5 um {} after t = 4 s (2 uN for 0.2 s on the tube)", secs(recover)), agree: recover.is_some_and(|t| t < 2.5), partly: false,
 synthetic: false, note: "the disturbance of the paper (a table movement) is not specified; ours is a force pulse on the tube".into() },
        ],
        energy_balance_rel_error: vec![("fig16".into(), o.summary.energy.balance_max_rel_error)],
    })
}

/// Fig. 17: ramp tracking.
fn fig17(root: &Root) -> Result<Figure> {
    let dir = root.join("fig17");
    let o = run_named(root, FIG17, "fig17_ramp", &dir, |_| vec![])?;
    let ramp_err = o
        .samples
        .iter()
        .filter(|s| s.time > 2.0 && s.time <= 10.0)
        .map(|s| (s.reference.map_or(0.0, |r| r[0]) - s.tip[0]).abs())
        .fold(0.0, f64::max);
    Ok(Figure {
        id: "fig17".into(),
        title: "Fig. 17: ramp tracking".into(),
        plots: vec![
            picture(
                "fig17/tracking.png",
                "Tip x against the 0.5 um/s ramp reference.",
            ),
            picture(
                "fig17/tracking_error.png",
                "Tracking error during the ramp.",
            ),
        ],
        claims: vec![Claim {
            claim: "the tracking error stays within +-0.5 um".into(),
            paper: "+-0.5 um".into(),
            ours: format!(
                "largest error during the ramp {:.3} um (0.5 um/s ramp)",
                1e6 * ramp_err
            ),
            agree: ramp_err <= 0.5e-6,
            partly: false,
            synthetic: false,
            note: "a type-0 loop lags a ramp by slope x tau = 0.5 um/s x 1.19 s = 0.6 um".into(),
        }],
        energy_balance_rel_error: vec![("fig17".into(), o.summary.energy.balance_max_rel_error)],
    })
}
