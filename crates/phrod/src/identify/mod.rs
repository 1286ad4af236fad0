//! Identification of damping and actuator parameters from measured data.

pub mod data;
mod fit;

pub use data::{read_data, DataError, DataSet, Measured, Quantity};
pub use fit::{
    fit_percent, identify, identify_with_progress, simulate_outputs, Experiment, ExperimentFit,
    FitParameter, FitReport, FitSettings, IdentifyError, ParameterKind, ParameterResult,
};
