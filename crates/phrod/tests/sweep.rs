//! A Monte Carlo through the library's sweep: with the controller's tube model fixed, the
//! sign of the loop's net stiffness K - (k_f / k_f,model) K_model + K~ tells which drawn
//! plants the IDA-PBC loop holds and which it loses (the claim of
//! examples/sweep/idapbc_monte_carlo.toml, at 40 draws of +-1 % instead of 1000 of +-5 %).

use phrod::sweep::{PointStatus, Sweep};
use std::path::Path;

const BASE: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 6
[piezo]
preset = "paper"
stiffness_n_per_m = [27571.3, 27571.3]
force_factor_n_per_v = [3.7785e-3, 3.7785e-3]
[time]
duration_s = 1.0
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 5.0
b_tilde_n_s_per_m = 1.0
[control.model]
preset = "paper"
[reference]
x = { kind = "step", at_s = 0.0, after = 5e-6 }
[output]
record_every = 100
"#;

const SPEC: &str = r#"
[sweep]
base = "base.toml"
seed = 3
metrics = ["control.axes[0].max_error_m"]
[random]
samples = 40
latin_hypercube = true
[[random.draw]]
key = "piezo.stiffness_n_per_m"
distribution = "uniform"
low = 0.99
high = 1.01
relative = true
[[random.draw]]
key = "piezo.force_factor_n_per_v"
distribution = "uniform"
low = 0.99
high = 1.01
relative = true
"#;

#[test]
fn the_net_stiffness_predicts_which_drawn_plants_the_loop_loses() {
    let sweep = Sweep::from_texts(SPEC, "spec.toml", BASE, Path::new(".")).unwrap();
    let (mut agree, mut unstable) = (0, 0);
    for i in 0..sweep.len() {
        let p = sweep.parameters(i).unwrap();
        let first = |v: &toml::Value| v.as_array().unwrap()[0].as_float().unwrap();
        let (k, kf) = (first(&p[0]), first(&p[1]));
        let net = k - kf / 3.7785e-3 * 27571.3 + 5.0;
        let r = sweep.evaluate(i, None).unwrap();
        // lost: the run failed, or the tip ran away from the 5 um step (a loop that holds
        // never errs by more than the initial 5 um)
        let lost =
            r.status == PointStatus::Failed || r.metrics[0].as_f64().is_none_or(|e| e > 1.5 * 5e-6);
        unstable += lost as usize;
        agree += ((net < 0.0) == lost) as usize;
    }
    // both kinds occur, and the sign predicts all but draws within a hair of the boundary
    assert!((5..35).contains(&unstable), "{unstable} of 40 lost");
    assert!(
        agree >= 36,
        "the sign of the net stiffness predicted {agree} of 40"
    );
}

/// The summary without the keys that time the run (wall clock and what is derived from it).
fn without_timing(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(m) = v.as_object_mut() {
        for key in phrod::run::RunSummary::TIMING_KEYS {
            assert!(m.remove(key).is_some(), "{key} missing");
        }
    }
    v
}

/// One finished run for every front end: the summary.json that `phrod run` writes (through
/// `run_to`), the summary Python's `phrod.run` returns (through `run`) and a one-point run
/// sweep's summary are the same, warnings included (the step check's, a large trajectory's,
/// a diverging loop's, the run's own), on a scenario whose step the check warns of.
#[test]
fn one_summary_for_every_front_end() {
    use phrod::run::{run, run_to, Recorder, RunOptions};
    let base = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 8
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 10.0, frequency_hz = 84.0 }
[time]
duration_s = 0.02
dt_s = 2e-3
[output]
record_every = 2
"#;
    let spec = r#"
[sweep]
base = "base.toml"
metrics = ["warnings", "step_accuracy.dt_s"]
[[axis]]
key = "rod.length_m"
values = [0.03]
"#;
    let sweep = Sweep::from_texts(spec, "spec.toml", base, Path::new(".")).unwrap();
    let scenario = sweep.scenario(0).unwrap();
    let dir = std::env::temp_dir().join(format!("phrod-one-summary-{}", std::process::id()));
    let written = run_to(&dir, &scenario, Recorder::default(), &RunOptions::default()).unwrap();
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let returned = run(&scenario, Recorder::default(), &RunOptions::default()).unwrap();
    let swept = sweep.summarize(&scenario, None).unwrap();
    assert!(
        !returned.warnings.is_empty(),
        "the step check should warn of dt = 2 ms at 84 Hz"
    );
    let file = without_timing(file);
    assert_eq!(
        without_timing(serde_json::to_value(&written).unwrap()),
        file
    );
    assert_eq!(
        without_timing(serde_json::to_value(&returned).unwrap()),
        file
    );
    assert_eq!(without_timing(swept), file);
}
