//! Tip control (paper Section IV, docs/model.md, Control).

use crate::common;

use phrod::actuator::{FiberScanner, PiezoTube};
use phrod::ph::PortHamiltonian;
use phrod::rod::RodGrid;
use phrod::run::{Recorder, RunOptions};
use phrod::scenario::Scenario;
use phrod::simulation::Sample;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn fiber(cells: usize) -> RodGrid {
    common::damped_fiber(cells)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: RngSeed::Fixed(11), ..ProptestConfig::default() })]

    /// The matching condition (eq. 39): under the matched law (piezo-position feedback, true
    /// velocity, continuous time) the closed-loop vector field equals (J_cl - R_cl) grad H_cl,
    /// i.e. the vector field of the same scanner whose tube has stiffness K~ about p* and damping
    /// b~. Compared entry by entry to round-off for random states.
    #[test]
    fn matched_idapbc_satisfies_the_matching_condition(unit in proptest::collection::vec(-1.0f64..1.0, 4 + 12 * 6),
                                                       px in -1e-5f64..1e-5, py in -1e-5f64..1e-5) {
        let tube = PiezoTube::paper();
        let (k_tilde, b_tilde) = (2.0, 1.0);
        let plant = FiberScanner::new(fiber(6), tube.clone()).unwrap();
        let mut shaped = tube.clone();
        shaped.axis1.stiffness = k_tilde;
        shaped.axis2.stiffness = k_tilde;
        shaped.axis1.damping = b_tilde;
        shaped.axis2.damping = b_tilde;
        let target = FiberScanner::new(fiber(6), shaped).unwrap();
        let rod = plant.rod().rod().clone();
        let amp = [1e-6, 1e-4 * rod.mass_per_length(), 1e-2, 1e-4 * rod.inertia_per_length()[0]];
        let x: Vec<f64> = unit.iter().enumerate().map(|(i, r)| if i < 4 { r * 1e-6 } else { r * amp[((i - 4) % 12) / 3] }).collect();
        // closed loop: V = beta / k_f with beta = K~ (p* - p_pzt) + K p_pzt + (b - b~) q_pzt
        let (p, q) = (plant.piezo().position(&x), plant.piezo().velocity(&x));
        let beta = |r: f64, p: f64, q: f64| k_tilde * (r - p) + tube.axis1.stiffness * p + (tube.axis1.damping - b_tilde) * q;
        let mut u = plant.zero_input();
        u[0] = beta(px, p.0, q.0) / tube.axis1.force_factor;
        u[1] = beta(py, p.1, q.1) / tube.axis2.force_factor;
        let mut f_cl = vec![0.0; x.len()];
        let mut y = vec![0.0; u.len()];
        plant.flow(&x, &u, &mut f_cl, &mut y);
        // target: H_cl with the spring K~ (p_pzt - p*): shift the tube position by p*
        let mut xs = x.clone();
        xs[0] -= px;
        xs[2] -= py;
        let mut f_t = vec![0.0; x.len()];
        target.flow(&xs, &target.zero_input(), &mut f_t, &mut y);
        for i in 0..x.len() {
            let scale = f_cl[i].abs().max(f_t[i].abs()).max(1e-300);
            // the tube rows cancel the large K p terms: allow their rounding, eps * K |p|
            let floor = if i < 4 { 1e-15 * tube.axis1.stiffness * 1e-5 } else { 0.0 };
            prop_assert!((f_cl[i] - f_t[i]).abs() <= 1e-12 * scale + floor, "row {}: {:e} vs {:e}", i, f_cl[i], f_t[i]);
        }
    }
}

fn scenario(control: &str, reference: &str, duration: f64, dt: f64) -> Scenario {
    let text = format!(
        r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 10
[time]
duration_s = {duration}
dt_s = {dt}
[piezo]
preset = "paper"
[control]
{control}
[reference]
{reference}
[output]
record_every = 10
shape_snapshots = 0
"#
    );
    Scenario::from_toml(&text, "test").unwrap()
}

fn run(s: &Scenario) -> (phrod::run::RunSummary, Vec<Sample>) {
    let mut keep = Recorder::default();
    let summary = phrod::run::run(s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, phrod::run::RunStatus::Completed);
    (summary, keep.samples)
}

/// H_cl at every sample of a completed run, and its largest increase between samples relative
/// to H_cl(0).
fn closed_loop_energies(s: &Scenario) -> (Vec<f64>, f64) {
    let (_, samples) = run(s);
    let h: Vec<f64> = samples
        .iter()
        .map(|s| s.closed_loop_energy.unwrap())
        .collect();
    let worst = h
        .windows(2)
        .map(|w| (w[1] - w[0]) / h[0])
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "H_cl from {:.3e} to {:.3e} J, largest relative increase {worst:.2e}",
        h[0],
        h[h.len() - 1]
    );
    (h, worst)
}

/// With the true velocity and a fast rate (100 kHz), H_cl of the matched law does not increase
/// after a set-point change: dH_cl/dt = -b~ q^2 - D_rod <= 0. The tolerance is the ZOH error of
/// the shaped spring over one sample, K |dp| T, relative to H_cl.
#[test]
fn closed_loop_energy_of_the_matched_law_does_not_increase() {
    let s = scenario(
        "law = \"idapbc_matched\"\nk_tilde = 2.0\nb_tilde_n_s_per_m = 1.0\nrate_hz = 100000\nvelocity_estimator = \"true\"",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        0.5,
        1e-5,
    );
    let (h, worst) = closed_loop_energies(&s);
    assert!(worst < 1e-6, "H_cl increased by {worst:e} of H_cl(0)");
    assert!(h[h.len() - 1] < 0.2 * h[0]);
}

/// The output regulator with the matched law (its internal model collocated with its force on
/// the tube): H_cl, IDA-PBC's energy plus the oscillators' k/2 ((w + e)^2 + v^2), does not
/// increase while the reference holds still (docs/model.md, Output regulation). A step excites
/// two oscillators per axis; same tolerance as above.
#[test]
fn closed_loop_energy_with_the_internal_model_does_not_increase() {
    let s = scenario(
        "law = \"output_regulation_matched\"\nk_tilde = 2.0\nb_tilde_n_s_per_m = 1.0\nregulator_stiffness = 3.0\nregulator_frequencies_hz = [20.0, 50.0]\nrate_hz = 100000\nvelocity_estimator = \"true\"",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }\ny = { kind = \"step\", at_s = 0.0, after = -3e-6 }",
        0.5,
        1e-5,
    );
    let (h, worst) = closed_loop_energies(&s);
    assert!(worst < 1e-6, "H_cl increased by {worst:e} of H_cl(0)");
    assert!(h[h.len() - 1] < 0.5 * h[0]);
    // at t = 0 H_cl holds K~/2 e^2 and k/2 e^2 per oscillator and axis
    let e2 = 5e-6f64.powi(2) + 3e-6f64.powi(2);
    let expected = 0.5 * (2.0 + 2.0 * 3.0) * e2;
    assert!(
        (h[0] / expected - 1.0).abs() < 1e-3,
        "{} vs {expected}",
        h[0]
    );
}

/// The paper's law (tip feedback) reaches the set point: no steady-state error in exact
/// arithmetic (the K p term cancels the tube's spring and K~ acts on p* - p); below 1 nm after
/// 14 s at K~ = 2 N/m. It does not satisfy the matching condition while the fiber bends: the
/// mismatch force K~ (p_pzt - p_tip) is measured on the same run.
#[test]
fn paper_idapbc_settles_below_a_nanometre() {
    let s = scenario(
        "law = \"idapbc\"\nk_tilde = 2000.0\nk_tilde_unit = \"mN/m\"\nb_tilde_n_s_per_m = 1.0",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        14.0,
        1e-4,
    );
    let (summary, samples) = run(&s);
    let last = samples.last().unwrap();
    let err = (5e-6 - last.tip[0]).abs();
    let mismatch = samples
        .iter()
        .map(|s| 2.0 * (s.piezo.unwrap()[0] - s.tip[0]).abs())
        .fold(0.0, f64::max);
    println!("final error {err:.3e} m; largest mismatch force K~ |p_pzt - p_tip| = {mismatch:.3e} N; metrics {:?}", summary.control.as_ref().unwrap().axes[0]);
    assert!(err < 1e-9);
    assert!(mismatch > 0.0);
}

/// PD on the tip error settles at the closed form K~ p* / (K + K~): the tube's own spring
/// stays in the loop. (K~ = 2 N/m, b~ = 0; the tube, at 836 Hz and zeta = 0.027, settles in
/// 0.3 s; the fiber's slower ringing barely moves the 1000 times heavier tube, so the tube
/// position is compared.)
#[test]
fn pd_steady_state_matches_its_closed_form() {
    let s = scenario(
        "law = \"pd\"\nk_tilde = 2.0\nb_tilde_n_s_per_m = 0.0\nvelocity_estimator = \"true\"",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        0.3,
        1e-4,
    );
    let (_, samples) = run(&s);
    let k = PiezoTube::paper().axis1.stiffness;
    let expected = 2.0 * 5e-6 / (k + 2.0);
    let piezo = samples.last().unwrap().piezo.unwrap()[0];
    println!("PD tube {piezo:.6e} m, closed form {expected:.6e} m");
    assert!((piezo - expected).abs() < 1e-2 * expected);
}

/// Same seed, same output, bit for bit (noisy sensors).
#[test]
fn same_seed_same_output() {
    let s = scenario(
        "law = \"idapbc\"\nk_tilde = 2.0\nnoise_piezo_m = 5e-9\nnoise_tip_m = 5e-9\nseed = 7",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        0.05,
        1e-4,
    );
    let (_, a) = run(&s);
    let (_, b) = run(&s);
    assert_eq!(a, b);
    let other = scenario(
        "law = \"idapbc\"\nk_tilde = 2.0\nnoise_piezo_m = 5e-9\nnoise_tip_m = 5e-9\nseed = 8",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        0.05,
        1e-4,
    );
    let (_, c) = run(&other);
    assert_ne!(a, c);
}

/// The sampled loop adds damping: a ZOH of the spring cancellation K p over T acts like a
/// damper K T / 2 (1.38 N s/m at 10 kHz), so the step time constant is (b~ + K T/2) / K~.
#[test]
fn sampled_loop_time_constant_matches_the_zoh_estimate() {
    let tube = PiezoTube::paper();
    let s = scenario(
        "law = \"idapbc_matched\"\nk_tilde = 2.0\nb_tilde_n_s_per_m = 1.0\nvelocity_estimator = \"true\"",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        1.0,
        1e-4,
    );
    let (_, samples) = run(&s);
    let tau = (1.0 + tube.axis1.stiffness * 1e-4 / 2.0) / 2.0;
    let at = samples.iter().find(|s| s.time >= 0.5).unwrap();
    let expected = 5e-6 * (1.0 - (-at.time / tau).exp());
    let got = at.piezo.unwrap()[0];
    println!(
        "piezo at {:.2} s: {got:.4e} m, ZOH estimate {expected:.4e} m (tau = {tau:.3} s)",
        at.time
    );
    assert!((got - expected).abs() < 0.02 * expected);
}

/// The paper's K~ = 2000 read literally in N/m makes the tip-feedback loop diverge (the
/// two-mass estimate puts the limit at 4.3 N/m): the run fails with a message that says the
/// loop went unstable, with its growth and peak voltage, not only the solver's symptom.
#[test]
fn a_diverging_loop_is_reported_as_unstable() {
    let s = scenario(
        "law = \"idapbc\"\nk_tilde = 2000.0\nb_tilde_n_s_per_m = 1.0\nrate_hz = 10000",
        "x = { kind = \"step\", at_s = 0.0, after = 5e-6 }",
        1.0,
        1e-4,
    );
    let mut keep = Recorder::default();
    let summary = phrod::run::run(&s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    let phrod::run::RunStatus::Failed(error) = summary.status else {
        panic!("the loop did not diverge: {:?}", summary.status);
    };
    assert!(matches!(
        error,
        phrod::simulation::SimulationError::Unstable { .. }
    ));
    let why = error.to_string();
    assert!(
        why.contains("went unstable") && why.contains("peak"),
        "{why}"
    );
    assert!(summary.simulated_seconds < 0.5);
    assert!(!keep.samples.is_empty());
}

const FIG14: &str = include_str!("../../../examples/paper/fig14_ktilde_5000.toml");

/// A loop in a limit cycle completes but says so: the Fig. 14 set point at K~ = 15.1 N/m
/// (beyond the stability limit; 6 cells, 1 s) warns and reports `control.limit_cycle`, the
/// nominal K~ = 2 N/m does not, and a sweep over both counts the first point ok and the
/// second warned, its reason in the record.
#[test]
fn a_loop_that_does_not_settle_warns_and_a_sweep_counts_it_warned() {
    let cut = [("discretization.cells", "6"), ("time.duration_s", "1.0")];
    let at = |k: &str| {
        let mut set = cut.to_vec();
        set.push(("control.k_tilde", k));
        let s = common::with_overrides(FIG14, &set).unwrap();
        phrod::run::run(&s, Recorder::default(), &RunOptions::UNCHECKED).unwrap()
    };
    let bad = at("15100");
    let cycle = bad.control.as_ref().unwrap().limit_cycle.clone();
    assert!(
        cycle.as_deref().is_some_and(|c| c.contains("limit cycle")),
        "{cycle:?}"
    );
    assert!(
        bad.warnings.iter().any(|w| w.contains("does not settle")),
        "{:?}",
        bad.warnings
    );
    let good = at("2000");
    assert_eq!(good.control.as_ref().unwrap().limit_cycle, None);
    let spec = "[sweep]\nbase = \"base.toml\"\nmetrics = [\"control.axes[0].rms_error_m\"]\nset = [\"discretization.cells = 6\", \"time.duration_s = 1.0\"]\n[[axis]]\nkey = \"control.k_tilde\"\nvalues = [2000.0, 15100.0]\n";
    let sweep =
        phrod::sweep::Sweep::from_texts(spec, "spec.toml", FIG14, std::path::Path::new("."))
            .unwrap();
    let statuses: Vec<_> = (0..2)
        .map(|i| sweep.evaluate(i, None).unwrap())
        .map(|r| (r.status, r.error))
        .collect();
    assert_eq!(statuses[0].0, phrod::sweep::PointStatus::Ok);
    assert_eq!(statuses[1].0, phrod::sweep::PointStatus::Warned);
    assert!(statuses[1]
        .1
        .as_deref()
        .is_some_and(|e| e.contains("limit cycle")));
}
