//! A simulation built in code rather than from a scenario file: a rod, its cells, the step,
//! the tube, signals, loads and the start; everything else at the scenario defaults.

use super::{Simulation, SimulationError};
use crate::actuator::PiezoTube;
use crate::integrate::MidpointSettings;
use crate::rod::{Rod, Scheme, StaticLoads};
use crate::scenario::{Drive, Preload, Scenario, ScenarioError};
use crate::signal::Signal;

/// Builds a [`Simulation`] without a scenario file: a rod (fixed clamp, or on a piezo tube),
/// its cells, the time step, signals and loads; everything else at the scenario defaults
/// (docs/scenarios.md).
#[derive(Debug, Clone)]
pub struct SimulationBuilder {
    rod: Rod,
    cells: usize,
    scheme: Scheme,
    dt: f64,
    tube: Option<PiezoTube>,
    voltage: [Signal; 2],
    loads: StaticLoads,
    initial: Preload,
    solver: MidpointSettings,
}

impl SimulationBuilder {
    /// A fixed-clamp `rod` with 20 cells and a step of 1e-4 s.
    pub fn new(rod: Rod) -> Self {
        Self {
            rod,
            cells: 20,
            scheme: Scheme::Staggered,
            dt: 1e-4,
            tube: None,
            voltage: [Signal::ZERO, Signal::ZERO],
            loads: StaticLoads::default(),
            initial: Preload::Rest,
            solver: MidpointSettings::default(),
        }
    }
    /// Number of cells.
    pub fn cells(mut self, cells: usize) -> Self {
        self.cells = cells;
        self
    }
    /// The discretization in space (the staggered grid by default).
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }
    /// Time step, s.
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }
    /// Clamp the rod on this piezo tube.
    pub fn piezo(mut self, tube: PiezoTube) -> Self {
        self.tube = Some(tube);
        self
    }
    /// Scheduled voltage signals (x, y), V (used while no voltage is set by name).
    pub fn voltage(mut self, x: Signal, y: Signal) -> Self {
        self.voltage = [x, y];
        self
    }
    /// Loads during the run (dead loads, global frame).
    pub fn loads(mut self, loads: StaticLoads) -> Self {
        self.loads = loads;
        self
    }
    /// How the run starts.
    pub fn initial(mut self, initial: Preload) -> Self {
        self.initial = initial;
        self
    }
    /// Newton settings.
    pub fn solver(mut self, solver: MidpointSettings) -> Self {
        self.solver = solver;
        self
    }
    /// The scenario these settings describe (validated).
    pub fn scenario(self) -> Result<Scenario, SimulationError> {
        let drive = match self.tube {
            Some(tube) => {
                tube.validate().map_err(ScenarioError::from)?;
                Some(Drive {
                    tube,
                    amplifier_gain: 1.0,
                    saturation_v: f64::MAX,
                    voltage: self.voltage,
                    settle_voltage: None,
                    compensation: None,
                })
            }
            None => None,
        };
        let scenario = Scenario {
            name: "simulation".into(),
            description: String::new(),
            rod: self.rod,
            cells: self.cells,
            scheme: self.scheme,
            duration: self.dt,
            dt: self.dt,
            dt_auto: None,
            initial: self.initial,
            loads: self.loads,
            solver: self.solver,
            statics: Default::default(),
            record_every: 1,
            shape_snapshots: 0,
            drive,
            control: None,
            model: crate::scenario::ModelKind::Full,
            imaging: None,
            source: Default::default(),
        };
        scenario.check()?;
        Ok(scenario)
    }
    /// The simulation at t = 0.
    pub fn build(self) -> Result<Simulation, SimulationError> {
        Simulation::new(&self.scenario()?)
    }
}
