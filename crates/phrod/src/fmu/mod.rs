//! A scenario as a co-simulation unit of the Functional Mock-up Interface (FMI 2.0 and 3.0
//! Co-Simulation): the unit the C entry points of the `phrod-fmu` crate drive, its variables
//! and its model description. Everything here is safe Rust; the C ABI is a thin layer on top.
//!
//! A unit holds a [`Simulation`] of the exported scenario. Inputs are held over a
//! communication step (zero-order hold, as [`Simulation::set_voltage`]); a communication step
//! is a whole number of the scenario's internal steps; parameters change the scenario as
//! `--set key=value` would and are validated the same way when initialization ends.

pub mod description;
pub mod variables;

use crate::scenario::overrides::Override;
use crate::scenario::{Scenario, ScenarioError};
use crate::simulation::{Checkpoint, Simulation, SimulationError};
use std::path::{Path, PathBuf};
use variables::{Causality, Layout, Quantity, Variable};

/// The model identifier: the shared library is `binaries/<platform>/phrod_fmu.so`.
pub const MODEL_IDENTIFIER: &str = "phrod_fmu";
/// The scenario in the unit's `resources/` folder, with every `--set` of the export applied.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// The unit's own settings in `resources/` (`open_loop`, `name`).
pub const SETTINGS_FILE: &str = "fmu.toml";

/// The FMI version of a model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 Co-Simulation.
    Two,
    /// FMI 3.0 Co-Simulation.
    Three,
}

/// What went wrong in a unit; the C layer logs the text and returns the error status.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// A resource file could not be read.
    #[error("cannot read the FMU resource {path}: {source}")]
    Resource {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// `fmu.toml` is not what the exporter writes.
    #[error("the FMU resource fmu.toml is not valid: {0}")]
    Settings(String),
    /// The scenario (or a parameter's change) does not validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The simulation refused an input or a step failed.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// No variable has this value reference.
    #[error("value reference {0} is not a variable of this FMU")]
    UnknownReference(u32),
    /// The variable cannot be set (an output), or not now (a parameter after initialization).
    #[error("{name} cannot be set {when}")]
    NotSettable {
        /// The variable.
        name: &'static str,
        /// "(it is an output)", "after initialization".
        when: &'static str,
    },
    /// A value that is not a finite number.
    #[error("{name} = {value} is not a finite number")]
    NotFinite {
        /// The variable.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// A communication step that is not a whole number of internal steps.
    #[error("communication step {h} s is not a whole number of internal steps dt = {dt} s (the step must be k * dt, k = 1, 2, ...)")]
    StepNotWhole {
        /// The communication step, s.
        h: f64,
        /// The internal step, s.
        dt: f64,
    },
    /// The communication point is not the unit's time.
    #[error("communication point t = {t} s is not the FMU's time {now} s")]
    TimeMismatch {
        /// The importer's time, s.
        t: f64,
        /// The unit's, s.
        now: f64,
    },
    /// A null pointer where the standard asks for an array or a state.
    #[error("a null pointer where an array or an FMU state is due")]
    NullPointer,
    /// An array of values whose length is not that of the value references.
    #[error("{values} values for {references} value references (every variable is a scalar)")]
    ArraySizes {
        /// Value references given.
        references: usize,
        /// Values given.
        values: usize,
    },
    /// A function the FMU has but does not support.
    #[error("{0} is not supported by a phrod FMU")]
    Unsupported(&'static str),
    /// A serialized state that is not one of this FMU's.
    #[error("the serialized FMU state cannot be read: {0}")]
    State(String),
    /// A call made in a phase that does not allow it.
    #[error("{call} is not allowed {phase}")]
    Phase {
        /// The call.
        call: &'static str,
        /// "before initialization", "after terminate".
        phase: &'static str,
    },
}

/// Where a unit is in its life (FMI's states, as far as they change what a call may do).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated: parameters and inputs may be set.
    Instantiated,
    /// Between enter and exit of initialization mode.
    Initializing,
    /// Steps may be taken.
    Stepping,
    /// Terminated: only reads, reset and free.
    Terminated,
}

/// The inputs as the importer last set them.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Inputs {
    /// Commanded voltage (x, y), V.
    pub command: [f64; 2],
    /// Force at the tip, N.
    pub tip_force: [f64; 3],
    /// Force on the tube, N.
    pub tube_force: [f64; 2],
}

/// A stretch of a unit's history: `steps` internal steps taken with these inputs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Stretch {
    inputs: Inputs,
    steps: u64,
}

/// A saved state of a unit (FMI's FMU state): the simulation's checkpoint, and what made it
/// (the parameters' changes and the inputs of every step since initialization), which is its
/// serialized form.
#[derive(Debug, Clone)]
pub struct UnitState {
    checkpoint: Checkpoint,
    inputs: Inputs,
    phase: Phase,
    changes: Vec<(String, f64)>,
    history: Vec<Stretch>,
}

/// The serialized form of a [`UnitState`]: a unit replays it from its start, bit for bit (the
/// simulation is deterministic), so it needs no byte form of the solver's cache.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SerializedState {
    format: String,
    token: String,
    phase: String,
    changes: Vec<(String, f64)>,
    inputs: Inputs,
    history: Vec<Stretch>,
}

/// The `format` of a serialized state.
const STATE_FORMAT: &str = "phrod-fmu-state 1";

/// A scenario as a co-simulation unit.
#[derive(Debug, Clone)]
pub struct Unit {
    text: String,
    name: String,
    dir: PathBuf,
    open_loop: bool,
    /// The parameters set by the importer: (dotted scenario key, value), each key once.
    changes: Vec<(String, f64)>,
    simulation: Simulation,
    inputs: Inputs,
    phase: Phase,
    /// The inputs of every step since initialization, runs of equal inputs merged.
    history: Vec<Stretch>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Settings {
    name: String,
    open_loop: bool,
}

impl Unit {
    /// The unit of scenario `text` (validated as `phrod run` validates it; files it names are
    /// read relative to `dir`). `open_loop`: the importer sets the voltages and the
    /// scenario's `[control]`, if any, is not run.
    pub fn new(text: &str, name: &str, dir: &Path, open_loop: bool) -> Result<Self, FmuError> {
        Self::with_scenario(
            text,
            Scenario::from_toml_in(text, name, dir)?,
            dir,
            open_loop,
        )
    }

    /// The unit of scenario `text`, already validated as `scenario`.
    fn with_scenario(
        text: &str,
        scenario: Scenario,
        dir: &Path,
        open_loop: bool,
    ) -> Result<Self, FmuError> {
        let name = scenario.name.clone();
        let simulation = Simulation::new(&scenario)?;
        let inputs = Inputs {
            command: start_command(&scenario),
            ..Inputs::default()
        };
        Ok(Self {
            text: text.to_string(),
            name,
            dir: dir.to_path_buf(),
            open_loop,
            changes: Vec::new(),
            simulation,
            inputs,
            phase: Phase::Instantiated,
            history: Vec::new(),
        })
    }

    /// The unit of a scenario file with `changes` (dotted keys, as `--set` gives them)
    /// applied: validated and named as `phrod run --set` would, and carrying the changed text.
    pub fn from_file(path: &Path, changes: &[Override], open_loop: bool) -> Result<Self, FmuError> {
        let text = std::fs::read_to_string(path).map_err(|source| FmuError::Resource {
            path: path.display().to_string(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        // validated once, its errors naming the changed keys; the unit keeps the changed text
        let scenario = Scenario::from_toml_with(&text, changes, "--set", &stem, dir)?;
        let text = crate::scenario::overrides::apply(&text, changes)?;
        Self::with_scenario(&text, scenario, dir, open_loop)
    }

    /// The unit stored in an FMU's `resources/` folder.
    pub fn load(resources: &Path) -> Result<Self, FmuError> {
        let read = |file: &str| {
            let path = resources.join(file);
            std::fs::read_to_string(&path).map_err(|source| FmuError::Resource {
                path: path.display().to_string(),
                source,
            })
        };
        let settings: Settings =
            toml::from_str(&read(SETTINGS_FILE)?).map_err(|e| FmuError::Settings(e.to_string()))?;
        Self::new(
            &read(SCENARIO_FILE)?,
            &settings.name,
            resources,
            settings.open_loop,
        )
    }

    /// The files of `resources/` for this unit: the scenario text and the settings.
    pub fn resources(&self) -> [(&'static str, String); 2] {
        let settings = format!(
            "# written by phrod fmu: the unit's settings\nname = {}\nopen_loop = {}\n",
            toml::Value::String(self.name.clone()),
            self.open_loop
        );
        [
            (SCENARIO_FILE, self.text.clone()),
            (SETTINGS_FILE, settings),
        ]
    }

    /// The scenario simulated (with the parameters' changes once initialized).
    pub fn scenario(&self) -> &Scenario {
        self.simulation.scenario()
    }
    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.simulation
    }
    /// Which variables the unit has.
    pub fn layout(&self) -> Layout {
        Layout {
            tube: self.scenario().drive.is_some(),
            open_loop: self.open_loop || self.scenario().control.is_none(),
        }
    }
    /// Where the unit is in its life.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// A token that changes with the scenario text and the settings: the FMI 2 `guid` and the
    /// FMI 3 `instantiationToken` (FNV-1a, 128 bits, written as a GUID).
    pub fn token(&self) -> String {
        let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
        let prime: u128 = 0x0000000001000000000000000000013B;
        for b in self
            .text
            .bytes()
            .chain(self.name.bytes())
            .chain([self.open_loop as u8])
        {
            h ^= b as u128;
            h = h.wrapping_mul(prime);
        }
        let hex = format!("{h:032x}");
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &hex[0..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..32]
        )
    }

    fn variable(&self, reference: u32) -> Result<Variable, FmuError> {
        let layout = self.layout();
        variables::ALL
            .iter()
            .find(|v| v.reference == reference && layout.has(v.quantity))
            .copied()
            .ok_or(FmuError::UnknownReference(reference))
    }

    /// The start value of an input or parameter (the scenario's), or an output's value now.
    pub fn start(&self, v: &Variable) -> f64 {
        match v.quantity {
            Quantity::Command(i) => start_command(self.scenario())[i],
            Quantity::TipForce(_) | Quantity::TubeForce(_) => 0.0,
            _ => self.value(v, &std::cell::OnceCell::new()),
        }
    }

    /// The value of variable `reference` (time for reference 0).
    pub fn get(&self, reference: u32) -> Result<f64, FmuError> {
        let mut out = [0.0];
        self.get_many(&[reference], &mut out)?;
        Ok(out[0])
    }

    /// The values of `references` into `out` (of the same length). The tip's velocity, an
    /// evaluation of the system's flow, is computed once for all its components.
    pub fn get_many(&self, references: &[u32], out: &mut [f64]) -> Result<(), FmuError> {
        if references.len() != out.len() {
            return Err(FmuError::ArraySizes {
                references: references.len(),
                values: out.len(),
            });
        }
        let velocity = std::cell::OnceCell::new();
        for (r, o) in references.iter().zip(out) {
            *o = match *r {
                0 => self.simulation.time(),
                r => self.value(&self.variable(r)?, &velocity),
            };
        }
        Ok(())
    }

    /// Set each of `references` to its value ([`Self::set`]); stops at the first refusal.
    pub fn set_many(&mut self, references: &[u32], values: &[f64]) -> Result<(), FmuError> {
        if references.len() != values.len() {
            return Err(FmuError::ArraySizes {
                references: references.len(),
                values: values.len(),
            });
        }
        references
            .iter()
            .zip(values)
            .try_for_each(|(r, v)| self.set(*r, *v))
    }

    fn value(&self, v: &Variable, velocity: &std::cell::OnceCell<[f64; 3]>) -> f64 {
        let s = &self.simulation;
        let ledger = s.ledger();
        let tube = s.piezo().unwrap_or([0.0; 4]);
        match v.quantity {
            Quantity::Command(i) => self.inputs.command[i],
            Quantity::TipForce(i) => self.inputs.tip_force[i],
            Quantity::TubeForce(i) => self.inputs.tube_force[i],
            Quantity::TipPosition(i) => s.tip_position()[i],
            Quantity::TipDisplacement(i) => s.tip_displacement()[i],
            Quantity::TipVelocity(i) => velocity.get_or_init(|| s.tip_velocity())[i],
            Quantity::TubePosition(i) => tube[i],
            Quantity::TubeVelocity(i) => tube[2 + i],
            Quantity::Applied(i) => s.applied_voltage()[i],
            Quantity::AtTube(i) => s.tube_voltage()[i],
            Quantity::Stored => ledger.stored,
            Quantity::Dissipated => ledger.dissipated,
            Quantity::Supplied => ledger.total_supplied(),
            Quantity::BalanceError => ledger.balance_error(),
            Quantity::NewtonIterations => s.last_step().iterations as f64,
            Quantity::NewtonResidual => s.last_step().residual,
            Quantity::TimeStep => s.scenario().dt,
            Quantity::AmplifierGain => s
                .scenario()
                .drive
                .as_ref()
                .map_or(1.0, |d| d.amplifier_gain),
        }
    }

    /// Set variable `reference` to `value`: an input for the next steps, or (before
    /// initialization ends) a parameter.
    pub fn set(&mut self, reference: u32, value: f64) -> Result<(), FmuError> {
        let v = self.variable(reference)?;
        if !value.is_finite() {
            return Err(FmuError::NotFinite {
                name: v.name,
                value,
            });
        }
        match (v.causality, self.phase) {
            (Causality::Output, _) => Err(FmuError::NotSettable {
                name: v.name,
                when: "(it is an output)",
            }),
            (_, Phase::Terminated) => Err(FmuError::NotSettable {
                name: v.name,
                when: "after terminate",
            }),
            (Causality::Parameter, Phase::Stepping) => Err(FmuError::NotSettable {
                name: v.name,
                when: "after initialization (it is a fixed parameter)",
            }),
            (Causality::Parameter, _) => {
                let key = v.key().unwrap_or_default();
                self.changes.retain(|(k, _)| k != key);
                self.changes.push((key.to_string(), value));
                Ok(())
            }
            (Causality::Input, _) => {
                match v.quantity {
                    Quantity::Command(i) => self.inputs.command[i] = value,
                    Quantity::TipForce(i) => self.inputs.tip_force[i] = value,
                    Quantity::TubeForce(i) => self.inputs.tube_force[i] = value,
                    _ => unreachable!("the table's inputs are commands and forces"),
                }
                Ok(())
            }
        }
    }

    /// Enter initialization mode.
    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        match self.phase {
            Phase::Instantiated => {
                self.phase = Phase::Initializing;
                Ok(())
            }
            _ => Err(self.phase_error("entering initialization mode")),
        }
    }

    /// Leave initialization mode: the parameters' changes are applied and validated as `--set`
    /// would validate them, and the simulation starts anew from the changed scenario.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        if self.phase != Phase::Initializing {
            return Err(self.phase_error("leaving initialization mode"));
        }
        if !self.changes.is_empty() {
            let scenario = Scenario::from_toml_with(
                &self.text,
                &to_overrides(&self.changes),
                "FMU parameter",
                &self.name,
                &self.dir,
            )?;
            self.simulation = Simulation::new(&scenario)?;
        }
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// Take the communication step from `t` to `t + h`: `h / dt` internal steps with the
    /// inputs held. On an error the state is the last good one (readable) and the error says
    /// why.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        if self.phase != Phase::Stepping {
            return Err(self.phase_error("doStep"));
        }
        let dt = self.scenario().dt;
        let now = self.simulation.time();
        if !t.is_finite() || (t - now).abs() > 1e-9 * dt.max(now.abs()) {
            return Err(FmuError::TimeMismatch { t, now });
        }
        let k = (h / dt).round();
        let whole = h.is_finite() && (k * dt - h).abs() <= 1e-9 * h.abs();
        if !whole || !(1.0..=crate::scenario::MAX_STEPS as f64).contains(&k) {
            return Err(FmuError::StepNotWhole { h, dt });
        }
        self.advance(self.inputs, k as u64)
    }

    /// Take `steps` internal steps with `inputs` held, recording them in the history (the
    /// steps taken before a failure too: the state is theirs).
    fn advance(&mut self, inputs: Inputs, steps: u64) -> Result<(), FmuError> {
        let layout = self.layout();
        if layout.tube && layout.open_loop {
            self.simulation.set_voltage(inputs.command)?;
        }
        self.simulation.set_tip_force(inputs.tip_force)?;
        if layout.tube {
            self.simulation.set_piezo_force(inputs.tube_force)?;
        }
        let mut taken = 0;
        let mut result = Ok(());
        while taken < steps {
            if let Err(e) = self.simulation.step() {
                result = Err(e.into());
                break;
            }
            taken += 1;
        }
        match self.history.last_mut() {
            Some(last) if last.inputs == inputs => last.steps += taken,
            _ if taken > 0 => self.history.push(Stretch {
                inputs,
                steps: taken,
            }),
            _ => {}
        }
        result
    }

    /// Terminate: no more steps.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// Back to the state after instantiation (parameters at their start values).
    pub fn reset(&mut self) -> Result<(), FmuError> {
        *self = Self::new(&self.text, &self.name, &self.dir, self.open_loop)?;
        Ok(())
    }

    /// The state to come back to ([`Self::restore`]): everything that changes in a run.
    pub fn save(&self) -> UnitState {
        UnitState {
            checkpoint: self.simulation.checkpoint(),
            inputs: self.inputs,
            phase: self.phase,
            changes: self.changes.clone(),
            history: self.history.clone(),
        }
    }

    /// Continue from a saved state of this unit: the run goes on bit for bit.
    pub fn restore(&mut self, state: &UnitState) -> Result<(), FmuError> {
        if state.changes != self.changes {
            // a state saved under other parameters: their scenario first
            let mut fresh = Self::new(&self.text, &self.name, &self.dir, self.open_loop)?;
            fresh.changes.clone_from(&state.changes);
            fresh.phase = Phase::Initializing;
            fresh.exit_initialization()?;
            *self = fresh;
        }
        self.simulation.restore(&state.checkpoint)?;
        self.inputs = state.inputs;
        self.phase = state.phase;
        self.changes.clone_from(&state.changes);
        self.history.clone_from(&state.history);
        Ok(())
    }

    /// The serialized form of `state` (JSON: the token, the parameters' changes, the inputs of
    /// every step; floats written to round trip).
    pub fn serialize(&self, state: &UnitState) -> Vec<u8> {
        let serialized = SerializedState {
            format: STATE_FORMAT.into(),
            token: self.token(),
            phase: format!("{:?}", state.phase),
            changes: state.changes.clone(),
            inputs: state.inputs,
            history: state.history.clone(),
        };
        serde_json::to_vec(&serialized).unwrap_or_default()
    }

    /// The state serialized by [`Self::serialize`] (by this unit or another instance of the same
    /// FMU), rebuilt by replaying its history from the start: bit for bit the state that was
    /// saved, at a cost of the simulated time so far.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<UnitState, FmuError> {
        let bad = |why: String| FmuError::State(why);
        let s: SerializedState = serde_json::from_slice(bytes)
            .map_err(|e| bad(format!("not a phrod FMU state ({e})")))?;
        if s.format != STATE_FORMAT {
            return Err(bad(format!(
                "format {:?}, expected {STATE_FORMAT:?}",
                s.format
            )));
        }
        if s.token != self.token() {
            return Err(bad(format!(
                "saved by the FMU {}, not this one ({})",
                s.token,
                self.token()
            )));
        }
        let phase = match s.phase.as_str() {
            "Instantiated" => Phase::Instantiated,
            "Initializing" => Phase::Initializing,
            "Stepping" => Phase::Stepping,
            "Terminated" => Phase::Terminated,
            other => return Err(bad(format!("phase {other:?} is not a phase of a unit"))),
        };
        let mut unit = Self::new(&self.text, &self.name, &self.dir, self.open_loop)?;
        unit.changes = s.changes;
        if matches!(phase, Phase::Stepping | Phase::Terminated) {
            unit.phase = Phase::Initializing;
            unit.exit_initialization()?;
            for stretch in &s.history {
                unit.advance(stretch.inputs, stretch.steps)?;
            }
        } else if !s.history.is_empty() {
            return Err(bad("steps taken before initialization".into()));
        }
        unit.inputs = s.inputs;
        unit.phase = phase;
        Ok(unit.save())
    }

    fn phase_error(&self, call: &'static str) -> FmuError {
        let phase = match self.phase {
            Phase::Instantiated => "before initialization",
            Phase::Initializing => "in initialization mode",
            Phase::Stepping => "after initialization",
            Phase::Terminated => "after terminate",
        };
        FmuError::Phase { call, phase }
    }
}

/// Parameter changes as overrides of their dotted keys.
fn to_overrides(changes: &[(String, f64)]) -> Vec<Override> {
    changes
        .iter()
        .map(|(key, value)| Override {
            path: key.split('.').map(str::to_string).collect(),
            value: toml::Value::Float(*value),
        })
        .collect()
}

/// The scenario's commanded voltages at t = 0: the start values of an open-loop unit's
/// voltage inputs.
fn start_command(scenario: &Scenario) -> [f64; 2] {
    scenario
        .drive
        .as_ref()
        .map_or([0.0; 2], |d| d.voltage.each_ref().map(|s| s.value(0.0)))
}
