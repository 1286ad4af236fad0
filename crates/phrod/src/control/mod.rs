//! Tip control of the piezo-driven fiber (paper Section IV, docs/model.md, Control): controllers,
//! velocity estimators, references, disturbances, the sampled-data loop and its metrics.

mod closed_loop;
mod controller;
mod estimator;
mod internal_model;
mod metrics;
mod reference;
mod uncertainty;

pub use closed_loop::{
    ClosedLoop, ClosedLoopRecord, ClosedLoopSettings, ControlError, Disturbance, DisturbanceTarget,
    SensorNoise,
};
pub use controller::{closed_loop_energy, Controller, ControllerKind, Law};
pub use estimator::{filter_pole, observer_update_matrix, EstimatorKind, VelocityEstimator};
pub use internal_model::{InternalModel, RegulatorPhase};
pub use metrics::{
    periodic_tracking, step_metrics, tracking_metrics, AxisMetrics, FrequencyTracking,
    PeriodicTracking,
};
pub use reference::{spiral_points, Reference};
pub use uncertainty::{Bound, Range, Uncertain, UncertaintyBox};
