//! The mixed elements of order 4 (docs/model.md, Mixed elements).

use phrod::rod::{rod_modes, ModeKind, RodBuilder, RodGrid, Scheme};

fn bending_hz(grid: &RodGrid, count: usize) -> Vec<f64> {
    let modes = rod_modes(grid, &grid.rest_state(), &grid.zero_input()).unwrap();
    let mut f: Vec<f64> = modes
        .iter()
        .filter(|m| m.kind == ModeKind::Bending)
        .map(|m| m.frequency_hz)
        .collect();
    f.dedup_by(|a, b| (*a / *b - 1.0).abs() < 1e-6);
    f.truncate(count);
    f
}

#[test]
fn probe() {
    let rod = RodBuilder::paper_fiber().build().unwrap();
    for scheme in [Scheme::Staggered, Scheme::MixedP2] {
        for n in [4, 8, 16, 32] {
            let g = RodGrid::with_scheme(rod.clone(), n, scheme).unwrap();
            println!("{scheme:?} {n} {:?}", bending_hz(&g, 3));
        }
    }
}
