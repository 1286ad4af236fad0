//! `phrod.Sweep`: a parameter study on worker threads.

use crate::{bad, guarded};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A sweep file: its points, their parameters, and the evaluation of one point (what each
/// task of `phrod sweep` runs), for mapping points over a cluster from Python.
#[pyclass(name = "Sweep", module = "phrod", frozen)]
pub(crate) struct PySweep {
    inner: phrod::sweep::Sweep,
}

#[pymethods]
impl PySweep {
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        guarded(|| {
            Ok(PySweep {
                inner: phrod::sweep::Sweep::load(&path).map_err(bad)?,
            })
        })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// Name of the sweep.
    #[getter]
    fn name(&self) -> String {
        self.inner.spec.name.clone()
    }

    /// Hash of the sweep file and its base scenario.
    #[getter]
    fn fingerprint(&self) -> String {
        self.inner.fingerprint().to_string()
    }

    /// Names of the parameter columns.
    #[getter]
    fn parameter_columns(&self) -> Vec<String> {
        self.inner.parameter_columns()
    }

    /// Names of the metric columns.
    #[getter]
    fn metric_columns(&self) -> Vec<String> {
        self.inner.metric_columns()
    }

    /// The parameter values of a point, as TOML text each (`1000.0`, `[1.0, 2.0]`).
    fn parameter_texts(&self, index: usize) -> PyResult<Vec<String>> {
        self.check(index)?;
        let p = self.inner.parameters(index).map_err(bad)?;
        Ok(p.iter().map(phrod::sweep::results::toml_cell).collect())
    }

    /// Evaluate one point; the record as JSON text.
    fn evaluate_json(&self, py: Python<'_>, index: usize) -> PyResult<String> {
        self.check(index)?;
        guarded(|| {
            let r = py
                .detach(|| self.inner.evaluate(index, None))
                .map_err(bad)?;
            serde_json::to_string(&r).map_err(bad)
        })
    }

    /// `results.csv` of records given as JSON texts, exactly as `phrod sweep` writes it.
    fn results_csv(&self, records: Vec<String>) -> PyResult<String> {
        guarded(|| {
            let records = records
                .iter()
                .map(|t| serde_json::from_str::<phrod::sweep::Record>(t))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| bad(format!("not a point record of evaluate(): {e}")))?;
            let mut out = Vec::new();
            phrod::sweep::results::write_csv(&self.inner, &records, &mut out).map_err(bad)?;
            String::from_utf8(out).map_err(bad)
        })
    }
}

impl PySweep {
    fn check(&self, index: usize) -> PyResult<()> {
        if index >= self.inner.len() {
            return Err(bad(format!(
                "point index {index}: expected 0..{} (the sweep has {} points)",
                self.inner.len(),
                self.inner.len()
            )));
        }
        Ok(())
    }
}
