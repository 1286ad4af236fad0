//! The midpoint solver's Newton error test and energy scaling: few solves per step, the same
//! solution as converging every step to `rtol` (to a small fraction of the method's own
//! discretization error), and the energy balance to round-off.

use crate::common;
use phrod::run::{Recorder, RunOptions, RunSummary};
use phrod::scenario::Scenario;

/// The undamped fiber released from a 10 um tip deflection (linear to 1e-4).
const FIBER: &str = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 20
[initial]
tip_displacement_m = [10e-6, 0.0, 0.0]
[output]
record_every = 1
shape_snapshots = 0
"#;

/// A shipped example with the keys `set` changed (as `--set` changes them), at step `dt`.
fn example_at(text: &str, set: &[(&str, &str)], dt: f64) -> String {
    let dt = format!("{dt:?}");
    let set: Vec<(&str, &str)> = set.iter().copied().chain([("time.dt_s", &*dt)]).collect();
    common::edit(text, &set)
}

/// A base scenario without `[time]` and `[solver]`, run at `dt` for `duration`.
fn timed(base: &str, dt: f64, duration: f64) -> String {
    format!("{base}\n[time]\ndt_s = {dt}\nduration_s = {duration}\n")
}

/// A scenario without `[solver]`, with these `[solver]` lines.
fn run(text: &str, solver: &str) -> (RunSummary, Recorder) {
    let text = format!("{text}\n[solver]\n{solver}\n");
    let s = Scenario::from_toml(&text, "newton").unwrap();
    let mut rec = Recorder::default();
    let summary = phrod::run::run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    (summary, rec)
}

/// Largest distance between two runs' tips at their common samples (every `stride`-th of `b`).
fn deviation(a: &Recorder, b: &Recorder, stride: usize) -> f64 {
    a.samples
        .iter()
        .zip(b.samples.iter().step_by(stride))
        .map(|(p, q)| {
            assert!((p.time - q.time).abs() < 1e-12);
            (0..3)
                .map(|k| (p.tip[k] - q.tip[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

fn solves_per_step(s: &RunSummary) -> f64 {
    s.newton_iterations as f64 / s.steps as f64
}

/// The runs with the error test against the same runs converged to rtol at every step and
/// against a run at a quarter of the step (the discretization error): Newton's error per step
/// is at most 1e-3 of the predictor's, which is about 12 local truncation errors, so the
/// deviation stays near 1.2 % of the discretization error; the bound, 3 %, leaves room for the
/// estimated contraction's own error (a safety factor 2 covers it).
/// `at(dt)` is the scenario's text at step dt.
fn keeps_the_converged_solution(at: impl Fn(f64) -> String, dt: f64, max_solves: f64) {
    keeps_the_converged_solution_with("", at, dt, max_solves, 0.5);
}

/// [`keeps_the_converged_solution`] with these `[solver]` lines (the method); where the
/// residual test alone takes more than 1.5 solves per step, more than `estimate_share` of the
/// steps must be accepted by the error estimate.
fn keeps_the_converged_solution_with(
    solver: &str,
    at: impl Fn(f64) -> String,
    dt: f64,
    max_solves: f64,
    estimate_share: f64,
) {
    let strict_solver = format!("{solver}\nnewton_fraction = 0");
    let (fast, fast_rec) = run(&at(dt), solver);
    let (strict, strict_rec) = run(&at(dt), &strict_solver);
    let (_, fine_rec) = run(&at(dt / 4.0), &strict_solver);
    let newton = deviation(&fast_rec, &strict_rec, 1);
    let discretization = deviation(&strict_rec, &fine_rec, 4);
    println!(
        "solves/step {:.3} (converged to rtol: {:.3}), residuals/step {:.3}, deviation {newton:.3e} m, discretization error {discretization:.3e} m, balance {:.2e} and {:.2e}",
        solves_per_step(&fast),
        solves_per_step(&strict),
        fast.residual_evaluations as f64 / fast.steps as f64,
        fast.energy.balance_max_rel_error,
        strict.energy.balance_max_rel_error,
    );
    assert!(
        newton <= 0.03 * discretization,
        "Newton's deviation {newton:e} m against the discretization error {discretization:e} m"
    );
    assert!(solves_per_step(&fast) <= max_solves, "{fast:?}");
    if solves_per_step(&strict) > 1.5 {
        // where the residual test alone takes more than one solve, the estimate accepts
        assert!(
            fast.newton_estimate_accepts as f64 > estimate_share * fast.steps as f64,
            "{fast:?}"
        );
    }
    // the balance to round-off: the scaling holds each step to 1e-14 of the stored energy,
    // the run's sum of steps to a few 1e-14
    assert!(
        fast.energy.balance_max_rel_error < 1e-13,
        "{:?}",
        fast.energy
    );
    assert!(strict.energy.balance_max_rel_error < 1e-13);
}

#[test]
fn small_amplitude_release_takes_about_one_solve_per_step() {
    keeps_the_converged_solution(|dt| timed(FIBER, dt, 0.05), 1e-4, 1.2);
}

/// gauss4's error test (the estimated error within the residual's tolerance) and its
/// predictor (the last step's collocation polynomial continued, corrected by its error
/// extrapolated from the last steps'): the same solution as converging the stage residual to
/// rtol. Under a smooth drive one solve per step; the undamped release keeps its unresolved
/// modes, which no predictor follows, and takes about three; damped, they decay and the
/// corrected predictor brings the release near one solve per step.
#[test]
fn gauss4_keeps_the_converged_solution() {
    let sine = concat!(
        include_str!("../../../examples/paper/fig09_sine_5Hz.toml"),
        "\n"
    );
    let edits = [("time.duration_s", "0.2"), ("output.record_every", "1")];
    let gauss4 = "method = \"gauss4\"";
    keeps_the_converged_solution_with(gauss4, |dt| example_at(sine, &edits, dt), 1e-4, 1.2, 0.0);
    keeps_the_converged_solution_with(gauss4, |dt| timed(FIBER, dt, 0.05), 2e-4, 3.1, 0.1);
    let damped = format!("{FIBER}\n[rod.damping]\nfirst_mode_damping_ratio = 0.005\n");
    keeps_the_converged_solution_with(gauss4, |dt| timed(&damped, dt, 0.5), 2e-4, 1.5, 0.4);
}

/// The paper's Fig. 3 steel rod released from a large deflection (0.5 N at the tip).
#[test]
fn large_deflection_release_takes_at_most_two_and_a_half_solves_per_step() {
    let fig03 = include_str!("../../../examples/paper/fig03_steel_release.toml");
    let edits = [
        ("time.duration_s", "0.03"),
        ("output.record_every", "1"),
        ("output.shape_snapshots", "0"),
    ];
    keeps_the_converged_solution(|dt| example_at(fig03, &edits, dt), 1e-4, 2.5);
}

/// The paper's Fig. 12 closed loop (IDA-PBC at 10 kHz driving the tube to a set point): the
/// controller's samples see the same plant as when every step converges to rtol.
#[test]
fn closed_loop_keeps_the_converged_solution() {
    let fig12 = include_str!("../../../examples/paper/fig12_setpoint_2d.toml");
    let edits = [("time.duration_s", "0.3"), ("output.record_every", "1")];
    keeps_the_converged_solution(|dt| example_at(fig12, &edits, dt), 1e-4, 1.2);
}

/// With damping and a driven port the scaling is not exact in one go (the clamp's voltage
/// port and the rod's damping); it must still hold every step's balance to 1e-14.
#[test]
fn the_energy_scaling_holds_a_damped_driven_run() {
    let text = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.02
[discretization]
cells = 16
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 60.0, frequency_hz = 700 }
y = { kind = "sine", amplitude = 30.0, frequency_hz = 350 }
[time]
dt_s = 1e-4
duration_s = 0.03
[output]
record_every = 1
shape_snapshots = 0
"#;
    let s = Scenario::from_toml(text, "driven").unwrap();
    let summary = phrod::run::run(&s, &mut Recorder::default(), &RunOptions::UNCHECKED).unwrap();
    println!("{summary:?}");
    assert!(summary.energy_corrections > 0);
    assert!(
        summary.energy.balance_max_rel_error < 1e-13,
        "{:?}",
        summary.energy
    );
    // 60 V near the second mode: the chord contracts by about 1e-3, two solves per step
    assert!(solves_per_step(&summary) < 2.5);
}

/// A release that decays far from its preload: the Jacobian factored at the start drifts from
/// the state, and more and more steps take two corrections (1.55 solves per step over these
/// 5 s with the refresh switched off, measured by setting `REFRESH_AFTER_SLOW_STEPS` to
/// `u32::MAX`); a refresh after a run of slow steps brings them back to one, at the cost of a
/// few factorizations, with the balance to round-off.
#[test]
fn a_decaying_release_refreshes_its_drifted_jacobian() {
    let base = common::edit(
        FIBER,
        &[
            ("rod.damping.first_mode_damping_ratio", "0.005"),
            ("output.record_every", "1000"),
        ],
    );
    let (summary, _) = run(&timed(&base, 1e-4, 5.0), "");
    let solves = summary.newton_iterations as f64 / summary.steps as f64;
    println!(
        "5 s damped release: {solves:.3} solves per step, {} factorizations, balance {:.1e}",
        summary.factorizations, summary.energy.balance_max_rel_error
    );
    assert!(solves <= 1.2, "{solves}");
    assert!(summary.factorizations <= 5, "{}", summary.factorizations);
    assert!(summary.energy.balance_max_rel_error < 1e-11);
}

/// gauss4 at a long step on a resonant scanner's large motion (the endoscope spiral at
/// 2e-5 s, five times its own step, into the spiral's ramp): its simplified Newton iteration
/// contracts by no better than the stages' spread of the Jacobian, which a refresh does not
/// remove, so the matrix is kept (549 factorizations in the 2500 steps with the midpoint
/// rule's refresh threshold, 7 with gauss4's own; the solves per step unchanged, 3.7 and 3.5;
/// 2.99 since the predictor may follow a two-term recurrence, decision 45).
#[test]
fn gauss4_keeps_its_matrix_on_a_large_resonant_motion() {
    let endoscope = include_str!("../../../examples/scanning/endoscope_spiral.toml");
    let text = example_at(
        endoscope,
        &[("time.duration_s", "0.05"), ("imaging.frame_s", "0.02")],
        2e-5,
    );
    let (summary, _) = run(&text, "method = \"gauss4\"");
    println!(
        "{} steps: {} factorizations, {:.2} solves per step, balance {:.1e}",
        summary.steps,
        summary.factorizations,
        solves_per_step(&summary),
        summary.energy.balance_max_rel_error
    );
    assert_eq!(summary.steps, 2500);
    // (the first, and a logarithmic number from the slow-step refresh: 64, 128, ... steps)
    assert!(summary.factorizations <= 12, "{summary:?}");
    assert!(solves_per_step(&summary) <= 3.3, "{summary:?}");
    assert!(summary.energy.balance_max_rel_error < 1e-13);
}
