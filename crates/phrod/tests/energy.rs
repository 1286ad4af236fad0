//! The discrete energy balance of implicit midpoint (docs/model.md, Time integration): for a quadratic
//! Hamiltonian the midpoint gradient is a discrete gradient, so per step
//! H(x+) - H(x) = dt (-e_m^T R e_m + y_m^T u_m) up to the Newton residual; with no damping and
//! no input, H is conserved whatever the time step.

use phrod::integrate::{ImplicitMidpoint, MidpointSettings};
use phrod::ph::PortHamiltonian;
use phrod::rod::reconstruct::tip_position;
use phrod::rod::{
    solve_statics, BasePose, Damping, RodBuilder, RodGrid, StaticLoads, StaticSettings,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn fiber(damping: Damping, cells: usize) -> RodGrid {
    let rod = RodBuilder::paper_fiber().damping(damping).build().unwrap();
    RodGrid::new(rod, cells).unwrap()
}

fn preloaded(grid: &RodGrid, force: [f64; 3]) -> Vec<f64> {
    solve_statics(
        grid,
        &StaticLoads {
            tip_force: force,
            ..Default::default()
        },
        &BasePose::default(),
        &StaticSettings::default(),
    )
    .unwrap()
    .state
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: RngSeed::Fixed(42), ..ProptestConfig::default() })]

    /// One step from a random (large) deformed and moving state, with random inputs at every
    /// port, on a damped rod: the balance closes to the Newton tolerance. The bound is
    /// |residual| <= 2 |grad H(x_m)|_E |r|_E <= 4 rtol H-scale; we allow 10 rtol.
    #[test]
    fn step_balance_closes(unit in proptest::collection::vec(-1.0f64..1.0, 12 * 8),
                           uin in proptest::collection::vec(-1.0f64..1.0, 12 + 48),
                           log_dt in -6.0f64..-3.5) {
        let grid = fiber(Damping { shear_extension: [1e-6; 3], bending_torsion: [1e-9; 3], air_drag: 1e-4 }, 8);
        // shear/extension strain ~ 1e-4, curvature ~ 1 /m (kappa L ~ 0.03), velocity ~ 0.05
        // m/s, angular velocity ~ 5 rad/s
        let rod = grid.rod().clone();
        let amp = [1e-4, 1.0, 0.05 * rod.mass_per_length(), 5.0 * rod.inertia_per_length()[0]];
        let x: Vec<f64> = unit.iter().enumerate().map(|(i, r)| r * amp[(i % 12) / 3]).collect();
        let mut u: Vec<f64> = uin.iter().map(|v| 1e-3 * v).collect();
        u[..6].iter_mut().for_each(|v| *v *= 100.0); // clamp velocities ~ 0.1 m/s
        let dt = 10f64.powf(log_dt);
        let settings = MidpointSettings::default();
        let mut solver = ImplicitMidpoint::new(settings);
        let mut x1 = x.clone();
        let report = solver.step(&grid, 0.0, &mut x1, &u, dt).unwrap();
        let e = &report.energy;
        let scale = e.before.max(e.after) + e.dissipated + e.supplied.iter().map(|s| s.abs()).sum::<f64>();
        prop_assert!(e.dissipated >= 0.0);
        prop_assert!(e.residual().abs() <= 10.0 * settings.rtol * scale,
            "residual {:e} vs scale {:e}", e.residual(), scale);
    }
}

/// The undamped, unforced fiber released from a 3D preload (bending in x and y plus a twist
/// velocity) keeps |H(t) - H(0)| / H(0) below 1e-9 over 10^4 steps at dt = 1e-4 s, a time step
/// 300 times longer than the axial wave crossing time of a cell.
#[test]
fn undamped_energy_is_conserved_over_ten_thousand_large_steps() {
    let grid = fiber(Damping::NONE, 20);
    let mut x = preloaded(&grid, [2e-4, -1e-4, 0.0]);
    for k in 1..=20 {
        x[grid.index(k, phrod::rod::grid::X4) + 2] = 1e-14 * k as f64; // spin
    }
    let h0 = grid.energy(&x);
    let u = grid.zero_input();
    let mut solver = ImplicitMidpoint::default();
    let mut worst = 0.0f64;
    for i in 0..10_000 {
        solver
            .step(&grid, i as f64 * 1e-4, &mut x, &u, 1e-4)
            .unwrap();
        worst = worst.max((grid.energy(&x) - h0).abs() / h0);
    }
    let stats = solver.stats();
    println!(
        "max |H - H0| / H0 = {worst:.3e}; {} Newton iterations, {} factorizations",
        stats.newton_iterations, stats.factorizations
    );
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
}

/// Implicit midpoint is second order: the fiber at rest is driven at the clamp with the smooth
/// velocity V (1 - cos(2 pi f t)) / 2 (f = 40 Hz: no impulsive start, so no stiff mode rings),
/// and the error of the tip position after 10 ms against a run at dt/64 falls by 4 per halving
/// of dt over dt = 0.1 ms .. 12.5 us.
#[test]
fn midpoint_is_second_order_in_time() {
    let grid = fiber(Damping::NONE, 10);
    let t_end = 0.01;
    let drive = |t: f64| 1e-3 * (1.0 - (2.0 * std::f64::consts::PI * 40.0 * t).cos()) / 2.0;
    let run = |dt: f64| {
        let mut x = grid.rest_state();
        let mut base = BasePose::default();
        let mut u = grid.zero_input();
        let mut solver = ImplicitMidpoint::default();
        let steps = (t_end / dt).round() as usize;
        for i in 0..steps {
            let t = i as f64 * dt;
            u[0] = drive(t + 0.5 * dt);
            solver.step(&grid, t, &mut x, &u, dt).unwrap();
            base.position[0] += dt * u[0];
        }
        tip_position(&grid, &x, &base).x
    };
    let reference = run(1e-4 / 64.0);
    let errors: Vec<f64> = [1e-4, 5e-5, 2.5e-5, 1.25e-5]
        .iter()
        .map(|&dt| (run(dt) - reference).abs())
        .collect();
    // overall slope over three halvings, and each halving: the stiff axial and shear modes
    // (omega dt >> 1, midpoint amplification near -1) add a small non-smooth part, so single
    // halvings scatter by about 0.2 around 2
    let overall = (errors[0] / errors[3]).log2() / 3.0;
    println!("tip errors {errors:?}: overall order {overall:.3}");
    assert!((1.9..=2.1).contains(&overall), "overall order {overall}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("halving order {order:.3}");
        assert!((1.7..=2.3).contains(&order), "order {order}");
    }
}
