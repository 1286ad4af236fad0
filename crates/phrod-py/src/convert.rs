//! Python values into the library's: a scenario from a path or a dict (with `set=`
//! overrides), numpy arrays out.

use numpy::{PyArray1, PyArrayMethods};
use phrod::scenario::overrides::Override;
use phrod::scenario::{quoted, Scenario};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

use crate::bad;

/// A Python value as a TOML value (`at` names the key for the error message).
pub(crate) fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    use toml::Value;
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract::<bool>()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(Value::Integer(i)),
            Err(_) => Err(bad(format!(
                "scenario key `{at}`: the integer {} is out of range",
                obj.str()?
            ))),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(obj.extract::<f64>()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| bad(format!("scenario key `{at}`: table keys must be strings")))?;
            let path = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            if v.is_none() {
                continue;
            }
            table.insert(key, to_toml(&v, &path)?);
        }
        return Ok(Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(to_toml(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml(&plain, at);
        }
    }
    Err(bad(format!(
        "scenario key `{at}`: a {} cannot be written in a scenario (use numbers, strings, lists and dicts)",
        obj.get_type().name()?
    )))
}

/// Overrides from a dict of dotted key paths to values (`{"rod.length_m": 0.04}`).
pub(crate) fn overrides_of(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for (k, v) in set.iter() {
        let key: String = k
            .extract()
            .map_err(|_| bad("set: the keys must be dotted paths such as \"rod.length_m\""))?;
        let path: Vec<String> = key.split('.').map(str::to_string).collect();
        if path.iter().any(|p| p.is_empty()) {
            return Err(bad(format!(
                "set: {} is not a dotted key path",
                quoted(&key)
            )));
        }
        out.push(Override {
            path,
            value: to_toml(&v, &key)?,
        });
    }
    Ok(out)
}

/// A scenario from a path (str or os.PathLike) or a dict with the keys of a scenario file,
/// with the overrides `set` applied as `--set` applies them.
pub(crate) fn scenario_with(
    obj: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scenario> {
    let changes = overrides_of(set)?;
    if let Ok(d) = obj.cast::<PyDict>() {
        let value = to_toml(d.as_any(), "")?;
        let text = toml::to_string(&value).map_err(bad)?;
        let text = phrod::scenario::overrides::apply(&text, &changes).map_err(bad)?;
        return Scenario::from_toml_in(&text, "scenario", Path::new(".")).map_err(bad);
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        bad(format!(
            "scenario: expected a path to a TOML file or a dict, got a {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    Scenario::load_with(&path, &changes).map_err(bad)
}

pub(crate) fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

pub(crate) fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    flat: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let cols = flat.len().checked_div(rows).unwrap_or(0);
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows, cols])?
        .into_any())
}

pub(crate) fn points<'py>(py: Python<'py>, p: &[[f64; 3]]) -> PyResult<Bound<'py, PyAny>> {
    matrix(py, p.len(), p.iter().flatten().copied().collect())
}
