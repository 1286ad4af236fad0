//! `--set key.path=value` overrides equal the edited file, and bad ones are errors that name
//! the path.

use phrod::scenario::overrides::Override;
use phrod::scenario::Scenario;
use std::path::{Path, PathBuf};

fn example(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(rel)
}

fn set(items: &[&str]) -> Vec<Override> {
    items.iter().map(|s| s.parse().unwrap()).collect()
}

#[test]
fn overrides_equal_the_edited_file() {
    let path = example("paper/fig14_ktilde_2000.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let edited = text
        .replace("k_tilde = 2000.0", "k_tilde = 3000.0")
        .replace("law = \"idapbc\"", "law = \"pd\"")
        .replace(
            "preset = \"paper_fiber\"",
            "preset = \"paper_fiber\"\nlength_m = 0.04",
        );
    assert_ne!(edited, text);
    let by_hand =
        Scenario::from_toml_in(&edited, "fig14_ktilde_2000", path.parent().unwrap()).unwrap();
    let by_set = Scenario::load_with(
        &path,
        &set(&[
            "control.k_tilde=3000",
            "control.law=pd",
            "rod.length_m=0.04",
        ]),
    )
    .unwrap();
    assert_eq!(by_set, by_hand);
    // a bare word is a string, a table is created where the file has none
    let s = Scenario::load_with(
        &example("fiber_release.toml"),
        &set(&[
            "solver.max_iterations=7",
            "loads.gravity_m_s2=[-9.81, 0.0, 0.0]",
        ]),
    )
    .unwrap();
    assert_eq!(s.solver().max_iterations, 7);
    assert_eq!(s.loads().gravity, [-9.81, 0.0, 0.0]);
    // no override: the file as it is
    assert_eq!(
        Scenario::load_with(&path, &[]).unwrap(),
        Scenario::load(&path).unwrap()
    );
}

#[test]
fn bad_overrides_name_the_path() {
    let path = example("fiber_release.toml");
    for (item, needle) in [
        ("rod.colour=1", "--set rod.colour: unknown field `colour`"),
        (
            "control.law=pid",
            "--set control.law: unknown variant `pid`",
        ),
        ("control.law=pd", "needs a [piezo] table"),
        ("discretization.cells=0", "discretization.cells"),
        ("rod.length_m=-1", "length_m"),
        ("rod.length_m.x=1", "rod.length_m"),
    ] {
        let e = Scenario::load_with(&path, &set(&[item]))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{item}: {e}");
        assert!(!e.contains('\n'));
    }
    // a field the overrides did not name (a default that the new step or duration breaks)
    // keeps its whole message
    let endoscope = example("scanning/endoscope_spiral.toml");
    let e = Scenario::load_with(&endoscope, &set(&["time.duration_s=0.07"]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("with --set time.duration_s: scenario field `imaging.calibration_start_s`"),
        "{e}"
    );
    for item in ["rod.length_m", "=3", "rod..x=1", "rod.length_m="] {
        let e = item.parse::<Override>().unwrap_err().to_string();
        assert!(e.contains("--set"), "{item}: {e}");
    }
}
