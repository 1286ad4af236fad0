//! An identification's experiments (a scenario and its measurements) and what can go wrong.

use super::data::DataSet;
use crate::scenario::Scenario;

/// An experiment: a scenario, its measurements, and whether it is used for fitting.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Name.
    pub name: String,
    /// The scenario simulated.
    pub scenario: Scenario,
    /// The measurements.
    pub data: DataSet,
    /// Used for identification (true) or only for validation.
    pub identification: bool,
}

/// An identification that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// A simulation failed.
    #[error("experiment `{experiment}`: simulation failed: {reason}")]
    Simulation {
        /// Experiment.
        experiment: String,
        /// Why.
        reason: String,
    },
    /// The data do not fit the experiment.
    #[error("experiment `{experiment}`: {reason}")]
    Data {
        /// Experiment.
        experiment: String,
        /// Why.
        reason: String,
    },
    /// A stop was requested (Ctrl-C) before the fit ended.
    #[error("interrupted after {simulations} simulations")]
    Interrupted {
        /// Simulations run before the stop.
        simulations: usize,
    },
    /// A fit setting out of its range.
    #[error("{field} {reason}")]
    Setting {
        /// The setting, e.g. `fit.fd_step`.
        field: &'static str,
        /// What is expected, with the value given.
        reason: String,
    },
    /// Bad parameter settings.
    #[error("parameter `{name}`: {reason}")]
    Parameter {
        /// Parameter.
        name: String,
        /// Why.
        reason: String,
    },
}
