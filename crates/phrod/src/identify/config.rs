//! The identification config file (TOML): `[[experiment]]` (name, scenario file, data file,
//! role), `[[parameter]]` (name, initial, lower, upper, scale) and `[fit]`; validated into
//! the experiments, parameters and settings of [`super::identify`]. Files are read relative
//! to the config's folder. Every key is documented in `docs/identify.md`.

use super::{read_data, Experiment, FitParameter, FitSettings, ParameterKind};
use crate::scenario::{quoted, Scenario};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    #[serde(default)]
    experiment: Vec<RawExperiment>,
    #[serde(default)]
    parameter: Vec<RawParameter>,
    #[serde(default)]
    fit: RawFit,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    name: String,
    scenario: String,
    data: String,
    role: Option<Role>,
}

/// What an experiment is used for.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum Role {
    Identification,
    Validation,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    /// The parameter's scenario key (`key`, or `name` for the older names).
    #[serde(alias = "key")]
    name: String,
    initial: f64,
    lower: f64,
    upper: f64,
    scale: Option<Scale>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum Scale {
    Log,
    Linear,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFit {
    max_evaluations: Option<i64>,
    fd_step: Option<f64>,
}

/// A validated identification config.
#[derive(Debug, Clone)]
pub struct IdentifyConfig {
    /// The experiments with their scenarios and data.
    pub experiments: Vec<Experiment>,
    /// The parameters to fit.
    pub parameters: Vec<FitParameter>,
    /// The fit settings.
    pub settings: FitSettings,
}

/// A config that cannot be used; the message names the file, the entry and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("identification config {path}: {reason}")]
pub struct ConfigError {
    /// The config file.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

impl IdentifyConfig {
    /// Read and validate the config at `path`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let err = |reason: String| ConfigError {
            path: path.display().to_string(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        Self::parse(&text, dir).map_err(err)
    }

    /// Parse and validate config text; files are read relative to `dir`.
    pub fn from_toml_in(text: &str, dir: &Path) -> Result<Self, ConfigError> {
        Self::parse(text, dir).map_err(|reason| ConfigError {
            path: format!("(text, files from {})", dir.display()),
            reason,
        })
    }

    fn parse(text: &str, dir: &Path) -> Result<Self, String> {
        let raw: RawConfig =
            toml::from_str(text).map_err(|e| crate::scenario::toml_message(text, &e))?;
        if raw.experiment.is_empty() {
            return Err("no [[experiment]] given".into());
        }
        let mut experiments = Vec::new();
        for e in &raw.experiment {
            let scenario = Scenario::load(&dir.join(&e.scenario))
                .map_err(|s| format!("experiment {}: {s}", quoted(&e.name)))?;
            let data_path = dir.join(&e.data);
            let data_text = std::fs::read_to_string(&data_path).map_err(|io| {
                format!(
                    "experiment {}: cannot read measured data {}: {io}",
                    quoted(&e.name),
                    data_path.display()
                )
            })?;
            let data = read_data(&data_text, &data_path.display().to_string())
                .map_err(|d| format!("experiment {}: {d}", quoted(&e.name)))?;
            experiments.push(Experiment {
                name: e.name.clone(),
                scenario,
                data,
                identification: e.role.unwrap_or(Role::Identification) == Role::Identification,
            });
        }
        let parameters = raw
            .parameter
            .iter()
            .enumerate()
            .map(|(i, p)| parameter(p, &format!("parameter[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
        let settings = settings(&raw.fit)?;
        super::fit::validate(&experiments, &parameters).map_err(|e| e.to_string())?;
        Ok(Self {
            experiments,
            parameters,
            settings,
        })
    }

    /// The parameters and fit settings of tables with a config's keys (`[[parameter]]`
    /// entries and `[fit]`, as a program gives them: Python's dicts), validated as the file's
    /// are; the experiments are checked against them when the fit starts.
    pub fn parameters_from(
        entries: &[toml::Table],
        fit: &toml::Table,
    ) -> Result<(Vec<FitParameter>, FitSettings), ConfigError> {
        let err = |reason: String| ConfigError {
            path: "phrod.identify".into(),
            reason,
        };
        let parameters = entries
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let at = format!("parameters[{i}]");
                let raw: RawParameter = toml::Value::Table(t.clone())
                    .try_into()
                    .map_err(|e| format!("{at}: {}", toml_reason(&e)))?;
                parameter(&raw, &at)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(err)?;
        let raw: RawFit = toml::Value::Table(fit.clone())
            .try_into()
            .map_err(|e| err(format!("fit: {}", toml_reason(&e))))?;
        Ok((parameters, settings(&raw).map_err(err)?))
    }
}

/// A serde error's message on one line, without the TOML position it has not got.
fn toml_reason(e: &toml::de::Error) -> String {
    e.message().trim().replace('\n', " ")
}

/// One `[[parameter]]` entry, `at` naming it in errors: its key (or older name), its start and
/// bounds, and its scale (damping in log space unless told).
fn parameter(p: &RawParameter, at: &str) -> Result<FitParameter, String> {
    let kind = ParameterKind::from_name(&p.name).ok_or_else(|| {
        format!(
            "{at}.key {} is not a parameter: expected one of the keys {} (or its older name)",
            quoted(&p.name),
            ParameterKind::ALL
                .iter()
                .map(|k| k.key())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let log = match p.scale {
        None => kind.is_damping(),
        Some(s) => s == Scale::Log,
    };
    Ok(FitParameter {
        kind,
        initial: p.initial,
        lower: p.lower,
        upper: p.upper,
        log,
    })
}

/// The `[fit]` settings, checked.
fn settings(raw: &RawFit) -> Result<FitSettings, String> {
    let mut settings = FitSettings::default();
    if let Some(m) = raw.max_evaluations {
        settings.max_evaluations = usize::try_from(m)
            .map_err(|_| format!("fit.max_evaluations must lie in 1..=100000, got {m}"))?;
    }
    if let Some(h) = raw.fd_step {
        settings.fd_step = h;
    }
    settings.check().map_err(|e| e.to_string())?;
    Ok(settings)
}
