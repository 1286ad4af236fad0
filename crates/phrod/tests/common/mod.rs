//! Shared fixtures of the integration tests.

use phrod::rod::{Damping, Rod, RodBuilder, RodGrid, SegmentSpec};
use std::path::PathBuf;

/// The repository's root (examples, docs).
#[allow(dead_code)] // not every test binary uses every fixture
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Table II fiber (L = 30 mm, r = 126 um, E = 9 GPa, rho = 1930 kg/m^3, nu = 0.17) with
/// Kelvin-Voigt damping from zeta1 = 0.005, discretized with `cells` cells.
#[allow(dead_code)] // not every test binary uses every fixture
pub fn damped_fiber(cells: usize) -> RodGrid {
    let rod = RodBuilder::paper_fiber()
        .first_mode_damping_ratio(0.005)
        .build()
        .unwrap();
    RodGrid::new(rod, cells).unwrap()
}

/// Scenario `text` with each `(key, value)` set as `--set key=value` sets it.
#[allow(dead_code)] // not every test binary uses every fixture
pub fn edit(text: &str, set: &[(&str, &str)]) -> String {
    phrod::scenario::overrides::edit(text, set).unwrap()
}

/// Scenario `text` without the dotted keys `keys` (values or whole tables).
#[allow(dead_code)] // not every test binary uses every fixture
pub fn without(text: &str, keys: &[&str]) -> String {
    phrod::scenario::overrides::without(text, keys).unwrap()
}

/// Scenario `text` with `--set`-style overrides `(key, value)`; the error as text.
#[allow(dead_code)] // not every test binary uses every fixture
pub fn with_overrides(
    text: &str,
    set: &[(&str, &str)],
) -> Result<phrod::scenario::Scenario, String> {
    let changes: Vec<phrod::scenario::overrides::Override> = set
        .iter()
        .map(|(k, v)| format!("{k}={v}").parse().unwrap())
        .collect();
    phrod::scenario::Scenario::from_toml_with(
        text,
        &changes,
        "--set",
        "t",
        std::path::Path::new("."),
    )
    .map_err(|e| e.to_string())
}

/// The paper's tube under a 200 V step on x (the Fig. 8 experiment), 6 cells, 20 ms at 1e-5 s.
#[allow(dead_code)] // not every test binary uses every fixture
pub const PIEZO_STEP: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 6
[time]
duration_s = 0.02
dt_s = 1e-5
[piezo]
preset = "paper"
[voltage]
x = { kind = "step", at_s = 0.001, after = 200.0 }
"#;

/// The Table II fiber with strong Kelvin-Voigt damping, air drag and a rest curvature
/// (nu = 0.3: the central-difference tolerances of the structure tests were set on it);
/// `shaped`: as a 12 mm step and an 18 mm taper of denser glass with a tip body (per-node
/// coefficients, the free end at a velocity node).
#[allow(dead_code)] // not every test binary uses every fixture
pub fn damped_precurved_fiber(shaped: bool) -> Rod {
    let mut b = RodBuilder::paper_fiber();
    if shaped {
        b = b
            .clear_section()
            .clear_length()
            .segments(vec![
                SegmentSpec::circle(0.012, 126e-6),
                SegmentSpec {
                    density: Some(2500.0),
                    ..SegmentSpec::taper(0.018, 126e-6, 60e-6)
                },
            ])
            .tip_body(3e-7, [2e-14, 2e-14, 1e-14]);
    }
    b.poisson_ratio(0.3)
        .damping(Damping {
            shear_extension: [1e-4, 2e-4, 3e-4],
            bending_torsion: [1e-9, 2e-9, 3e-9],
            air_drag: 1e-3,
        })
        .rest_curvature([0.5, -0.2, 0.1])
        .build()
        .unwrap()
}
