//! The piezo tube and the interconnected fiber scanner (paper Section III, docs/model.md, Piezo tube).

use crate::common;

use phrod::actuator::{FiberScanner, PiezoSystem, PiezoTube};
use phrod::integrate::ImplicitMidpoint;
use phrod::ph::{equilibrium, modal_analysis};
use phrod::rod::reconstruct::tip_position;
use phrod::rod::{BasePose, RodGrid};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Table III read in g-mm-ms units gives the datasheet's stroke and a plausible resonance:
/// 0.137 um/V (PT230.94: +-35 um at +-250 V, 0.14 um/V), 836 Hz, zeta = 0.027.
#[test]
fn paper_piezo_matches_the_datasheet_cross_checks() {
    let p = PiezoTube::paper();
    assert!(
        (p.static_gain() * 1e6 - 0.137).abs() < 0.0005,
        "gain {} um/V",
        p.static_gain() * 1e6
    );
    assert!(
        (p.natural_frequency_hz() - 836.0).abs() < 1.0,
        "{} Hz",
        p.natural_frequency_hz()
    );
    assert!(
        (p.damping_ratio() - 0.027).abs() < 0.0005,
        "zeta {}",
        p.damping_ratio()
    );
}

/// The step response of the piezo alone against the closed form of a damped second-order
/// system, x(t) = x_s [1 - e^{-zeta w t} (cos(w_d t) + zeta w / w_d sin(w_d t))]: implicit
/// midpoint's phase error is (w dt)^2 / 12 per radian; over 3 ms at dt = 0.1 us it stays below
/// 1e-6 x_s.
#[test]
fn piezo_step_response_matches_the_closed_form() {
    let tube = PiezoTube::paper();
    let sys = PiezoSystem::new(tube.clone()).unwrap();
    let volts = 200.0;
    let xs = tube.static_gain() * volts;
    let w = 2.0 * std::f64::consts::PI * tube.natural_frequency_hz();
    let z = tube.damping_ratio();
    let wd = w * (1.0 - z * z).sqrt();
    let dt = 1e-7;
    let mut x = vec![0.0; 4];
    let u = [volts, 0.0, 0.0, 0.0];
    let mut solver = ImplicitMidpoint::default();
    let mut worst = 0.0f64;
    for i in 0..30_000 {
        solver.step(&sys, i as f64 * dt, &mut x, &u, dt).unwrap();
        let t = (i + 1) as f64 * dt;
        let exact =
            xs * (1.0 - (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin()));
        worst = worst.max((x[0] - exact).abs());
    }
    println!("max error {:.3e} of the final value {xs:.3e} m", worst / xs);
    assert!(worst < 1e-6 * xs);
}

fn fiber(cells: usize) -> RodGrid {
    common::damped_fiber(cells)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: RngSeed::Fixed(5), ..ProptestConfig::default() })]

    /// The total energy balance of the interconnected system per step, on trajectories driven
    /// by random voltages (square waves of random amplitude and period) through an anisotropic,
    /// misaligned tube: the electrical supply is the only source and the dissipation the only
    /// sink (the clamp port is internal). Bound: 10 rtol of the energy scale (see energy.rs).
    #[test]
    fn scanner_step_balance_closes(vx in -100.0f64..100.0, vy in -100.0f64..100.0,
                                   period in 5usize..60, misalignment in -0.5f64..0.5) {
        let mut piezo = PiezoTube::paper();
        piezo.axis2.stiffness *= 1.1;
        piezo.misalignment_rad = misalignment;
        piezo.damping_xy = 0.1;
        let sys = FiberScanner::new(fiber(10), piezo).unwrap();
        let mut x = sys.rest_state();
        let mut u = sys.zero_input();
        let mut solver = ImplicitMidpoint::default();
        for i in 0..200 {
            let sign = if (i / period) % 2 == 0 { 1.0 } else { -1.0 };
            u[0] = sign * vx;
            u[1] = sign * vy;
            let report = solver.step(&sys, i as f64 * 1e-5, &mut x, &u, 1e-5).unwrap();
            let e = &report.energy;
            let scale = e.before.max(e.after) + e.dissipated + e.supplied.iter().map(|s| s.abs()).sum::<f64>();
            prop_assert!(e.dissipated >= 0.0);
            prop_assert_eq!(e.supplied[1], 0.0);
            prop_assert_eq!(e.supplied[2], 0.0);
            prop_assert!(e.residual().abs() <= 10.0 * solver.settings().rtol * scale, "step {}: residual {:e} of {:e}", i, e.residual(), scale);
        }
    }
}

/// A static voltage moves the base and the tip by the same amount: at equilibrium the fiber
/// carries no force and stays straight (to 1e-9 m).
#[test]
fn static_voltage_moves_base_and_tip_together() {
    let sys = FiberScanner::new(fiber(20), PiezoTube::paper()).unwrap();
    let mut u = sys.zero_input();
    u[0] = 100.0;
    u[1] = -50.0;
    let x = equilibrium(&sys, &sys.rest_state(), &u).unwrap();
    let (bx, by) = sys.piezo().position(&x);
    let base = BasePose {
        position: [bx, by, 0.0],
        ..Default::default()
    };
    let tip = tip_position(sys.rod(), sys.rod_state(&x), &base);
    let gain = PiezoTube::paper().static_gain();
    println!(
        "base ({bx:.4e}, {by:.4e}) m, tip ({:.4e}, {:.4e}) m",
        tip.x, tip.y
    );
    assert!((bx - 100.0 * gain).abs() < 1e-12 && (by + 50.0 * gain).abs() < 1e-12);
    assert!((tip.x - bx).abs() < 1e-9 && (tip.y - by).abs() < 1e-9);
}

/// With a very stiff, heavy piezo the clamp barely moves, and the first mode of the coupled
/// system is the clamped fiber's.
#[test]
fn stiff_heavy_piezo_gives_the_clamped_fiber_mode() {
    let grid = fiber(20);
    let clamped = modal_analysis(&grid, &grid.rest_state(), &grid.zero_input(), false).unwrap()[0]
        .frequency_hz;
    let mut piezo = PiezoTube::paper();
    piezo.mass = 10.0;
    piezo.axis1.stiffness = 1e12;
    piezo.axis2.stiffness = 1e12;
    let sys = FiberScanner::new(grid, piezo).unwrap();
    let coupled =
        modal_analysis(&sys, &sys.rest_state(), &sys.zero_input(), false).unwrap()[0].frequency_hz;
    println!("clamped {clamped:.6} Hz, coupled {coupled:.6} Hz");
    assert!((coupled - clamped).abs() < 1e-6 * clamped);
    // and with the paper's piezo the fiber mode moves (the base is compliant)
    let sys = FiberScanner::new(fiber(20), PiezoTube::paper()).unwrap();
    let f = modal_analysis(&sys, &sys.rest_state(), &sys.zero_input(), false).unwrap();
    println!(
        "paper piezo: coupled modes {:.3} Hz, {:.3} Hz",
        f[0].frequency_hz, f[1].frequency_hz
    );
}

/// Bad piezo parameters are errors that name the field.
#[test]
fn bad_piezo_parameters_name_the_field() {
    let mut p = PiezoTube::paper();
    p.mass = -1.0;
    assert!(p.validate().unwrap_err().to_string().contains("mass_kg"));
    let mut p = PiezoTube::paper();
    p.damping_xy = 1.0;
    assert!(p.validate().unwrap_err().to_string().contains("damping_xy"));
}

/// The Bode magnitude of tip/voltage at 50 Hz equals the amplitude ratio of a long
/// time-domain sine run at that frequency within 1 % (after the transient has decayed:
/// 3 s = 8 first-mode time constants 1/(zeta w1)).
#[test]
fn bode_magnitude_matches_a_long_sine_run() {
    use phrod::ph::frequency_response;
    let sys = FiberScanner::new(fiber(20), PiezoTube::paper()).unwrap();
    let x0 = sys.rest_state();
    let u0 = sys.zero_input();
    let f = 50.0;
    let c = vec![sys.tip_output_row(&x0, 0), sys.piezo_output_row(0)];
    let g = frequency_response(&sys, &x0, &u0, 0, &c, &[f]).unwrap();
    let (tip_gain, piezo_gain) = (g[0][0].magnitude, g[1][0].magnitude);
    let dt = 1e-4;
    let mut x = x0.clone();
    let mut u = u0.clone();
    let mut solver = ImplicitMidpoint::default();
    let (mut tip_amp, mut piezo_amp) = (0.0f64, 0.0f64);
    for i in 0..30_000 {
        let t = i as f64 * dt;
        u[0] = (2.0 * std::f64::consts::PI * f * (t + 0.5 * dt)).sin();
        solver.step(&sys, t, &mut x, &u, dt).unwrap();
        if t > 2.5 {
            let (bx, by) = sys.piezo().position(&x);
            let base = BasePose {
                position: [bx, by, 0.0],
                ..Default::default()
            };
            tip_amp = tip_amp.max(tip_position(sys.rod(), sys.rod_state(&x), &base).x.abs());
            piezo_amp = piezo_amp.max(bx.abs());
        }
    }
    println!("tip: Bode {tip_gain:.5e} m/V, time domain {tip_amp:.5e}; piezo: {piezo_gain:.5e} vs {piezo_amp:.5e}");
    // the fast linear algebra serves the whole run: one block factorization, which the chord
    // iteration never needs to refresh (it contracts by more than 0.05 per iteration)
    let stats = solver.stats();
    let per_step = stats.newton_iterations as f64 / stats.steps as f64;
    println!(
        "{} factorizations ({} banded), {per_step:.3} iterations per step",
        stats.factorizations, stats.banded_factorizations
    );
    assert_eq!(stats.banded_factorizations, 0);
    assert_eq!(stats.factorizations, 1);
    assert!((tip_amp - tip_gain).abs() < 0.01 * tip_gain);
    assert!((piezo_amp - piezo_gain).abs() < 0.01 * piezo_gain);
}
