//! A validated scenario's values, read-only (a change goes through its keys:
//! [`Scenario::with`]), and the text it was validated from.

use super::{Drive, ModelKind, Preload, Scenario};
use crate::integrate::MidpointSettings;
use crate::rod::{Rod, StaticLoads, StaticSettings};

/// A validated scenario's values, read-only: a change goes through its keys
/// ([`Scenario::with`]), so that it is validated as the file's own values are.
impl Scenario {
    /// Name of the run.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Free text.
    pub fn description(&self) -> &str {
        &self.description
    }
    /// The rod.
    pub fn rod(&self) -> &Rod {
        &self.rod
    }
    /// Number of cells (elements of the mixed scheme).
    pub fn cells(&self) -> usize {
        self.cells
    }
    /// The discretization in space (`[discretization] order`).
    pub fn scheme(&self) -> crate::rod::Scheme {
        self.scheme
    }
    /// Simulated time, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// How `dt` was chosen when `time.dt_s = "auto"`.
    pub fn dt_auto(&self) -> &Option<crate::plant::AutoStep> {
        &self.dt_auto
    }
    /// Initial state.
    pub fn initial(&self) -> &Preload {
        &self.initial
    }
    /// Loads during the run.
    pub fn loads(&self) -> &StaticLoads {
        &self.loads
    }
    /// Newton settings of the time stepper.
    pub fn solver(&self) -> &MidpointSettings {
        &self.solver
    }
    /// Settings of the static solver.
    pub fn statics(&self) -> &StaticSettings {
        &self.statics
    }
    /// Steps between two trajectory samples.
    pub fn record_every(&self) -> usize {
        self.record_every
    }
    /// Number of centerline snapshots over the run.
    pub fn shape_snapshots(&self) -> usize {
        self.shape_snapshots
    }
    /// The piezo drive, if the clamp is driven by the tube.
    pub fn drive(&self) -> &Option<Drive> {
        &self.drive
    }
    /// The tip controller, if the voltages are set by feedback.
    pub fn control(&self) -> &Option<crate::control::ClosedLoopSettings> {
        &self.control
    }
    /// The model of the scanner: full nonlinear, or reduced.
    pub fn model(&self) -> ModelKind {
        self.model
    }
    /// The image the scan makes, if asked for.
    pub fn imaging(&self) -> &Option<crate::imaging::ImagingSettings> {
        &self.imaging
    }
}

/// The text a scenario was validated from, its default name and the folder its files are read
/// from; empty for a scenario built in code. Two scenarios of equal values are equal whatever
/// their texts.
#[derive(Debug, Clone, Default)]
pub(crate) struct Source(pub(super) Option<std::sync::Arc<(String, String, std::path::PathBuf)>>);

impl PartialEq for Source {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}
