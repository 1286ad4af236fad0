//! The tube's hysteresis and creep: passivity with an exact energy balance, the slow-limit
//! parallelogram of one elasto-plastic element, the creep chain's sum of exponentials, the
//! compensation of both, and the scenario checks.

use crate::common;

use phrod::actuator::{Creep, Hysteresis, PiezoSystem, PiezoTube};
use phrod::integrate::{ImplicitMidpoint, MidpointSettings};
use phrod::ph::PortHamiltonian;
use phrod::run::{run, Recorder, RunOptions};
use phrod::scenario::Scenario;
use proptest::prelude::*;

/// The paper's tube with `h` and `c`.
fn tube_with(h: Hysteresis, c: Creep) -> PiezoTube {
    PiezoTube {
        hysteresis: h,
        creep: c,
        ..PiezoTube::paper()
    }
}

/// Per step: (dissipated, balance residual, stored energy after), J.
type Ledger = Vec<(f64, f64, f64)>;

/// The tube alone driven by `volts(t)` on x for `steps` steps of `dt`: the states after each
/// step and each step's dissipation and balance residual.
fn drive(
    tube: PiezoTube,
    volts: impl Fn(f64) -> f64,
    steps: usize,
    dt: f64,
) -> (Vec<Vec<f64>>, Ledger) {
    let sys = PiezoSystem::new(tube).unwrap();
    let mut solver = ImplicitMidpoint::new(MidpointSettings::default());
    let mut x = vec![0.0; sys.state_dim()];
    let mut states = Vec::with_capacity(steps);
    let mut ledger = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        let u = [volts(t + 0.5 * dt), 0.0, 0.0, 0.0];
        let r = solver.step(&sys, t, &mut x, &u, dt).unwrap();
        ledger.push((r.energy.dissipated, r.energy.residual(), r.energy.after));
        states.push(x.clone());
    }
    (states, ledger)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// For random passive elements and random drives, every step dissipates (>= 0) and its
    /// energy balance holds to round-off (the Hamiltonian is quadratic: the midpoint gradient
    /// is a discrete gradient whatever the slip law).
    #[test]
    fn random_drives_dissipate_and_balance(
        k in prop::collection::vec(1e2f64..5e4, 1..5),
        f_scale in 1e-4f64..1e-1,
        slip_time in 1e-5f64..1e-2,
        creep_k in prop::collection::vec(1e4f64..1e7, 0..3),
        amplitude in 10.0f64..300.0,
        hz in 1.0f64..200.0,
        square in any::<bool>(),
    ) {
        let n = k.len();
        let h = Hysteresis {
            threshold: (0..n).map(|i| f_scale * (i + 1) as f64 / n as f64).collect(),
            stiffness: k,
            slip_time,
        };
        let c = Creep {
            time_constant: (0..creep_k.len()).map(|j| 1e-3 * 10f64.powi(j as i32)).collect(),
            stiffness: creep_k,
        };
        let volts = move |t: f64| {
            let s = (2.0 * std::f64::consts::PI * hz * t).sin();
            amplitude * if square { s.signum() } else { s }
        };
        let (_, ledger) = drive(tube_with(h, c), volts, 400, 2e-5);
        let top = ledger.iter().map(|l| l.2).fold(0.0, f64::max);
        for (d, residual, _) in ledger {
            prop_assert!(d >= 0.0, "dissipation {d}");
            prop_assert!(residual.abs() <= 1e-11 * top, "balance {residual} of {top}");
        }
    }
}

/// One element between the tube and the frame under a slow triangular drive: its force follows
/// k times the stop operator of width r = f / k of the tube position (the parallelogram of a
/// play operator), within the viscoplastic overshoot k tau_s |v|; the loop's area, the energy
/// the slider dissipates per cycle, is 4 f (A - r) for a position amplitude A.
#[test]
fn one_element_draws_the_parallelogram_in_the_slow_limit() {
    let k = 1.0e4;
    let f = 0.05;
    let slip_time = 1e-4;
    let h = Hysteresis {
        stiffness: vec![k],
        threshold: vec![f],
        slip_time,
    };
    let tube = tube_with(h.clone(), Creep::default());
    let hz = 2.0;
    let volts = |t: f64| {
        // triangle from 0 V, 200 V peak
        let phase = (t * hz + 0.25).fract();
        200.0 * (1.0 - 4.0 * (phase - 0.5).abs())
    };
    let dt = 1e-4;
    let steps = (2.0 / hz / dt) as usize;
    let (states, _) = drive(tube.clone(), volts, steps, dt);
    let at = 4; // the element's elongation
    let mut stop = [0.0];
    let mut p_old = 0.0;
    let (mut worst, mut v_max): (f64, f64) = (0.0, 0.0);
    let mut area = 0.0;
    let (mut p_min, mut p_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let second = steps / 2;
    for (i, x) in states.iter().enumerate() {
        let p = tube.position(x).0;
        let v = x[1] / tube.mass;
        h.stop_force(p_old, p, &mut stop);
        let sigma = k * x[at];
        worst = worst.max((sigma - k * stop[0]).abs());
        v_max = v_max.max(v.abs());
        if i >= second {
            area += 0.5 * (sigma + k * states[i - 1][at]) * (p - p_old);
            p_min = p_min.min(p);
            p_max = p_max.max(p);
        }
        p_old = p;
    }
    // the viscoplastic overshoot k tau_s |v| (under 1 % of f here, with the mass' ringing after
    // the triangle's corners in the peak velocity: the slow limit)
    let overshoot = k * slip_time * v_max;
    assert!(overshoot < 0.01 * f);
    assert!(
        worst <= overshoot + 1e-3 * f,
        "force off the stop operator by {worst} N (overshoot {overshoot} N)"
    );
    let amplitude = 0.5 * (p_max - p_min);
    let r = f / k;
    let expected = 4.0 * f * (amplitude - r);
    assert!(
        (area - expected).abs() <= 0.02 * expected,
        "loop area {area} J, parallelogram {expected} J"
    );
}

/// The creep chain under a held force: after the tube's own 840 Hz transient, the position is
/// F (1/K + sum_j (1 - exp(-t / tau_j)) / k_j) (the force held on the chain is exactly F at
/// rest: the mass carries none).
#[test]
fn creep_step_is_the_sum_of_exponentials() {
    let k = PiezoTube::paper().axis1.stiffness;
    let creep = Creep::per_decade(3, 0.06 / k, 0.01);
    let tube = tube_with(Hysteresis::default(), creep.clone());
    let dt = 1e-4;
    let steps = 20_000;
    let (states, _) = drive(tube.clone(), |_| 100.0, steps, dt);
    let force = tube.axis1.force_factor * 100.0;
    let mut worst: f64 = 0.0;
    for (i, x) in states.iter().enumerate().skip(1000) {
        let t = (i + 1) as f64 * dt;
        let expected = force / k + creep.step_creep(force, t);
        worst = worst.max((tube.position(x).0 - expected).abs() / (force / k));
    }
    // from 0.1 s, where the mass' 840 Hz transient (decay time 7 ms) is gone; the midpoint
    // rule's error on the fastest element (tau = 0.01 s, 100 steps) is far below 1e-4
    assert!(worst < 1e-4, "relative error {worst}");
    // and it crept: by 2 s, 0.02 (2 + 1 - exp(-2)) = 5.7 % of the instantaneous step
    let last = tube.position(states.last().unwrap()).0;
    assert!(
        (last / (force / k) - 1.057).abs() < 1e-3,
        "{}",
        last / (force / k)
    );
}

/// The Fig. 9 protocol at 1 Hz on a coarse fiber: the literature-typical hysteresis opens the
/// loop to about 15 %, the compensation (with the exact model) closes it below 2.5 %.
#[test]
fn compensation_closes_the_loop() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/paper/fig09_sine_1Hz.toml"),
    )
    .unwrap();
    let loop_percent = |set: &[(&str, &str)], compensated: bool| {
        let mut text = text.clone();
        if compensated {
            text.push_str("\n[compensation]\n");
        }
        let s = common::with_overrides(&text, set).unwrap();
        let summary = run(&s, &mut Recorder::default(), &RunOptions::UNCHECKED).unwrap();
        summary.piezo_loops[0].hysteresis_percent
    };
    let coarse = [("discretization.cells", "4"), ("time.dt_s", "2e-4")];
    let open = loop_percent(&coarse, false);
    let closed = loop_percent(&coarse, true);
    assert!((12.0..20.0).contains(&open), "open loop {open} %");
    assert!(closed < 2.5, "compensated {closed} %");
}

#[test]
fn scenario_checks_name_the_passivity_condition() {
    let base = r#"
[rod]
preset = "paper_fiber"
[piezo]
preset = "paper"
[piezo.hysteresis]
stiffness_n_per_m = [1000.0, 2000.0]
threshold_n = [0.01, 0.02]
slip_time_s = 1e-3
"#;
    assert!(Scenario::from_toml(base, "t").is_ok());
    let bad = |key: &str, value: &str| {
        Scenario::from_toml(&common::edit(base, &[(key, value)]), "t")
            .unwrap_err()
            .to_string()
    };
    let e = bad("piezo.hysteresis.stiffness_n_per_m", "[1000.0, -2000.0]");
    assert!(
        e.contains("piezo.hysteresis.stiffness_n_per_m[1]") && e.contains("passivity"),
        "{e}"
    );
    let e = bad("piezo.hysteresis.threshold_n", "[0.01]");
    assert!(e.contains("piezo.hysteresis.threshold_n"), "{e}");
    let e = bad("piezo.hysteresis.slip_time_s", "0.0");
    assert!(e.contains("slip_time_s") && e.contains("passivity"), "{e}");
    let creep = "[piezo.creep]\nstiffness_n_per_m = [1e6]\ntime_constant_s = [-1.0]\n";
    let e = Scenario::from_toml(&format!("{base}{creep}"), "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("piezo.creep.time_constant_s[0]"), "{e}");
    // a reduced model cannot carry the nonlinear tube
    let reduced = format!("{base}[model]\nkind = \"reduced\"\n");
    let e = match Scenario::from_toml(&reduced, "t") {
        Err(e) => e.to_string(),
        Ok(s) => phrod::simulation::Simulation::new(&s)
            .map(|_| ())
            .unwrap_err()
            .to_string(),
    };
    assert!(e.contains("linear tube"), "{e}");
    // [compensation] needs something to compensate, and a known name
    let e = Scenario::from_toml(
        "[rod]\npreset = \"paper_fiber\"\n[piezo]\npreset = \"paper\"\n[compensation]\n",
        "t",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("compensates nothing"), "{e}");
    let e = Scenario::from_toml(
        &format!("{base}[compensation]\nhysteresis = \"model\"\n"),
        "t",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("compensation.hysteresis"), "{e}");
    // the controller's model of the tube is linear
    let moved = common::edit(
        &common::without(base, &["piezo.hysteresis"]),
        &[(
            "control.model.hysteresis",
            "{ stiffness_n_per_m = [1000.0, 2000.0], threshold_n = [0.01, 0.02], slip_time_s = 1e-3 }",
        )],
    );
    let e = Scenario::from_toml(&moved, "t").unwrap_err().to_string();
    assert!(!e.is_empty());
}

/// A tube with hysteresis and creep settles under a held voltage (the slip elements held
/// unstressed, the creep chain fully crept) and stays there.
#[test]
fn settling_under_a_voltage_holds_the_sliders() {
    let text = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 4
[time]
duration_s = 0.01
dt_s = 1e-4
[initial]
settle_voltage_v = [100.0, 0.0]
[piezo]
preset = "paper"
[piezo.hysteresis]
stiffness_n_per_m = [5000.0, 5000.0]
threshold_n = [0.01, 0.02]
slip_time_s = 1e-3
[piezo.creep]
stiffness_n_per_m = [1e6]
time_constant_s = [1.0]
[voltage]
x = { kind = "constant", value = 100.0 }
"#;
    let s = Scenario::from_toml(text, "t").unwrap();
    let mut sim = phrod::simulation::Simulation::new(&s).unwrap();
    let p0 = sim.piezo().unwrap()[0];
    let tube = PiezoTube::paper();
    let force = tube.axis1.force_factor * 100.0;
    let expected = force / tube.axis1.stiffness + force / 1e6;
    assert!((p0 - expected).abs() < 1e-12 * expected, "{p0} {expected}");
    sim.run_until(0.01).unwrap();
    let p1 = sim.piezo().unwrap()[0];
    assert!((p1 - p0).abs() < 1e-9 * p0, "{p0} -> {p1}");
}
