//! Public behaviour checked against what it must give: the amplifier's gain and saturation,
//! the settle voltage, tip disturbances, an observer that stops a run, the measurement delay,
//! the feedforward law, gravity in statics and dynamics, and fitting Young's modulus and the
//! tube's mass.

use phrod::identify::{
    identify, synthesize, Experiment, FitParameter, FitSettings, ParameterKind, Quantity,
};
use phrod::rod::Shape;
use phrod::run::{run, Observer, Recorder, RunOptions, RunStatus};
use phrod::scenario::Scenario;
use phrod::simulation::Sample;
use phrod::simulation::Simulation;
use std::ops::ControlFlow;

const FIBER: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 10
"#;

fn scenario(extra: &str) -> Scenario {
    Scenario::from_toml(&format!("{FIBER}\n{extra}"), "t").unwrap()
}

/// Applied = clamp(gain x command, +-saturation): 20 x 3 V = 60 V, 20 x 10 V clipped to 100 V.
#[test]
fn amplifier_gain_and_saturation_shape_the_applied_voltage() {
    let s = scenario(
        "[time]\nduration_s = 1e-3\ndt_s = 1e-5\n[piezo]\namplifier_gain = 20.0\nsaturation_v = 100.0\n[voltage]\nx = { kind = \"constant\", value = 3.0 }\ny = { kind = \"constant\", value = -10.0 }",
    );
    let mut sim = Simulation::new(&s).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.applied_voltage(), [60.0, -100.0]);
    sim.set_voltage([1.0, 7.0]).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.applied_voltage(), [20.0, 100.0]);
}

/// Settled at 60 V the tube sits at k_f V / K and carries the straight fiber with it: the tip
/// is displaced as much as the tube (a rigid translation), to round-off.
#[test]
fn settle_voltage_starts_at_the_static_equilibrium() {
    let s = scenario("[time]\nduration_s = 1e-3\ndt_s = 1e-5\n[piezo]\n[initial]\nsettle_voltage_v = [60.0, 0.0]");
    let sim = Simulation::new(&s).unwrap();
    let tube = &s.drive().as_ref().unwrap().tube;
    let expected = tube.axis1.force_factor * 60.0 / tube.axis1.stiffness;
    let p = sim.piezo().unwrap();
    assert!(
        (p[0] - expected).abs() < 1e-9 * expected,
        "{} vs {expected}",
        p[0]
    );
    assert!((sim.tip_displacement()[0] - expected).abs() < 1e-9 * expected);
    assert_eq!(sim.applied_voltage(), [60.0, 0.0]);
}

/// A constant tip force from t = 0 on the feedforward loop (reference 0, so V = 0): the tip
/// oscillates about the static deflection F (L^3 / 3EI + 1/K); over the last 40 of 170
/// first-mode periods the mean lies within 2 % of it (the decaying oscillation and the
/// discretization error at 10 cells), and the force's work is booked on the tip port.
#[test]
fn a_tip_disturbance_deflects_the_fiber_by_its_compliance() {
    let f = 2e-7;
    let s = scenario(&format!(
        "[time]\nduration_s = 2.0\ndt_s = 1e-4\n[piezo]\n[control]\nlaw = \"feedforward\"\n[[disturbance]]\ntarget = \"tip\"\nforce_n = [{f}, 0.0]\nstart_s = 0.0\n[output]\nrecord_every = 1\nshape_snapshots = 0"
    ));
    let mut keep = Recorder::default();
    let summary = run(&s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    let rod = &s.rod();
    let k = s.drive().as_ref().unwrap().tube.axis1.stiffness;
    let expected =
        f * (rod.length.powi(3) / (3.0 * rod.youngs_modulus * rod.second_moments[1]) + 1.0 / k);
    let tail: Vec<&Sample> = keep.samples.iter().filter(|p| p.time >= 1.5).collect();
    let rest = summary.rest_tip_position_m[0];
    let mean = tail.iter().map(|p| p.tip[0] - rest).sum::<f64>() / tail.len() as f64;
    assert!(
        (mean - expected).abs() < 2e-2 * expected,
        "{mean} vs {expected}"
    );
    let tip_work = summary
        .energy
        .supplied_by_port
        .iter()
        .find(|(p, _)| p == "tip")
        .unwrap()
        .1;
    assert!(tip_work > 0.0);
}

/// An observer that breaks after 10 samples ends the run there with status `stopped`.
#[test]
fn an_observer_can_stop_a_run() {
    struct StopAfter(usize);
    impl Observer for StopAfter {
        fn on_sample(&mut self, _: &Sample) -> ControlFlow<()> {
            self.0 -= 1;
            if self.0 == 0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
        fn on_shape(&mut self, _: f64, _: &Shape) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
    }
    let s = scenario("[time]\nduration_s = 0.01\ndt_s = 1e-5\n[output]\nshape_snapshots = 0");
    let summary = run(&s, &mut StopAfter(10), &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Stopped);
    assert_eq!(summary.steps, 9); // the sample at t = 0 and 9 steps
}

/// Progress reports the simulated time of the steps done, also where no sample is recorded
/// between reports; the last report is the end of the run.
#[test]
fn progress_reports_the_simulated_time() {
    #[derive(Default)]
    struct Progress(Vec<(usize, usize, f64)>);
    impl Observer for Progress {
        fn on_sample(&mut self, _: &Sample) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn on_shape(&mut self, _: f64, _: &Shape) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn on_progress(&mut self, done: usize, total: usize, time: f64) {
            self.0.push((done, total, time));
        }
    }
    let s = scenario(
        "[time]\nduration_s = 0.01\ndt_s = 1e-5\n[output]\nrecord_every = 100000\nshape_snapshots = 0",
    );
    let mut progress = Progress::default();
    run(&s, &mut progress, &RunOptions::UNCHECKED).unwrap();
    assert!(progress.0.len() >= 3);
    for &(done, total, time) in &progress.0 {
        assert_eq!(total, 1000);
        assert!(
            (time - done as f64 * 1e-5).abs() < 1e-12,
            "{done} steps at t = {time}"
        );
    }
    assert_eq!(progress.0.last().unwrap().0, 1000);
}

/// With a pure proportional law (PD, b~ = 0) the command reveals the measurement:
/// V = K~ (r - y_measured) / k_f. With `delay_samples = 3`, the measurement used at sample k
/// is the true tip of sample k - 3 (the first sample's until the delay line has filled).
#[test]
fn delay_samples_delays_the_measurement_by_whole_samples() {
    let s = scenario(
        "[time]\nduration_s = 0.02\ndt_s = 1e-4\n[piezo]\n[control]\nlaw = \"pd\"\nk_tilde = 0.5\nb_tilde_n_s_per_m = 0.0\nrate_hz = 10000\ndelay_samples = 3\n[reference]\nx = { kind = \"constant\", value = 5e-6 }\n[output]\nrecord_every = 1\nshape_snapshots = 0",
    );
    let mut keep = Recorder::default();
    run(&s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    let kf = s.drive().as_ref().unwrap().tube.axis1.force_factor;
    // sample i (i >= 1) holds the voltage chosen at the start of step i - 1, from the tip
    // measured then: the tip of sample i - 1 - 3
    let s = &keep.samples;
    for i in 5..s.len() {
        let measured = 5e-6 - s[i].voltage.unwrap()[0] * kf / 0.5;
        let true_then = s[i - 1 - 3].tip[0];
        assert!(
            (measured - true_then).abs() < 1e-12 * 5e-6,
            "sample {i}: {measured} vs {true_then}"
        );
    }
}

/// The feedforward law holds V = K p* / k_f: the tube settles at p*.
#[test]
fn feedforward_puts_the_tube_at_the_reference() {
    let s = scenario(
        "[time]\nduration_s = 0.3\ndt_s = 1e-4\n[piezo]\n[control]\nlaw = \"feedforward\"\n[reference]\nx = { kind = \"constant\", value = 4e-6 }\ny = { kind = \"constant\", value = -2e-6 }\n[output]\nrecord_every = 100\nshape_snapshots = 0",
    );
    let tube = s.drive().as_ref().unwrap().tube.clone();
    let mut keep = Recorder::default();
    run(&s, &mut keep, &RunOptions::UNCHECKED).unwrap();
    let last = keep.samples.last().unwrap();
    let v = last.voltage.unwrap();
    assert!((v[0] - tube.axis1.stiffness * 4e-6 / tube.axis1.force_factor).abs() < 1e-9);
    let p = last.piezo.unwrap();
    // the tube's transient (836 Hz, zeta 0.027) is gone after 0.3 s; the fiber's reaction
    // on it is what remains, below 1 %
    assert!((p[0] - 4e-6).abs() < 1e-2 * 4e-6, "{}", p[0]);
    assert!((p[1] + 2e-6).abs() < 1e-2 * 2e-6, "{}", p[1]);
}

/// Under its own weight the cantilever's tip sags by q L^4 / (8 EI), q = rho A g (small
/// deflection, 30 mm fiber: the sag is 1e-3 of L, the geometric correction far below the 0.5 %
/// tolerance, which covers the second-order discretization error at 40 cells). Started in
/// that equilibrium with the same gravity acting during the run, the fiber stays put.
#[test]
fn gravity_sags_the_cantilever_and_holds_it_in_dynamics() {
    let s = Scenario::from_toml(
        "[rod]\npreset = \"paper_fiber\"\n[rod.damping]\nfirst_mode_damping_ratio = 0.005\n[discretization]\ncells = 40\n[time]\nduration_s = 0.01\ndt_s = 1e-4\n[initial]\ngravity_m_s2 = [-9.81, 0.0, 0.0]\n[loads]\ngravity_m_s2 = [-9.81, 0.0, 0.0]",
        "g",
    )
    .unwrap();
    let st = phrod::analysis::statics(&s).unwrap();
    let rod = &s.rod();
    let q = rod.mass_per_length() * 9.81;
    let expected = -q * rod.length.powi(4) / (8.0 * rod.youngs_modulus * rod.second_moments[1]);
    let sag = st.shape.tip_position().x;
    assert!(
        (sag - expected).abs() < 5e-3 * expected.abs(),
        "{sag} vs {expected}"
    );
    let mut sim = Simulation::new(&s).unwrap();
    let start = sim.tip_position();
    sim.run_until(0.01).unwrap();
    let end = sim.tip_position();
    assert!(
        (end[0] - start[0]).abs() < 1e-6 * sag.abs(),
        "{} vs {}",
        end[0],
        start[0]
    );
}

/// Young's modulus (from a tip release) and the tube's mass (from a step) are recovered
/// from noise-free synthetic data to 1e-4, starting 10 % and 12 % off (the step response rings at the tube frequency, so a start far off lands in another minimum).
#[test]
fn youngs_modulus_and_piezo_mass_are_identified() {
    let release = |e: f64| {
        Scenario::from_toml(
            &format!("[rod]\npreset = \"paper_fiber\"\nyoungs_modulus_pa = {e}\n[rod.damping]\nfirst_mode_damping_ratio = 0.005\n[discretization]\ncells = 6\n[time]\nduration_s = 0.03\ndt_s = 1e-4\n[initial]\ntip_displacement_m = [1e-5, 0.0, 0.0]\n[output]\nshape_snapshots = 0"),
            "r",
        )
        .unwrap()
    };
    let step = |m: f64| {
        Scenario::from_toml(
            &format!("[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 4\n[time]\nduration_s = 0.005\ndt_s = 1e-5\n[piezo]\nmass_kg = {m}\n[voltage]\nx = {{ kind = \"step\", at_s = 0.0, after = 200.0 }}\n[output]\nshape_snapshots = 0"),
            "s",
        )
        .unwrap()
    };
    for (truth, model, kind, value, start, bounds) in [
        (
            release(1e10),
            release(9e9),
            ParameterKind::YoungsModulus,
            1e10,
            9e9,
            (1e9, 1e11),
        ),
        (
            step(1.2e-3),
            step(1.05e-3),
            ParameterKind::PiezoMass,
            1.2e-3,
            1.05e-3,
            (1e-4, 1e-2),
        ),
    ] {
        let q = if kind == ParameterKind::PiezoMass {
            Quantity::PiezoX
        } else {
            Quantity::TipX
        };
        let data = synthesize(&truth, &[q], 0.0, 1).unwrap();
        let report = identify(
            &[Experiment {
                name: "e".into(),
                scenario: model,
                data,
                identification: true,
            }],
            &[FitParameter {
                kind,
                initial: start,
                lower: bounds.0,
                upper: bounds.1,
                log: true,
            }],
            &FitSettings::default(),
        )
        .unwrap();
        let got = report.parameters[0].value;
        assert!(
            (got - value).abs() < 1e-4 * value,
            "{kind:?}: {got} vs {value}"
        );
    }
}

/// IDA-PBC replaces the tube's spring K by K~ through the controller's model K_m: with the
/// plant's K = K_m + dK the static loop K p = K_m p + K~ (p* - p) (the matched law, on the
/// tube's position p) holds the tube at p = K~ p* / (dK + K~), and with dK < -K~ the loop has
/// a negative stiffness and diverges. (The tube settles within 0.3 s; the fiber, damped at
/// zeta = 0.005, still rings about it.)
#[test]
fn the_controllers_own_tube_model_sets_the_static_error_and_the_stability() {
    let run_at = |factor: f64| {
        let s = scenario(&format!(
            r#"
[piezo]
preset = "paper"
stiffness_n_per_m = [{k}, {k}]
[time]
duration_s = 0.3
dt_s = 1e-4
[control]
law = "idapbc_matched"
k_tilde = 5.0
b_tilde_n_s_per_m = 1.0
[control.model]
preset = "paper"
[reference]
x = {{ kind = "step", at_s = 0.0, after = 5e-6 }}
[output]
record_every = 10
"#,
            k = 27571.3 * factor
        ));
        let mut rec = Recorder::default();
        let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
        (summary, rec)
    };
    let (stiff, rec) = run_at(1.01);
    assert_eq!(stiff.status, RunStatus::Completed);
    let expected = 5.0 * 5e-6 / (0.01 * 27571.3 + 5.0);
    let piezo = rec.samples.last().unwrap().piezo.unwrap()[0];
    assert!(
        (piezo / expected - 1.0).abs() < 1e-3,
        "tube at {piezo:e} m, expected {expected:e} m"
    );
    assert!(stiff.control.unwrap().diverging.is_none());
    // the same error the other way: a negative net stiffness
    let (soft, _) = run_at(0.99);
    let diverged = matches!(soft.status, RunStatus::Failed(_))
        || soft.control.as_ref().is_some_and(|c| c.diverging.is_some());
    assert!(diverged, "{:?}", soft.status);
    // without [control.model] the controller knows the plant: the tip reaches the reference
    let s = scenario(
        r#"
[piezo]
preset = "paper"
stiffness_n_per_m = [27846.0, 27846.0]
[time]
duration_s = 3.0
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 5.0
b_tilde_n_s_per_m = 1.0
[reference]
x = { kind = "step", at_s = 0.0, after = 5e-6 }
[output]
record_every = 100
"#,
    );
    let mut rec = Recorder::default();
    run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    let tip = rec.samples.last().unwrap().tip[0];
    assert!((tip / 5e-6 - 1.0).abs() < 0.01, "{tip:e}");
}

/// The matched IDA-PBC replaces the tube's spring and damper by K~ and b~: the tube tracks a
/// sine reference with G = K~ / (K~ - M w^2 + i c w), and the tip follows the tube (5 Hz is
/// far below the fiber's 85 Hz: 0.35 % more). The damping c is b~ plus K T / 2: the law
/// cancels the spring K p with the position held from the last sample, T/2 late on average,
/// which acts as a damper K T / 2 (1.38 N s/m at 10 kHz, more than b~ here). The periodic
/// metrics of summary.json give it.
#[test]
fn periodic_metrics_give_the_closed_loops_frequency_response() {
    let s = scenario(
        r#"
[piezo]
preset = "paper"
[time]
duration_s = 1.5
dt_s = 1e-4
[control]
law = "idapbc_matched"
k_tilde = 20.0
b_tilde_n_s_per_m = 0.5
velocity_estimator = "true"
[reference]
x = { kind = "sine", amplitude = 5e-6, frequency_hz = 5.0 }
[output]
record_every = 100
"#,
    );
    let summary = run(&s, &mut Recorder::default(), &RunOptions::UNCHECKED).unwrap();
    let control = summary.control.unwrap();
    let p = control.periodic[0]
        .as_ref()
        .expect("periodic metrics for a sine reference");
    assert!(control.periodic[1].is_none());
    let f = &p.frequencies[0];
    let w = 2.0 * std::f64::consts::PI * 5.0;
    let (k, b, m) = (20.0, 0.5 + 27571.3 * 1e-4 / 2.0, 1e-3);
    let (re, im) = (k - m * w * w, b * w);
    let gain = k / re.hypot(im);
    let phase = -im.atan2(re).to_degrees();
    let fiber = 1.0 / (1.0 - (5.0f64 / 84.67).powi(2));
    let ratio = 1.0 + f.amplitude_error_percent / 100.0;
    assert!(
        (ratio / (gain * fiber) - 1.0).abs() < 0.01,
        "{f:?}: expected gain {}",
        gain * fiber
    );
    assert!(
        (f.phase_error_deg - phase).abs() < 1.0,
        "{f:?}: expected phase {phase}"
    );
    assert!(p.rms_error_m > 0.0);
}

/// A sine-driven linear tube draws an ellipse against the voltage: its hysteresis is
/// 100 sin(phi) % with phi = atan2(b w, K - M w^2) the tube's phase lag (the fiber's reaction,
/// 3e-3 of the tube's mass, changes it by less than the tolerance at 300 Hz, between the
/// fiber's modes).
#[test]
fn a_sine_driven_tube_reports_the_loop_of_its_phase_lag() {
    let s = scenario(
        r#"
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 10.0, frequency_hz = 300.0 }
[time]
duration_s = 0.06
dt_s = 1e-5
[output]
record_every = 100
"#,
    );
    let summary = run(&s, &mut Recorder::default(), &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.piezo_loops.len(), 1);
    let l = &summary.piezo_loops[0];
    assert_eq!(l.axis, "x");
    let w = 2.0 * std::f64::consts::PI * 300.0;
    let (k, b, m) = (27571.3, 0.2821, 1e-3);
    let phi = (b * w).atan2(k - m * w * w);
    let gain = 0.7557 / 200.0 / (k - m * w * w).hypot(b * w);
    assert!(
        (l.hysteresis_percent / (100.0 * phi.sin()) - 1.0).abs() < 0.03,
        "{l:?}: expected {} %",
        100.0 * phi.sin()
    );
    assert!(
        (l.output_range_m / (2.0 * 10.0 * gain) - 1.0).abs() < 0.01,
        "{l:?}"
    );
}
