//! The stepping `Simulation`: inputs set by name drive the same system as the index-based
//! path, checkpoints restart bit for bit, phrod::run::run is a loop over it, and the preload of a
//! tip force on the piezo-driven fiber is the static equilibrium.

use phrod::actuator::PiezoTube;
use phrod::integrate::ImplicitMidpoint;
use phrod::ph::PortHamiltonian;
use phrod::rod::{RodBuilder, StaticLoads};
use phrod::run::{run, Recorder, RunOptions};
use phrod::scenario::{Preload, Scenario};
use phrod::simulation::{Simulation, SimulationBuilder, SimulationError};

fn scanner(dt: f64) -> SimulationBuilder {
    let rod = RodBuilder::paper_fiber()
        .first_mode_damping_ratio(0.005)
        .build()
        .unwrap();
    SimulationBuilder::new(rod)
        .cells(12)
        .dt(dt)
        .piezo(PiezoTube::paper())
}

fn volts(t: f64) -> [f64; 2] {
    let w = 2.0 * std::f64::consts::PI * 300.0;
    [40.0 * (w * t).sin(), 25.0 * (w * t).cos()]
}

/// `set_voltage` by name and a tip force by name give, bit for bit, the states of the same
/// plant integrated by hand with the voltages written at input indices 0 and 1.
#[test]
fn inputs_by_name_equal_the_index_based_path() {
    let dt = 2e-5;
    let mut sim = scanner(dt).build().unwrap();
    let plant = sim.plant().clone();
    let mut x = sim.state().to_vec();
    let mut solver = ImplicitMidpoint::new(*sim.scenario().solver());
    let mut u = plant.zero_input();
    for i in 0..300 {
        let t = i as f64 * dt;
        let v = volts(t);
        sim.set_voltage(v).unwrap();
        sim.step().unwrap();
        u[0] = v[0];
        u[1] = v[1];
        solver.step(&plant, t, &mut x, &u, dt).unwrap();
        assert_eq!(sim.state(), &x[..], "step {i}");
    }
    assert_eq!(sim.steps(), 300);
    assert_eq!(sim.time(), 300.0 * dt);
    // the name-based setter is the same as the typed one
    let mut a = scanner(dt).build().unwrap();
    let mut b = scanner(dt).build().unwrap();
    for i in 0..50 {
        let v = volts(i as f64 * dt);
        a.set_voltage(v).unwrap();
        b.set_input("voltage", &v).unwrap();
        a.set_tip_force([1e-6, 0.0, 0.0]).unwrap();
        b.set_input("tip_force", &[1e-6, 0.0, 0.0]).unwrap();
        a.step().unwrap();
        b.step().unwrap();
    }
    assert_eq!(a.state(), b.state());
}

/// A checkpoint taken mid-run, restored into a fresh simulation of the same scenario,
/// continues bit for bit: state, time and ledger (the solver's factorization and predictor,
/// the controller's estimator and noise generator travel with it).
#[test]
fn checkpoint_restart_is_bitwise() {
    let text = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 10
[time]
duration_s = 0.01
dt_s = 1e-5
[piezo]
preset = "paper"
[control]
law = "idapbc"
k_tilde = 2.0
rate_hz = 10000
noise_tip_m = 1e-8
[reference]
x = { kind = "step", at_s = 0.0, after = 5e-6 }
"#;
    let scenario = Scenario::from_toml(text, "t").unwrap();
    let mut a = Simulation::new(&scenario).unwrap();
    a.run_until(0.004).unwrap();
    let cp = a.checkpoint();
    a.run_until(0.008).unwrap();
    let mut b = Simulation::new(&scenario).unwrap();
    b.restore(&cp).unwrap();
    assert_eq!(b.time(), 0.004);
    b.run_until(0.008).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(a.time(), b.time());
    assert_eq!(a.ledger(), b.ledger());
    assert_eq!(a.sample(), b.sample());
    // and restoring into the same simulation rewinds it
    a.restore(&cp).unwrap();
    a.run_until(0.008).unwrap();
    assert_eq!(a.state(), b.state());
}

/// phrod::run::run is a loop over Simulation: the samples of a scenario with signals equal those
/// of stepping the simulation by hand.
#[test]
fn run_equals_stepping_the_simulation() {
    let text = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 8
[time]
duration_s = 0.002
dt_s = 1e-5
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 30.0, frequency_hz = 500.0 }
"#;
    let scenario = Scenario::from_toml(text, "t").unwrap();
    let mut keep = Recorder::default();
    let summary = run(&scenario, &mut keep, &RunOptions::UNCHECKED).unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut samples = vec![sim.sample()];
    while sim.steps() < summary.steps {
        sim.step().unwrap();
        samples.push(sim.sample());
    }
    assert_eq!(keep.samples, samples);
}

/// A tip force preload on the piezo-driven fiber is the static equilibrium: the tube's spring
/// carries the whole force (piezo x = F / K exactly in equilibrium), and the tip moves by the
/// cantilever's and the tube's compliance together, F (L^3 / 3EI + 1/K), to the second-order
/// discretization error at 20 cells (below 0.5 %: the fixed-clamp statics tests bound it).
#[test]
fn tip_force_preload_on_the_tube_is_the_static_equilibrium() {
    let f = 1e-7;
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let tube = PiezoTube::paper();
    let mut sim = SimulationBuilder::new(rod.clone())
        .cells(20)
        .piezo(tube.clone())
        .initial(Preload::Loads(StaticLoads {
            tip_force: [f, 0.0, 0.0],
            ..Default::default()
        }))
        .build()
        .unwrap();
    let k = tube.axis1.stiffness;
    let piezo = sim.piezo().unwrap();
    assert!(
        (piezo[0] - f / k).abs() < 1e-6 * f / k,
        "{} vs {}",
        piezo[0],
        f / k
    );
    let ei = rod.youngs_modulus * rod.second_moments[1];
    let expected = f * (rod.length.powi(3) / (3.0 * ei) + 1.0 / k);
    let tip = sim.tip_displacement()[0];
    assert!(
        (tip - expected).abs() < 5e-3 * expected,
        "{tip} vs {expected}"
    );
    // held by the same force, the fiber stays put (an equilibrium of the dynamics)
    sim.set_tip_force([f, 0.0, 0.0]).unwrap();
    sim.run_until(1e-3).unwrap();
    assert!((sim.tip_displacement()[0] - tip).abs() < 1e-6 * tip);
}

#[test]
fn bad_inputs_and_states_are_errors_that_name_them() {
    let mut sim = scanner(1e-5).build().unwrap();
    let e = sim.set_input("volts", &[1.0, 2.0]).unwrap_err().to_string();
    assert!(e.contains("volts") && e.contains("voltage"), "{e}");
    let e = sim.set_input("voltage", &[1.0]).unwrap_err().to_string();
    assert!(e.contains("2 values"), "{e}");
    let e = sim.set_voltage([f64::NAN, 0.0]).unwrap_err().to_string();
    assert!(e.contains("voltage") && e.contains("finite"), "{e}");
    let e = sim.set_state(&[0.0; 3]).unwrap_err();
    assert!(
        matches!(e, SimulationError::StateSize { got: 3, .. }),
        "{e}"
    );
    let mut x = sim.state().to_vec();
    x[5] = f64::INFINITY;
    let e = sim.set_state(&x).unwrap_err().to_string();
    assert!(e.contains("entry 5"), "{e}");
    let rod = RodBuilder::paper_fiber().build().unwrap();
    let mut fixed = SimulationBuilder::new(rod).build().unwrap();
    let e = fixed.set_voltage([1.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains("piezo"), "{e}");
    // a scenario's keys changed into invalid ones are refused by name, not a panic (its
    // fields are read-only: a change goes through its keys)
    let zero = phrod::scenario::overrides::Override::new("discretization.cells", 0);
    let e = sim
        .scenario()
        .with(std::slice::from_ref(&zero), "test")
        .unwrap_err()
        .to_string();
    assert!(e.contains("built in code"), "{e}");
    let file =
        phrod::scenario::Scenario::from_toml("[rod]\npreset = \"paper_fiber\"\n", "f").unwrap();
    let e = file.with(&[zero], "test").unwrap_err().to_string();
    assert!(e.contains("cells"), "{e}");
    // a time out of reach is an error (the value in scientific notation), not an endless run
    for t_end in [f64::NAN, 1e308, 1e3] {
        let e = sim.run_until(t_end).unwrap_err().to_string();
        assert!(e.contains("t_end") && e.len() < 200, "{e}");
    }
    assert!(sim
        .run_until(1e308)
        .unwrap_err()
        .to_string()
        .contains("1e308"));
    assert_eq!(sim.run_until(-1.0).unwrap(), 0);
}

/// set_state starts the ledger anew: the energy of the state set, and a balance of zero.
#[test]
fn set_state_restarts_the_ledger() {
    let mut sim = scanner(1e-5).build().unwrap();
    sim.set_voltage([50.0, 0.0]).unwrap();
    sim.run_until(1e-3).unwrap();
    let x = sim.state().to_vec();
    let mut other = scanner(1e-5).build().unwrap();
    other.set_state(&x).unwrap();
    assert_eq!(other.ledger().stored, other.plant().energy(&x));
    assert_eq!(other.ledger().balance_error(), 0.0);
    assert_eq!(other.tip_position(), sim.tip_position());
}

/// A step's voltages from the command to the tube: the schedule's signal at the step's
/// midpoint, through the amplifier's gain and saturation, to the tube; a program's voltage
/// replaces the command, and goes through the same amplifier.
#[test]
fn a_steps_voltages_are_named_from_the_command_to_the_tube() {
    let text = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 6
[piezo]
preset = "paper"
amplifier_gain = 20.0
saturation_v = 100.0
[time]
duration_s = 1e-3
dt_s = 1e-4
[voltage]
x = { kind = "sine", amplitude = 8.0, frequency_hz = 300.0 }
y = { kind = "constant", value = 2.0 }
"#;
    let s = Scenario::from_toml(text, "t").unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let dt = 1e-4;
    let mut clipped = 0;
    for k in 0..5 {
        sim.step().unwrap();
        let mid = (k as f64 + 0.5) * dt;
        let v = sim.voltages();
        let command = 8.0 * (2.0 * std::f64::consts::PI * 300.0 * mid).sin();
        assert!((v.commanded[0] - command).abs() < 1e-12, "{v:?}");
        assert_eq!(v.commanded[1], 2.0);
        // gain 20, clipped at 100 V
        assert_eq!(v.applied[0], (20.0 * v.commanded[0]).clamp(-100.0, 100.0));
        assert_eq!(v.applied[1], 40.0);
        assert_eq!(v.at_tube, v.applied);
        assert_eq!(sim.applied_voltage(), v.applied);
        assert_eq!(sim.commanded_voltage(), v.commanded);
        assert_eq!(sim.tube_voltage(), v.at_tube);
        clipped += usize::from(v.applied[0] == 100.0);
    }
    // (the sine's 160 V after the gain reaches the saturation within the five steps)
    assert!(clipped > 0);
    sim.set_voltage([1.0, -10.0]).unwrap();
    sim.step().unwrap();
    let v = sim.voltages();
    assert_eq!(v.commanded, [1.0, -10.0]);
    assert_eq!(v.applied, [20.0, -100.0]);
}
