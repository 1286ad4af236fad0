//! Time steps from the modes: the implicit midpoint rule's discrete frequency
//! (2/dt) atan(omega dt/2) measured in a run, and `time.dt_s = "auto"` choosing the largest
//! step that holds the limiting frequency to the allowed bias.

use phrod::integrate::midpoint_frequency_bias;
use phrod::run::{run, Recorder, RunOptions};
use phrod::scenario::Scenario;

const FIBER: &str = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 12
[initial]
tip_displacement_m = [1e-6, 0.0, 0.0]
[output]
record_every = 1
shape_snapshots = 0
"#;

/// The frequency of the tip's oscillation from its upward zero crossings (linear
/// interpolation), Hz.
fn measured_frequency(rec: &Recorder) -> f64 {
    let s = &rec.samples;
    let mean = s.iter().map(|p| p.tip[0]).sum::<f64>() / s.len() as f64;
    let crossings: Vec<f64> = s
        .windows(2)
        .filter(|w| w[0].tip[0] - mean < 0.0 && w[1].tip[0] - mean >= 0.0)
        .map(|w| {
            let (a, b) = (w[0].tip[0] - mean, w[1].tip[0] - mean);
            w[0].time + (w[1].time - w[0].time) * (-a / (b - a))
        })
        .collect();
    let n = crossings.len() - 1;
    n as f64 / (crossings[n] - crossings[0])
}

#[test]
fn the_run_oscillates_at_the_midpoint_rules_discrete_frequency() {
    // undamped, a large bias (2 %) so that it stands far above the measurement's error
    let text = format!(
        "{FIBER}\n[time]\nduration_s = 0.3\ndt_s = \"auto\"\nmax_frequency_bias = 0.02\nauto_modes = 1\n"
    );
    let s = Scenario::from_toml(&text, "t").unwrap();
    let auto = s.dt_auto().clone().expect("an automatic step");
    assert_eq!(auto.limiting, "mode 1");
    assert!(
        auto.predicted_bias <= 0.02 && auto.predicted_bias > 0.019,
        "{auto:?}"
    );
    let f1 = auto.limiting_hz;
    let mut rec = Recorder::default();
    run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    let measured = measured_frequency(&rec);
    let x = 2.0 * std::f64::consts::PI * f1 * s.dt();
    let predicted = f1 * (1.0 - midpoint_frequency_bias(x));
    assert!(
        (measured / predicted - 1.0).abs() < 1e-3,
        "measured {measured} Hz, midpoint rule {predicted} Hz, continuous {f1} Hz"
    );
    // and it is not the continuous frequency
    assert!((measured / f1 - 1.0).abs() > 0.015);
}

#[test]
fn auto_steps_divide_the_control_period_and_bad_settings_are_named() {
    let text = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 10
[piezo]
preset = "paper"
[time]
duration_s = 0.01
dt_s = "auto"
max_frequency_bias = 1e-4
[control]
law = "idapbc"
k_tilde = 2.0
rate_hz = 10000
[reference]
x = { kind = "sine", amplitude = 1e-6, frequency_hz = 400.0 }
"#;
    let s = Scenario::from_toml(text, "t").unwrap();
    let per = 1e-4 / s.dt();
    assert!((per - per.round()).abs() < 1e-9 && per >= 1.0, "{per}");
    let auto = s.dt_auto().clone().unwrap();
    assert!(auto.predicted_bias <= 1e-4, "{auto:?}");
    for (bad, needle) in [
        ("dt_s = \"automatic\"", "\"auto\""),
        (
            "dt_s = 1e-4\nmax_frequency_bias = 1e-3",
            "only with time.dt_s",
        ),
        (
            "dt_s = \"auto\"\nmax_frequency_bias = 0.5",
            "max_frequency_bias",
        ),
        ("dt_s = \"auto\"\nauto_modes = 0", "auto_modes"),
    ] {
        let text = format!("{FIBER}\n[time]\nduration_s = 0.1\n{bad}\n");
        let e = Scenario::from_toml(&text, "t").unwrap_err().to_string();
        assert!(e.contains(needle), "{bad}: {e}");
    }
}

/// The step check asks every method for the accuracy the midpoint rule has at 20 steps per
/// period (a frequency bias of 0.82 %): gauss4, whose bias is about (omega dt)^4 / 720, needs
/// 3.9 steps per period of a mode or of an open-loop drive it takes at its stage times, and
/// still 20 of a drive it holds over the step (a controller's reference).
#[test]
fn the_step_check_asks_each_method_for_the_same_accuracy() {
    use phrod::analysis::step_accuracy;
    use phrod::integrate::Method;
    use phrod::integrate::{frequency_bias, min_steps_per_period};
    let tau = 2.0 * std::f64::consts::PI;
    assert!((min_steps_per_period(Method::Midpoint) - 20.0).abs() < 1e-9);
    let gauss4 = min_steps_per_period(Method::Gauss4);
    let target = frequency_bias(Method::Midpoint, tau / 20.0);
    assert!((frequency_bias(Method::Gauss4, tau / gauss4) - target).abs() < 1e-12);
    assert!((3.8..4.0).contains(&gauss4), "{gauss4}");
    // a 2 kHz tube drive at 8 steps per period, open loop and as a controller's reference
    let base = concat!(
        "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 8\n[piezo]\n",
        "preset = \"paper\"\n[time]\nduration_s = 0.01\ndt_s = 6.25e-5\n"
    );
    let sine = "{ kind = \"sine\", amplitude = 1e-7, frequency_hz = 2000.0 }";
    let open = format!(
        "{base}[voltage]\nx = {{ kind = \"sine\", amplitude = 10.0, frequency_hz = 2000.0 }}\n"
    );
    let closed = format!(
        "{base}[control]\nlaw = \"idapbc\"\nk_tilde = 2.0\nrate_hz = 16000\n[reference]\nx = {sine}\n"
    );
    let drive_warnings = |text: &str, method: &str| -> usize {
        let text = format!("{text}\n[solver]\nmethod = \"{method}\"\n");
        let s = Scenario::from_toml(&text, "t").unwrap();
        let check = step_accuracy(&s);
        check
            .warnings
            .iter()
            .filter(|w| w.contains("time steps per period"))
            .count()
    };
    // the same drive through the tube's creep and its feedforward: held over the step
    let compensated = format!(
        "{open}[piezo.creep]\nstiffness_n_per_m = [1.4e6]\ntime_constant_s = [0.1]\n[compensation]\ncreep = \"plant\"\n"
    );
    assert_eq!(drive_warnings(&open, "midpoint"), 1);
    assert_eq!(drive_warnings(&open, "gauss4"), 0);
    assert_eq!(drive_warnings(&closed, "gauss4"), 1);
    assert_eq!(drive_warnings(&closed, "midpoint"), 1);
    assert_eq!(drive_warnings(&compensated, "gauss4"), 1);
    // the step check and the step read the same rule
    let within = |text: &str| {
        Scenario::from_toml(text, "t")
            .unwrap()
            .drive_within_step()
            .is_some()
    };
    assert!(within(&open));
    assert!(!within(&closed));
    assert!(!within(&compensated));
}
