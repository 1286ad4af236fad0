//! Exact identities of the discretization (docs/model.md, Staggered grid): the assembled interconnection
//! is skew to round-off, the Kelvin-Voigt dissipation is symmetric positive semi-definite and
//! strains nothing under a rigid clamp motion, the exact (dual-number) Jacobian agrees with
//! central differences, and the semi-discrete power balance holds.

use phrod::math::banded::banded_jacobian;
use phrod::ph::PortHamiltonian;
use phrod::rod::{Part, RodGrid};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// The damped, precurved fiber on `cells` cells; `shaped`: as a step, a taper and a tip body.
fn damped_rod(cells: usize, shaped: bool) -> RodGrid {
    RodGrid::new(crate::common::damped_precurved_fiber(shaped), cells).unwrap()
}

/// A state with strains of order `amp` and velocities of order `amp` m/s, rad/s.
fn state_from(grid: &RodGrid, unit: &[f64], amp: f64) -> Vec<f64> {
    let q = grid.hessian_diagonal();
    let h = grid.spacing();
    unit.iter()
        .zip(q)
        .enumerate()
        .map(|(i, (r, qi))| {
            let field = i % 12;
            if field < 6 {
                amp * r
            } else {
                // momentum = velocity / (h / Q) ... Q = h / mass-density
                amp * r * h / qi
            }
        })
        .collect()
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 48,
        rng_seed: RngSeed::Fixed(20261213),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// J + J^T = 0 entry by entry, relative to the largest entry (round-off: the entries are
    /// computed by the same formulas, so the bound is a few ulps).
    #[test]
    fn interconnection_is_skew(unit in proptest::collection::vec(-1.0f64..1.0, 12 * 6), shaped in proptest::bool::ANY) {
        let grid = damped_rod(6, shaped);
        let x = state_from(&grid, &unit, 0.3);
        let j = grid.assemble(&x, Part::Skew);
        let max = j.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for (a, row) in j.iter().enumerate() {
            for (b, v) in row.iter().enumerate() {
                worst = worst.max((v + j[b][a]).abs());
            }
        }
        prop_assert!(worst <= 1e-15 * max, "max |J + J^T| = {worst:e}, max |J| = {max:e}");
    }

    /// R = A^T B A is symmetric and positive semi-definite (checked by z^T R z >= 0 for random
    /// z and by symmetry entry by entry).
    #[test]
    fn dissipation_is_symmetric_psd(unit in proptest::collection::vec(-1.0f64..1.0, 12 * 6),
                                    z in proptest::collection::vec(-1.0f64..1.0, 12 * 6 + 12 + 36),
                                    shaped in proptest::bool::ANY) {
        let grid = damped_rod(6, shaped);
        let x = state_from(&grid, &unit, 0.3);
        let neg_r = grid.assemble(&x, Part::Dissipative);
        let max = neg_r.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, row) in neg_r.iter().enumerate() {
            for (b, v) in row.iter().enumerate() {
                prop_assert!((v - neg_r[b][a]).abs() <= 1e-15 * max);
            }
        }
        let quad: f64 = neg_r.iter().zip(&z).map(|(row, za)| za * row.iter().zip(&z).map(|(r, zb)| r * zb).sum::<f64>()).sum();
        prop_assert!(-quad >= -1e-13 * max, "z^T R z = {}", -quad);
    }

    /// The dual-number Jacobian of the vector field against central differences.
    #[test]
    fn jacobian_matches_central_differences(unit in proptest::collection::vec(-1.0f64..1.0, 12 * 5),
                                             uin in proptest::collection::vec(-1.0f64..1.0, 12 + 30)) {
        let grid = damped_rod(5, false);
        let x = state_from(&grid, &unit, 0.2);
        let u: Vec<f64> = uin.iter().map(|v| 0.1 * v).collect();
        let ud: Vec<phrod::math::Dual> = u.iter().map(|&v| phrod::math::Dual::new(v, 0.0)).collect();
        let mut yd = vec![phrod::math::Dual::default(); u.len()];
        let jac = banded_jacobian(&x, grid.half_bandwidth(), |xd, out| { grid.flow(xd, &ud, out, &mut yd); });
        let n = x.len();
        let mut y = vec![0.0; u.len()];
        let mut fp = vec![0.0; n];
        let mut fm = vec![0.0; n];
        for c in 0..n {
            // f is a polynomial of degree <= 3: the central difference error is step^2 f'''/6
            let typical = if c % 12 < 6 { 0.2 } else { 0.2 * grid.spacing() / grid.hessian_diagonal()[c] };
            let step = 1e-4 * typical;
            let mut xp = x.clone();
            xp[c] += step;
            let mut xmn = x.clone();
            xmn[c] -= step;
            grid.flow(&xp, &u, &mut fp, &mut y);
            grid.flow(&xmn, &u, &mut fm, &mut y);
            for r in 0..n {
                let fd = (fp[r] - fm[r]) / (2.0 * step);
                let ad = jac.get(r, c);
                let scale = fd.abs().max(ad.abs()).max(1e-300);
                // entries outside the band must vanish
                if (r as i64 - c as i64).unsigned_abs() as usize > grid.half_bandwidth() {
                    prop_assert!(fd.abs() <= 1e-12 * (fp[r].abs() + fm[r].abs()) / step, "out of band ({r},{c}) = {fd}");
                } else {
                    // truncation ~ 1e-8 relative; cancellation ~ eps |f_r| / step
                    let floor = 1e-12 * (fp[r].abs() + fm[r].abs()) / step;
                    prop_assert!((fd - ad).abs() <= 1e-6 * scale + floor, "({r},{c}): fd {fd:e} vs dual {ad:e}");
                }
            }
        }
    }

    /// Semi-discrete power balance: grad H . xdot = -D + y . u exactly (to round-off).
    #[test]
    fn power_balance_is_exact(unit in proptest::collection::vec(-1.0f64..1.0, 12 * 6),
                              uin in proptest::collection::vec(-1.0f64..1.0, 12 + 36)) {
        let grid = damped_rod(6, false);
        let x = state_from(&grid, &unit, 0.3);
        let u: Vec<f64> = uin.iter().map(|v| 0.1 * v).collect();
        let mut xdot = vec![0.0; x.len()];
        let mut y = vec![0.0; u.len()];
        let d = grid.flow(&x, &u, &mut xdot, &mut y);
        let q = grid.hessian_diagonal();
        let dh: f64 = (0..x.len()).map(|i| q[i] * x[i] * xdot[i]).sum();
        let supply: f64 = y.iter().zip(&u).map(|(a, b)| a * b).sum();
        let scale: f64 = (0..x.len()).map(|i| (q[i] * x[i] * xdot[i]).abs()).sum::<f64>() + d.abs() + supply.abs();
        prop_assert!(d >= 0.0);
        prop_assert!((dh - (-d + supply)).abs() <= 1e-13 * scale, "dH/dt {dh:e} vs {:e}", -d + supply);
    }
}

/// A rigid translation of the clamp together with the whole rod strains nothing: no
/// dissipation, and the clamp feels no viscous force (docs/model.md, Staggered grid, "damping at a moving
/// clamp").
#[test]
fn rigid_translation_is_not_damped() {
    let grid = damped_rod(8, false);
    let rod = grid.rod().clone();
    // straight rest shape needed for a uniform velocity to be rigid
    let rod = phrod::rod::RodBuilder::new()
        .length(rod.length)
        .radius(126e-6)
        .youngs_modulus(rod.youngs_modulus)
        .density(rod.density)
        .damping(rod.damping)
        .build()
        .unwrap();
    let grid = RodGrid::new(rod, 8).unwrap();
    let mut x = grid.rest_state();
    let vel = [1e-3, -2e-3, 0.5e-3];
    let rho_a = grid.rod().mass_per_length();
    for k in 1..=8 {
        for i in 0..3 {
            x[grid.index(k, phrod::rod::grid::X2) + i] = rho_a * vel[i];
        }
    }
    let mut u = grid.zero_input();
    u[..3].copy_from_slice(&vel);
    let mut xdot = vec![0.0; x.len()];
    let mut y = vec![0.0; u.len()];
    let rod_no_drag = grid.rod().damping.air_drag;
    assert_eq!(rod_no_drag, 1e-3);
    let d = grid.flow(&x, &u, &mut xdot, &mut y);
    // only the air drag acts: h * sum c |q|^2
    let drag = grid.spacing() * 8.0 * 1e-3 * (vel[0].powi(2) + vel[1].powi(2) + vel[2].powi(2));
    assert!(
        (d - drag).abs() < 1e-12 * drag,
        "dissipation {d:e} vs drag {drag:e}"
    );
    assert!(
        y[..3].iter().all(|v| v.abs() < 1e-15),
        "clamp force {:?}",
        &y[..3]
    );
}
