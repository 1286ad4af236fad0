//! Identification of damping and actuator parameters from measured data.
//!
//! ```
//! use phrod::identify::{identify, simulate_outputs, DataSet, Experiment, FitParameter, FitSettings, Measured, ParameterKind, Quantity};
//! use phrod::scenario::Scenario;
//! // "measurements": a 200 V step of a tube whose stiffness is 2.5e4 N/m
//! let text = r#"
//! [rod]
//! preset = "paper_fiber"
//! [discretization]
//! cells = 4
//! [time]
//! duration_s = 0.005
//! dt_s = 1e-5
//! [piezo]
//! stiffness_n_per_m = [2.5e4, 2.5e4]
//! [voltage]
//! x = { kind = "step", at_s = 0.0, after = 200.0 }
//! "#;
//! let truth = Scenario::from_toml(text, "truth").unwrap();
//! let time: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-5).collect();
//! let template = DataSet { time: time.clone(), signals: vec![Measured { quantity: Quantity::PiezoX, values: vec![] }] };
//! let values = simulate_outputs(&truth, &template, "truth").unwrap().remove(0);
//! let data = DataSet { time, signals: vec![Measured { quantity: Quantity::PiezoX, values }] };
//! // fit the stiffness from the paper's value
//! let model = Scenario::from_toml(&text.replace("stiffness_n_per_m = [2.5e4, 2.5e4]", ""), "model").unwrap();
//! let exp = Experiment { name: "step".into(), scenario: model, data, identification: true };
//! let k = FitParameter { kind: ParameterKind::PiezoStiffness, initial: 27571.3, lower: 1e3, upper: 1e6, log: false };
//! let report = identify(&[exp], &[k], &FitSettings::default()).unwrap();
//! assert!((report.parameters[0].value - 2.5e4).abs() < 1.0);
//! ```

pub mod config;
pub mod data;
mod experiment;
mod fit;
mod parameter;
mod simulate;

pub use config::{ConfigError, IdentifyConfig};
pub use data::{read_data, ColumnError, DataError, DataSet, Measured, Quantity};
pub use experiment::{Experiment, IdentifyError};
pub use fit::{
    candidate, identify, identify_with_hooks, identify_with_progress, ExperimentFit, FitReport,
    FitSettings, ParameterResult,
};
pub use parameter::{written, FitParameter, ParameterKind};
pub use simulate::{fit_percent, simulate_outputs, spread, synthesize};
