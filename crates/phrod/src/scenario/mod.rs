//! Scenarios: the TOML files that describe a run, validated into domain values (the runner
//! that simulates them is [`crate::run`]).

mod field;
mod law;
pub mod overrides;
pub(crate) mod schema;
mod section;
mod text;
mod validate;
mod values;

pub(crate) use values::Source;

pub use crate::plant::{Plant, Preload};
pub use text::{quoted, toml_error, toml_message, TomlError};

use field::{field_err, positive};

use crate::actuator::{FiberScanner, PiezoTube};
use crate::integrate::MidpointSettings;
use crate::rod::{GridError, Rod, RodError, RodGrid, StaticLoads, StaticSettings};
use crate::signal::{Signal, SignalError};
use schema::RawScenario;
use std::path::Path;

/// A scenario that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("invalid scenario: {0}")]
    Toml(Box<TomlError>),
    /// A scenario built in code has no keys to change.
    #[error("scenario `{name}` was built in code: it has no keys to change (load it from a file or a table)")]
    BuiltInCode {
        /// The scenario's name.
        name: String,
    },
    /// An override's value is wrong: named by the override, not by a line of the rewritten
    /// text.
    #[error("invalid scenario: {label} {key}: {}", .error.message)]
    Override {
        /// What the overrides are called (`--set`, `sweep key`).
        label: String,
        /// The override's dotted key.
        key: String,
        /// The error.
        error: Box<TomlError>,
    },
    /// The overrides broke a value they did not name (a default the new duration no longer
    /// fits).
    #[error("invalid scenario: with {label} {}: {}", .keys.join(", "), .error.detail())]
    Overridden {
        /// What the overrides are called.
        label: String,
        /// Their keys.
        keys: Vec<String>,
        /// The error.
        error: Box<ScenarioError>,
    },
    /// A value could not be used as the scenario's part it is (its text says which).
    #[error("invalid scenario: {0}")]
    Parse(String),
    /// A field has a value that cannot be used.
    #[error("scenario field `{field}` {reason}, got {value}")]
    Field {
        /// Dotted path of the field.
        field: String,
        /// The value given.
        value: String,
        /// What is wrong.
        reason: std::borrow::Cow<'static, str>,
    },
    /// An override's path runs through a value that is not a table.
    #[error("scenario field `{field}` is not a table: an override cannot reach below it")]
    NotATable {
        /// Dotted path of the value the override runs through.
        field: String,
    },
    /// The rod is invalid.
    #[error("scenario [rod]: {0}")]
    Rod(#[from] RodError),
    /// The discretization is invalid.
    #[error("scenario [discretization]: {0}")]
    Grid(#[from] GridError),
    /// The piezo is invalid.
    #[error("scenario [piezo]: {0}")]
    Piezo(#[from] crate::actuator::PiezoError),
    /// A signal is invalid.
    #[error("scenario [voltage]: {0}")]
    Signal(#[from] SignalError),
}

impl ScenarioError {
    /// The error without the "invalid scenario" its message starts with (for a message that
    /// wraps it).
    pub fn detail(&self) -> String {
        match self {
            ScenarioError::Toml(t) => t.to_string(),
            ScenarioError::Parse(m) => m.clone(),
            other => other.to_string(),
        }
    }

    /// Whether the error is about a key the schema does not know (a misspelt key).
    pub fn is_unknown_key(&self) -> bool {
        match self {
            ScenarioError::Toml(t) | ScenarioError::Override { error: t, .. } => t.unknown_key,
            ScenarioError::Overridden { error, .. } => error.is_unknown_key(),
            _ => false,
        }
    }
}

/// The piezo drive of a scenario: the tube, its amplifier and the commanded voltages.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// The tube.
    pub tube: PiezoTube,
    /// Amplifier gain, V applied per V commanded.
    pub amplifier_gain: f64,
    /// Saturation of the applied voltage, V (infinite: none).
    pub saturation_v: f64,
    /// Commanded voltage per axis (x, y), V.
    pub voltage: [Signal; 2],
    /// Start in equilibrium under these applied voltages (V), if given.
    pub settle_voltage: Option<[f64; 2]>,
    /// The feedforward that inverts the tube's hysteresis and creep, in its initial state.
    pub compensation: Option<crate::actuator::Compensator>,
}

impl Drive {
    /// The scheduled commands at time t, V (before the amplifier).
    pub fn commanded(&self, t: f64) -> [f64; 2] {
        self.voltage.each_ref().map(|s| s.value(t))
    }
    /// The applied voltages at time t of the scheduled commands: [`Self::amplify`] of
    /// [`Self::commanded`].
    pub fn applied(&self, t: f64) -> [f64; 2] {
        self.amplify(self.commanded(t))
    }
    /// The applied voltages for `commanded` ones: gain times command, clipped to the
    /// saturation.
    pub fn amplify(&self, commanded: [f64; 2]) -> [f64; 2] {
        self.clip(commanded.map(|c| self.amplifier_gain * c))
    }
    /// Voltages clipped to the saturation.
    pub fn clip(&self, volts: [f64; 2]) -> [f64; 2] {
        volts.map(|v| v.clamp(-self.saturation_v, self.saturation_v))
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name of the run.
    pub(crate) name: String,
    /// Free text.
    pub(crate) description: String,
    /// The rod.
    pub(crate) rod: Rod,
    /// Number of cells (elements of the mixed scheme).
    pub(crate) cells: usize,
    /// The discretization in space (`[discretization] order`).
    pub(crate) scheme: crate::rod::Scheme,
    /// Simulated time, s.
    pub(crate) duration: f64,
    /// Time step, s.
    pub(crate) dt: f64,
    /// How `dt` was chosen when `time.dt_s = "auto"`.
    pub(crate) dt_auto: Option<crate::plant::AutoStep>,
    /// Initial state.
    pub(crate) initial: Preload,
    /// Loads during the run (global frame, dead loads evaluated at the start of each step).
    pub(crate) loads: StaticLoads,
    /// Newton settings of the time stepper.
    pub(crate) solver: MidpointSettings,
    /// Settings of the static solver.
    pub(crate) statics: StaticSettings,
    /// Steps between two trajectory samples.
    pub(crate) record_every: usize,
    /// Number of centerline snapshots over the run.
    pub(crate) shape_snapshots: usize,
    /// The piezo drive, if the clamp is driven by the tube.
    pub(crate) drive: Option<Drive>,
    /// The tip controller, if the voltages are set by feedback.
    pub(crate) control: Option<crate::control::ClosedLoopSettings>,
    /// The model of the scanner: full nonlinear, or reduced (`[model]`).
    pub(crate) model: ModelKind,
    /// The image the scan makes (`[imaging]`), if asked for.
    pub(crate) imaging: Option<crate::imaging::ImagingSettings>,
    /// The text it was validated from, so that [`Scenario::with`] can change its keys.
    pub(crate) source: Source,
}

/// Which model of the scanner a scenario simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ModelKind {
    /// The discretized nonlinear Cosserat rod on the tube.
    #[default]
    Full,
    /// The structure-preserving reduced linear model (`crate::reduced`).
    Reduced {
        /// Modes per lateral plane.
        modes_per_plane: usize,
    },
}

/// The output regulator's own keys: what a change to a law without an internal model takes
/// out ([`Scenario::edited`]).
pub const REGULATOR_KEYS: [&str; 3] = [
    "control.regulator_stiffness",
    "control.regulator_frequencies_hz",
    "control.regulator_phase",
];

/// Most cells a scenario may have (the per-step cost grows linearly: about 0.4 us per cell).
pub const MAX_CELLS: usize = 1000;
/// Most time steps a run may take.
pub const MAX_STEPS: u64 = 10_000_000;
/// Most cell-steps (cells times steps) a run may take: about 80 s of wall time.
pub const MAX_CELL_STEPS: u64 = 200_000_000;
/// Most cells of a static preload on a fixed clamp: a dense Newton solve (the dead load's
/// direction depends on every strain) whose cost grows like n^3: measured 3.8 s at 160 cells,
/// 39 s at 400 for the fiber's tip displacement.
pub const MAX_STATIC_CELLS: usize = 200;
/// Most static work, load increments times cells^3, of a static preload (about 10 s).
pub const MAX_STATIC_WORK: f64 = 8e7;
/// Most load increments of the static solver.
pub const MAX_STATIC_INCREMENTS: usize = 10_000;
/// Most Newton iterations per time step (`solver.max_iterations`; a converging step takes 1-4).
pub const MAX_NEWTON_ITERATIONS: usize = 1000;
/// Loosest `solver.rtol`: at 1e-2 the fiber's release still matches the default's to 3e-11
/// (the Newton-error test decides), at 1 the predictor passes unchecked.
pub const MAX_RTOL: f64 = 1e-3;
/// Loosest `solver.energy_rtol`, relative to the stored energy.
pub const MAX_ENERGY_RTOL: f64 = 1e-6;
/// Most modes the automatic time step resolves (`time.auto_modes`).
pub const MAX_AUTO_MODES: usize = 20;
/// Most sampling periods of delay in a control loop (`control.delay_samples`): the loop's
/// linear model carries four states per period, so `phrod margins` grows as its cube.
pub const MAX_DELAY_SAMPLES: usize = 64;
/// Most frequencies per axis of the output regulator's internal model
/// (`control.regulator_frequencies_hz`, or the reference's sines).
pub const MAX_REGULATOR_FREQUENCIES: usize = 32;

impl Scenario {
    /// Read and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(path, &[])
    }

    /// Read a scenario file, apply `overrides` (dotted key paths, as `--set` gives them) and
    /// validate the result as one file.
    pub fn load_with(path: &Path, changes: &[overrides::Override]) -> Result<Self, ScenarioError> {
        Self::load_with_text(path, changes).map(|(s, _)| s)
    }

    /// [`Self::load_with`], and the text it validated (the file with `changes` applied), for
    /// what varies a scenario's keys further (the design check under uncertainty).
    pub fn load_with_text(
        path: &Path,
        changes: &[overrides::Override],
    ) -> Result<(Self, String), ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        let applied = overrides::apply(&text, changes)?;
        let s = Self::validated_with(&applied, changes, "--set", &stem, dir)?;
        Ok((s, applied))
    }

    /// Scenario text with `changes` applied, validated as one file; an error in a changed key
    /// is named by `label` and the key (`--set rod.length_m: ...`) rather than by a line of the
    /// rewritten text.
    pub fn from_toml_with(
        text: &str,
        changes: &[overrides::Override],
        label: &str,
        default_name: &str,
        dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let text = overrides::apply(text, changes)?;
        Self::validated_with(&text, changes, label, default_name, dir)
    }

    /// Text with `changes` already applied, validated; errors named as in
    /// [`Self::from_toml_with`].
    fn validated_with(
        text: &str,
        changes: &[overrides::Override],
        label: &str,
        default_name: &str,
        dir: &Path,
    ) -> Result<Self, ScenarioError> {
        Self::from_toml_in(text, default_name, dir).map_err(|e| {
            let keys: Vec<String> = changes.iter().map(|c| c.path.join(".")).collect();
            match e {
                // the line numbers of a rewritten text are no use: name the override instead
                ScenarioError::Toml(t) if !changes.is_empty() => {
                    match keys.iter().find(|k| t.key.as_deref() == Some(k.as_str())) {
                        Some(k) => ScenarioError::Override {
                            label: label.to_string(),
                            key: k.clone(),
                            error: t,
                        },
                        None => ScenarioError::Overridden {
                            label: label.to_string(),
                            keys,
                            error: Box::new(ScenarioError::Toml(Box::new(t.without_position()))),
                        },
                    }
                }
                ScenarioError::Parse(_) if !changes.is_empty() => ScenarioError::Overridden {
                    label: label.to_string(),
                    keys,
                    error: Box::new(e),
                },
                other => other,
            }
        })
    }

    /// A scenario given as a parsed table (a Python dict, a program's own): validated as its
    /// file would be, its errors naming keys, never a line of a text nobody wrote.
    pub fn from_table(
        table: &toml::Table,
        default_name: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let text = toml::to_string(table).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        Self::from_toml_in(&text, default_name, base_dir).map_err(|e| match e {
            ScenarioError::Toml(t) => ScenarioError::Toml(Box::new(t.without_position())),
            other => other,
        })
    }

    /// Parse and validate scenario text; `default_name` names the run if the file does not.
    /// Files named in the scenario are read relative to the working directory.
    pub fn from_toml(text: &str, default_name: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_in(text, default_name, Path::new("."))
    }

    /// As [`Scenario::from_toml`], with files read relative to `base_dir`.
    pub fn from_toml_in(
        text: &str,
        default_name: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let raw: RawScenario = toml::from_str(text)
            .map_err(|e: toml::de::Error| ScenarioError::Toml(Box::new(toml_error(text, &e))))?;
        let mut s = Self::from_raw(raw, default_name, base_dir)?;
        s.source = Source(Some(std::sync::Arc::new((
            text.to_string(),
            default_name.to_string(),
            base_dir.to_path_buf(),
        ))));
        Ok(s)
    }

    /// This scenario with `changes` applied to the keys of the text it was validated from and
    /// validated again, exactly as `--set` changes a file (errors named by `label` and the
    /// key). A scenario built in code has no text: an error.
    pub fn with(
        &self,
        changes: &[overrides::Override],
        label: &str,
    ) -> Result<Scenario, ScenarioError> {
        self.edited(changes, &[], label)
    }

    /// [`Self::with`], the dotted keys `remove` taken out of the text first (where it has
    /// them): what a change of law needs, whose old keys the new one refuses.
    pub fn edited(
        &self,
        changes: &[overrides::Override],
        remove: &[&str],
        label: &str,
    ) -> Result<Scenario, ScenarioError> {
        let Some(source) = &self.source.0 else {
            return Err(ScenarioError::BuiltInCode {
                name: self.name.clone(),
            });
        };
        let (text, name, dir) = &**source;
        if remove.is_empty() {
            return Self::from_toml_with(text, changes, label, name, dir);
        }
        let mut table: toml::Table = toml::from_str(text)
            .map_err(|e| ScenarioError::Toml(Box::new(toml_error(text, &e))))?;
        for key in remove {
            overrides::remove(&mut table, key);
        }
        let text = toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        Self::from_toml_with(&text, changes, label, name, dir)
    }

    /// The simulated system: the rod, the rod on the piezo tube, or its reduced model.
    pub fn plant(&self) -> Plant {
        match &self.drive {
            None => Plant::Rod(self.grid()),
            Some(d) => {
                let full = FiberScanner::new(self.grid(), d.tube.clone())
                    .expect("validated on construction");
                match self.model {
                    ModelKind::Full => Plant::Scanner(full),
                    // (the modes that the grid has, should a program have lowered the cells)
                    ModelKind::Reduced { modes_per_plane } => Plant::Reduced(Box::new(
                        crate::reduced::ReducedScanner::new(
                            full,
                            modes_per_plane.min(self.nodes() / 2).max(1),
                        )
                        .expect("a checked scenario has the modes it asks for"),
                    )),
                }
            }
        }
    }

    /// The state the run starts from on `grid` (this scenario's rod, or a grid of it) and the
    /// global tip force that holds it ([`crate::plant::initial_state`]).
    pub fn initial_state(
        &self,
        grid: &RodGrid,
    ) -> Result<(Vec<f64>, StaticLoads), crate::rod::StaticError> {
        crate::plant::initial_state(&self.initial, grid, &self.statics)
    }

    /// The discretized rod of this scenario.
    pub fn grid(&self) -> RodGrid {
        RodGrid::with_scheme(self.rod.clone(), self.cells, self.scheme)
            .expect("validated on construction")
    }

    /// Nodes of the grid (strain points and velocity nodes each): the cells times the
    /// scheme's nodes per cell. The cost of a step and the size of a modal analysis grow with
    /// them.
    pub fn nodes(&self) -> usize {
        self.cells * self.scheme.nodes_per_cell()
    }

    /// The open-loop drive, if its voltages are scheduled functions of time that a step may
    /// take within itself (gauss4 takes them at its stage times): none under control (the
    /// voltages are samples, held over the step) or with a feedforward (its memory advances
    /// once per step, so its voltages are held too).
    pub fn drive_within_step(&self) -> Option<&Drive> {
        self.drive
            .as_ref()
            .filter(|d| self.control.is_none() && d.compensation.is_none())
    }

    /// The sine frequencies of the scenario's voltages and references: (input, Hz).
    pub fn drive_frequencies(&self) -> Vec<(String, f64)> {
        let mut drives = Vec::new();
        let mut add = |input: &str, signal: &crate::signal::Signal| {
            for f in signal.frequencies_hz() {
                if f > 0.0 {
                    drives.push((input.to_string(), f));
                }
            }
        };
        if let Some(d) = &self.drive {
            add("voltage.x", &d.voltage[0]);
            add("voltage.y", &d.voltage[1]);
        }
        if let Some(c) = &self.control {
            if let crate::control::Reference::Axes([x, y]) = &c.reference {
                add("reference.x", x);
                add("reference.y", y);
            }
        }
        drives
    }

    /// Number of time steps.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round().max(1.0) as usize
    }

    /// The run's steps and cell-steps within [`MAX_STEPS`] and [`MAX_CELL_STEPS`], the message
    /// naming the knob that sets the step.
    fn check_steps(&self) -> Result<(), ScenarioError> {
        let steps = (self.duration / self.dt).round();
        // with dt_s = "auto", the step follows from the bias allowed: name that knob
        let dt = match &self.dt_auto {
            Some(a) => format!(
                "dt_s = \"auto\" = {:.3e} s for time.max_frequency_bias = {:e} on {} at {:.4} Hz",
                a.dt_s, a.max_frequency_bias, a.limiting, a.limiting_hz
            ),
            None => format!("dt_s = {}", self.dt),
        };
        let remedy = if self.dt_auto.is_some() {
            "raise time.max_frequency_bias"
        } else {
            "raise time.dt_s"
        };
        if steps > MAX_STEPS as f64 {
            return Err(field_err(
                "time.duration_s",
                format!("{} (with {dt}: {steps:.3e} steps)", self.duration),
                format!("gives more than {MAX_STEPS:.0e} time steps: shorten the run or {remedy}"),
            ));
        }
        // a cell of the mixed scheme holds two nodes: the work of two staggered cells
        let nodes = self.nodes() as f64;
        if steps * nodes > MAX_CELL_STEPS as f64 {
            return Err(field_err(
                "time.duration_s",
                format!(
                    "{} (with {dt} and {} cells of {} nodes each: {:.3e} cell-steps)",
                    self.duration,
                    self.cells,
                    self.scheme.nodes_per_cell(),
                    steps * nodes
                ),
                format!(
                    "gives more than {MAX_CELL_STEPS:.0e} cells times steps (about 80 s of computing): shorten the run, {remedy} or use fewer cells"
                ),
            ));
        }
        Ok(())
    }

    /// Check the invariants that the fields of a scenario must keep (also after it was edited
    /// in code): sizes within [`MAX_CELLS`], [`MAX_STEPS`], [`MAX_CELL_STEPS`] and
    /// [`MAX_STATIC_INCREMENTS`], positive finite times, at most one snapshot per step.
    pub fn check(&self) -> Result<(), ScenarioError> {
        if self.cells == 0 || self.cells > MAX_CELLS {
            return Err(field_err(
                "discretization.cells",
                self.cells,
                format!("must be a whole number from 1 to {MAX_CELLS}"),
            ));
        }
        RodGrid::with_scheme(self.rod.clone(), self.cells, self.scheme)?;
        if let Some(d) = &self.drive {
            // (a program may have changed the tube since it was read)
            d.tube.validate()?;
        }
        if let ModelKind::Reduced { .. } = self.model {
            if self.nodes() > crate::plant::MAX_MODAL_CELLS || self.drive.is_none() {
                return Err(field_err(
                    "model.kind",
                    quoted("reduced"),
                    format!("needs a [piezo] table and at most {} cells (it is built from dense matrices)", crate::plant::MAX_MODAL_CELLS),
                ));
            }
            if self.drive.as_ref().is_some_and(|d| !d.tube.is_linear()) {
                return Err(field_err(
                    "model.kind",
                    quoted("reduced"),
                    "needs a linear tube: remove [piezo.hysteresis] and [piezo.creep], or use the full model",
                ));
            }
        }
        positive("time.duration_s", self.duration)?;
        positive("time.dt_s", self.dt)?;
        if self.dt > self.duration * (1.0 + 1e-12) {
            return Err(field_err(
                "time.dt_s",
                self.dt,
                "must not exceed time.duration_s",
            ));
        }
        self.check_steps()?;
        if self.record_every == 0 {
            return Err(field_err("output.record_every", 0, "must be >= 1"));
        }
        if self.drive.is_none() && self.initial != Preload::Rest {
            // (a dense solve over the nodes: an element of order 4 holds two)
            if self.nodes() > MAX_STATIC_CELLS {
                return Err(field_err(
                    "discretization.cells",
                    self.cells,
                    "must be at most 200 with a static preload in [initial] (a dense solve over the nodes: 100 at order 4); use fewer cells",
                ));
            }
            // the static solve costs about increments x cells^3: 8 x 200^3 took 3.6 s
            let work = self.statics.increments as f64 * (self.nodes() as f64).powi(3);
            if work > MAX_STATIC_WORK {
                return Err(field_err(
                    "solver.static_increments",
                    format!("{} (with {} nodes)", self.statics.increments, self.nodes()),
                    "times cells^3 must stay below 8e7 for a static preload (about 10 s): use fewer increments or cells",
                ));
            }
        }
        if self.shape_snapshots > self.steps() + 1 {
            return Err(field_err(
                "output.shape_snapshots",
                self.shape_snapshots,
                "must not exceed the number of steps + 1 (one snapshot per step at most)",
            ));
        }
        if let Some(imaging) = &self.imaging {
            if self.drive.is_none() {
                return Err(field_err(
                    "imaging",
                    "a table",
                    "needs a [piezo] table: the scan is the driven fiber's",
                ));
            }
            imaging
                .windows(self.duration, self.dt)
                .map_err(|e| ScenarioError::Parse(e.to_string()))?;
        }
        if self.statics.increments == 0 || self.statics.increments > MAX_STATIC_INCREMENTS {
            return Err(field_err(
                "solver.static_increments",
                self.statics.increments,
                "must lie in 1..=10000",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
        [rod]
        length_m = 0.03
        radius_m = 126e-6
        youngs_modulus_pa = 9e9
        density_kg_m3 = 1930
    "#;

    /// Sizes are bounded before anything is computed: the step count, the cells (and those of
    /// a dense static preload), the static work, the snapshots.
    #[test]
    fn sizes_are_bounded_before_anything_runs() {
        let pre = "\n[initial]\ntip_force_n = [1e-6, 0.0, 0.0]";
        for (extra, needle) in [
            ("\n[discretization]\ncells = 1001", "discretization.cells"),
            (
                "\n[discretization]\ncells = 9223372036854775807",
                "discretization.cells",
            ),
            ("\n[time]\ndt_s = 1e-30", "1e7 time steps"),
            ("\n[time]\nduration_s = 1e9", "1e7 time steps"),
            (
                "\n[discretization]\ncells = 1000\n[time]\nduration_s = 10.0\ndt_s = 1e-5",
                "cells times steps",
            ),
            ("\n[output]\nshape_snapshots = 10000000", "shape_snapshots"),
            (
                "\n[solver]\nstatic_increments = 100000",
                "static_increments",
            ),
        ] {
            let e = Scenario::from_toml(&format!("{MIN}{extra}"), "x")
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{extra}: {e}");
        }
        for (extra, needle) in [
            (
                "\n[discretization]\ncells = 300",
                "at most 200 with a static preload",
            ),
            (
                "\n[discretization]\ncells = 40\n[solver]\nstatic_increments = 5000",
                "solver.static_increments",
            ),
        ] {
            let e = Scenario::from_toml(&format!("{MIN}{pre}{extra}"), "x")
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{extra}: {e}");
            // without the preload the same sizes are fine
            Scenario::from_toml(&format!("{MIN}{extra}"), "x").unwrap();
        }
    }

    #[test]
    fn the_paper_fiber_preset_is_table_ii_and_each_key_overrides_it() {
        let p = Scenario::from_toml("[rod]\npreset = \"paper_fiber\"", "x").unwrap();
        let r = &p.rod;
        assert_eq!((r.length, r.youngs_modulus, r.density), (0.03, 9e9, 1930.0));
        let area = std::f64::consts::PI * 126e-6_f64.powi(2);
        assert!((r.area - area).abs() < 1e-15 * area);
        assert!((r.shear_modulus - 9e9 / (2.0 * 1.17)).abs() < 1e-6);
        let q =
            Scenario::from_toml("[rod]\npreset = \"paper_fiber\"\nlength_m = 0.05", "x").unwrap();
        assert_eq!(q.rod.length, 0.05);
        assert_eq!(q.rod.youngs_modulus, 9e9);
        let e = Scenario::from_toml("[rod]\npreset = \"fibre\"", "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rod.preset") && e.contains("paper_fiber"), "{e}");
    }

    #[test]
    fn minimal_scenario_takes_the_documented_defaults() {
        let s = Scenario::from_toml(MIN, "x").unwrap();
        assert_eq!(s.cells, 20);
        assert_eq!(s.dt, 1e-4);
        assert_eq!(s.duration, 0.1);
        assert_eq!(s.initial, Preload::Rest);
    }

    #[test]
    fn errors_name_the_field_and_value() {
        let cases = [
            ("length_m = 0.03", "length_m = -0.03", "length_m"),
            ("length_m = 0.03", "length_m = nan", "length_m"),
            (
                "density_kg_m3 = 1930",
                "density_kg_m3 = 1930\ncolour = 3",
                "colour",
            ),
        ];
        for (from, to, needle) in cases {
            let text = MIN.replace(from, to);
            let e = Scenario::from_toml(&text, "x").unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
        let e = Scenario::from_toml(&format!("{MIN}\n[discretization]\ncells = 0"), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cells") && e.contains('0'), "{e}");
        let e = Scenario::from_toml(&format!("{MIN}\n[time]\ndt_s = -1e-4"), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("time.dt_s") && e.contains("-0.0001"), "{e}");
        let e = Scenario::from_toml(&format!("{MIN}\n[time]\ndt_s = 0.0"), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("time.dt_s"), "{e}");
        let e = Scenario::from_toml(&format!("{MIN}\n[rod.damping]\npreset = \"soft\""), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("preset") && e.contains("soft"), "{e}");
        let e = Scenario::from_toml("[rod\nlength_m = 1", "x")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("invalid scenario"), "{e}");
    }
}
