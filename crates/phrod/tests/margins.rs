//! The linearized sampled loop against the nonlinear simulation it models: the K~ where the
//! closed-loop eigenvalues leave the unit circle separates runs that settle from runs that
//! diverge; the margins of a stable loop are positive and vanish at the limit.

use crate::common;
use phrod::margins::SampledLoop;
use phrod::run::{run, Recorder, RunOptions, RunStatus};
use phrod::scenario::Scenario;

const LOOP: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 10
[piezo]
preset = "paper"
[time]
duration_s = 2.0
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 2.0
b_tilde_n_s_per_m = 1.0
rate_hz = 10000
velocity_estimator = "filtered_difference"
estimator_cutoff_hz = 500
[reference]
x = { kind = "step", at_s = 0.0, after = 5e-6 }
[output]
record_every = 10
"#;

fn scenario(k: f64) -> Scenario {
    Scenario::from_toml(
        &common::edit(LOOP, &[("control.k_tilde", &format!("{k:?}"))]),
        "t",
    )
    .unwrap()
}

#[test]
fn the_predicted_stability_limit_separates_settling_from_diverging_runs() {
    let lin = SampledLoop::new(&scenario(2.0)).unwrap();
    let limit = lin
        .stability_limit(1.0, 100.0)
        .unwrap()
        .expect("a limit in 1..100 N/m");
    println!("predicted limit K~ = {limit} N/m");
    let report = lin.report(2.0).unwrap();
    assert!(report.stable && report.spectral_radius < 1.0, "{report:?}");
    // broken at the voltage, the loop cancels the tube's spring with its model: at 0 Hz
    // L = -(1 - K~/K) exactly (the fiber carries no static force), a gain margin of
    // -20 log10(1 - K~/K) dB: an error of K~/K in the force factor destabilizes the loop
    let m = &report.axes[0];
    let expected = -20.0 * (1.0 - 2.0 / 27571.3f64).log10();
    let gm = m.gain_margin_db.expect("a gain margin");
    assert_eq!(m.gain_margin_hz, Some(0.0));
    assert!(
        (gm / expected - 1.0).abs() < 1e-6,
        "{gm} dB, expected {expected} dB"
    );
    let at = lin.report(0.98 * limit).unwrap();
    assert!(at.stable);
    assert!(!lin.report(1.02 * limit).unwrap().stable);
    growth_rates_match(&lin, limit, scenario);
}

/// The nonlinear run's oscillation (the fiber's first mode, about 85 Hz, which the tip
/// feedback destabilizes) grows or decays at the rate of the predicted eigenvalue, at 0.7 and
/// 1.4 times the predicted limit (within 20 %).
fn growth_rates_match(lin: &SampledLoop, limit: f64, scenario: impl Fn(f64) -> Scenario) {
    for factor in [0.7, 1.4] {
        let k = factor * limit;
        let vals = lin.eigenvalues(k).unwrap();
        let mode = vals
            .iter()
            .find(|v| v.im.atan2(v.re).abs() > 0.01)
            .expect("an oscillatory eigenvalue");
        let predicted = mode.norm().ln() / 1e-4;
        let s = scenario(k);
        let mut rec = Recorder::default();
        let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
        assert_eq!(summary.status, RunStatus::Completed);
        // RMS of the sample-to-sample change of the tip (the oscillation, not the slow
        // approach) over two half seconds
        let rms = |from: f64, to: f64| {
            let w: Vec<f64> = rec
                .samples
                .windows(2)
                .filter(|p| p[0].time >= from && p[1].time <= to)
                .map(|p| p[1].tip[0] - p[0].tip[0])
                .collect();
            (w.iter().map(|d| d * d).sum::<f64>() / w.len() as f64).sqrt()
        };
        let measured = (rms(1.5, 2.0) / rms(1.0, 1.5)).ln() / 0.5;
        println!(
            "K~ = {k:.3} N/m: growth rate predicted {predicted:.4} 1/s, measured {measured:.4} 1/s"
        );
        assert_eq!(predicted > 0.0, measured > 0.0, "K~ = {k}");
        assert!(
            (measured - predicted).abs() < 0.2 * predicted.abs(),
            "K~ = {k}: predicted {predicted}, measured {measured}"
        );
    }
}

/// The loop with the model-based observer of the tube's velocity (its update taken as the
/// linear map the controller runs) is predicted as well: the limit it moves to, and the growth
/// rates on both sides of it.
#[test]
fn the_observer_loop_is_predicted_too() {
    let text = common::edit(
        &common::without(LOOP, &["control.estimator_cutoff_hz"]),
        &[
            ("control.velocity_estimator", "\"observer\""),
            ("control.observer_bandwidth_hz", "500"),
        ],
    );
    assert!(text.contains("observer"));
    let make = |k: f64| {
        Scenario::from_toml(
            &common::edit(&text, &[("control.k_tilde", &format!("{k:?}"))]),
            "t",
        )
        .unwrap()
    };
    let lin = SampledLoop::new(&make(2.0)).unwrap();
    let limit = lin
        .stability_limit(1.0, 100.0)
        .unwrap()
        .expect("a limit in 1..100 N/m");
    println!("observer: predicted limit K~ = {limit} N/m");
    growth_rates_match(&lin, limit, make);
}

/// An output regulator's gain margin is its loop's, not the pole of its internal model (the
/// phase crosses -180 degrees through the infinite gain at the reference's 50 Hz, which gave
/// -255 dB before): the loop gain raised by the margin (through the amplifier, which the
/// controller does not model) puts the closed loop on the unit circle, stable at 0.99 of that
/// gain and unstable at 1.01.
#[test]
fn a_regulators_gain_margin_raises_its_loop_to_the_stability_limit() {
    use phrod::scenario::overrides::Override;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/regulation/circle_50hz_robust.toml"
    );
    let base = Scenario::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    let lin = SampledLoop::new(&base).unwrap();
    let report = lin.report(lin.k_tilde()).unwrap();
    assert!(report.stable, "{report:?}");
    let m = &report.axes[0];
    let (gm, at) = (m.gain_margin_db.unwrap(), m.gain_margin_hz.unwrap());
    // (docs/decisions.md 55: 1.39 dB at 84.7 Hz, the fiber's first mode)
    assert!(
        (gm - 1.389).abs() < 0.005 && (at - 84.67).abs() < 0.05,
        "{m:?}"
    );
    let radius = |factor: f64| {
        let gain = factor * 10f64.powf(gm / 20.0);
        let s = base
            .with(&[Override::new("piezo.amplifier_gain", gain)], "raised")
            .unwrap();
        let lin = SampledLoop::new(&s).unwrap();
        lin.report(lin.k_tilde()).unwrap().spectral_radius
    };
    let (below, above) = (radius(0.99), radius(1.01));
    assert!(
        below < 1.0 && above > 1.0,
        "{gm} dB at {at} Hz: {below} {above}"
    );
}
