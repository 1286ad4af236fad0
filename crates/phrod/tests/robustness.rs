//! Control under model errors (docs/model.md, Integral law; docs/scenarios.md,
//! `[control.uncertainty]`): the integral law holds where the paper's IDA-PBC fails, and the
//! design check's linear verdicts match the nonlinear runs.

use crate::common;
use phrod::control::{ControllerKind, Uncertain};
use phrod::robustness::{DesignCheck, Point};
use phrod::run::{Recorder, RunOptions};
use phrod::scenario::Scenario;
use std::path::Path;

/// The Fig. 12 set point (10, -10) um at 10 cells, K~ = 2 N/m, b~ = 1 N s/m, 10 kHz.
fn set_point(law: &str, duration: f64) -> String {
    format!(
        r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 10
[piezo]
preset = "paper"
[time]
duration_s = {duration}
dt_s = 1e-4
[control]
law = "{law}"
k_tilde = 2.0
b_tilde_n_s_per_m = 1.0
[reference]
set_points = [[0.0, 10e-6, -10e-6]]
[output]
record_every = 100
shape_snapshots = 0
"#
    )
}

/// The run's x-axis metrics, or None if it diverged (reported or failed).
fn outcome(s: &Scenario) -> Option<phrod::control::AxisMetrics> {
    let mut keep = Recorder::default();
    let summary = phrod::run::run(s, &mut keep, &RunOptions::UNCHECKED).ok()?;
    let control = summary.control?;
    if control.diverging.is_some() || summary.status != phrod::run::RunStatus::Completed {
        return None;
    }
    Some(control.axes[0].clone())
}

/// The controller's model of the tube off by `dk` on K and `dkf` on k_f.
fn with_model_error(law: &str, duration: f64, dk: f64, dkf: f64) -> Scenario {
    let tube = phrod::actuator::PiezoTube::paper();
    let k = tube.axis1.stiffness * (1.0 + dk);
    let kf = tube.axis1.force_factor * (1.0 + dkf);
    common::with_overrides(
        &set_point(law, duration),
        &[
            ("control.model.stiffness_n_per_m", &format!("[{k}, {k}]")),
            (
                "control.model.force_factor_n_per_v",
                &format!("[{kf}, {kf}]"),
            ),
        ],
    )
    .unwrap()
}

/// The paper's law cancels the tube's 27.6 kN/m spring to impose K~ = 2 N/m: a 10 % error
/// leaves a spring 1400 times K~ in the loop, of either sign. The integral law keeps the
/// spring, so the same errors change the loop by a few percent: it settles within 1 % at
/// every corner of the +-10 % box, within twice its nominal settling time, and its nominal
/// settling is no slower than 1.2 times the paper law's.
#[test]
fn the_integral_law_settles_where_idapbc_fails() {
    let paper = outcome(&with_model_error("idapbc", 6.0, 0.0, 0.0)).unwrap();
    let nominal = outcome(&with_model_error("integral", 6.0, 0.0, 0.0)).unwrap();
    let (tp, ti) = (
        paper.settling_time_s.unwrap(),
        nominal.settling_time_s.unwrap(),
    );
    println!("nominal settling: idapbc {tp:.3} s, integral {ti:.3} s");
    assert!(ti <= 1.2 * tp);
    for (dk, dkf) in [(0.1, -0.1), (-0.1, 0.1), (0.1, 0.1), (-0.1, -0.1)] {
        let m = outcome(&with_model_error("integral", 6.0, dk, dkf)).unwrap();
        let settling = m.settling_time_s.unwrap();
        println!(
            "model K {:+.0} %, k_f {:+.0} %: settling {settling:.3} s, final error {:.2e} m",
            100.0 * dk,
            100.0 * dkf,
            m.steady_state_error_m
        );
        assert!(m.steady_state_error_m.abs() < 1e-2 * 10e-6);
        assert!(settling < 2.0 * ti);
    }
    // the paper's law at the corner where the model's spring is the larger
    assert!(outcome(&with_model_error("idapbc", 1.0, 0.1, -0.1)).is_none());
}

fn check(law: &str, box_: &str) -> (Scenario, DesignCheck) {
    let text = format!("{}\n[control.uncertainty]\n{box_}\n", set_point(law, 1.0));
    let s = Scenario::from_toml(&text, "check").unwrap();
    let c = DesignCheck::new(&text, Path::new("."), &s).unwrap();
    (s, c)
}

/// The design check's verdict at each point of a +-5 % box on K, k_f, M and E (16 vertices,
/// 8 seeded random points) agrees with a 1 s nonlinear run of the perturbed plant for both
/// laws. Points with a radius from 1 to 1 + 1e-3 are left out: at 10 kHz a radius 1 + 1e-3
/// grows 10x in 0.23 s, slower growth may not show in a 1 s run (a stable loop's radius is
/// close to 1 too: its set-point pole, e^(-T/tau) = 0.9999 for tau = 1 s).
#[test]
fn the_design_check_predicts_the_nonlinear_runs() {
    let box_ = "stiffness = 0.05\nforce_factor = 0.05\nmass = 0.05\nyoungs_modulus = 0.05\nrandom_points = 8\nseed = 3";
    for law in ["idapbc", "integral"] {
        let (_, c) = check(law, box_);
        let report = c.run(&|| {}).unwrap();
        assert_eq!(report.points.len(), 1 + 16 + 8);
        let (mut agree, mut compared) = (0, 0);
        for r in &report.points {
            if (1.0..1.0 + 1e-3).contains(&r.spectral_radius) {
                continue;
            }
            compared += 1;
            let ran = outcome(&c.perturbed(&r.point).unwrap()).is_some();
            if ran == r.stable {
                agree += 1;
            } else {
                println!(
                    "disagree at {}: radius {}",
                    r.point.describe(),
                    r.spectral_radius
                );
            }
        }
        println!(
            "{law}: {:.1} % stable, {agree} of {compared} verdicts agree; worst {} at {}",
            100.0 * report.stable_fraction,
            report.points[report.worst].spectral_radius,
            report.points[report.worst].point.describe()
        );
        assert!(compared >= 16);
        assert_eq!(agree, compared);
        if law == "integral" {
            assert!(report.robustly_stable);
            // the kept spring leaves gain margin on every plant of the box
            let gm = report.worst_gain_margin_db.unwrap();
            println!(
                "integral: smallest gain margin {gm:.2} dB, phase margin {:?} deg",
                report.worst_phase_margin_deg
            );
            assert!(gm > 1.0);
        } else {
            assert!(report.stable_fraction < 0.9);
        }
    }
}

/// A perturbed plant scales each parameter wherever it is given, both axes alike, keeps
/// the controller on the nominal tube, and adds the delay.
#[test]
fn a_perturbed_plant_changes_the_plant_only() {
    let (s, c) = check(
        "integral",
        "stiffness = [-0.1, 0.2]\nforce_factor = { min = 3.5e-3, max = 4e-3 }\nyoungs_modulus = 0.1\ndamping_ratio = 0.5\ndelay_samples = 2\nrandom_points = 0",
    );
    let nominal = s.drive().as_ref().unwrap().tube.clone();
    let point = Point {
        kind: "vertex",
        deviations: vec![
            (Uncertain::Stiffness, 0.2),
            (Uncertain::ForceFactor, -0.1),
            (Uncertain::YoungsModulus, 0.1),
            (Uncertain::DampingRatio, -0.5),
        ],
        extra_delay_samples: 2,
    };
    let p = c.perturbed(&point).unwrap();
    let tube = &p.drive().as_ref().unwrap().tube;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(tube.axis1.stiffness, 1.2 * nominal.axis1.stiffness));
    assert!(close(tube.axis2.stiffness, 1.2 * nominal.axis2.stiffness));
    assert!(close(
        tube.axis2.force_factor,
        0.9 * nominal.axis2.force_factor
    ));
    assert!(close(tube.mass, nominal.mass));
    assert!(close(p.rod().youngs_modulus, 1.1 * s.rod().youngs_modulus));
    // B = 2 zeta1 / omega1 K: zeta halved, omega1 and K up by sqrt(1.1) and 1.1
    let b = |s: &Scenario| s.rod().damping.bending_torsion[0];
    assert!(close(b(&p), b(&s) * 0.5 * 1.1 / 1.1f64.sqrt()));
    let control = p.control().as_ref().unwrap();
    assert_eq!(
        control.model.as_ref().unwrap().axis1.stiffness,
        nominal.axis1.stiffness
    );
    assert_eq!(control.delay_samples, 2);
    assert!(matches!(
        control.controller,
        ControllerKind::Integral { .. }
    ));
    // the vertices: 4 wide bounds and the delay; the absolute bound read against k_f
    let points = c.points();
    assert_eq!(points.len(), 1 + 32);
    let kf = nominal.axis1.force_factor;
    let ends: Vec<f64> = points[1..].iter().map(|p| p.deviations[1].1).collect();
    assert!(ends
        .iter()
        .all(|d| close(*d, 3.5e-3 / kf - 1.0) || close(*d, 4e-3 / kf - 1.0)));
}

/// Bad bounds name the key, the value and what is expected.
#[test]
fn bad_uncertainty_is_refused_with_the_key() {
    for (line, needle) in [
        ("stiffness = 1.5", "control.uncertainty.stiffness"),
        ("mass = [0.1, -0.1]", "control.uncertainty.mass"),
        (
            "density = { min = 0.0, max = 2000.0 }",
            "control.uncertainty.density",
        ),
        ("delay_samples = -1", "control.uncertainty.delay_samples"),
        (
            "random_points = 1000000000",
            "control.uncertainty.random_points",
        ),
        ("seed = 2", "needs at least one bound"),
        ("stifness = 0.05", "stifness"),
        ("stiffness = \"five\"", "a relative half-width (0.05)"),
        ("stiffness = [0.1]", "a relative half-width (0.05)"),
    ] {
        let text = format!(
            "{}\n[control.uncertainty]\n{line}\n",
            set_point("integral", 1.0)
        );
        let e = Scenario::from_toml(&text, "bad").unwrap_err().to_string();
        println!("{line}: {e}");
        assert!(e.contains(needle), "{line}: {e}");
    }
    // a fiber without damping values has no damping to vary
    let text = common::without(
        &format!(
            "{}\n[control.uncertainty]\ndamping_ratio = 0.1\n",
            set_point("integral", 1.0)
        ),
        &["rod.damping.first_mode_damping_ratio"],
    );
    let s = Scenario::from_toml(&text, "bad").unwrap();
    let e = DesignCheck::new(&text, Path::new("."), &s)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("control.uncertainty.damping_ratio"), "{e}");
    // the law's own key
    let e = Scenario::from_toml(
        &common::edit(
            &set_point("idapbc", 1.0),
            &[("control.integral_time_s", "0.5")],
        ),
        "bad",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("control.integral_time_s"), "{e}");
}

/// The integral output regulator on the 50 Hz circle (10 cells, 16 s) tracks within 1 % in
/// amplitude and 1 degree in phase at the nominal point and at every corner of a +-5 % box of
/// the model's K and k_f, where IDA-PBC's regulator diverges at one corner. Without a
/// regulator stiffness it is refused (no default converges in a useful time).
#[test]
fn integral_regulation_tracks_under_model_errors() {
    let file = common::root().join("examples/regulation/circle_50hz_robust.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let tube = phrod::actuator::PiezoTube::paper();
    for (dk, dkf) in [
        (0.0, 0.0),
        (0.05, -0.05),
        (-0.05, 0.05),
        (0.05, 0.05),
        (-0.05, -0.05),
    ] {
        let k = tube.axis1.stiffness * (1.0 + dk);
        let kf = tube.axis1.force_factor * (1.0 + dkf);
        let s = common::with_overrides(
            &text,
            &[
                ("discretization.cells", "10"),
                ("control.model.stiffness_n_per_m", &format!("[{k}, {k}]")),
                (
                    "control.model.force_factor_n_per_v",
                    &format!("[{kf}, {kf}]"),
                ),
            ],
        )
        .unwrap();
        let mut keep = Recorder::default();
        let summary = phrod::run::run(&s, &mut keep, &RunOptions::UNCHECKED).unwrap();
        let control = summary.control.unwrap();
        assert_eq!(control.law_name, "output_regulation_integral");
        assert!(control.diverging.is_none() && control.limit_cycle.is_none());
        for axis in &control.periodic {
            let f = &axis.as_ref().unwrap().frequencies[0];
            println!(
                "K {:+.0} %, k_f {:+.0} %: amplitude {:+.3} %, phase {:+.4} deg",
                100.0 * dk,
                100.0 * dkf,
                f.amplitude_error_percent,
                f.phase_error_deg
            );
            assert!(f.amplitude_error_percent.abs() < 1.0);
            assert!(f.phase_error_deg.abs() < 1.0);
        }
    }
    let e = Scenario::from_toml(
        &common::without(&text, &["control.regulator_stiffness"]),
        "bad",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("control.regulator_stiffness"), "{e}");
}

/// A vertex of the +-5 % box whose closed loop (two identical axes: every eigenvalue twice)
/// made faer's blocked eigenvalue solver loop without end: the locus of `phrod margins`
/// completes on it (math::eigen, docs/decisions.md 52).
#[test]
fn margins_end_on_the_loop_that_hung_the_eigensolver() {
    let tube = phrod::actuator::PiezoTube::paper();
    let (k, kf) = (0.95 * tube.axis1.stiffness, 0.95 * tube.axis1.force_factor);
    let b = 0.95 * tube.axis1.damping;
    let text =
        std::fs::read_to_string(common::root().join("examples/sweep/robust_nominal.toml")).unwrap();
    let s = common::with_overrides(
        &text,
        &[
            ("discretization.cells", "10"),
            ("piezo.stiffness_n_per_m", &format!("[{k}, {k}]")),
            ("piezo.force_factor_n_per_v", &format!("[{kf}, {kf}]")),
            ("piezo.mass_kg", &format!("{}", 1.05 * tube.mass)),
            ("piezo.damping_n_s_per_m", &format!("[{b}, {b}]")),
            ("rod.youngs_modulus_pa", "8.55e9"),
            ("rod.damping.first_mode_damping_ratio", "0.00475"),
        ],
    )
    .unwrap();
    let lin = phrod::margins::SampledLoop::new(&s).unwrap();
    let ks: Vec<f64> = (0..25)
        .map(|i| 2.0 * 10f64.powf(-2.0 + i as f64 / 6.0))
        .collect();
    let locus = lin.locus(&ks).unwrap();
    assert_eq!(locus.len(), 25);
    assert!(locus[12].1[0].norm() < 1.0);
}

/// The integral regulator's stiffness as the examples choose it: the kept spring makes the
/// tube |K + i w b~| / |K~ + i w b~| = 88 times stiffer at 50 Hz and 1450 at 3 Hz than
/// IDA-PBC's, and the fiber's first mode bounds it above, between 70 and 80 N/m on the 50 Hz
/// circle and between 1000 and 2000 N/m on the 3-4 Hz Lissajous figure (20 cells, the
/// examples' comments and docs/model.md).
#[test]
fn the_integral_regulator_stiffness_is_bounded_by_the_fiber_mode() {
    let tube = phrod::actuator::PiezoTube::paper();
    let ratio = |f: f64| {
        let w = 2.0 * std::f64::consts::PI * f;
        tube.axis1.stiffness.hypot(w) / 2.0f64.hypot(w)
    };
    assert_eq!(ratio(50.0).round(), 88.0);
    assert_eq!((ratio(3.0) / 10.0).round() * 10.0, 1450.0);
    for (file, stable, unstable) in [
        ("circle_50hz_robust.toml", 70000.0, 80000.0),
        ("lissajous_robust.toml", 1.0e6, 2.0e6),
    ] {
        let text =
            std::fs::read_to_string(common::root().join("examples/regulation").join(file)).unwrap();
        for (k, expected) in [(stable, true), (unstable, false)] {
            let s =
                common::with_overrides(&text, &[("control.regulator_stiffness", &k.to_string())])
                    .unwrap();
            let radius = phrod::robustness::spectral_radius(&s).unwrap();
            println!("{file} at {k} mN/m: spectral radius {radius}");
            assert_eq!(radius < 1.0, expected, "{file} at {k} mN/m");
        }
    }
}
