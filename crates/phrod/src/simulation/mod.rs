//! A stepping simulation: one object that owns the system (fixed-clamp rod or piezo-driven
//! fiber), its state, the implicit-midpoint solver, the time, the energy ledger and the input
//! schedule of a [`Scenario`]. A program steps it, sets inputs by name, reads the tip, the
//! tube and the energy, and checkpoints or restarts it. [`crate::run::run`] is a loop over
//! it.
//!
//! ```
//! use phrod::actuator::PiezoTube;
//! use phrod::rod::RodBuilder;
//! use phrod::simulation::SimulationBuilder;
//! let rod = RodBuilder::paper_fiber().build().unwrap();
//! let mut sim = SimulationBuilder::new(rod).piezo(PiezoTube::paper()).dt(1e-4).build().unwrap();
//! let mut amplitude = 0.0_f64;
//! while sim.time() < 0.01 {
//!     let v = 50.0 * (2.0 * std::f64::consts::PI * 100.0 * sim.time()).sin();
//!     sim.set_voltage([v, 0.0]);
//!     sim.step().unwrap();
//!     amplitude = amplitude.max(sim.tip_displacement()[0].abs());
//! }
//! assert!(amplitude > 0.0);
//! ```
//!
//! Inputs: the scenario's schedule (its `[voltage]` signals or its `[control]` law, its
//! `[loads]` and `[[disturbance]]`s) drives every step unless the program sets an input by
//! name ([`Simulation::set_voltage`], [`Simulation::set_tip_force`],
//! [`Simulation::set_piezo_force`]); a value set is held over every following step until it is
//! set again or [`Simulation::use_schedule`] is called. A voltage set by the program replaces
//! the scenario's signal or controller; a tip or tube force set by the program is added to the
//! scenario's loads and disturbances.

use crate::control::{closed_loop_energy, ClosedLoop, ClosedLoopRecord, ControllerKind, Law};
use crate::integrate::{Integrator, StepError};
use crate::ph::{EnergyLedger, PortHamiltonian};
use crate::rod::reconstruct::tip_position;
use crate::rod::{BasePose, Shape, StaticLoads};
use crate::scenario::{Plant, Scenario, ScenarioError};

mod builder;
mod sample;
mod voltages;

pub use builder::SimulationBuilder;
pub use sample::Sample;
use std::time::Instant;
pub use voltages::StepVoltages;

/// Why a simulation cannot be built or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// The initial state could not be computed.
    #[error("preload failed: {0}")]
    Preload(String),
    /// The controller cannot run with this time step.
    #[error(transparent)]
    Control(#[from] crate::control::ControlError),
    /// The closed loop diverged, and a step then failed.
    #[error("{diagnosis}; the step then failed: {cause}")]
    Unstable {
        /// What grew, how fast, at what frequency, to what peak.
        diagnosis: String,
        /// The failure it led to.
        cause: Box<SimulationError>,
    },
    /// The step could not be solved (the state is unchanged).
    #[error(transparent)]
    Step(#[from] StepError),
    /// A step gave a non-finite number.
    #[error("the {quantity} became non-finite in the step ending at t = {time} s; the state is kept at the start of that step")]
    NotFinite {
        /// End of the step, s.
        time: f64,
        /// Which quantity.
        quantity: &'static str,
    },
    /// An input set by name has a bad value or does not exist on this system.
    #[error("input `{name}` {reason}, got {value}")]
    Input {
        /// The input's name.
        name: String,
        /// The value given.
        value: String,
        /// What is expected.
        reason: &'static str,
    },
    /// A state or checkpoint that does not fit this system.
    #[error("state has {got} entries, this system has {expected}")]
    StateSize {
        /// The system's state dimension.
        expected: usize,
        /// The given length.
        got: usize,
    },
    /// A state with a non-finite entry.
    #[error("state entry {index} is {value}, expected a finite number")]
    StateNotFinite {
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The builder's values do not make a valid scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioErrorText),
}

/// A scenario error carried as text (so that [`SimulationError`] stays `Clone`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ScenarioErrorText(pub String);

impl From<ScenarioError> for SimulationError {
    fn from(e: ScenarioError) -> Self {
        SimulationError::Scenario(ScenarioErrorText(e.to_string()))
    }
}

/// Inputs set by the program by name; `None` leaves the input to the scenario's schedule.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InputOverrides {
    /// Commanded voltage (x, y), V, before the amplifier's gain and saturation; replaces the
    /// scenario's signals or controller.
    pub voltage: Option<[f64; 2]>,
    /// Force at the tip (global frame, dead load), N; added to the scenario's loads.
    pub tip_force: Option<[f64; 3]>,
    /// Force on the tube (x, y), N; added to the scenario's disturbances.
    pub piezo_force: Option<[f64; 2]>,
}

/// What the last step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Final Newton residual, energy norm, sqrt(J).
    pub residual: f64,
    /// Whether the Jacobian was recomputed.
    pub refreshed_jacobian: bool,
    /// The step's discrete energy-balance residual $H^+ - H + D - S$, J.
    pub balance_residual_j: f64,
}

/// The complete dynamic state of a [`Simulation`]: restoring it continues the run bit for bit
/// (state, time, ledger, solver cache, controller, inputs).
#[derive(Debug, Clone)]
pub struct Checkpoint {
    steps: u64,
    time: f64,
    x: Vec<f64>,
    ledger: EnergyLedger,
    solver: Integrator,
    control: Option<ClosedLoop>,
    overrides: InputOverrides,
    /// The last step's voltages, from the command to the tube.
    voltages: StepVoltages,
    /// The hysteresis and creep feedforward's memory, if `[compensation]` is given.
    compensator: Option<crate::actuator::Compensator>,
    tip_velocity_local: [f64; 2],
    last: StepStats,
}

impl Checkpoint {
    /// Steps taken when the checkpoint was made.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Time of the checkpoint, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The state vector.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
}

/// The stepping simulation of a [`Scenario`].
#[derive(Debug, Clone)]
pub struct Simulation {
    scenario: Scenario,
    plant: Plant,
    rest_tip: [f64; 3],
    preload_tip_force: [f64; 3],
    preload_wall_seconds: f64,
    now: Checkpoint,
    u: Vec<f64>,
    rod_u: Vec<f64>,
    /// The state at the start of the step being taken.
    before: Vec<f64>,
    /// The reduced model's midpoint step, solved once for dt.
    linear_step: Option<crate::reduced::LinearStep>,
    /// Whether the step's input has rod loads (tip force or moment, distributed).
    rod_loaded: bool,
}

impl Simulation {
    /// The simulation of `scenario` at t = 0, in its initial state (the preload is solved here).
    pub fn new(scenario: &Scenario) -> Result<Self, SimulationError> {
        scenario.check()?;
        let plant = scenario.plant();
        let grid = plant.rod();
        let rest = tip_position(grid, &grid.rest_state(), &BasePose::default());
        let start = Instant::now();
        // the feedforward, settled at the settling voltage if there is one (the tube then
        // settles under the voltage the feedforward applies)
        let mut compensator = scenario.drive.as_ref().and_then(|d| d.compensation.clone());
        let settle = scenario.drive.as_ref().and_then(|d| d.settle_voltage);
        let settle_at_tube = match (compensator.as_mut(), settle) {
            (Some(c), Some(v)) => Some(c.settle(v)),
            _ => settle,
        };
        let (x, preload) = plant
            .initial_state(&scenario.initial, &scenario.statics, settle_at_tube)
            .map_err(|e| SimulationError::Preload(e.to_string()))?;
        let preload_wall_seconds = start.elapsed().as_secs_f64();
        let ports: Vec<String> = plant.ports().into_iter().map(|p| p.name).collect();
        let ledger = EnergyLedger::new(ports, plant.energy(&x));
        let applied = scenario
            .drive
            .as_ref()
            .and_then(|d| d.settle_voltage)
            .unwrap_or([0.0; 2]);
        let control = match (&scenario.control, plant.tube()) {
            (Some(settings), Some(tube)) => {
                let mut l = ClosedLoop::new(settings.clone(), tube, scenario.dt)?;
                let tip = plant.tip(&x);
                let p = plant.piezo_motion(&x).unwrap_or([0.0; 4]);
                l.reset([p[0], p[1]], [tip[0], tip[1]]);
                l.record = ClosedLoopRecord {
                    reference: settings.reference.at(0.0),
                    commanded: [0.0; 2],
                };
                Some(l)
            }
            _ => None,
        };
        let u = plant.zero_input();
        let rod_u = grid.zero_input();
        let linear_step = match &plant {
            Plant::Reduced(r) => Some(
                crate::reduced::LinearStep::new(r, scenario.dt)
                    .map_err(|e| SimulationError::Preload(e.to_string()))?,
            ),
            _ => None,
        };
        Ok(Self {
            linear_step,
            rod_loaded: false,
            now: Checkpoint {
                steps: 0,
                time: 0.0,
                x,
                ledger,
                solver: Integrator::new(scenario.solver),
                control,
                overrides: InputOverrides::default(),
                voltages: StepVoltages {
                    // (nothing is commanded before the first step; the settle voltages are
                    // applied ones, and a gain of 0 has no command that gives them)
                    commanded: [0.0; 2],
                    applied,
                    at_tube: settle_at_tube.unwrap_or([0.0; 2]),
                },
                compensator,
                tip_velocity_local: [0.0; 2],
                last: StepStats::default(),
            },
            scenario: scenario.clone(),
            plant,
            rest_tip: [rest.x, rest.y, rest.z],
            preload_tip_force: preload.tip_force,
            preload_wall_seconds,
            u,
            rod_u,
            before: Vec::new(),
        })
    }

    /// The scenario simulated.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The simulated system.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// Time, s (steps taken times the step).
    pub fn time(&self) -> f64 {
        self.now.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.now.steps
    }
    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.scenario.dt
    }
    /// The state vector (piezo states first on the scanner, then the rod's node by node).
    pub fn state(&self) -> &[f64] {
        &self.now.x
    }
    /// The energy ledger since t = 0 (or since the last [`Simulation::set_state`]).
    pub fn ledger(&self) -> &EnergyLedger {
        &self.now.ledger
    }
    /// What the last step did.
    pub fn last_step(&self) -> StepStats {
        self.now.last
    }
    /// The solver's cost counters.
    pub fn solver_stats(&self) -> crate::integrate::SolverStats {
        match &self.linear_step {
            // one solved product per step, one factorization for the run
            Some(_) => crate::integrate::SolverStats {
                steps: self.now.steps,
                newton_iterations: self.now.steps,
                factorizations: 1,
                ..Default::default()
            },
            None => self.now.solver.stats(),
        }
    }
    /// Wall time spent in the preload (statics or settling), s.
    pub fn preload_wall_seconds(&self) -> f64 {
        self.preload_wall_seconds
    }
    /// Global tip force that holds the initial state (zero unless preloaded), N.
    pub fn preload_tip_force(&self) -> [f64; 3] {
        self.preload_tip_force
    }
    /// Tip position of the undeformed rod on the tube at rest, m.
    pub fn rest_tip_position(&self) -> [f64; 3] {
        self.rest_tip
    }
    /// Applied voltages over the last step (after amplifier and saturation; before the
    /// `[compensation]` feedforward, if any), V.
    pub fn applied_voltage(&self) -> [f64; 2] {
        self.now.voltages.applied
    }
    /// Commanded voltages over the last step (before the amplifier; zero before the first
    /// step), V.
    pub fn commanded_voltage(&self) -> [f64; 2] {
        self.now.voltages.commanded
    }
    /// The last step's voltages, from the command to the tube.
    pub fn voltages(&self) -> StepVoltages {
        self.now.voltages
    }
    /// The voltages at the tube over the last step (after the feedforward, clipped again), V.
    pub fn tube_voltage(&self) -> [f64; 2] {
        self.now.voltages.at_tube
    }
    /// The inputs the program has set.
    pub fn overrides(&self) -> InputOverrides {
        self.now.overrides
    }
    /// The controller's record of its last sample (reference and command), in a controlled
    /// scenario.
    pub fn control_record(&self) -> Option<ClosedLoopRecord> {
        self.now.control.as_ref().map(|l| l.record)
    }

    /// Tip position, global frame, m.
    pub fn tip_position(&self) -> [f64; 3] {
        self.plant.tip(&self.now.x)
    }
    /// Tip displacement from the rest position, global frame, m.
    pub fn tip_displacement(&self) -> [f64; 3] {
        let p = self.tip_position();
        [0, 1, 2].map(|c| p[c] - self.rest_tip[c])
    }
    /// Tip velocity, global frame, m/s: the tip port's output $y = g^T \nabla H$ at the current
    /// state, turned from the tip frame to the global one.
    pub fn tip_velocity(&self) -> [f64; 3] {
        let x = &self.now.x;
        let mut xdot = vec![0.0; x.len()];
        let mut y = vec![0.0; self.plant.input_dim()];
        self.plant.flow(x, &self.u, &mut xdot, &mut y);
        let at = self.plant.rod_ports_offset();
        let local = nalgebra::Vector3::new(y[at], y[at + 1], y[at + 2]);
        let v = self.shape().tip_frame() * local;
        [v.x, v.y, v.z]
    }
    /// Piezo (tube tip) position and velocity (x, y, vx, vy), m and m/s, on the scanner.
    pub fn piezo(&self) -> Option<[f64; 4]> {
        self.plant.piezo_motion(&self.now.x)
    }
    /// The centerline and frames at the current state.
    pub fn shape(&self) -> Shape {
        self.plant.shape(&self.now.x)
    }

    /// Set the commanded voltage (x, y), V, for the following steps (replaces the schedule).
    pub fn set_voltage(&mut self, volts: [f64; 2]) -> Result<(), SimulationError> {
        if self.scenario.drive.is_none() {
            return Err(input_err(
                "voltage",
                &volts,
                "needs a piezo tube (this rod has a fixed clamp)",
            ));
        }
        finite_input("voltage", &volts)?;
        self.now.overrides.voltage = Some(volts);
        Ok(())
    }
    /// Set a tip force (global frame, dead load), N, added to the scenario's loads.
    pub fn set_tip_force(&mut self, force: [f64; 3]) -> Result<(), SimulationError> {
        finite_input("tip_force", &force)?;
        self.now.overrides.tip_force = Some(force);
        Ok(())
    }
    /// Set a force on the tube (x, y), N, added to the scenario's disturbances.
    pub fn set_piezo_force(&mut self, force: [f64; 2]) -> Result<(), SimulationError> {
        if self.scenario.drive.is_none() {
            return Err(input_err(
                "piezo_force",
                &force,
                "needs a piezo tube (this rod has a fixed clamp)",
            ));
        }
        finite_input("piezo_force", &force)?;
        self.now.overrides.piezo_force = Some(force);
        Ok(())
    }
    /// Set an input by name: `voltage` (2 values, V), `tip_force` (3 values, N) or
    /// `piezo_force` (2 values, N).
    pub fn set_input(&mut self, name: &str, values: &[f64]) -> Result<(), SimulationError> {
        let sized = |n: usize| -> Result<(), SimulationError> {
            if values.len() == n {
                Ok(())
            } else {
                Err(input_err(
                    name,
                    values,
                    match n {
                        2 => "needs 2 values (x, y)",
                        _ => "needs 3 values (x, y, z)",
                    },
                ))
            }
        };
        match name {
            "voltage" => {
                sized(2)?;
                self.set_voltage([values[0], values[1]])
            }
            "tip_force" => {
                sized(3)?;
                self.set_tip_force([values[0], values[1], values[2]])
            }
            "piezo_force" => {
                sized(2)?;
                self.set_piezo_force([values[0], values[1]])
            }
            _ => Err(input_err(
                name,
                values,
                "is not an input: expected voltage, tip_force or piezo_force",
            )),
        }
    }
    /// Hand every input back to the scenario's schedule.
    pub fn use_schedule(&mut self) {
        self.now.overrides = InputOverrides::default();
    }

    /// A checkpoint of everything that changes in a run.
    pub fn checkpoint(&self) -> Checkpoint {
        self.now.clone()
    }
    /// Continue from a checkpoint of this simulation (or of one built from the same scenario).
    pub fn restore(&mut self, checkpoint: &Checkpoint) -> Result<(), SimulationError> {
        self.check_state(&checkpoint.x)?;
        self.now = checkpoint.clone();
        Ok(())
    }
    /// Replace the state vector; time and inputs are kept, the energy ledger starts anew from
    /// this state and the solver forgets what it learned of the old one.
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), SimulationError> {
        self.check_state(x)?;
        self.now.x.copy_from_slice(x);
        self.now.solver.invalidate();
        self.now.ledger = EnergyLedger::new(self.now.ledger.ports.clone(), self.plant.energy(x));
        Ok(())
    }
    fn check_state(&self, x: &[f64]) -> Result<(), SimulationError> {
        let expected = self.plant.state_dim();
        if x.len() != expected {
            return Err(SimulationError::StateSize {
                expected,
                got: x.len(),
            });
        }
        match x.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(SimulationError::StateNotFinite {
                index,
                value: x[index],
            }),
            None => Ok(()),
        }
    }

    /// Take one step of `dt` with the inputs held at their values for this step. On an error
    /// the state and time are those at the start of the step.
    pub fn step(&mut self) -> Result<StepStats, SimulationError> {
        let dt = self.scenario.dt;
        let t = self.now.time;
        // the feedforward's memory advances with the step, and only if the step succeeds
        let compensator_before = self.now.compensator.clone();
        self.assemble_input(t, dt);
        let mut x = std::mem::take(&mut self.now.x);
        self.before.clear();
        self.before.extend_from_slice(&x);
        // (energy flows, tip port output at the midpoint, iterations, residual, refreshed)
        let result = match (&self.plant, self.linear_step.as_mut()) {
            (Plant::Reduced(r), Some(step)) => {
                let loaded = self.rod_loaded;
                let (energy, tip) = step.step(r, &mut x, &self.u, loaded);
                Ok((energy, tip, 1, 0.0, false))
            }
            _ => {
                let offset = self.plant.rod_ports_offset();
                // an open-loop drive varies within the step: gauss4 takes it at its stage
                // times (unless the caller has set the voltages: held over the step)
                let varying = self
                    .scenario
                    .drive_within_step()
                    .filter(|_| self.now.overrides.voltage.is_none());
                let (u, held) = (&self.u, self.now.voltages.applied);
                let stage_u = |c: f64| {
                    let mut v = u.clone();
                    if let Some(drive) = varying {
                        let a = drive.applied(t + c * dt);
                        v[0] += a[0] - held[0];
                        v[1] += a[1] - held[1];
                    }
                    v
                };
                self.now
                    .solver
                    .step_varying(&self.plant, t, &mut x, u, stage_u, dt)
                    .map(|r| {
                        let tip = [r.outputs_mid[offset], r.outputs_mid[offset + 1]];
                        (
                            r.energy,
                            tip,
                            r.iterations,
                            r.residual,
                            r.refreshed_jacobian,
                        )
                    })
            }
        };
        let (energy, tip_velocity_local, iterations, residual, refreshed_jacobian) = match result {
            Ok(r) => r,
            Err(e) => {
                x.copy_from_slice(&self.before);
                self.now.x = x;
                self.now.compensator = compensator_before;
                return Err(e.into());
            }
        };
        let t1 = (self.now.steps + 1) as f64 * dt;
        let energy = &energy;
        // H = x^T Q x / 2 with Q > 0: a finite energy means a finite state
        let bad = if !energy.after.is_finite() {
            Some("state")
        } else if !energy.dissipated.is_finite() || energy.supplied.iter().any(|s| !s.is_finite()) {
            Some("energy ledger")
        } else {
            None
        };
        if let Some(quantity) = bad {
            x.copy_from_slice(&self.before);
            self.now.x = x;
            self.now.compensator = compensator_before;
            return Err(SimulationError::NotFinite { time: t1, quantity });
        }
        self.now.x = x;
        self.now.ledger.record(energy);
        self.now.tip_velocity_local = tip_velocity_local;
        self.now.steps += 1;
        self.now.time = t1;
        self.now.last = StepStats {
            iterations,
            residual,
            refreshed_jacobian,
            balance_residual_j: energy.residual(),
        };
        Ok(self.now.last)
    }

    /// The steps from now to the step nearest `t_end` (s): an error for a time that is not
    /// finite or more than [`crate::scenario::MAX_STEPS`] steps ahead (as in a scenario's
    /// run: a typo such as 1e308 is an error, not a run that does not end); 0 for a time
    /// already passed.
    pub fn steps_to(&self, t_end: f64) -> Result<u64, SimulationError> {
        if !t_end.is_finite() {
            return Err(input_err("t_end", &[t_end], "must be a finite time in s"));
        }
        let ahead = (t_end / self.scenario.dt).round() - self.now.steps as f64;
        if ahead > crate::scenario::MAX_STEPS as f64 {
            return Err(input_err(
                "t_end",
                &[t_end],
                "is more than 10^7 time steps ahead: step to it in several calls",
            ));
        }
        Ok(ahead.max(0.0) as u64)
    }

    /// Step to the step nearest `t_end` (s) ([`Self::steps_to`]); returns the steps taken.
    pub fn run_until(&mut self, t_end: f64) -> Result<u64, SimulationError> {
        let steps = self.steps_to(t_end)?;
        for _ in 0..steps {
            self.step()?;
        }
        Ok(steps)
    }

    /// The input vector of the step starting at `t`: voltages (program, controller or signals,
    /// through the amplifier), tube forces, dead loads at the tip and gravity.
    fn assemble_input(&mut self, t: f64, dt: f64) {
        let o = self.now.overrides;
        let mut loads = self.scenario.loads;
        if let Some(f) = o.tip_force {
            for (l, f) in loads.tip_force.iter_mut().zip(f) {
                *l += f;
            }
        }
        if let Some(drive) = &self.scenario.drive {
            let amplify = |v: [f64; 2]| drive.amplify(v);
            let mut on_piezo = o.piezo_force.unwrap_or([0.0; 2]);
            if let Some(l) = self.now.control.as_mut() {
                if o.voltage.is_none() {
                    let x = &self.now.x;
                    let plant = &self.plant;
                    let m = plant.piezo_motion(x).unwrap_or([0.0; 4]);
                    self.now.voltages.applied = l.before_step(
                        self.now.steps as usize,
                        t,
                        [m[0], m[1]],
                        || {
                            let tip = plant.tip(x);
                            [tip[0], tip[1]]
                        },
                        ([m[2], m[3]], self.now.tip_velocity_local),
                        amplify,
                    );
                }
                let (p, q) = l.disturbances(t + 0.5 * dt);
                on_piezo = [on_piezo[0] + p[0], on_piezo[1] + p[1]];
                loads.tip_force[0] += q[0];
                loads.tip_force[1] += q[1];
            }
            let v = &mut self.now.voltages;
            match (o.voltage, self.now.control.as_ref()) {
                (Some(commanded), _) => {
                    v.commanded = commanded;
                    v.applied = amplify(commanded);
                }
                // (the controller set the applied voltages above)
                (None, Some(l)) => v.commanded = l.record.commanded,
                // inputs held over the step at their midpoint value
                (None, None) => {
                    v.commanded = drive.commanded(t + 0.5 * dt);
                    v.applied = amplify(v.commanded);
                }
            }
            let at_tube = match self.now.compensator.as_mut() {
                Some(c) => drive.clip(c.voltage(v.applied, dt)),
                None => v.applied,
            };
            v.at_tube = at_tube;
            let kf = [drive.tube.axis1.force_factor, drive.tube.axis2.force_factor];
            self.u[0] = at_tube[0] + on_piezo[0] / kf[0];
            self.u[1] = at_tube[1] + on_piezo[1] / kf[1];
        }
        let offset = self.plant.rod_ports_offset();
        let rod_inputs = &mut self.u[offset..];
        self.rod_loaded = loads != StaticLoads::default();
        if !self.rod_loaded {
            rod_inputs.fill(0.0);
        } else {
            self.plant
                .rod_load_input(&self.now.x, &loads, &mut self.rod_u);
            rod_inputs.copy_from_slice(&self.rod_u[crate::rod::grid::input::TIP_FORCE..]);
        }
    }

    /// The trajectory sample of the current state.
    pub fn sample(&self) -> Sample {
        let tip = self.tip_position();
        let ledger = &self.now.ledger;
        // the reference at the sample's own time (the last control sample's would lag the
        // tip by up to one control period: 1.8 degrees at 50 Hz and 10 kHz)
        let reference = self
            .scenario
            .control
            .as_ref()
            .map(|c| c.reference.at(self.now.time));
        Sample {
            time: self.now.time,
            tip,
            stored: ledger.stored,
            dissipated: ledger.dissipated,
            supplied: ledger.total_supplied(),
            balance_error: ledger.balance_error(),
            newton_iterations: self.now.last.iterations,
            piezo: self.piezo(),
            voltage: self
                .scenario
                .drive
                .as_ref()
                .map(|_| self.now.voltages.at_tube),
            reference,
            closed_loop_energy: reference.map(|r| self.closed_loop_energy(r, tip)),
        }
    }

    /// The closed-loop energy $H_{cl} = H_{rod} + \tfrac12 m |\dot p|^2 + \tfrac12 \tilde K
    /// |p - p^*|^2$ (paper eq. 42; p is the tip, or the tube for the matched law), plus the
    /// output regulator's internal-model energy, J.
    pub fn closed_loop_energy(&self, reference: [f64; 2], tip: [f64; 3]) -> f64 {
        let x = &self.now.x;
        let k_tilde = self.now.control.as_ref().map_or(0.0, |l| l.k_tilde());
        let controller = self.scenario.control.as_ref().map(|c| c.controller);
        let on_piezo = controller.and_then(|c| c.feedback()) == Some(Law::Piezo);
        // the integral law keeps the tube's spring: its energy stays in H_cl
        let keeps_spring = matches!(controller, Some(ControllerKind::Integral { .. }));
        match (self.plant.scanner(), self.plant.tube_state(x)) {
            (Some(s), Some(t)) => {
                let tube = s.piezo();
                let q = s.hessian_diagonal();
                let piezo_energy: f64 = t.iter().zip(q).map(|(v, q)| 0.5 * q * v * v).sum();
                let p = if on_piezo {
                    let (px, py) = tube.position(&t);
                    [px, py]
                } else {
                    [tip[0], tip[1]]
                };
                let regulator = self.now.control.as_ref().map_or(0.0, |l| {
                    l.internal_model_energy([reference[0] - p[0], reference[1] - p[1]])
                });
                let kinetic = (t[1] * t[1] + t[3] * t[3]) / (2.0 * tube.mass);
                let kept = if keeps_spring {
                    piezo_energy - kinetic
                } else {
                    0.0
                };
                closed_loop_energy(
                    self.plant.energy(x) - piezo_energy + kept,
                    [t[1], t[3]],
                    tube.mass,
                    k_tilde,
                    p,
                    reference,
                ) + regulator
            }
            _ => self.plant.energy(x),
        }
    }
}

fn input_err(name: &str, values: &[f64], reason: &'static str) -> SimulationError {
    SimulationError::Input {
        name: name.to_string(),
        value: format!(
            "[{}]",
            values
                .iter()
                .map(|v| crate::message::compact_numbers(&v.to_string()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        reason,
    }
}

fn finite_input(name: &str, values: &[f64]) -> Result<(), SimulationError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(input_err(name, values, "must be finite"))
    }
}
