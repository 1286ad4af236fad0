//! Hostile input to the surfaces built since the first round of edge cases: each class of
//! defect found (a value silently cut or ignored, a size without a bound, an exit with a
//! non-finite or meaningless result, a message in Rust's words) has its regression here; the
//! proptest harness over every reader is in `fuzz`.

use crate::common::{with_overrides, PIEZO_STEP};
use phrod::scenario::Scenario;

const RELEASE: &str = include_str!("../../../examples/fiber_release.toml");
const SINE_HYSTERESIS: &str = include_str!("../../../examples/paper/fig09_sine_1Hz.toml");

fn refused(text: &str, set: &[(&str, &str)], expect: &[&str]) {
    let e = with_overrides(text, set).expect_err(&format!("{set:?} was accepted"));
    assert!(!e.contains('\n'), "{e}");
    for word in ["struct ", "enum ", "Raw", "NaN", "f64"] {
        assert!(!e.contains(word), "Rust words `{word}` in: {e}");
    }
    for part in expect {
        assert!(e.contains(part), "{set:?}: `{part}` not in: {e}");
    }
}

/// An array longer than its field is refused like a shorter one, not cut to its length.
#[test]
fn an_array_longer_than_its_field_is_refused() {
    for (key, value) in [
        ("initial.tip_displacement_m", "[1e-5, 0.0, 0.0, 7.0]"),
        ("initial.tip_displacement_m", "[1e-5, 0.0]"),
        ("rod.rest_curvature_per_m", "[0.0, 0.0, 0.0, 0.0]"),
        ("loads.gravity_m_s2", "[0.0, 0.0, -9.81, 1.0]"),
    ] {
        refused(
            RELEASE,
            &[(key, value)],
            &[key, "expected an array of 3 numbers"],
        );
    }
    refused(
        PIEZO_STEP,
        &[("piezo.stiffness_n_per_m", "[1.0, 2.0, 3.0]")],
        &["piezo.stiffness_n_per_m", "array of 2 numbers, got 3"],
    );
}

/// Physical values far outside any rod's (an E of 1e-300 made runs of NaN tips) are refused
/// with the field's range; the bounds themselves are accepted.
#[test]
fn material_and_geometry_outside_their_physical_range_are_refused() {
    for (key, value) in [
        ("rod.youngs_modulus_pa", "1e-300"),
        ("rod.youngs_modulus_pa", "1e300"),
        ("rod.density_kg_m3", "1e-30"),
        ("rod.length_m", "1e9"),
        ("rod.radius_m", "1e-30"),
        ("rod.damping.first_mode_damping_ratio", "1e300"),
    ] {
        let field = key.rsplit('.').next().unwrap();
        refused(RELEASE, &[(key, value)], &[field, "must lie in ["]);
    }
    for (field, lo, hi) in phrod::rod::RANGES {
        assert!(lo < hi && lo.is_finite() && hi.is_finite(), "{field}");
    }
    with_overrides(RELEASE, &[("rod.youngs_modulus_pa", "1e13")]).unwrap();
    // both a radius and a section: one message naming both, no placeholder value
    refused(
        RELEASE,
        &[
            ("rod.radius_m", "1e-4"),
            ("rod.area_m2", "1e-8"),
            ("rod.second_moments_m4", "[1e-17, 1e-17]"),
            ("rod.torsion_constant_m4", "2e-17"),
        ],
        &["radius_m", "area_m2"],
    );
}

/// Every count a user gives has an upper bound, named in the message.
#[test]
fn every_count_has_an_upper_bound() {
    for (key, value, limit) in [
        ("solver.max_iterations", "100000000", "1000"),
        ("solver.static_increments", "1000000", "10000"),
        ("discretization.cells", "100000", "1000"),
        ("output.shape_snapshots", "100000000000", "10000000"),
    ] {
        refused(RELEASE, &[(key, value)], &[key, limit]);
    }
    let segments: String = (0..phrod::rod::MAX_SEGMENTS + 1)
        .map(|_| "\n[[rod.segment]]\nlength_m = 0.00001\nradius_m = 1e-4\n")
        .collect();
    let text = format!("[rod]\nyoungs_modulus_pa = 9e9\ndensity_kg_m3 = 1930.0\n{segments}");
    let e = Scenario::from_toml(&text, "t").unwrap_err().to_string();
    assert!(e.contains("1001 segments") && e.contains("1000"), "{e}");
}

/// A Newton tolerance so loose that a step passes on its predictor (the tip a hundred times
/// too small with a perfect energy balance) is refused.
#[test]
fn a_solver_tolerance_that_skips_newton_is_refused() {
    refused(
        RELEASE,
        &[("solver.rtol", "1")],
        &["solver.rtol", "at most 1e-3"],
    );
    refused(
        RELEASE,
        &[("solver.energy_rtol", "0.5")],
        &["solver.energy_rtol"],
    );
    with_overrides(RELEASE, &[("solver.rtol", "1e-3")]).unwrap();
}

/// A value of several lines in one override is refused, not cut to its first line.
#[test]
fn a_multi_line_override_is_refused() {
    let o: Result<phrod::scenario::overrides::Override, _> =
        "rod.length_m=0.03\nrod.radius_m=1".parse();
    let e = o.unwrap_err().to_string();
    assert!(e.contains("several lines"), "{e}");
    // a TOML array over several lines is one value
    let o: phrod::scenario::overrides::Override = "voltage.x.points=[0.0,\n1.0]".parse().unwrap();
    assert_eq!(o.value.as_array().map(|a| a.len()), Some(2));
}

/// serde's names of the schema's types never reach a message.
#[test]
fn type_errors_speak_of_tables_and_forms() {
    refused(RELEASE, &[("rod", "3")], &["expected a table"]);
    refused(RELEASE, &[("time.dt_s", "[1]")], &["time.dt_s", "\"auto\""]);
}

/// With `dt_s = "auto"`, a bias so tight that the run is too long names the bias.
#[test]
fn a_tiny_frequency_bias_names_itself() {
    refused(
        RELEASE,
        &[
            ("time.dt_s", "\"auto\""),
            ("time.max_frequency_bias", "1e-12"),
        ],
        &[
            "time.max_frequency_bias = 1e-12",
            "raise time.max_frequency_bias",
        ],
    );
}

/// Linearizing a tube with hysteresis and creep names every state.
#[test]
fn a_linearized_hysteretic_tube_names_every_state() {
    let s = with_overrides(SINE_HYSTERESIS, &[("discretization.cells", "6")]).unwrap();
    let tube = &s.drive().as_ref().unwrap().tube;
    assert!(!tube.is_linear(), "the example has hysteresis");
    let lin = phrod::linear::linearize(&s, false).unwrap();
    assert_eq!(lin.states.len(), lin.a.nrows());
    let names: std::collections::HashSet<&str> =
        lin.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names.len(), lin.states.len(), "names repeat");
    assert!(names.contains("tube_slip1_1") && names.contains("tube_slip2_1"));
}

/// A drive beyond the amplifier's saturation is refused with the largest feasible share.
#[test]
fn a_drive_beyond_saturation_is_refused() {
    let s = with_overrides(PIEZO_STEP, &[("piezo.saturation_v", "10.0")]).unwrap();
    let ok = phrod::electrodes::drive_for_tip(&s, 50.0, [1e-7; 2], [0.0; 2]).unwrap();
    assert!(ok.amplitude_v.iter().all(|v| *v < 10.0), "{ok:?}");
    let e = phrod::electrodes::drive_for_tip(&s, 50.0, [1e-3; 2], [0.0; 2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("piezo.saturation_v = 10 V"), "{e}");
}

/// Measured values too large to square keep their scale: an identification on them is not
/// "converged: the residuals are zero".
#[test]
fn a_huge_measured_value_keeps_its_scale() {
    let mut v = vec![1e-6; 1000];
    v[500] = 1e200;
    let s = phrod::identify::spread(&v);
    assert!(s.is_finite() && s > 1e198 && s < 1e200, "{s}");
    assert_eq!(phrod::identify::spread(&[3.0; 4]), 0.0);
    let s = phrod::identify::spread(&[1.0, 3.0]);
    assert!((s - 1.0).abs() < 1e-15, "{s}");
}

/// A repeated column is refused, by name (it would count twice), in measured data and in a
/// drive table; reading a measured file is linear in its rows.
#[test]
fn repeated_columns_are_refused_and_reading_is_linear() {
    let e = phrod::identify::read_data("time_s,tip_x_um,tip_x_um\n0,1,1\n1,2,2\n", "d.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`tip_x_um` appears twice"), "{e}");
    let e = phrod::identify::read_data("time_s,tip_x_um,tip_x_mm\n0,1,1\n1,2,2\n", "d.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("two columns measure"), "{e}");
    let e = phrod::signal::read_table("time_s,v,v\n0,1,1\n1,2,2\n", None, "v.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`v` appears twice"), "{e}");
    // 2e5 rows: a quadratic reader (the line counted from the top for every row) takes
    // minutes; counted only for a message, well under a second
    let mut text = String::from("time_s,tip_x_um\n");
    for i in 0..200_000 {
        text.push_str(&format!("{i},{}\n", i % 7));
    }
    text.push_str("200000,nan\n");
    let e = phrod::identify::read_data(&text, "big.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 200002"), "{e}");
    let mut ok = text.clone();
    ok.truncate(ok.len() - "200000,nan\n".len());
    assert_eq!(
        phrod::identify::read_data(&ok, "big.csv")
            .unwrap()
            .time
            .len(),
        200_000
    );
}
