//! Python values into the library's: a scenario from a path or a dict (with `set=`
//! overrides), numpy arrays out.

use numpy::{PyArray1, PyArrayMethods};
use phrod::scenario::overrides::Override;
use phrod::scenario::{quoted, Scenario};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

use crate::bad;

/// Deepest nesting of tables and lists in a scenario given as a dict (a scenario file nests
/// four deep; a dict that contains itself would recurse forever).
pub(crate) const MAX_DEPTH: usize = 32;

/// A Python value as a TOML value (`at` names the key for the error message).
pub(crate) fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    to_toml_at(obj, at, 0)
}

fn to_toml_at(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<toml::Value> {
    use toml::Value;
    if depth > MAX_DEPTH {
        return Err(bad(format!(
            "scenario key `{at}`: nested more than {MAX_DEPTH} deep (does a dict or list contain itself?)"
        )));
    }
    if obj.is_none() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "scenario key `{at}`: None is not a value; leave the key out to use its default"
        )));
    }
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
            table.insert(key, to_toml_at(&v, &path, depth + 1)?);
        }
        return Ok(Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(to_toml_at(&v?, &format!("{at}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml_at(&plain, at, depth + 1);
        }
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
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
        let toml::Value::Table(mut table) = to_toml(d.as_any(), "")? else {
            unreachable!("a dict is a table")
        };
        phrod::scenario::overrides::apply_to_table(&mut table, &changes).map_err(bad)?;
        return Scenario::from_table(&table, "scenario", Path::new(".")).map_err(bad);
    }
    Scenario::load_with(&path_of(obj)?, &changes).map_err(scenario_error)
}

/// A scenario argument that is not a dict: its path.
fn path_of(obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract().map_err(|_| {
        bad(format!(
            "scenario: expected a path to a TOML file or a dict, got a {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })
}

/// [`scenario_with`] and the text it was validated from (the overrides applied) with its
/// folder, for what perturbs a scenario's keys (the design check under uncertainty).
pub(crate) fn scenario_text_with(
    obj: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Scenario, String, PathBuf)> {
    let changes = overrides_of(set)?;
    if let Ok(d) = obj.cast::<PyDict>() {
        let toml::Value::Table(mut table) = to_toml(d.as_any(), "")? else {
            unreachable!("a dict is a table")
        };
        phrod::scenario::overrides::apply_to_table(&mut table, &changes).map_err(bad)?;
        let s = Scenario::from_table(&table, "scenario", Path::new(".")).map_err(bad)?;
        let text = toml::to_string(&table).map_err(bad)?;
        return Ok((s, text, PathBuf::from(".")));
    }
    let path = path_of(obj)?;
    let (s, text) = Scenario::load_with_text(&path, &changes).map_err(scenario_error)?;
    let dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    Ok((s, text, dir))
}

/// A scenario's error as Python's: a missing file is a `FileNotFoundError`, anything else a
/// `PhrodError`.
pub(crate) fn scenario_error(e: phrod::scenario::ScenarioError) -> PyErr {
    use phrod::scenario::ScenarioError;
    match &e {
        ScenarioError::Io { path, source } if source.kind() == std::io::ErrorKind::NotFound => {
            pyo3::exceptions::PyFileNotFoundError::new_err(format!(
                "scenario file {path} does not exist"
            ))
        }
        ScenarioError::Io { path, source } => {
            bad(format!("cannot read scenario file {path}: {source}"))
        }
        _ => bad(e),
    }
}

/// `N` numbers from a Python sequence (a tuple, a list, a numpy array) named `name` in the
/// messages: a `TypeError` for anything else, a text included (it is a sequence of letters).
pub(crate) fn numbers<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    use pyo3::exceptions::PyTypeError;
    let kind = || {
        obj.get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default()
    };
    let wanted = || {
        PyTypeError::new_err(format!(
            "{name} must be {N} numbers (a tuple, list or array), got a {}",
            kind()
        ))
    };
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(wanted());
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| wanted())?
        .collect::<PyResult<_>>()?;
    if items.len() != N {
        return Err(PyTypeError::new_err(format!(
            "{name} must be {N} numbers, got {} ({})",
            items.len(),
            kind()
        )));
    }
    let mut out = [0.0; N];
    for (i, item) in items.iter().enumerate() {
        if item.is_instance_of::<PyBool>() {
            return Err(PyTypeError::new_err(format!(
                "{name}[{i}] must be a number, got a bool"
            )));
        }
        out[i] = item.extract::<f64>().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name}[{i}] must be a number, got a {}",
                item.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
    }
    Ok(out)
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
