//! Fibers beyond a uniform rod (docs/model.md, Segments and tip body): the first bending
//! frequency of a cantilever with a tip body, of a stepped cantilever and of a tapered one
//! against the Euler-Bernoulli frequency equation solved by transfer matrices (an independent
//! reference: exact Krylov-function solutions on each uniform piece, and for a uniform rod with
//! a tip mass the closed-form equation, checked in the library's unit tests), with the
//! observed order of convergence; the static deflection of a stepped cantilever against
//! $w(L) = \int_0^L P (L - s)^2 / EI(s)\,ds$; and the energy balance of a driven, damped scanner
//! with segments and a tip body.
//!
//! The rods are slender (L/r >= 150): the shear and rotary-inertia corrections that separate
//! the Cosserat rod from Euler-Bernoulli are of order (r/L)^2 < 5e-5, far below the 0.5 %
//! asked for and below the discretization errors whose order is measured.

use crate::common;

use phrod::rod::reference::euler_bernoulli_omegas;
use phrod::rod::{
    rod_modes, solve_statics, BasePose, ModeKind, Rod, RodBuilder, RodGrid, SegmentSpec,
    StaticLoads, StaticSettings,
};
use phrod::run::{run, Recorder, RunOptions, RunStatus};
use std::f64::consts::PI;

fn silica() -> RodBuilder {
    RodBuilder::new()
        .youngs_modulus(72e9)
        .poisson_ratio(0.17)
        .density(2200.0)
}

/// A 20 mm fiber (r = 62.5 um) carrying a lens of 0.8 times its mass with a rotary inertia
/// of a 0.5 mm x 1 mm glass cylinder about its end.
fn with_lens() -> Rod {
    let fiber = silica().length(0.02).radius(62.5e-6).build().unwrap();
    let m = 0.8 * fiber.mass_per_length() * fiber.length;
    let j = m * (3.0 * 0.25e-3_f64.powi(2) + 1e-3_f64.powi(2)) / 12.0;
    silica()
        .length(0.02)
        .radius(62.5e-6)
        .tip_body(m, [j, j, m * 0.25e-3_f64.powi(2) / 2.0])
        .build()
        .unwrap()
}

/// 12 mm at r = 100 um, then 8 mm at 50 um of a stiffer, lighter glass.
fn stepped() -> Rod {
    stepped_at(0.012, None)
}

/// A step at `at` (of 20 mm) from r = 100 um to 50 um of a stiffer, lighter glass, with a
/// tip body of mass `lens` (kg) if given.
fn stepped_at(at: f64, lens: Option<f64>) -> Rod {
    let mut b = silica().segments(vec![
        SegmentSpec::circle(at, 100e-6),
        SegmentSpec {
            youngs_modulus: Some(90e9),
            density: Some(1900.0),
            ..SegmentSpec::circle(0.02 - at, 50e-6)
        },
    ]);
    if let Some(m) = lens {
        b = b.tip_body(m, [0.0; 3]);
    }
    b.build().unwrap()
}

/// 10 mm at 80 um, then a taper to 30 um over 15 mm.
fn tapered() -> Rod {
    silica()
        .segments(vec![
            SegmentSpec::circle(0.010, 80e-6),
            SegmentSpec::taper(0.015, 80e-6, 30e-6),
        ])
        .build()
        .unwrap()
}

fn first_bending_hz(rod: &Rod, cells: usize) -> f64 {
    let grid = RodGrid::new(rod.clone(), cells).unwrap();
    rod_modes(&grid, &grid.rest_state(), &grid.zero_input())
        .unwrap()
        .iter()
        .find(|m| m.kind == ModeKind::Bending)
        .unwrap()
        .frequency_hz
}

/// The first frequency at n = 10, 20, 40, 80: within 0.5 % of the reference from n = 20,
/// and self-convergent at an observed order in [1.7, 2.4] (the differences between n and 2n
/// fall by about 4; self-convergence rather than the error against Euler-Bernoulli, whose
/// floor of order (r/L)^2 the finest grids reach).
fn converges_to_the_frequency_equation(name: &str, rod: &Rod) {
    let reference = euler_bernoulli_omegas(rod, 0, 1)[0] / (2.0 * PI);
    let f: Vec<f64> = [10, 20, 40, 80]
        .iter()
        .map(|&n| {
            let f = first_bending_hz(rod, n);
            let e = (f - reference) / reference;
            println!(
                "{name}: n = {n:3}: f1 = {f:.6} Hz, reference {reference:.6} Hz, error {e:.3e}"
            );
            f
        })
        .collect();
    assert!(
        (f[1] - reference).abs() < 5e-3 * reference,
        "{name}: n = 20: {} vs {reference}",
        f[1]
    );
    let d: Vec<f64> = f.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    for w in d.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("{name}: observed order {order:.3}");
        assert!(
            (1.7..=2.4).contains(&order),
            "{name}: observed order {order}"
        );
    }
}

#[test]
fn a_tip_body_frequency_matches_the_frequency_equation_at_second_order() {
    let rod = with_lens();
    // the lens lowers the first frequency a lot: the test sees the body
    let bare = euler_bernoulli_omegas(
        &silica().length(0.02).radius(62.5e-6).build().unwrap(),
        0,
        1,
    )[0];
    let loaded = euler_bernoulli_omegas(&rod, 0, 1)[0];
    assert!(loaded < 0.6 * bare, "{loaded} vs {bare}");
    converges_to_the_frequency_equation("tip body", &rod);
}

/// Where the step falls on a cell boundary at every n (a tip body makes h = L/n, and the
/// step is at L/2), the convergence is cleanly second order.
#[test]
fn a_stepped_fiber_frequency_matches_the_transfer_matrix_at_second_order() {
    converges_to_the_frequency_equation("stepped, aligned", &stepped_at(0.01, Some(2e-7)));
}

/// Where the step falls anywhere in a cell, the error still falls like h^2 but its constant
/// depends on where the step sits in its cell, so successive differences are not regular:
/// the error against the n = 160 grid times n^2 stays bounded (measured: 0.007, 0.037, 0.051,
/// 0.047 for n = 10, 20, 40, 80; an O(h) error would double it per doubling), and every grid
/// is within 0.5 % of the transfer matrix.
#[test]
fn a_stepped_fiber_anywhere_in_a_cell_converges_like_h_squared() {
    let rod = stepped();
    let reference = euler_bernoulli_omegas(&rod, 0, 1)[0] / (2.0 * PI);
    let fine = first_bending_hz(&rod, 160);
    let scaled: Vec<f64> = [10, 20, 40, 80]
        .iter()
        .map(|&n| {
            let f = first_bending_hz(&rod, n);
            println!(
                "stepped: n = {n:3}: f1 = {f:.6} Hz, n = 160: {fine:.6}, transfer matrix {reference:.6} Hz"
            );
            assert!((f - reference).abs() < 5e-3 * reference);
            ((f - fine) / fine).abs() * (n * n) as f64
        })
        .collect();
    println!("stepped: |f(n) - f(160)| / f * n^2: {scaled:.3?}");
    let top = scaled.iter().fold(0.0_f64, |a, &b| a.max(b));
    assert!(top < 0.1, "{scaled:?}");
    // not growing with n: h^2, not h
    assert!(scaled[3] <= 1.5 * scaled[1].max(scaled[2]), "{scaled:?}");
}

#[test]
fn a_tapered_fiber_frequency_matches_the_transfer_matrix_at_second_order() {
    converges_to_the_frequency_equation("tapered", &tapered());
}

/// A uniform rod with a tip body of zero mass is the same rod discretized with its free end
/// at a velocity node: both grids converge to the same frequency.
#[test]
fn a_massless_tip_body_changes_only_the_grid() {
    let plain = silica().length(0.02).radius(62.5e-6).build().unwrap();
    let massless = silica()
        .length(0.02)
        .radius(62.5e-6)
        .tip_body(0.0, [0.0; 3])
        .build()
        .unwrap();
    let (a, b) = (
        first_bending_hz(&plain, 80),
        first_bending_hz(&massless, 80),
    );
    let exact = euler_bernoulli_omegas(&plain, 0, 1)[0] / (2.0 * PI);
    println!(
        "f1 {a:.5} (free end at a strain node), {b:.5} (at a velocity node), exact {exact:.5} Hz"
    );
    assert!((a - exact).abs() < 1e-4 * exact && (b - exact).abs() < 1e-4 * exact);
}

/// Under a small tip force P, the tip of the stepped-and-tapered cantilever deflects by
/// $\int_0^L P (L-s)^2 / EI(s)\,ds$ (Simpson on 20,000 intervals); the grid's harmonic cell
/// means make this second order: within 0.1 % at n = 40 and falling with n.
#[test]
fn a_stepped_fiber_deflects_by_the_compliance_integral() {
    let rod = silica()
        .segments(vec![
            SegmentSpec::circle(0.012, 100e-6),
            SegmentSpec::taper(0.008, 100e-6, 40e-6),
        ])
        .build()
        .unwrap();
    let l = rod.length;
    let m = 20_000;
    let hq = l / m as f64;
    let f = |s: f64| (l - s).powi(2) / rod.local(s).k_bt[0];
    let compliance: f64 = (0..=m)
        .map(|i| {
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(i as f64 * hq)
        })
        .sum::<f64>()
        * hq
        / 3.0;
    let p = 1e-9 / compliance; // 1 nm of deflection: linear
    let mut last = f64::INFINITY;
    for n in [10, 20, 40] {
        let grid = RodGrid::new(rod.clone(), n).unwrap();
        let loads = StaticLoads {
            tip_force: [0.0, p, 0.0],
            ..Default::default()
        };
        let eq = solve_statics(
            &grid,
            &loads,
            &BasePose::default(),
            &StaticSettings::default(),
        )
        .unwrap();
        let tip = phrod::rod::reconstruct::tip_position(&grid, &eq.state, &BasePose::default());
        let e = (tip[1] / (p * compliance) - 1.0).abs();
        println!(
            "n = {n}: tip {:.6e} m, integral {:.6e} m, error {e:.2e}",
            tip[1],
            p * compliance
        );
        assert!(e < last, "n = {n}: {e} not below {last}");
        last = e;
    }
    assert!(last < 1e-3, "{last}");
}

/// A scanner whose fiber has segments, a taper and a tip lens, with damping, driven by both
/// electrodes: every step's energy balance closes to round-off, and the tip moves.
#[test]
fn the_energy_balance_closes_with_segments_and_a_tip_body() {
    let text = r#"
[rod]
youngs_modulus_pa = 72e9
poisson_ratio = 0.17
density_kg_m3 = 2200.0
[[rod.segment]]
length_m = 0.012
radius_m = 62.5e-6
[[rod.segment]]
length_m = 0.006
radius_m = 62.5e-6
radius_end_m = 40e-6
density_kg_m3 = 2500.0
[rod.tip_mass]
mass_kg = 2e-7
rotary_inertia_kg_m2 = [3e-14, 3e-14, 1e-14]
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 12
[time]
duration_s = 0.05
dt_s = 2e-5
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 50.0, frequency_hz = 60.0 }
y = { kind = "sine", amplitude = 50.0, frequency_hz = 60.0, phase_rad = 1.5707963 }
"#;
    let s = common::with_overrides(text, &[]).unwrap();
    let mut rec = Recorder::default();
    let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    println!(
        "balance error {:.2e}, tip at the end {:?}",
        summary.energy.balance_max_rel_error,
        rec.samples.last().unwrap().tip
    );
    assert!(summary.energy.balance_max_rel_error < 1e-11);
    let tip = rec.samples.last().unwrap().tip;
    assert!(tip[0].hypot(tip[1]) > 1e-7);
}

/// Bad segments are refused with the field named.
#[test]
fn bad_segments_name_the_field() {
    let base = "[rod]\nyoungs_modulus_pa = 72e9\ndensity_kg_m3 = 2200.0\n";
    for (extra, needle) in [
        ("[[rod.segment]]\nlength_m = 0.01\n", "radius_m"),
        ("[[rod.segment]]\nlength_m = -0.01\nradius_m = 1e-4\n", "length_m"),
        ("[[rod.segment]]\nlength_m = 0.01\nradius_m = 1e-4\nradius_end_m = 0.0\n", "radius_end_m"),
        ("radius_m = 1e-4\n[[rod.segment]]\nlength_m = 0.01\nradius_m = 1e-4\n", "rod.radius_m"),
        ("length_m = 0.02\n[[rod.segment]]\nlength_m = 0.01\nradius_m = 1e-4\n", "length_m"),
        ("radius_m = 1e-4\nlength_m = 0.02\n[rod.tip_mass]\nmass_kg = -1.0\n", "tip_mass.mass_kg"),
        ("radius_m = 1e-4\nlength_m = 0.02\n[rod.tip_mass]\nrotary_inertia_kg_m2 = [0.0, 0.0, 0.0]\n", "tip_mass.mass_kg"),
    ] {
        let text = format!("{base}{extra}");
        let e = common::with_overrides(&text, &[]).unwrap_err();
        println!("{e}");
        assert!(e.contains(needle), "{e}");
    }
}
