//! `phrod.identify`: an identification config (dict) with its measurements.

use crate::convert::{scenario_with, to_toml};
use crate::{bad, guarded};
use phrod::identify::{identify_with_progress, read_data, DataSet, Experiment, IdentifyConfig};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Measured data from a CSV path or a dict of column -> array (`time_s` and `tip_x_um` etc.).
fn data_of(obj: &Bound<'_, PyAny>, experiment: &str) -> PyResult<DataSet> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut columns = Vec::new();
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                bad(format!(
                    "experiment `{experiment}`: data column names must be strings"
                ))
            })?;
            let values: Vec<f64> = v.extract().map_err(|_| {
                bad(format!(
                    "experiment `{experiment}`: data column `{name}` must be a 1-D array of numbers"
                ))
            })?;
            columns.push((name, values));
        }
        return DataSet::from_columns(&columns)
            .map_err(|e| bad(format!("experiment `{experiment}`: data: {e}")));
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        bad(format!(
            "experiment `{experiment}`: data must be a CSV path or a dict of arrays"
        ))
    })?;
    let text = std::fs::read_to_string(&path).map_err(|e| {
        bad(format!(
            "experiment `{experiment}`: cannot read measured data {}: {e}",
            path.display()
        ))
    })?;
    read_data(&text, &path.display().to_string()).map_err(bad)
}

fn item<'py>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| bad(format!("{what}: missing key `{key}`")))
}

/// Fit parameters to measured data (Levenberg-Marquardt). `experiments`: list of dicts with
/// name, scenario (path or dict), data (CSV path or dict of arrays) and optional role
/// ("identification" or "validation"); `parameters`: list of dicts with name, initial, lower,
/// upper and optional scale ("log" or "linear"). Returns the report as a JSON string.
#[pyfunction]
#[pyo3(signature = (experiments, parameters, max_evaluations=None, fd_step=None))]
pub(crate) fn identify(
    py: Python<'_>,
    experiments: &Bound<'_, PyList>,
    parameters: &Bound<'_, PyList>,
    max_evaluations: Option<i64>,
    fd_step: Option<f64>,
) -> PyResult<String> {
    guarded(|| {
        let mut list = Vec::new();
        for (i, e) in experiments.iter().enumerate() {
            let what = format!("experiments[{i}]");
            let e = e
                .cast::<PyDict>()
                .map_err(|_| bad(format!("{what}: expected a dict")))?;
            let name: String = item(e, "name", &what)?
                .extract()
                .map_err(|_| bad(format!("{what}.name: expected a string")))?;
            let scenario = scenario_with(&item(e, "scenario", &what)?, None)
                .map_err(|err| bad(format!("experiment `{name}`: {err}")))?;
            let data = data_of(&item(e, "data", &what)?, &name)?;
            let role: String = match e.get_item("role")? {
                None => "identification".into(),
                Some(r) => r
                    .extract()
                    .map_err(|_| bad(format!("{what}.role: expected a string")))?,
            };
            let identification = match role.as_str() {
                "identification" => true,
                "validation" => false,
                other => {
                    return Err(bad(format!(
                        "experiment `{name}`: role must be \"identification\" or \"validation\", got {}",
                        phrod::scenario::quoted(other)
                    )))
                }
            };
            list.push(Experiment {
                name,
                scenario,
                data,
                identification,
            });
        }
        // the parameters and settings go through the config file's own reader
        let entries = parameters
            .iter()
            .enumerate()
            .map(|(i, p)| match to_toml(&p, &format!("parameters[{i}]"))? {
                toml::Value::Table(t) => Ok(t),
                _ => Err(bad(format!("parameters[{i}]: expected a dict"))),
            })
            .collect::<PyResult<Vec<_>>>()?;
        let mut fit = toml::Table::new();
        if let Some(m) = max_evaluations {
            fit.insert("max_evaluations".into(), toml::Value::Integer(m));
        }
        if let Some(h) = fd_step {
            fit.insert("fd_step".into(), toml::Value::Float(h));
        }
        let (params, settings) = IdentifyConfig::parameters_from(&entries, &fit).map_err(bad)?;
        let report = py
            .detach(|| identify_with_progress(&list, &params, &settings, &|_, _| {}))
            .map_err(bad)?;
        serde_json::to_string(&report).map_err(bad)
    })
}
