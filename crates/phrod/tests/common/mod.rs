//! Shared fixtures of the integration tests.

use phrod::rod::{RodBuilder, RodGrid};

/// The Table II fiber (L = 30 mm, r = 126 um, E = 9 GPa, rho = 1930 kg/m^3, nu = 0.17) with
/// Kelvin-Voigt damping from zeta1 = 0.005, discretized with `cells` cells.
pub fn damped_fiber(cells: usize) -> RodGrid {
    let rod = RodBuilder::paper_fiber()
        .first_mode_damping_ratio(0.005)
        .build()
        .unwrap();
    RodGrid::new(rod, cells).unwrap()
}
