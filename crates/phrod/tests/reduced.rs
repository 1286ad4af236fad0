//! The reduced model (docs/linear.md, Reduced model) against the full model it reduces: its
//! structure, its own energy balance, its midpoint step against Newton's on the same system,
//! its frequency response converging to the full linearization's with the number of modes,
//! and its trajectories against the full nonlinear fiber's.

use crate::common;

use phrod::integrate::ImplicitMidpoint;
use phrod::ph::PortHamiltonian;
use phrod::reduced::{LinearStep, ReducedScanner};
use phrod::run::{Recorder, RunOptions, RunStatus};
use phrod::scenario::{Plant, Scenario};
use phrod::simulation::Sample;

const SPIRAL: &str = include_str!("../../../examples/paper/fig13_spiral.toml");
const SCANNER: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 12
[piezo]
preset = "paper"
[time]
duration_s = 0.05
dt_s = 1e-4
[voltage]
x = { kind = "sine", amplitude = 20.0, frequency_hz = 60.0 }
y = { kind = "sine", amplitude = 10.0, frequency_hz = 130.0 }
[output]
record_every = 1
shape_snapshots = 0
"#;

fn with(text: &str, set: &[(&str, &str)]) -> Scenario {
    common::with_overrides(text, set).unwrap()
}

fn reduced(text: &str, modes: usize, set: &[(&str, &str)]) -> Scenario {
    let m = modes.to_string();
    let mut all = vec![("model.kind", "\"reduced\""), ("model.modes", m.as_str())];
    all.extend_from_slice(set);
    with(text, &all)
}

fn run(s: &Scenario) -> (phrod::run::RunSummary, Vec<Sample>) {
    let mut keep = Recorder::default();
    let summary = phrod::run::run(s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    (summary, keep.samples)
}

fn model(s: &Scenario) -> ReducedScanner {
    match s.plant() {
        Plant::Reduced(r) => *r,
        _ => panic!("not reduced"),
    }
}

/// J_r skew to round-off, R_r >= 0, Q = I (the linearization's own check of the reduced
/// model), for 1, 3 and 6 modes per plane.
#[test]
fn the_reduced_model_keeps_the_port_hamiltonian_structure() {
    for k in [1, 3, 6] {
        let s = reduced(SCANNER, k, &[]);
        let lin = phrod::linear::linearize(&s, false).unwrap();
        let c = lin.check().unwrap();
        println!("{k} modes: {c:?}");
        assert!(c.skew_error < 1e-14, "{c:?}");
        assert!(c.r_min_over_max_eigenvalue > -1e-12, "{c:?}");
        assert_eq!(c.q_min, 1.0);
        assert_eq!(lin.q.len(), 4 + 4 * k);
    }
}

/// The solved step equals Newton's implicit midpoint step on the same reduced system to the
/// solver's tolerance, from a state with every mode excited and the voltages on.
#[test]
fn the_solved_step_is_the_midpoint_step() {
    let m = model(&reduced(SCANNER, 4, &[]));
    let n = m.state_dim();
    let mut u = vec![0.0; m.input_dim()];
    u[0] = 30.0;
    u[1] = -12.0;
    let z0: Vec<f64> = (0..n)
        .map(|i| 1e-6 * (1.0 + 0.3 * i as f64).sin())
        .collect();
    let dt = 1e-4;
    let mut a = z0.clone();
    let mut step = LinearStep::new(&m, dt).unwrap();
    let (energy, _) = step.step(&m, &mut a, &u, false);
    let mut b = z0.clone();
    let mut newton = ImplicitMidpoint::default();
    newton.step(&m, 0.0, &mut b, &u, dt).unwrap();
    let scale = a.iter().map(|v| v * v).sum::<f64>().sqrt();
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    println!("solved against Newton: {:.2e} of |z|", diff / scale);
    assert!(diff < 1e-9 * scale);
    // the step's own balance at round-off
    let e = &energy;
    assert!(e.residual().abs() < 1e-13 * e.after.max(e.before), "{e:?}");
}

/// A driven run of the reduced model books its energy exactly: the ledger's balance error at
/// round-off.
#[test]
fn the_reduced_ledger_balances() {
    let (summary, _) = run(&reduced(SCANNER, 3, &[]));
    println!("balance {:e}", summary.energy.balance_max_rel_error);
    assert!(summary.energy.balance_max_rel_error < 1e-11);
}

/// The tip's frequency response per volt converges to the full linearization's as modes are
/// added (max relative error over 1 to 50 Hz: measured 3.9e-3, 2.6e-4, 4.5e-5 for 1, 2, 3
/// modes at 20 cells), and the static gain is exact: the rigid motion of tube and fiber is in
/// the basis.
#[test]
fn the_frequency_response_converges_with_the_modes() {
    let full = with(SCANNER, &[("discretization.cells", "20")]);
    let reference = phrod::analysis::bode(&full, 1.0, 50.0, 40).unwrap();
    let mut errors = Vec::new();
    for k in [1, 2, 3, 5] {
        let s = reduced(SCANNER, k, &[("discretization.cells", "20")]);
        let b = phrod::analysis::bode(&s, 1.0, 50.0, 40).unwrap();
        let worst = (0..2)
            .flat_map(|a| reference.tip[a].iter().zip(&b.tip[a]))
            .map(|(f, r)| (r.magnitude / f.magnitude - 1.0).abs())
            .fold(0.0, f64::max);
        errors.push(worst);
    }
    println!("max relative error 1-50 Hz for 1, 2, 3, 5 modes: {errors:?}");
    assert!(errors.windows(2).all(|w| w[1] < 0.5 * w[0]), "{errors:?}");
    assert!(errors[0] < 1e-2 && errors[2] < 1e-4, "{errors:?}");
    let dc_full = phrod::analysis::bode(&full, 1e-3, 2e-3, 2).unwrap();
    let dc = phrod::analysis::bode(
        &reduced(SCANNER, 1, &[("discretization.cells", "20")]),
        1e-3,
        2e-3,
        2,
    )
    .unwrap();
    let ratio = dc.tip[0][0].magnitude / dc_full.tip[0][0].magnitude;
    assert!((ratio - 1.0).abs() < 1e-9, "static gain ratio {ratio}");
}

/// On the paper's spiral (2 s of it, IDA-PBC, 5 um), where the fiber stays linear, the reduced
/// model with 3 modes per plane follows the full nonlinear model's tip to 1e-6 of the motion.
#[test]
fn the_reduced_spiral_follows_the_full_nonlinear_one() {
    let short = [("time.duration_s", "2.0"), ("output.record_every", "10")];
    let (_, full) = run(&with(SPIRAL, &short));
    let (summary, red) = run(&reduced(SPIRAL, 3, &short));
    assert!(summary.energy.balance_max_rel_error < 1e-11);
    let (mut diff, mut motion) = (0.0, 0.0);
    for (a, b) in full.iter().zip(&red) {
        assert_eq!(a.time, b.time);
        diff += (a.tip[0] - b.tip[0]).powi(2) + (a.tip[1] - b.tip[1]).powi(2);
        motion += (a.tip[0] - full[0].tip[0]).powi(2) + (a.tip[1] - full[0].tip[1]).powi(2);
    }
    let rel = (diff / motion).sqrt();
    println!("RMS difference / RMS motion: {rel:.2e}");
    assert!(rel < 1e-6);
}

/// Bad settings are refused with the field named.
#[test]
fn reduced_settings_are_checked() {
    let err = |text: &str, set: &[(&str, &str)]| -> String {
        common::with_overrides(text, set).expect_err("accepted")
    };
    let rod_only = "[rod]\npreset = \"paper_fiber\"\n";
    assert!(err(rod_only, &[("model.kind", "\"reduced\"")]).contains("needs a [piezo] table"));
    for (modes, expected) in [("0", "model.modes"), ("7", "discretization.cells / 2")] {
        let e = err(
            SCANNER,
            &[("model.kind", "\"reduced\""), ("model.modes", modes)],
        );
        assert!(e.contains("model.modes") && e.contains(expected), "{e}");
    }
    assert!(err(SCANNER, &[("model.modes", "3")]).contains("needs model.kind"));
    assert!(err(SCANNER, &[("model.kind", "\"tiny\"")]).contains("model.kind"));
}

/// `identify` runs on the reduced model: the tube's stiffness, damping and force factor fitted
/// from a synthetic 200 V step (1 % noise) simulated on the full model, from guesses off by a
/// factor of 3, land within 1 % of the truth.
#[test]
fn identify_runs_on_the_reduced_model() {
    use phrod::identify::{identify, synthesize, Experiment, FitParameter, FitSettings};
    use phrod::identify::{ParameterKind, Quantity};
    let step = common::PIEZO_STEP;
    let truth = with(step, &[]);
    let data = synthesize(&truth, &[Quantity::PiezoX], 0.01, 2).unwrap();
    let model = reduced(step, 2, &[]);
    let tube = truth.drive().as_ref().unwrap().tube.clone();
    let kinds = [
        (
            ParameterKind::PiezoStiffness,
            tube.axis1.stiffness,
            1.0 / 3.0,
        ),
        (ParameterKind::PiezoDamping, tube.axis1.damping, 3.0),
        (
            ParameterKind::PiezoForceFactor,
            tube.axis1.force_factor,
            3.0,
        ),
    ];
    let params: Vec<FitParameter> = kinds
        .iter()
        .map(|&(kind, value, factor)| FitParameter {
            kind,
            initial: value * factor,
            lower: value * 1e-3,
            upper: value * 1e3,
            log: kind.is_damping(),
        })
        .collect();
    let exp = Experiment {
        name: "step".into(),
        scenario: model,
        data,
        identification: true,
    };
    let report = identify(&[exp], &params, &FitSettings::default()).unwrap();
    for (p, (_, truth, _)) in report.parameters.iter().zip(kinds) {
        println!("{}: {:.5e} (truth {truth:.5e})", p.name, p.value);
        assert!((p.value / truth - 1.0).abs() < 1e-2, "{}", p.name);
    }
}
