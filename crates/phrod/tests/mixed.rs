//! The mixed elements of order 4 in space (docs/model.md, Mixed elements): the observed order
//! of the bending frequencies by self-convergence (at least 3.8; the staggered grid's near 2),
//! the Euler-Bernoulli cantilever at 8 elements, the exact structure (S skew, D >= 0), the
//! discrete energy balance of damped, driven and closed-loop runs, the elastica at order 4
//! and the objectivity of the strains.

use phrod::ph::PortHamiltonian;
use phrod::rod::{
    reconstruct, rod_modes, solve_statics, BasePose, ModeKind, Part, RodBuilder, RodGrid, Scheme,
    SegmentSpec, StaticLoads, StaticSettings,
};

/// The first `count` bending frequencies (Hz) about the local x axis of `grid` at rest (the
/// two planes of a round fiber are degenerate: one of each pair).
fn bending_hz(grid: &RodGrid, count: usize) -> Vec<f64> {
    let modes = rod_modes(grid, &grid.rest_state(), &grid.zero_input()).unwrap();
    let mut f: Vec<f64> = modes
        .iter()
        .filter(|m| m.kind == ModeKind::Bending)
        .map(|m| m.frequency_hz)
        .collect();
    f.dedup_by(|a, b| (*a / *b - 1.0).abs() < 1e-7);
    f.truncate(count);
    assert_eq!(f.len(), count, "{f:?}");
    f
}

/// Observed orders $\log_2(|f_n - f_{2n}| / |f_{2n} - f_{4n}|)$ of the first three bending
/// frequencies of `rod` on `scheme` at n, 2n, 4n cells.
fn observed_orders(rod: &phrod::rod::Rod, scheme: Scheme, n: usize) -> Vec<f64> {
    let f: Vec<Vec<f64>> = [n, 2 * n, 4 * n]
        .iter()
        .map(|&c| bending_hz(&RodGrid::with_scheme(rod.clone(), c, scheme).unwrap(), 3))
        .collect();
    (0..3)
        .map(|m| ((f[0][m] - f[1][m]).abs() / (f[1][m] - f[2][m]).abs()).log2())
        .collect()
}

/// A tapered silica fiber: 12 mm uniform at 62.5 um radius, then 18 mm tapering to 20 um.
fn tapered_silica() -> phrod::rod::Rod {
    RodBuilder::new()
        .youngs_modulus(72e9)
        .density(2200.0)
        .poisson_ratio(0.17)
        .segments(vec![
            SegmentSpec::circle(0.012, 62.5e-6),
            SegmentSpec::taper(0.018, 62.5e-6, 20e-6),
        ])
        .build()
        .unwrap()
}

/// The paper's fiber and a tapered silica fiber: the mixed elements converge at order 4 in
/// the first three bending frequencies (observed >= 3.8 from 4, 8, 16 elements: measured
/// 4.02, 4.06, 4.10 and 5.2, 5.6, 6.4, the taper still above its asymptote), the staggered
/// grid at order 2 (1.8..2.2 from 8, 16, 32 cells on the uniform fiber; on the taper the
/// error of its second mode changes sign between 8 and 32 cells, so its observed order there,
/// 5.8, says nothing and is only printed).
#[test]
fn mixed_elements_converge_at_fourth_order_in_the_frequencies() {
    for (name, rod, uniform) in [
        (
            "paper fiber",
            RodBuilder::paper_fiber().build().unwrap(),
            true,
        ),
        ("tapered silica", tapered_silica(), false),
    ] {
        let mixed = observed_orders(&rod, Scheme::MixedP2, 4);
        let staggered = observed_orders(&rod, Scheme::Staggered, 8);
        println!("{name}: mixed {mixed:.3?}, staggered {staggered:.3?}");
        assert!(mixed.iter().all(|&p| p >= 3.8), "{name}: mixed {mixed:?}");
        assert!(
            !uniform || staggered.iter().all(|&p| (1.8..=2.2).contains(&p)),
            "{name}: staggered {staggered:?}"
        );
    }
}

/// A slender steel cantilever (L/r = 2000: shear and rotary inertia shift the frequencies by
/// about 1e-6): at 8 elements its first three bending frequencies lie within 0.1 % of
/// Euler-Bernoulli's, $f_m = (\beta_m L)^2/(2\pi L^2)\sqrt{EI/\rho A}$.
#[test]
fn eight_elements_give_the_euler_bernoulli_cantilever_to_a_tenth_of_a_percent() {
    let rod = RodBuilder::new()
        .length(0.4)
        .radius(0.2e-3)
        .youngs_modulus(207e9)
        .density(8000.0)
        .build()
        .unwrap();
    let grid = RodGrid::with_scheme(rod.clone(), 8, Scheme::MixedP2).unwrap();
    let f = bending_hz(&grid, 3);
    for (m, &fm) in f.iter().enumerate() {
        let exact = phrod::rod::reference::cantilever_omega(&rod, m) / (2.0 * std::f64::consts::PI);
        let error = fm / exact - 1.0;
        println!("mode {}: {fm:.4} Hz, {:+.4} %", m + 1, 100.0 * error);
        assert!(error.abs() < 1e-3, "mode {}: {error:e}", m + 1);
    }
}

/// The damped, precurved fiber as a step, a taper and a tip body on 4 mixed elements.
fn shaped_mixed() -> RodGrid {
    RodGrid::with_scheme(
        crate::common::damped_precurved_fiber(true),
        4,
        Scheme::MixedP2,
    )
    .unwrap()
}

/// A deformed, moving state: strains ~ 0.05 and 3 /m, velocities ~ 0.1 m/s and 5 rad/s.
fn moving_state(grid: &RodGrid) -> Vec<f64> {
    let q = grid.hessian_diagonal();
    let w = grid.row_weights();
    (0..grid.state_dim())
        .map(|i| {
            let c = (0.37 * i as f64 + 0.2).sin();
            match i % 12 {
                0..=2 => 0.05 * c,
                3..=5 => 3.0 * c,
                // momentum = velocity times the mass density w / q
                6..=8 => 0.1 * c * w[i] / q[i],
                _ => 5.0 * c * w[i] / q[i],
            }
        })
        .collect()
}

/// The weighted operator is skew and the Kelvin-Voigt part symmetric positive semi-definite
/// at a deformed, moving state (round-off: a few ulps of the largest entry), and the band
/// holds every entry of the Jacobian.
#[test]
fn the_mixed_operator_is_skew_and_its_dissipation_psd() {
    let grid = shaped_mixed();
    let x = moving_state(&grid);
    let j = grid.assemble(&x, Part::Skew);
    let max = j.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = (0..j.len())
        .flat_map(|a| (0..j.len()).map(move |b| (a, b)))
        .map(|(a, b)| (j[a][b] + j[b][a]).abs())
        .fold(0.0f64, f64::max);
    assert!(worst <= 1e-15 * max, "{worst:e} of {max:e}");
    let neg_d = grid.assemble(&x, Part::Dissipative);
    let max = neg_d.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, row) in neg_d.iter().enumerate() {
        for (b, v) in row.iter().enumerate() {
            assert!((v - neg_d[b][a]).abs() <= 1e-15 * max);
        }
    }
    for seed in 0..20 {
        let z: Vec<f64> = (0..neg_d.len())
            .map(|i| ((seed * 131 + i * 17) as f64).sin())
            .collect();
        let quad: f64 = (0..z.len())
            .map(|a| z[a] * (0..z.len()).map(|b| neg_d[a][b] * z[b]).sum::<f64>())
            .sum();
        assert!(-quad >= -1e-13 * max, "z^T D z = {}", -quad);
    }
    // the band: no entry of the exact Jacobian lies outside it
    let jac = phrod::ph::state_jacobian(&grid, &x, &grid.zero_input());
    let dense = grid.state_dim();
    let bw = grid.half_bandwidth();
    let u = grid.zero_input();
    let mut f0 = vec![0.0; dense];
    let mut f1 = vec![0.0; dense];
    let mut y = vec![0.0; u.len()];
    grid.flow(&x, &u, &mut f0, &mut y);
    for c in 0..dense {
        let mut xp = x.clone();
        xp[c] += 1e-7 * (1.0 + x[c].abs());
        grid.flow(&xp, &u, &mut f1, &mut y);
        for r in 0..dense {
            if r.abs_diff(c) > bw {
                assert_eq!(f1[r], f0[r], "({r}, {c}) outside the band {bw}");
            }
        }
    }
    assert!(jac.get(0, 0).is_finite());
}

/// Damped and driven (random inputs at every port) and undamped-unforced steps of both
/// integrators on mixed elements: the ledger closes to the Newton tolerance, and the
/// undamped energy is conserved over 2000 large steps to 1e-9.
#[test]
fn the_mixed_energy_balance_closes() {
    use phrod::integrate::{ImplicitMidpoint, MidpointSettings};
    let grid = shaped_mixed();
    let x = moving_state(&grid);
    for seed in 0..8 {
        let mut u: Vec<f64> = (0..grid.input_dim())
            .map(|i| 1e-3 * ((seed * 97 + i * 13) as f64).cos())
            .collect();
        u[..6].iter_mut().for_each(|v| *v *= 100.0);
        let settings = MidpointSettings::default();
        let mut solver = ImplicitMidpoint::new(settings);
        let mut x1 = x.clone();
        let report = solver.step(&grid, 0.0, &mut x1, &u, 2e-5).unwrap();
        let e = &report.energy;
        let scale =
            e.before.max(e.after) + e.dissipated + e.supplied.iter().map(|s| s.abs()).sum::<f64>();
        assert!(e.dissipated > 0.0);
        assert!(
            e.residual().abs() <= 10.0 * settings.rtol * scale,
            "residual {:e} vs scale {scale:e}",
            e.residual()
        );
    }
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let grid = RodGrid::with_scheme(rod, 6, Scheme::MixedP2).unwrap();
    let mut x = solve_statics(
        &grid,
        &StaticLoads {
            tip_force: [2e-4, -1e-4, 0.0],
            ..Default::default()
        },
        &BasePose::default(),
        &StaticSettings::default(),
    )
    .unwrap()
    .state;
    let h0 = grid.energy(&x);
    let u = grid.zero_input();
    let mut solver = ImplicitMidpoint::default();
    let mut worst = 0.0f64;
    for i in 0..2000 {
        solver
            .step(&grid, i as f64 * 1e-4, &mut x, &u, 1e-4)
            .unwrap();
        worst = worst.max((grid.energy(&x) - h0).abs() / h0);
    }
    assert!(worst < 1e-9, "relative drift {worst:e}");
}

/// Scenario runs on mixed elements through the whole stack: the damped piezo step (tube and
/// rod coupled), the closed loop of Fig. 12 and the gauss4 release keep their energy ledgers
/// to 1e-6 of the energy moved, and order 4 reaches the summary.
#[test]
fn mixed_runs_keep_their_ledgers() {
    let root = crate::common::root();
    let fig12 =
        std::fs::read_to_string(root.join("examples/paper/fig12_setpoint_2d.toml")).unwrap();
    let release = std::fs::read_to_string(root.join("examples/fiber_release.toml")).unwrap();
    for (name, text, set) in [
        ("piezo step", crate::common::PIEZO_STEP, vec![]),
        (
            "fig12",
            fig12.as_str(),
            vec![("time.duration_s", "0.05"), ("discretization.cells", "4")],
        ),
        (
            "release gauss4",
            release.as_str(),
            vec![("solver.method", "\"gauss4\""), ("time.duration_s", "0.01")],
        ),
    ] {
        let mut set = set;
        set.push(("discretization.order", "4"));
        let s = crate::common::with_overrides(text, &set).unwrap();
        assert_eq!(s.scheme(), Scheme::MixedP2);
        let mut rec = phrod::run::Recorder::default();
        let summary = phrod::run::run(&s, &mut rec, &phrod::run::RunOptions::UNCHECKED).unwrap();
        let e = &summary.energy;
        println!("{name}: balance rel error {:e}", e.balance_max_rel_error);
        assert!(e.balance_max_rel_error < 1e-6, "{name}: {e:?}");
        assert_eq!(summary.scheme, Scheme::MixedP2);
        assert!(rec
            .samples
            .iter()
            .all(|p| p.tip.iter().all(|v| v.is_finite())));
    }
}

/// The planar elastica: a cantilever under a tip moment M bends into a circle of curvature
/// M/EI, whose tip lies at (1 - cos(kL))/k, sin(kL)/k (extension and shear off by 1/EA,
/// 1/GA: the static strains are exact). Here kL = 1.2 rad: on mixed elements the tip lies
/// on the circle to 1e-10 L at 4 elements (the strains are constant: the Magnus step is exact),
/// and under a tip force (kL about 1) the tip converges at order 4 against 64 elements.
#[test]
fn the_elastica_converges_at_fourth_order() {
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let ei = rod.k_bt()[1];
    let l = rod.length;
    let moment = 1.2 * ei / l;
    let tip = |cells: usize, loads: &StaticLoads| {
        let grid = RodGrid::with_scheme(rod.clone(), cells, Scheme::MixedP2).unwrap();
        let eq = solve_statics(
            &grid,
            loads,
            &BasePose::default(),
            &StaticSettings::default(),
        )
        .unwrap();
        let (f, m) = eq.tip_loads_local;
        reconstruct(&grid, &eq.state, f, m, &BasePose::default()).tip_position()
    };
    let bent = tip(
        4,
        &StaticLoads {
            tip_moment: [0.0, moment, 0.0],
            ..Default::default()
        },
    );
    let k = moment / ei;
    let stretch = 1.0; // a pure moment neither shears nor stretches
    let expected = [(1.0 - (k * l).cos()) / k * stretch, 0.0, (k * l).sin() / k];
    for i in 0..3 {
        assert!(
            (bent[i] - expected[i]).abs() < 1e-10 * l,
            "{bent} vs {expected:?}"
        );
    }
    let force = StaticLoads {
        tip_force: [2.0 * ei / (l * l), 0.0, 0.0],
        ..Default::default()
    };
    let reference = tip(64, &force);
    let errors: Vec<f64> = [2, 4, 8]
        .iter()
        .map(|&n| (tip(n, &force) - reference).norm())
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("elastica tip errors {errors:?}, orders {orders:.2?}, tip {reference}");
    assert!(reference[0] > 0.3 * l, "a large deflection: {reference}");
    assert!(orders.iter().all(|&p| p >= 3.5), "{orders:?}");
}

/// Objectivity: the strains are the state, so a rigid rotation of the clamp (the reference
/// configuration) leaves a loaded equilibrium's strains unchanged (a tip load that turns
/// with the clamp) and moves its centerline rigidly.
#[test]
fn a_rigid_rotation_of_the_clamp_leaves_the_strains_unchanged() {
    let grid = RodGrid::with_scheme(
        RodBuilder::paper_fiber().build().unwrap(),
        5,
        Scheme::MixedP2,
    )
    .unwrap();
    let (a, b) = (0.7f64, -0.4f64);
    let turned = BasePose {
        position: [1e-3, 2e-3, -1e-3],
        rotation: [
            [a.cos(), -a.sin() * b.cos(), a.sin() * b.sin()],
            [a.sin(), a.cos() * b.cos(), -a.cos() * b.sin()],
            [0.0, b.sin(), b.cos()],
        ],
    };
    let r = nalgebra::Matrix3::from_fn(|i, j| turned.rotation[i][j]);
    let force = nalgebra::Vector3::new(3e-3, -1e-3, 5e-4);
    let loads = |f: nalgebra::Vector3<f64>| StaticLoads {
        tip_force: [f[0], f[1], f[2]],
        ..Default::default()
    };
    let settings = StaticSettings::default();
    let home = solve_statics(&grid, &loads(force), &BasePose::default(), &settings).unwrap();
    let away = solve_statics(&grid, &loads(r * force), &turned, &settings).unwrap();
    let worst = home
        .state
        .iter()
        .zip(&away.state)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0f64, f64::max);
    let size = home.state.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst <= 1e-9 * size, "{worst:e} of {size:e}");
    let (f, m) = home.tip_loads_local;
    let p_home = reconstruct(&grid, &home.state, f, m, &BasePose::default()).tip_position();
    let p_away = reconstruct(&grid, &away.state, f, m, &turned).tip_position();
    let moved = nalgebra::Vector3::from(turned.position) + r * p_home;
    assert!((moved - p_away).norm() < 1e-12, "{moved} vs {p_away}");
}

/// `[discretization] order` takes 2 and 4 and names what else it wants; order 4 needs an
/// element per segment.
#[test]
fn the_order_is_validated() {
    let text =
        std::fs::read_to_string(crate::common::root().join("examples/fiber_release.toml")).unwrap();
    for (order, wanted) in [
        ("3", "must be 2"),
        ("0", "discretization.order"),
        ("-1", "discretization.order"),
    ] {
        let e =
            crate::common::with_overrides(&text, &[("discretization.order", order)]).unwrap_err();
        assert!(e.contains(wanted), "{order}: {e}");
    }
    let tapered = format!(
        "{}\n",
        "[rod]\nyoungs_modulus_pa = 72e9\ndensity_kg_m3 = 2200.0\n[[rod.segment]]\nlength_m = 0.01\nradius_m = 62.5e-6\n[[rod.segment]]\nlength_m = 0.01\nradius_m = 62.5e-6\nradius_end_m = 20e-6\n[[rod.segment]]\nlength_m = 0.01\nradius_m = 20e-6\n[discretization]\ncells = 2\norder = 4\n"
    );
    let e = phrod::scenario::Scenario::from_toml(&tapered, "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least one element per segment"), "{e}");
}

/// The grid check of every run estimates the error of order 4 with (h_c / h)^4: on the
/// fiber at 8 elements its estimates for the first three bending modes lie within a factor
/// 1.5 of the errors measured against 64 elements (measured +0.00032 / +0.00032 %,
/// +0.0131 / +0.0125 %, +0.105 / +0.098 %: the Richardson estimate of a scheme in its
/// asymptotic range).
#[test]
fn the_grid_check_estimates_the_fourth_order_error() {
    let text =
        std::fs::read_to_string(crate::common::root().join("examples/fiber_release.toml")).unwrap();
    let s = crate::common::with_overrides(
        &text,
        &[("discretization.order", "4"), ("discretization.cells", "8")],
    )
    .unwrap();
    let grid = phrod::analysis::step_accuracy(&s)
        .grid
        .expect("a grid check");
    assert_eq!(grid.order, 4);
    let fine = RodGrid::with_scheme(s.rod().clone(), 64, Scheme::MixedP2).unwrap();
    let converged = bending_hz(&fine, 3);
    let mut checked = 0;
    for e in &grid.modes {
        let Some(f) = converged.iter().find(|f| (e.hz / **f - 1.0).abs() < 0.01) else {
            continue; // not one of the first three bending modes
        };
        let measured = 100.0 * (e.hz / f - 1.0);
        println!(
            "{:.3} Hz: estimated {:+.5} %, measured {measured:+.5} %",
            e.hz, e.error_percent
        );
        let ratio = e.error_percent / measured;
        assert!((1.0 / 1.5..=1.5).contains(&ratio), "{} Hz: {ratio}", e.hz);
        checked += 1;
    }
    assert!(checked >= 2, "{grid:?}");
}

/// The numbers docs/sweep.md quotes from `examples/sweep/grid_order.toml`: the fiber's third
/// bending mode, 1483.47 Hz converged (64 elements of order 4), is 1508.3 Hz at 4 elements
/// of order 4 and needs 16 cells of the staggered grid for about the same (1508.9 Hz).
#[test]
fn the_grid_order_example_says_what_docs_say() {
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let third = |cells, scheme| {
        bending_hz(
            &RodGrid::with_scheme(rod.clone(), cells, scheme).unwrap(),
            3,
        )[2]
    };
    for (cells, scheme, hz) in [
        (64, Scheme::MixedP2, 1483.47),
        (4, Scheme::MixedP2, 1508.3),
        (16, Scheme::Staggered, 1508.9),
    ] {
        let f = third(cells, scheme);
        assert!(
            (f - hz).abs() < 0.05,
            "{scheme:?} at {cells}: {f} Hz, docs {hz}"
        );
    }
}
