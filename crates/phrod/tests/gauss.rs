//! The 2-stage Gauss-Legendre method beside the implicit midpoint rule: observed temporal
//! orders 4 and 2 (self-convergence at fixed n on the fiber), the exact discrete energy
//! balance (damped, driven, closed loop), and the discrete frequency of a single mode against
//! each method's formula.

use crate::common;

use phrod::actuator::{PiezoSystem, PiezoTube};
use phrod::integrate::{Integrator, Method, MidpointSettings};
use phrod::ph::PortHamiltonian;
use phrod::run::{run, Recorder, RunOptions};

/// The damped fiber at 10 cells, for 10 ms.
const FIBER10: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[time]
duration_s = 0.01
dt_s = 1e-4
"#;

/// The tip's x displacement after 10 ms of `FIBER10` + `rest` at step `dt` with `method`.
fn tip_after(rest: &str, method: Method, dt: f64) -> f64 {
    let s = common::with_overrides(
        &format!("{FIBER10}{rest}"),
        &[
            ("time.dt_s", &dt.to_string()),
            ("solver.method", &format!("\"{}\"", method.name())),
        ],
    )
    .unwrap();
    let mut sim = phrod::simulation::Simulation::new(&s).unwrap();
    sim.run_until(0.01).unwrap();
    sim.tip_displacement()[0]
}

/// The fiber released from a 10 um tip preload.
fn release_tip(method: Method, dt: f64) -> f64 {
    tip_after(
        "[initial]\ntip_displacement_m = [10e-6, 0.0, 0.0]\n",
        method,
        dt,
    )
}

/// Errors against a run at a 16 times smaller step fall by 2^order per halving. The midpoint
/// rule is taken from 25 us: above that the release's stiff axial and shear modes (omega dt >>
/// 1, amplification near -1) scatter its halvings (1.65 and 1.92 from 0.1 ms).
#[test]
fn observed_orders_are_four_and_two() {
    for (method, steps, lo, hi) in [
        (Method::Gauss4, [2e-4, 1e-4, 5e-5], 3.7, 4.3),
        (Method::Midpoint, [2.5e-5, 1.25e-5, 6.25e-6], 1.9, 2.1),
    ] {
        let reference = release_tip(method, steps[2] / 16.0);
        let errors: Vec<f64> = steps
            .iter()
            .map(|&dt| (release_tip(method, dt) - reference).abs())
            .collect();
        println!("{method:?}: tip errors {errors:?}");
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            println!("{method:?}: halving order {order:.3}");
            assert!((lo..=hi).contains(&order), "{method:?}: order {order}");
        }
    }
}

/// The piezo-driven fiber from rest under a 300 Hz sine, gauss4.
fn driven_tip(dt: f64) -> f64 {
    let drive = "[piezo]\npreset = \"paper\"\n[voltage]\nx = { kind = \"sine\", amplitude = 40.0, frequency_hz = 300 }\n";
    tip_after(drive, Method::Gauss4, dt)
}

/// An open-loop drive is taken at gauss4's stage times, so a time-varying input keeps the
/// fourth order (held at the step's midpoint it would be second order).
#[test]
fn gauss4_keeps_order_four_under_a_time_varying_drive() {
    let steps = [2e-4, 1e-4, 5e-5];
    let reference = driven_tip(steps[2] / 16.0);
    let errors: Vec<f64> = steps
        .iter()
        .map(|&dt| (driven_tip(dt) - reference).abs())
        .collect();
    println!("driven gauss4: tip errors {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("driven gauss4: halving order {order:.3}");
        assert!((3.6..=4.4).contains(&order), "order {order}");
    }
}

/// The same accuracy costs gauss4 fewer steps: at dt = 2e-4 its tip error is below the
/// midpoint rule's at 5e-5.
#[test]
fn gauss4_at_four_times_the_step_beats_midpoint() {
    let reference = release_tip(Method::Gauss4, 1e-5);
    let g = (release_tip(Method::Gauss4, 2e-4) - reference).abs();
    let m = (release_tip(Method::Midpoint, 5e-5) - reference).abs();
    assert!(g < m, "gauss4 {g:e} against midpoint {m:e}");
}

/// An undamped tube (one mode per axis) advances its phase per step by exactly the method's
/// discrete frequency times dt: midpoint 2 atan(w dt / 2), gauss4
/// 2 atan2(w dt / 2, 1 - (w dt)^2 / 12).
#[test]
fn single_mode_phase_matches_each_formula() {
    let mut tube = PiezoTube::paper();
    tube.axis1.damping = 0.0;
    tube.axis2.damping = 0.0;
    let sys = PiezoSystem::new(tube.clone()).unwrap();
    let omega = (tube.axis1.stiffness / tube.mass).sqrt();
    for method in [Method::Midpoint, Method::Gauss4] {
        for dt in [1e-5, 1e-4, 5e-4] {
            let mut solver = Integrator::new(MidpointSettings {
                method,
                ..Default::default()
            });
            // energy coordinates: (sqrt(K) p, m / sqrt(M)) rotates by omega_d dt per step
            let mut x = vec![1e-6, 0.0, 0.0, 0.0];
            let u = vec![0.0; 4];
            let angle =
                |x: &[f64]| (-(x[1] / tube.mass.sqrt())).atan2(tube.axis1.stiffness.sqrt() * x[0]);
            let steps = 7;
            let mut total = 0.0;
            for k in 0..steps {
                let before = angle(&x);
                solver.step(&sys, k as f64 * dt, &mut x, &u, dt).unwrap();
                let mut d = angle(&x) - before;
                if d < 0.0 {
                    d += 2.0 * std::f64::consts::PI;
                }
                total += d;
            }
            let measured = total / (steps as f64 * dt);
            let expected = method.discrete_omega(omega, dt);
            // and the inverse map returns the mode's own frequency
            let back = method.continuous_omega(expected, dt);
            assert!(
                (back - omega).abs() <= 1e-12 * omega,
                "{method:?}: {back} {omega}"
            );
            println!(
                "{method:?} dt {dt:e}: omega_d {measured:.10e}, formula {expected:.10e}, omega {omega:.6e}"
            );
            assert!(
                (measured - expected).abs() <= 1e-9 * omega,
                "{method:?} dt {dt}: {measured} against {expected}"
            );
        }
    }
}

/// gauss4 books the energy exactly from its stage values: damped, driven and closed-loop runs
/// close their balance to round-off, where the stages converged to the residual tolerance
/// leave a balance error, by the scaling of the new state (a move within that tolerance).
#[test]
fn gauss4_energy_balance_is_exact() {
    let mut corrections = 0;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for (file, set) in [
        (
            "fiber_release.toml",
            vec![("time.duration_s", "0.02"), ("time.dt_s", "1e-4")],
        ),
        (
            "paper/fig09_sine_5Hz.toml",
            vec![("time.duration_s", "0.3"), ("discretization.cells", "6")],
        ),
        (
            "paper/fig12_setpoint_2d.toml",
            vec![("time.duration_s", "0.2"), ("discretization.cells", "6")],
        ),
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let mut set = set.clone();
        set.push(("solver.method", "\"gauss4\""));
        let s = common::with_overrides(&text, &set).unwrap();
        let summary = run(&s, &mut Recorder::default(), &RunOptions::UNCHECKED).unwrap();
        let e = summary.energy.balance_max_rel_error;
        println!(
            "{file}: balance {e:e}, {} iterations, {} of {} steps scaled onto the balance",
            summary.newton_iterations, summary.energy_corrections, summary.steps
        );
        assert!(e < 1e-11, "{file}: relative balance error {e:e}");
        assert!(summary.energy.dissipated > 0.0);
        corrections += summary.energy_corrections;
    }
    assert!(corrections > 0, "the scaling was exercised");
}

/// The stage matrix keeps the block structure: one flow pair and one block solve per
/// iteration, never the pivoted fallback, on the fiber scanner.
#[test]
fn gauss4_stage_matrix_uses_the_block_lu() {
    let s = common::with_overrides(
        common::PIEZO_STEP,
        &[
            ("solver.method", "\"gauss4\""),
            ("time.duration_s", "0.002"),
        ],
    )
    .unwrap();
    let plant = s.plant();
    let mut x = plant.rest_state();
    let mut u = plant.zero_input();
    u[0] = 200.0;
    let mut solver = Integrator::new(*s.solver());
    for k in 0..50 {
        solver
            .step(&plant, k as f64 * s.dt(), &mut x, &u, s.dt())
            .unwrap();
    }
    let stats = solver.stats();
    assert_eq!(stats.banded_factorizations, 0, "{stats:?}");
    assert_eq!(
        stats.residual_evaluations,
        2 * (stats.newton_iterations + 50)
    );
    assert!(plant.energy(&x) > 0.0);
}
