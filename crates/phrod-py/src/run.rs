//! `phrod.run`: a scenario run to its end through `phrod::run`, its files optionally written.

use crate::convert::{array, scenario_with};
use crate::{bad, guarded};
use numpy::{PyArray1, PyArrayMethods};
use phrod::rod::Shape;
use phrod::run::{Observer, RunOptions, RunStatus};
use phrod::simulation::Sample;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// Keeps every sample and snapshot of a run, and stops it on a Python signal (Ctrl-C).
#[derive(Default)]
struct Keep {
    samples: Vec<Sample>,
    shapes: Vec<(f64, Shape)>,
    /// The exception of a signal handler (KeyboardInterrupt), which ends the run.
    signal: Option<PyErr>,
}

impl Observer for Keep {
    fn keep_going(&self) -> bool {
        self.signal.is_none()
    }
    fn on_progress(&mut self, _done: usize, _total: usize, _time: f64) {
        // every 256 steps: take the GIL for a moment to run Python's signal handlers
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.signal = Some(e);
        }
    }
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()> {
        self.samples.push(sample.clone());
        ControlFlow::Continue(())
    }
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        self.shapes.push((time, shape.clone()));
        ControlFlow::Continue(())
    }
}

/// Run a scenario (path or dict) to its end, as `phrod run` does (the same summary, and with
/// `out` the same files). Returns a dict with `trajectory` (column -> array), `summary_json`,
/// `status`, `shape_times_s`, `shape_s_m` and `shapes_m` (snapshots x points x 3).
#[pyfunction]
#[pyo3(signature = (scenario, set=None, out=None))]
pub(crate) fn run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    set: Option<&Bound<'py, PyDict>>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let (summary, keep) = py.detach(|| {
            let mut keep = Keep::default();
            let options = RunOptions::default();
            let summary = match &out {
                Some(dir) => phrod::run::run_to(dir, &s, &mut keep, &options).map_err(bad),
                None => phrod::run::run(&s, &mut keep, &options).map_err(bad),
            };
            (summary, keep)
        });
        let mut keep = keep;
        if let Some(e) = keep.signal.take() {
            return Err(e);
        }
        let summary = summary?;
        let columns = Sample::columns(s.drive().is_some(), s.control().is_some());
        let rest = summary.rest_tip_position_m;
        let rows: Vec<Vec<f64>> = keep.samples.iter().map(|p| p.row(rest)).collect();
        let trajectory = PyDict::new(py);
        for (j, c) in columns.iter().enumerate() {
            let col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            trajectory.set_item(*c, PyArray1::from_vec(py, col))?;
        }
        let out = PyDict::new(py);
        out.set_item("trajectory", trajectory)?;
        out.set_item("columns", columns)?;
        out.set_item(
            "summary_json",
            serde_json::to_string(&summary).map_err(bad)?,
        )?;
        let message = match &summary.status {
            RunStatus::Failed(m) => m.to_string(),
            _ => String::new(),
        };
        out.set_item("status", summary.status.name())?;
        out.set_item("message", message)?;
        let times: Vec<f64> = keep.shapes.iter().map(|(t, _)| *t).collect();
        out.set_item("shape_times_s", array(py, &times))?;
        let s_m = keep
            .shapes
            .first()
            .map(|(_, sh)| sh.s.clone())
            .unwrap_or_default();
        let n = s_m.len();
        out.set_item("shape_s_m", array(py, &s_m))?;
        let flat: Vec<f64> = keep
            .shapes
            .iter()
            .flat_map(|(_, sh)| sh.positions.iter().flat_map(|p| [p.x, p.y, p.z]))
            .collect();
        out.set_item(
            "shapes_m",
            PyArray1::from_vec(py, flat).reshape([keep.shapes.len(), n, 3])?,
        )?;
        Ok(out)
    })
}
