//! Natural frequencies of the clamped-free rod against closed forms: Euler-Bernoulli bending
//! ($\beta_n L$ = 1.8751041, 4.6940911, 7.8547574), the axial bar and the torsional shaft,
//! $f_m = (2m-1)/(4L)\,c$ with $c = \sqrt{E/\rho}$ and $\sqrt{G/\rho}$. The staggered grid is
//! second order, so the first-mode error must fall with an observed order near 2.

use phrod::rod::{rod_modes, ModeKind, RodBuilder, RodGrid};
use std::f64::consts::PI;

const BETA_L: [f64; 3] = [1.875_104_1, 4.694_091_1, 7.854_757_4];

/// Steel, L/r = 2000: the Timoshenko corrections (shear, rotary inertia, of order (r/L)^2 =
/// 2.5e-7) are far below the discretization errors measured here.
fn slender() -> phrod::rod::Rod {
    RodBuilder::new()
        .length(0.4)
        .radius(0.2e-3)
        .youngs_modulus(207e9)
        .density(8000.0)
        .build()
        .unwrap()
}

fn bending_hz(rod: &phrod::rod::Rod, m: usize) -> f64 {
    let ei = rod.youngs_modulus * rod.second_moments[0];
    BETA_L[m] * BETA_L[m] / (2.0 * PI * rod.length * rod.length)
        * (ei / rod.mass_per_length()).sqrt()
}

fn modes_of(cells: usize) -> Vec<phrod::rod::RodMode> {
    let grid = RodGrid::new(slender(), cells).unwrap();
    rod_modes(&grid, &grid.rest_state(), &grid.zero_input()).unwrap()
}

#[test]
fn first_bending_mode_converges_at_second_order() {
    let rod = slender();
    let exact = bending_hz(&rod, 0);
    let errors: Vec<f64> = [10, 20, 40, 80]
        .iter()
        .map(|&n| {
            let modes = modes_of(n);
            let f = modes
                .iter()
                .find(|m| m.kind == ModeKind::Bending)
                .unwrap()
                .frequency_hz;
            let e = (f - exact).abs() / exact;
            println!("n = {n:3}: f1 = {f:.6} Hz, exact {exact:.6} Hz, relative error {e:.3e}");
            e
        })
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("observed order {order:.3}");
        assert!((1.8..=2.2).contains(&order), "observed order {order}");
    }
    assert!(errors[2] < 1e-3, "n = 40 error {}", errors[2]);
}

#[test]
fn higher_bending_axial_and_torsional_modes_match_closed_forms() {
    let rod = slender();
    let modes = modes_of(80);
    let bending: Vec<f64> = modes
        .iter()
        .filter(|m| m.kind == ModeKind::Bending)
        .map(|m| m.frequency_hz)
        .collect();
    // bending modes come in degenerate pairs (two planes)
    for m in 0..3 {
        let exact = bending_hz(&rod, m);
        for f in &bending[2 * m..2 * m + 2] {
            let e = (f - exact).abs() / exact;
            println!(
                "bending mode {}: {f:.4} Hz vs {exact:.4} Hz ({e:.2e})",
                m + 1
            );
            // second-order error grows like (beta_m h)^2
            assert!(
                e < 2e-3 * (BETA_L[m] / BETA_L[0]).powi(2),
                "bending {m}: {e}"
            );
        }
    }
    let bar = (rod.youngs_modulus / rod.density).sqrt() / (4.0 * rod.length);
    let shaft = (rod.shear_modulus / rod.density).sqrt() / (4.0 * rod.length);
    for (kind, c) in [(ModeKind::Axial, bar), (ModeKind::Torsion, shaft)] {
        let fs: Vec<f64> = modes
            .iter()
            .filter(|m| m.kind == kind)
            .map(|m| m.frequency_hz)
            .collect();
        assert!(fs.len() >= 3, "{kind:?}: only {} modes", fs.len());
        for (m, f) in fs.iter().take(3).enumerate() {
            let exact = (2 * m + 1) as f64 * c;
            let e = (f - exact).abs() / exact;
            println!(
                "{kind:?} mode {}: {f:.3} Hz vs {exact:.3} Hz ({e:.2e})",
                m + 1
            );
            assert!(e < 1e-3, "{kind:?} mode {m}: {e}");
        }
    }
}

#[test]
fn damping_preset_gives_the_requested_first_mode_ratio() {
    let rod = RodBuilder::paper_fiber()
        .first_mode_damping_ratio(0.005)
        .build()
        .unwrap();
    let grid = RodGrid::new(rod, 20).unwrap();
    let modes = rod_modes(&grid, &grid.rest_state(), &grid.zero_input()).unwrap();
    let first = &modes[0];
    println!(
        "fiber f1 = {:.3} Hz, zeta1 = {:.5}",
        first.frequency_hz, first.damping_ratio
    );
    // stiffness-proportional damping: zeta = beta omega / 2 with omega the discrete
    // frequency, which differs from the Euler-Bernoulli one by the discretization error (<0.2 %)
    assert!((first.damping_ratio - 0.005).abs() < 0.005 * 2e-3);
    assert_eq!(first.kind, ModeKind::Bending);
}

/// An undamped rod's modes have damping ratio 0, not the eigensolver's round-off: the real
/// parts of the eigenvalues of the energy-coordinate Jacobian (skew for an undamped system)
/// lie well below the floor (8 epsilon ||A||_F) under which they are reported as 0, on the
/// straight rod, a pre-curved and twisted one and the Table II fiber.
#[test]
fn undamped_modes_have_zero_damping() {
    let rods = [
        slender(),
        RodBuilder::paper_fiber()
            .rest_curvature([0.0, 20.0, 50.0])
            .build()
            .unwrap(),
        RodBuilder::paper_fiber().build().unwrap(),
    ];
    for rod in rods {
        for cells in [5, 20] {
            let grid = RodGrid::new(rod.clone(), cells).unwrap();
            let (x, u) = (grid.rest_state(), grid.zero_input());
            let a = phrod::ph::modal::linearize_energy_coordinates(&grid, &x, &u);
            let unit = f64::EPSILON * a.norm_l2();
            let worst = a
                .eigenvalues()
                .unwrap()
                .iter()
                .map(|l| l.re.abs() / unit)
                .fold(0.0, f64::max);
            println!("{cells} cells: largest |Re lambda| = {worst:.3} eps ||A||_F");
            assert!(worst < 2.0, "{worst}");
            let modes = rod_modes(&grid, &x, &u).unwrap();
            assert!(modes.len() >= 4);
            assert!(modes.iter().all(|m| m.damping_ratio == 0.0));
        }
    }
}

/// The grid check of a run (summary.json `step_accuracy.grid`) estimates each mode's spatial
/// error from the same system at half the cells (Richardson, second order). On the Table II
/// fiber at 20 and 10 cells the estimates of the first three bending frequencies' errors
/// match the errors against the grid converged in cells (Richardson of 40 and 80 cells)
/// within 12 % of themselves (at 10 cells the first two: the third, estimated from 5 cells,
/// runs 36 % high), and never fall short of them by more than 1 %; a 600 Hz drive at 10 cells warns of the second bending mode's
/// error (2 %), at 40 cells it does not.
#[test]
fn the_grid_check_estimates_the_grid_error() {
    use phrod::analysis::step_accuracy;
    use phrod::scenario::Scenario;
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let bending = |cells: usize| -> Vec<f64> {
        let grid = RodGrid::new(rod.clone(), cells).unwrap();
        rod_modes(&grid, &grid.rest_state(), &grid.zero_input())
            .unwrap()
            .iter()
            .filter(|m| m.kind == ModeKind::Bending)
            .step_by(2)
            .take(3)
            .map(|m| m.frequency_hz)
            .collect()
    };
    let (f40, f80) = (bending(40), bending(80));
    let ratio = (40.5f64 / 80.5).powi(-2);
    let converged: Vec<f64> = f40
        .iter()
        .zip(&f80)
        .map(|(a, b)| b - (a - b) / (ratio - 1.0))
        .collect();
    let base =
        "[rod]\npreset = \"paper_fiber\"\n[initial]\ntip_displacement_m = [1e-6, 0.0, 0.0]\n";
    for cells in [20, 10] {
        let text = format!("{base}[discretization]\ncells = {cells}\n");
        let check = step_accuracy(&Scenario::from_toml(&text, "t").unwrap());
        let grid = check.grid.expect("a grid check");
        assert_eq!((grid.cells, grid.coarse_cells), (cells, cells / 2));
        for (k, f0) in converged.iter().enumerate() {
            let e = &grid.modes[2 * k];
            let actual = 100.0 * (e.hz / f0 - 1.0);
            println!(
                "{cells} cells, bending mode {}: estimated {:+.4} %, actual {actual:+.4} %",
                k + 1,
                e.error_percent
            );
            // the coarser pair is less asymptotic: the estimate then runs high, on the safe
            // side of a warning (the third mode on 5 cells: +6.05 % for +4.46 %)
            if cells >= 20 || k < 2 {
                assert!((e.error_percent - actual).abs() < 0.12 * actual.abs());
            }
            assert!(e.error_percent >= 0.99 * actual);
        }
    }
    let driven = |cells: usize| -> Vec<String> {
        let text = format!(
            "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = {cells}\n[piezo]\npreset = \"paper\"\n[voltage]\nx = {{ kind = \"sine\", amplitude = 1.0, frequency_hz = 600.0 }}\n[time]\ndt_s = 2e-6\n"
        );
        step_accuracy(&Scenario::from_toml(&text, "t").unwrap())
            .warnings
            .into_iter()
            .filter(|w| w.contains("discretization.cells"))
            .collect()
    };
    let coarse = driven(10);
    assert!(
        coarse.len() == 1 && coarse[0].starts_with("mode 3 "),
        "{coarse:?}"
    );
    assert!(driven(40).is_empty());
    // driven at its first resonance, a fiber of Q = 100 (zeta 0.005, half-power band
    // +-0.5 %) bears the 20-cell grid's +0.10 %; one of Q = 1000 (+-0.05 %) does not
    let resonant = |zeta: f64| -> Vec<String> {
        let text = |hz: f64| {
            format!(
                "[rod]\npreset = \"paper_fiber\"\n[rod.damping]\nfirst_mode_damping_ratio = {zeta}\n[piezo]\npreset = \"paper\"\n[voltage]\nx = {{ kind = \"sine\", amplitude = 1.0, frequency_hz = {hz} }}\n[time]\ndt_s = 1e-5\n"
            )
        };
        let f1 = step_accuracy(&Scenario::from_toml(&text(10.0), "t").unwrap()).modes[0].hz;
        step_accuracy(&Scenario::from_toml(&text(f1), "t").unwrap())
            .warnings
            .into_iter()
            .filter(|w| w.contains("discretization.cells"))
            .collect()
    };
    assert!(resonant(0.005).is_empty());
    let sharp = resonant(0.0005);
    assert!(
        sharp.len() == 1 && sharp[0].starts_with("mode 1 ") && sharp[0].contains("half-power band"),
        "{sharp:?}"
    );
    println!("{}", sharp[0]);
    // a band no grid reaches is said so, not answered with an impossible cell count
    let beyond = resonant(1e-7);
    assert!(
        beyond.len() == 1 && beyond[0].contains("even the largest grid, 1000 cells"),
        "{beyond:?}"
    );
}
