//! Identification from synthetic data: measurements simulated with known parameters plus 1 %
//! Gaussian noise (seeded) are fitted back from initial guesses off by a factor of 3.

use crate::common;

use phrod::identify::{
    identify, synthesize, DataSet, Experiment, FitParameter, FitSettings, ParameterKind, Quantity,
};
use phrod::scenario::Scenario;

const FIBER: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[time]
duration_s = 0.1
dt_s = 5e-5
[initial]
tip_displacement_m = [10e-6, 5e-6, 0.0]
"#;

const PIEZO: &str = common::PIEZO_STEP;

/// Simulated measurements with Gaussian noise of 1 % of each signal's spread.
fn synthetic(s: &Scenario, quantities: &[Quantity], seed: u64) -> DataSet {
    synthesize(s, quantities, 0.01, seed).unwrap()
}

fn param(kind: ParameterKind, truth: f64, factor: f64) -> FitParameter {
    FitParameter {
        kind,
        initial: truth * factor,
        lower: truth * 1e-3,
        upper: truth * 1e3,
        log: kind.is_damping(),
    }
}

#[test]
fn fiber_bending_damping_is_recovered_and_torsion_flagged() {
    let truth = Scenario::from_toml(FIBER, "truth").unwrap();
    let [bx, by, bz] = truth.rod().damping.bending_torsion;
    let data = synthetic(&truth, &[Quantity::TipX, Quantity::TipY], 1);
    let exp = Experiment {
        name: "release".into(),
        scenario: truth.clone(),
        data,
        identification: true,
    };
    let params = [
        param(ParameterKind::BendingTorsion(0), bx, 3.0),
        param(ParameterKind::BendingTorsion(1), by, 1.0 / 3.0),
        param(ParameterKind::BendingTorsion(2), bz, 3.0),
    ];
    let report = identify(&[exp], &params, &FitSettings::default()).unwrap();
    for p in &report.parameters {
        println!(
            "{}: {:.4e} (std {:.2e}, identifiable {})",
            p.name, p.value, p.relative_std_error, p.identifiable
        );
    }
    println!(
        "fit {:?}, {} simulations, {}",
        report.experiments[0].fit_percent, report.simulations, report.termination
    );
    for (p, truth) in report.parameters.iter().zip([bx, by]) {
        assert!(p.identifiable, "{} should be identifiable", p.name);
        assert!(
            (p.value - truth).abs() < 0.05 * truth,
            "{}: {} vs {truth}",
            p.name,
            p.value
        );
    }
    assert!(
        !report.parameters[2].identifiable,
        "torsion damping has no effect on lateral tip motion"
    );
    for (_, f) in &report.experiments[0].fit_percent {
        assert!(*f > 95.0, "fit {f}");
    }
    assert!(report
        .toml_fragment
        .contains("kelvin_voigt_bending_torsion_n_m2_s"));
}

#[test]
fn piezo_parameters_are_recovered_from_a_step() {
    let truth = Scenario::from_toml(PIEZO, "truth").unwrap();
    let tube = truth.drive().as_ref().unwrap().tube.clone();
    let data = synthetic(&truth, &[Quantity::PiezoX], 2);
    let exp = Experiment {
        name: "step".into(),
        scenario: truth.clone(),
        data,
        identification: true,
    };
    let params = [
        param(
            ParameterKind::PiezoStiffness,
            tube.axis1.stiffness,
            1.0 / 3.0,
        ),
        param(ParameterKind::PiezoDamping, tube.axis1.damping, 3.0),
        param(
            ParameterKind::PiezoForceFactor,
            tube.axis1.force_factor,
            3.0,
        ),
    ];
    let report = identify(&[exp], &params, &FitSettings::default()).unwrap();
    for (p, t) in report.parameters.iter().zip([
        tube.axis1.stiffness,
        tube.axis1.damping,
        tube.axis1.force_factor,
    ]) {
        println!(
            "{}: {:.5e} vs {t:.5e} (rel std {:.2e})",
            p.name, p.value, p.relative_std_error
        );
        assert!(
            p.identifiable && (p.value - t).abs() < 0.05 * t,
            "{}: {} vs {t}",
            p.name,
            p.value
        );
    }
    assert!(report.experiments[0].fit_percent[0].1 > 95.0);
}

/// A range that excludes the truth: the fit ends on the bound, which is reported, and the
/// parameter gets no standard error and is not called identifiable.
#[test]
fn a_value_on_its_bound_is_flagged() {
    let truth = Scenario::from_toml(PIEZO, "truth").unwrap();
    let b = truth.drive().as_ref().unwrap().tube.axis1.damping;
    let exp = Experiment {
        name: "step".into(),
        scenario: truth.clone(),
        data: synthetic(&truth, &[Quantity::PiezoX], 4),
        identification: true,
    };
    let damping = FitParameter {
        kind: ParameterKind::PiezoDamping,
        initial: 0.25 * b,
        lower: 0.01 * b,
        upper: 0.5 * b,
        log: true,
    };
    let report = identify(&[exp], &[damping], &FitSettings::default()).unwrap();
    let p = &report.parameters[0];
    println!(
        "{}: {:.5e} (bound {:.5e}), at bound {}",
        p.name,
        p.value,
        0.5 * b,
        p.at_bound
    );
    assert!(
        (p.value - 0.5 * b).abs() < 1e-9 * b,
        "{} vs {}",
        p.value,
        0.5 * b
    );
    assert!(p.at_bound && !p.identifiable && p.std_error.is_infinite());
}

#[test]
fn data_shorter_than_the_experiment_is_an_error() {
    let truth = Scenario::from_toml(FIBER, "truth").unwrap();
    let mut data = synthetic(&truth, &[Quantity::TipX], 3);
    let keep = data.time.len() / 2;
    data.time.truncate(keep);
    data.signals[0].values.truncate(keep);
    let exp = Experiment {
        name: "short".into(),
        scenario: truth.clone(),
        data,
        identification: true,
    };
    let params = [param(
        ParameterKind::BendingTorsion(1),
        truth.rod().damping.bending_torsion[1],
        3.0,
    )];
    let e = identify(&[exp], &params, &FitSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("short") && e.contains("shorter than the experiment"),
        "{e}"
    );
    // data running on past the simulated time are refused too (docs/identify.md)
    let mut long = synthetic(&truth, &[Quantity::TipX], 3);
    let dt = long.time[1] - long.time[0];
    let last = *long.time.last().unwrap();
    long.time.push(last + 10.0 * dt);
    long.signals[0].values.push(0.0);
    let exp = Experiment {
        name: "long".into(),
        scenario: truth.clone(),
        data: long,
        identification: true,
    };
    let e = identify(&[exp], &params, &FitSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("long") && e.contains("outside"), "{e}");
}

/// The tube's hysteresis and creep from a 1 Hz sine (the virgin curve and two loops) and a
/// held step (the creep), both measured at the tube with 1 % noise: the four scale parameters
/// are recovered within 2 % from guesses off by 1.5 to 2.
#[test]
fn hysteresis_and_creep_are_recovered() {
    let elements = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 4
[piezo]
preset = "paper"
[piezo.hysteresis]
stiffness_n_per_m = [2297.61, 2297.61, 2297.61, 2297.61, 2297.61, 2297.61]
threshold_n = [1.1808e-3, 2.3616e-3, 3.5423e-3, 4.7231e-3, 5.9039e-3, 7.0847e-3]
slip_time_s = 1e-3
[piezo.creep]
stiffness_n_per_m = [1.3786e6, 1.3786e6, 1.3786e6, 1.3786e6]
time_constant_s = [0.1, 1.0, 10.0, 100.0]
[output]
record_every = 10
"#;
    let sine = format!(
        "{elements}[time]\nduration_s = 2.0\ndt_s = 2e-4\n[voltage]\nx = {{ kind = \"sine\", amplitude = 50.0, frequency_hz = 1 }}\n"
    );
    let hold = format!(
        "{elements}[time]\nduration_s = 3.0\ndt_s = 5e-4\n[voltage]\nx = {{ kind = \"step\", at_s = 0.01, before = 0.0, after = 150.0 }}\n"
    );
    let truth: Vec<Scenario> = [sine, hold]
        .iter()
        .map(|t| Scenario::from_toml(t, "truth").unwrap())
        .collect();
    let tube = &truth[0].drive().as_ref().unwrap().tube;
    let values = [
        (
            ParameterKind::HysteresisStiffness,
            tube.hysteresis.total_stiffness(),
            1.5,
        ),
        (
            ParameterKind::HysteresisThreshold,
            tube.hysteresis.max_threshold(),
            0.6,
        ),
        (ParameterKind::CreepCompliance, tube.creep.compliance(), 2.0),
        (ParameterKind::CreepTime, tube.creep.shortest_time(), 0.5),
    ];
    let experiments: Vec<Experiment> = truth
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let data = synthetic(s, &[Quantity::PiezoX], 11 + i as u64);
            // the model starts from the guesses
            let mut model = s.clone();
            for (kind, v, factor) in values {
                kind.apply(&mut model, v * factor);
            }
            Experiment {
                name: ["sine_1Hz", "hold_150V"][i].into(),
                scenario: model,
                data,
                identification: true,
            }
        })
        .collect();
    let params: Vec<FitParameter> = values
        .iter()
        .map(|&(kind, v, factor)| param(kind, v, factor))
        .collect();
    let report = identify(&experiments, &params, &FitSettings::default()).unwrap();
    for (p, (_, truth, _)) in report.parameters.iter().zip(values) {
        println!(
            "{}: {:.5e} (truth {truth:.5e}, {:+.2} %, std {:.2e}, identifiable {})",
            p.name,
            p.value,
            100.0 * (p.value / truth - 1.0),
            p.relative_std_error,
            p.identifiable
        );
        assert!(p.identifiable, "{}", p.name);
        assert!(
            (p.value - truth).abs() < 0.02 * truth,
            "{}: {} vs {truth}",
            p.name,
            p.value
        );
    }
    assert!(report.toml_fragment.contains("[piezo.hysteresis]"));
    assert!(report.toml_fragment.contains("[piezo.creep]"));
}

/// A candidate of the fit is its experiment's file with the parameters' keys changed, as
/// `--set` changes it: a Young's modulus doubled on a fiber damped by `first_mode_damping_ratio`
/// gives the damping and shear modulus the file derives from the new modulus (field writes
/// kept the damping of the old one), equal to `--set rod.youngs_modulus_pa=...`; the tube's
/// stiffness reaches both axes; a bound outside the rod's physical range is refused by key
/// before the fit starts; every name is a key, with the older names read as aliases.
#[test]
fn candidates_change_keys_as_set_does() {
    let base = Scenario::from_toml(FIBER, "fiber").unwrap();
    let e2 = 2.0 * base.rod().youngs_modulus;
    let fit_e = |lower: f64, upper: f64| FitParameter {
        kind: ParameterKind::YoungsModulus,
        initial: e2,
        lower,
        upper,
        log: false,
    };
    let candidate =
        phrod::identify::candidate(&base, &[fit_e(e2 / 10.0, e2 * 10.0)], &[e2]).unwrap();
    let by_set =
        common::with_overrides(FIBER, &[("rod.youngs_modulus_pa", &format!("{e2:e}"))]).unwrap();
    assert_eq!(candidate.rod(), by_set.rod());
    assert_ne!(
        candidate.rod().damping,
        base.rod().damping,
        "the ratio's damping follows E"
    );
    let tube = Scenario::from_toml(PIEZO, "tube").unwrap();
    let k = FitParameter {
        kind: ParameterKind::PiezoStiffness,
        initial: 3e4,
        lower: 1e3,
        upper: 1e6,
        log: false,
    };
    let c = phrod::identify::candidate(&tube, &[k], &[3e4]).unwrap();
    let t = &c.drive().as_ref().unwrap().tube;
    assert_eq!((t.axis1.stiffness, t.axis2.stiffness), (3e4, 3e4));
    // a bound beyond E's range (1e13 Pa) is refused, naming the key and the bound
    let data = synthetic(&base, &[Quantity::TipX], 1);
    let exp = Experiment {
        name: "release".into(),
        scenario: base.clone(),
        data,
        identification: true,
    };
    let err = identify(&[exp], &[fit_e(e2 / 10.0, 1e14)], &FitSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("rod.youngs_modulus_pa") && err.contains("upper") && err.contains("1e14"),
        "{err}"
    );
    for kind in ParameterKind::ALL {
        assert_eq!(ParameterKind::from_name(kind.key()), Some(kind));
        assert_eq!(ParameterKind::from_name(kind.alias()), Some(kind));
    }
}
