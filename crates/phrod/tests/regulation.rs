//! Output regulation (docs/model.md, Output regulation): the internal-model regulator on the
//! full nonlinear fiber against its linearized sampled loop, the steady-state errors of the examples against IDA-PBC's, and the scenario checks.

use crate::common;

use phrod::margins::SampledLoop;
use phrod::run::{Recorder, RunOptions, RunStatus, RunSummary};
use phrod::scenario::Scenario;
use phrod::simulation::Sample;

const CIRCLE: &str = include_str!("../../../examples/regulation/circle_50hz.toml");
const LISSAJOUS: &str = include_str!("../../../examples/regulation/lissajous.toml");
const SPIRAL: &str = include_str!("../../../examples/regulation/spiral.toml");
const MODEL_ERROR: &str = include_str!("../../../examples/regulation/circle_50hz_model_error.toml");

/// An example at 10 cells (the fiber's f1 within 0.3 % of 20 cells), with overrides.
fn scenario(text: &str, set: &[(&str, &str)]) -> Scenario {
    let mut all = vec![("discretization.cells", "10")];
    all.extend_from_slice(set);
    common::with_overrides(text, &all).unwrap()
}

fn run(s: &Scenario) -> (RunSummary, Vec<Sample>) {
    let mut keep = Recorder::default();
    let summary = phrod::run::run(s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    (summary, keep.samples)
}

/// The same scenario under plain IDA-PBC (the internal model removed: the law's key).
fn without_regulator(s: &Scenario) -> Scenario {
    let law = phrod::scenario::overrides::Override::new("control.law", "idapbc");
    s.edited(&[law], &phrod::scenario::REGULATOR_KEYS, "test")
        .unwrap()
}

/// Worst amplitude (%) and phase (degrees) error over both axes and every frequency.
fn worst_errors(summary: &RunSummary) -> (f64, f64) {
    summary.control.as_ref().unwrap().worst_periodic_errors()
}

/// On the linearized sampled loop the regulator's closed loop is asymptotically stable, and
/// its internal model appears as a pair of eigenvalues at each reference frequency, inside the
/// unit circle: the regulation error at that frequency decays at their rate. The nonlinear run
/// at 1 um (geometrically linear) shows that rate: the RMS error over each 0.1 s window decays
/// as exp(sigma t) with the predicted sigma (a fit over 1 to 4 s, within 5 %).
#[test]
fn the_error_decays_at_the_rate_of_the_internal_models_eigenvalues() {
    let s = scenario(
        CIRCLE,
        &[
            ("control.regulator_stiffness", "2000.0"),
            ("reference.x.amplitude", "1e-6"),
            ("reference.y.amplitude", "1e-6"),
            ("time.duration_s", "4.0"),
        ],
    );
    let lin = SampledLoop::new(&s).unwrap();
    let report = lin.report(lin.k_tilde()).unwrap();
    assert!(report.stable, "{report:?}");
    let period = report.period_s;
    // continuous-equivalent rates ln|z| / T of the eigenvalues at 50 Hz
    let vals = lin.eigenvalues(lin.k_tilde()).unwrap();
    let at_50: Vec<f64> = vals
        .iter()
        .filter(|z| z.norm() > 0.0)
        .filter(|z| ((z.im.atan2(z.re) / period / (2.0 * std::f64::consts::PI)) - 50.0).abs() < 0.5)
        .map(|z| z.norm().ln() / period)
        .collect();
    assert_eq!(at_50.len(), 2, "one pair per axis at +50 Hz: {at_50:?}");
    let sigma = at_50[0];
    assert!(
        sigma < 0.0 && (at_50[1] / sigma - 1.0).abs() < 1e-6,
        "{at_50:?}"
    );
    let (_, samples) = run(&s);
    // RMS of the x error over 0.1 s windows, log, least-squares slope over 1..4 s
    let mut points = Vec::new();
    for w in 10..40 {
        let (t0, t1) = (0.1 * w as f64, 0.1 * (w + 1) as f64);
        let e: Vec<f64> = samples
            .iter()
            .filter(|p| p.time >= t0 && p.time < t1)
            .map(|p| p.reference.unwrap()[0] - p.tip[0])
            .collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        points.push((0.5 * (t0 + t1), rms.ln()));
    }
    let n = points.len() as f64;
    let (mt, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = points.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    println!("predicted decay {sigma:.4} 1/s, measured {slope:.4} 1/s");
    assert!((slope / sigma - 1.0).abs() < 0.05, "{slope} vs {sigma}");
}

/// The three examples with the sampled loop (10 kHz, filtered-difference velocity): the
/// steady-state amplitude error at every reference frequency below 1 % and the phase error
/// below 1 degree; IDA-PBC with the same gains misses the amplitude by more than 50 %.
#[test]
fn the_examples_are_regulated_where_idapbc_is_not() {
    for (name, text) in [
        ("lissajous", LISSAJOUS),
        ("circle", CIRCLE),
        ("spiral", SPIRAL),
    ] {
        let s = scenario(text, &[]);
        let (summary, _) = run(&s);
        let (amplitude, phase) = worst_errors(&summary);
        let (plain, _) = run(&without_regulator(&s));
        let (ida_amplitude, ida_phase) = worst_errors(&plain);
        println!(
            "{name}: regulator {amplitude:.3} %, {phase:.3} deg; IDA-PBC {ida_amplitude:.1} %, {ida_phase:.1} deg"
        );
        assert!(amplitude < 1.0 && phase < 1.0, "{name}");
        assert!(ida_amplitude > 50.0, "{name}");
        assert!(summary.energy.balance_max_rel_error < 1e-9, "{name}");
    }
}

/// The regulator designed on a tube whose K and k_f are 5 % high: the steady-state error stays
/// below 3 % (the internal-model principle needs only stability).
#[test]
fn the_regulator_is_robust_to_a_five_percent_model_error() {
    let (summary, _) = run(&scenario(MODEL_ERROR, &[]));
    let (amplitude, phase) = worst_errors(&summary);
    println!("model error: {amplitude:.3} %, {phase:.3} deg");
    assert!(amplitude < 3.0 && phase < 3.0);
}

/// Bad regulator settings are refused with the field named.
#[test]
fn regulator_settings_are_checked() {
    let with = |set: &[(&str, &str)]| common::with_overrides(CIRCLE, set).err();
    let cases: [(&[(&str, &str)], &str); 6] = [
        (
            &[("control.regulator_frequencies_hz", "[]")],
            "control.regulator_frequencies_hz",
        ),
        (
            &[("control.regulator_frequencies_hz", "[50.0, -1.0]")],
            "control.regulator_frequencies_hz[1]",
        ),
        (
            &[("control.regulator_frequencies_hz", "[6000.0]")],
            "Nyquist",
        ),
        (
            &[("control.regulator_stiffness", "-1.0")],
            "control.regulator_stiffness",
        ),
        (
            &[("control.law", "\"idapbc\"")],
            "needs an output-regulation law",
        ),
        (&[("reference.x.frequency_hz", "7000.0")], "Nyquist"),
    ];
    for (set, expected) in cases {
        let e = with(set).unwrap_or_else(|| panic!("{set:?} accepted"));
        assert!(e.contains(expected), "{set:?}: {e}");
    }
    // set points have no frequencies: they must be given
    let e = Scenario::from_toml(
        &common::edit(
            &common::without(CIRCLE, &["reference"]),
            &[("reference.set_points", "[[0.0, 1e-6, 0.0]]")],
        ),
        "t",
    )
    .expect_err("a regulator without frequencies")
    .to_string();
    assert!(e.contains("control.regulator_frequencies_hz"), "{e}");
    // the default stiffness is K~
    let s = scenario(CIRCLE, &[]);
    let text = common::without(CIRCLE, &["control.regulator_stiffness"]);
    let d = Scenario::from_toml(&text, "t").unwrap();
    let im = d.control().clone().unwrap().internal_model.unwrap();
    assert_eq!(im.stiffness_n_per_m, 2.0);
    assert_eq!(im.frequencies_hz, [vec![50.0], vec![50.0]]);
    assert_eq!(
        s.control()
            .clone()
            .unwrap()
            .internal_model
            .unwrap()
            .stiffness_n_per_m,
        3.0
    );
}

/// Above the fiber's first resonance (84.7 Hz) the tip inverts: the passive internal model
/// then pushes its pair to the right (the linearized loop is unstable at 120 Hz), and the
/// phase-aligned form, phi = -pi/2 - arg G from the linearized loop, pulls it left: stable,
/// and a 10 um circle at 120 Hz is tracked within 1 % in 4 s on the nonlinear fiber.
#[test]
fn the_aligned_regulator_tracks_above_the_fibers_resonance() {
    let at_120 = [
        ("reference.x.frequency_hz", "120.0"),
        ("reference.y.frequency_hz", "120.0"),
        ("reference.x.amplitude", "10e-6"),
        ("reference.y.amplitude", "10e-6"),
        ("time.duration_s", "4.0"),
    ];
    let passive = scenario(CIRCLE, &at_120);
    let lin = SampledLoop::new(&passive).unwrap();
    assert!(!lin.report(lin.k_tilde()).unwrap().stable);
    let mut set = at_120.to_vec();
    set.push(("control.regulator_phase", "\"aligned\""));
    let aligned = scenario(CIRCLE, &set);
    let im = aligned
        .control()
        .as_ref()
        .unwrap()
        .internal_model
        .clone()
        .unwrap();
    assert!(im.phases_rad[0][0].abs() > 1.0, "{im:?}");
    let lin = SampledLoop::new(&aligned).unwrap();
    assert!(lin.report(lin.k_tilde()).unwrap().stable);
    let (summary, _) = run(&aligned);
    let (amplitude, phase) = worst_errors(&summary);
    println!(
        "aligned at 120 Hz: {amplitude:.3} %, {phase:.3} deg (phi = {:.3} rad)",
        im.phases_rad[0][0]
    );
    assert!(amplitude < 1.0 && phase < 1.0);
    assert!(summary.control.unwrap().diverging.is_none());
}

/// The limits of docs/model.md (Output regulation), on the linearized loop of the 50 Hz circle:
/// the regulator's stiffness k is bounded by the fiber's first mode under tip feedback (stable
/// at 3 N/m, unstable at 6 N/m); model errors of opposite signs in K and k_f leave a spring on
/// the tube: negative (K +5 %, k_f -5 %: a real eigenvalue outside the unit circle, IDA-PBC
/// itself unstable) or positive (K -5 %, k_f +5 %: stable, but the internal model's pair at
/// 50 Hz decays below 0.2 1/s).
#[test]
fn the_regulators_documented_limits_hold_on_the_linearized_loop() {
    let rate = |s: &Scenario| -> Vec<(f64, f64)> {
        let lin = SampledLoop::new(s).unwrap();
        lin.eigenvalues(lin.k_tilde())
            .unwrap()
            .iter()
            .filter(|z| z.norm() > 0.0)
            .map(|z| {
                (
                    z.norm().ln() / 1e-4,
                    z.im.atan2(z.re) / (2.0 * std::f64::consts::PI * 1e-4),
                )
            })
            .collect()
    };
    let largest = |s: &Scenario| {
        rate(s)
            .iter()
            .map(|r| r.0)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let k3 = largest(&scenario(
        CIRCLE,
        &[("control.regulator_stiffness", "3000.0")],
    ));
    let k6 = largest(&scenario(
        CIRCLE,
        &[("control.regulator_stiffness", "6000.0")],
    ));
    println!("largest growth rate: k = 3 N/m {k3:.3} 1/s, k = 6 N/m {k6:.3} 1/s");
    assert!(k3 < 0.0 && k6 > 0.0);
    let model = |k: f64, kf: f64| {
        let (k, kf) = (27571.3 * k, 0.7557 / 200.0 * kf);
        scenario(
            CIRCLE,
            &[
                ("control.model.stiffness_n_per_m", &format!("[{k}, {k}]")),
                (
                    "control.model.force_factor_n_per_v",
                    &format!("[{kf}, {kf}]"),
                ),
            ],
        )
    };
    let negative = rate(&model(1.05, 0.95));
    let real_growth = negative
        .iter()
        .filter(|r| r.1.abs() < 1e-6)
        .map(|r| r.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let stiff = rate(&model(0.95, 1.05));
    let at_50 = stiff
        .iter()
        .filter(|r| (r.1 - 50.0).abs() < 0.5)
        .map(|r| r.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let worst_stiff = stiff.iter().map(|r| r.0).fold(f64::NEG_INFINITY, f64::max);
    println!("K +5 %, k_f -5 %: real eigenvalue at {real_growth:.1} 1/s; K -5 %, k_f +5 %: pair at 50 Hz {at_50:.3} 1/s");
    assert!(real_growth > 0.0);
    assert!(worst_stiff < 0.0 && at_50 < 0.0 && at_50 > -0.2);
}
