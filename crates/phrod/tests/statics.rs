//! Large-deflection statics against closed forms.
//! - A pure tip moment M bends the rod into a circular arc of angle phi = M L / EI:
//!   axial position L sin(phi)/phi, lateral L (1 - cos(phi))/phi.
//! - A perpendicular dead tip force with P L^2 / EI = 1 follows the inextensible elastica
//!   (Bisshopp and Drucker 1945): tip deflection 0.30172 L, shortening 0.05643 L.
//!
//! Both within 0.5 % at n = 40 for a slender rod (L/r = 400: shear and extension compliance
//! change these by O((r/L)^2) ~ 1e-5).

use phrod::rod::reconstruct::tip_position;
use phrod::rod::{
    reconstruct, solve_statics, BasePose, RodBuilder, RodGrid, StaticLoads, StaticSettings,
};

fn slender_grid(cells: usize) -> RodGrid {
    let rod = RodBuilder::new()
        .length(0.4)
        .radius(1e-3)
        .youngs_modulus(207e9)
        .density(8000.0)
        .build()
        .unwrap();
    RodGrid::new(rod, cells).unwrap()
}

#[test]
fn pure_tip_moment_gives_a_circular_arc() {
    let grid = slender_grid(40);
    let l = grid.rod().length;
    let ei = grid.cell_stiffness(1).1[1];
    for phi in [0.5, 1.0, 2.0, 3.0] {
        let m = phi * ei / l;
        let eq = solve_statics(
            &grid,
            &StaticLoads {
                tip_moment: [0.0, m, 0.0],
                ..Default::default()
            },
            &BasePose::default(),
            &StaticSettings::default(),
        )
        .unwrap();
        let (f, mm) = eq.tip_loads_local;
        let tip = reconstruct(&grid, &eq.state, f, mm, &BasePose::default()).tip_position();
        let axial = l * phi.sin() / phi;
        let lateral = l * (1.0 - phi.cos()) / phi;
        let err = ((tip.z - axial).powi(2) + (tip.x - lateral).powi(2)).sqrt() / l;
        println!(
            "phi = {phi}: tip ({:.6}, {:.6}) vs ({axial:.6}, {lateral:.6}), error {err:.2e} L",
            tip.z, tip.x
        );
        assert!(err < 5e-3, "phi = {phi}: error {err}");
        assert!(tip.y.abs() < 1e-12);
    }
}

#[test]
fn perpendicular_tip_force_follows_the_elastica() {
    let grid = slender_grid(40);
    let l = grid.rod().length;
    let ei = grid.cell_stiffness(1).1[1];
    let p = ei / (l * l);
    let eq = solve_statics(
        &grid,
        &StaticLoads {
            tip_force: [p, 0.0, 0.0],
            ..Default::default()
        },
        &BasePose::default(),
        &StaticSettings::default(),
    )
    .unwrap();
    let tip = tip_position(&grid, &eq.state, &BasePose::default());
    let deflection = tip.x / l;
    let shortening = 1.0 - tip.z / l;
    println!("deflection {deflection:.5} L (0.30172), shortening {shortening:.5} L (0.05643), {} Newton iterations", eq.iterations);
    assert!(
        (deflection - 0.30172).abs() < 5e-3 * 0.30172,
        "deflection {deflection}"
    );
    assert!(
        (shortening - 0.05643).abs() < 5e-3 * 0.05643,
        "shortening {shortening}"
    );
}

/// The statics error falls at second order in the number of cells.
#[test]
fn elastica_converges_at_second_order() {
    let mut errs = Vec::new();
    for n in [10, 20, 40] {
        let grid = slender_grid(n);
        let l = grid.rod().length;
        let p = grid.cell_stiffness(1).1[1] / (l * l);
        let eq = solve_statics(
            &grid,
            &StaticLoads {
                tip_force: [p, 0.0, 0.0],
                ..Default::default()
            },
            &BasePose::default(),
            &StaticSettings::default(),
        )
        .unwrap();
        errs.push(tip_position(&grid, &eq.state, &BasePose::default()).x / l);
    }
    // Richardson: differences shrink by 4 for a second-order method
    let ratio = (errs[0] - errs[1]) / (errs[1] - errs[2]);
    println!("deflections {errs:?}, difference ratio {ratio:.3}");
    assert!((3.4..=4.6).contains(&ratio), "ratio {ratio}");
}
