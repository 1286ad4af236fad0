//! `phrod._phrod`: the Python extension module of phrod. The Python package `phrod`
//! (`python/phrod/__init__.py`) wraps it; its API is documented in `docs/python.md` and in
//! the type stubs `python/phrod/_phrod.pyi`.
//!
//! Every entry point validates through the library (one-line messages that name the field and
//! the value), raises `phrod.PhrodError` (a `ValueError`) on bad input, converts a Rust panic
//! into a `RuntimeError` instead of letting it cross into Python, and releases the GIL while it
//! simulates.

use numpy::{PyArray1, PyArrayMethods};
use phrod::identify::{
    identify_with_progress, read_data, DataSet, Experiment, FitParameter, FitSettings,
    ParameterKind,
};
use phrod::rod::Shape;
use phrod::run::{Observer, RunOptions, RunStatus};
use phrod::scenario::overrides::Override;
use phrod::scenario::{quoted, Scenario};
use phrod::simulation::Sample;
use phrod::simulation::{Checkpoint, Simulation};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::ops::ControlFlow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

pyo3::create_exception!(
    _phrod,
    PhrodError,
    PyValueError,
    "Bad input to phrod, or a computation that failed on it; the message names the field and the value."
);

fn bad(e: impl std::fmt::Display) -> PyErr {
    PhrodError::new_err(phrod::message::compact_numbers(&e.to_string()))
}

/// Run `f`, turning a panic (a bug of phrod) into a RuntimeError.
fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(PyRuntimeError::new_err(format!(
                "internal error of phrod (please report it): {msg}"
            )))
        }
    }
}

// ---------------------------------------------------------------- scenarios from Python

/// A Python value as a TOML value (`at` names the key for the error message).
fn to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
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
fn overrides_of(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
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
fn scenario_with(obj: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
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

fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

fn matrix<'py>(py: Python<'py>, rows: usize, flat: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let cols = flat.len().checked_div(rows).unwrap_or(0);
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows, cols])?
        .into_any())
}

fn points<'py>(py: Python<'py>, p: &[[f64; 3]]) -> PyResult<Bound<'py, PyAny>> {
    matrix(py, p.len(), p.iter().flatten().copied().collect())
}

// ---------------------------------------------------------------- run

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
fn run<'py>(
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
        let columns = Sample::columns(s.drive.is_some(), s.control.is_some());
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
        let (status, message) = match &summary.status {
            RunStatus::Completed => ("completed", String::new()),
            RunStatus::Stopped => ("stopped", String::new()),
            RunStatus::Interrupted => ("interrupted", String::new()),
            RunStatus::Failed(m) => ("failed", m.to_string()),
        };
        out.set_item("status", status)?;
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

// ---------------------------------------------------------------- Simulation

/// A checkpoint of a simulation: restoring it continues the run bit for bit.
#[pyclass(name = "State", module = "phrod", frozen)]
struct PyState {
    inner: Checkpoint,
}

#[pymethods]
impl PyState {
    /// The state vector (copy).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.inner.state())
    }
    /// Time of the checkpoint, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    fn __repr__(&self) -> String {
        format!(
            "phrod.State(time={} s, steps={}, {} states)",
            self.inner.time(),
            self.inner.steps(),
            self.inner.state().len()
        )
    }
}

/// A stepping simulation of a scenario.
#[pyclass(name = "Simulation", module = "phrod")]
struct PySimulation {
    inner: Simulation,
}

fn sim_err(e: phrod::simulation::SimulationError) -> PyErr {
    bad(e)
}

#[pymethods]
impl PySimulation {
    /// A simulation of the scenario at `path` (TOML), or of a dict with its keys.
    #[new]
    #[pyo3(signature = (scenario, set=None))]
    fn new(scenario: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        guarded(|| {
            let s = scenario_with(scenario, set)?;
            let py = scenario.py();
            let inner = py.detach(|| Simulation::new(&s)).map_err(sim_err)?;
            Ok(Self { inner })
        })
    }
    /// A simulation of the scenario file at `path`.
    #[staticmethod]
    #[pyo3(signature = (path, set=None))]
    fn from_toml(path: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::new(path, set)
    }
    /// A simulation of a scenario given as a dict with the keys of a scenario file.
    #[staticmethod]
    #[pyo3(signature = (scenario, set=None))]
    fn from_dict(scenario: &Bound<'_, PyDict>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::new(scenario.as_any(), set)
    }
    /// Take one step; inputs given here are set by name first and held until set again.
    #[pyo3(signature = (voltage=None, tip_force=None, piezo_force=None))]
    fn step(
        &mut self,
        voltage: Option<[f64; 2]>,
        tip_force: Option<[f64; 3]>,
        piezo_force: Option<[f64; 2]>,
    ) -> PyResult<()> {
        guarded(|| {
            self.set(voltage, tip_force, piezo_force)?;
            self.inner.step().map_err(sim_err)?;
            Ok(())
        })
    }
    /// Set inputs by name without stepping.
    #[pyo3(signature = (voltage=None, tip_force=None, piezo_force=None))]
    fn set_inputs(
        &mut self,
        voltage: Option<[f64; 2]>,
        tip_force: Option<[f64; 3]>,
        piezo_force: Option<[f64; 2]>,
    ) -> PyResult<()> {
        self.set(voltage, tip_force, piezo_force)
    }
    /// Hand every input back to the scenario's schedule (signals or controller).
    fn use_schedule(&mut self) {
        self.inner.use_schedule();
    }
    /// Step to the step nearest `t` (s), with the GIL released (taken back every 1000 steps
    /// to run Python's signal handlers: Ctrl-C stops it); returns the steps taken.
    fn run_until(&mut self, py: Python<'_>, t: f64) -> PyResult<u64> {
        guarded(|| {
            let mut left = self.inner.steps_to(t).map_err(sim_err)?;
            let start = self.inner.steps();
            while left > 0 {
                let chunk = left.min(1000);
                let inner = &mut self.inner;
                py.detach(|| (0..chunk).try_for_each(|_| inner.step().map(|_| ())))
                    .map_err(sim_err)?;
                left -= chunk;
                py.check_signals()?;
            }
            Ok(self.inner.steps() - start)
        })
    }
    /// Time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    /// Tip position (x, y, z), global frame, m.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.tip_position())
    }
    /// Tip displacement from rest (x, y, z), m.
    #[getter]
    fn tip_displacement<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.tip_displacement())
    }
    /// Tip velocity (x, y, z), global frame, m/s.
    #[getter]
    fn tip_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.tip_velocity())
    }
    /// Tube position and velocity (x, y, vx, vy), m and m/s; None on a fixed clamp.
    #[getter]
    fn piezo<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.piezo().map(|p| array(py, &p))
    }
    /// Applied voltages over the last step (x, y), V.
    #[getter]
    fn voltage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.applied_voltage())
    }
    /// Voltages at the tube over the last step (x, y), V: the applied ones after the
    /// `[compensation]` feedforward (the same without one).
    #[getter]
    fn tube_voltage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.tube_voltage())
    }
    /// The energy ledger: stored, dissipated, supplied (J), balance_error (J) and
    /// supplied_by_port (dict, J).
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.inner.ledger();
        let d = PyDict::new(py);
        d.set_item("stored", l.stored)?;
        d.set_item("initial", l.initial)?;
        d.set_item("dissipated", l.dissipated)?;
        d.set_item("supplied", l.total_supplied())?;
        d.set_item("balance_error", l.balance_error())?;
        let ports = PyDict::new(py);
        for (p, s) in l.ports.iter().zip(&l.supplied) {
            ports.set_item(p, *s)?;
        }
        d.set_item("supplied_by_port", ports)?;
        Ok(d)
    }
    /// Newton statistics of the last step: iterations, residual, refreshed_jacobian,
    /// balance_residual_j.
    #[getter]
    fn last_step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.last_step();
        let d = PyDict::new(py);
        d.set_item("iterations", s.iterations)?;
        d.set_item("residual", s.residual)?;
        d.set_item("refreshed_jacobian", s.refreshed_jacobian)?;
        d.set_item("balance_residual_j", s.balance_residual_j)?;
        Ok(d)
    }
    /// Centerline points (clamp, nodes, tip) x 3, global frame, m.
    #[getter]
    fn centerline<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let shape = self.inner.shape();
        let p: Vec<[f64; 3]> = shape.positions.iter().map(|v| [v.x, v.y, v.z]).collect();
        points(py, &p)
    }
    /// The current values in the columns of `trajectory.csv` (dict column -> float).
    fn sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.sample();
        let sc = self.inner.scenario();
        let d = PyDict::new(py);
        let columns = Sample::columns(sc.drive.is_some(), sc.control.is_some());
        for (c, v) in columns.iter().zip(s.row(self.inner.rest_tip_position())) {
            d.set_item(*c, v)?;
        }
        Ok(d)
    }
    /// The full state as a checkpoint (get), or restore a checkpoint / set a state vector
    /// (set: a `State` continues bit for bit; an array starts the ledger anew).
    #[getter]
    fn state(&self) -> PyState {
        PyState {
            inner: self.inner.checkpoint(),
        }
    }
    #[setter]
    fn set_state(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        if let Ok(cp) = value.cast::<PyState>() {
            return self.inner.restore(&cp.get().inner).map_err(sim_err);
        }
        let x: Vec<f64> = value
            .extract()
            .map_err(|_| bad("state: expected a phrod.State or a 1-D array of floats"))?;
        self.inner.set_state(&x).map_err(sim_err)
    }
    /// A checkpoint (the same as reading `state`).
    fn checkpoint(&self) -> PyState {
        self.state()
    }
    /// Restore a checkpoint.
    fn restore(&mut self, state: &Bound<'_, PyState>) -> PyResult<()> {
        self.inner.restore(&state.get().inner).map_err(sim_err)
    }
    fn __repr__(&self) -> String {
        let s = self.inner.scenario();
        format!(
            "phrod.Simulation('{}', {} cells, dt={} s, t={} s, {})",
            s.name,
            s.cells,
            s.dt,
            self.inner.time(),
            if s.drive.is_some() {
                "on the piezo tube"
            } else {
                "fixed clamp"
            }
        )
    }
}

impl PySimulation {
    fn set(
        &mut self,
        voltage: Option<[f64; 2]>,
        tip_force: Option<[f64; 3]>,
        piezo_force: Option<[f64; 2]>,
    ) -> PyResult<()> {
        if let Some(v) = voltage {
            self.inner.set_voltage(v).map_err(sim_err)?;
        }
        if let Some(f) = tip_force {
            self.inner.set_tip_force(f).map_err(sim_err)?;
        }
        if let Some(f) = piezo_force {
            self.inner.set_piezo_force(f).map_err(sim_err)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- analyses

/// Modes of the linearized rod (fixed clamp): dict with frequencies_hz, damping_ratios,
/// kinds, energy_shares (modes x 6), s_m and shapes (modes x points x 3).
#[pyfunction]
#[pyo3(signature = (scenario, count=10, preloaded=false, set=None))]
fn modes<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    count: usize,
    preloaded: bool,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let modes = py
            .detach(|| phrod::analysis::modes(&s, preloaded))
            .map_err(bad)?;
        let modes: Vec<_> = modes.into_iter().take(count).collect();
        let d = PyDict::new(py);
        let f: Vec<f64> = modes.iter().map(|m| m.frequency_hz).collect();
        let z: Vec<f64> = modes.iter().map(|m| m.damping_ratio).collect();
        let kinds: Vec<String> = modes
            .iter()
            .map(|m| {
                serde_json::to_value(m.kind)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default()
            })
            .collect();
        d.set_item("frequencies_hz", array(py, &f))?;
        d.set_item("damping_ratios", array(py, &z))?;
        d.set_item("kinds", kinds)?;
        d.set_item(
            "energy_shares",
            matrix(
                py,
                modes.len(),
                modes.iter().flat_map(|m| m.energy_shares).collect(),
            )?,
        )?;
        let s_m = modes.first().map(|m| m.s.clone()).unwrap_or_default();
        let n = s_m.len();
        d.set_item("s_m", array(py, &s_m))?;
        let flat: Vec<f64> = modes
            .iter()
            .flat_map(|m| m.displacement.iter().flatten().copied())
            .collect();
        d.set_item(
            "shapes",
            PyArray1::from_vec(py, flat).reshape([modes.len(), n, 3])?,
        )?;
        d.set_item(
            "euler_bernoulli_first_hz",
            s.rod.first_bending_frequency_hz(),
        )?;
        Ok(d)
    })
}

/// Static equilibrium under the scenario's [initial] loads (fixed clamp, large deflection).
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
fn statics<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let st = py.detach(|| phrod::analysis::statics(&s)).map_err(bad)?;
        let p = st.shape.tip_position();
        let r = st.shape.tip_frame();
        let d = PyDict::new(py);
        d.set_item("tip_position_m", array(py, &[p.x, p.y, p.z]))?;
        d.set_item(
            "tip_displacement_m",
            array(py, &[p.x, p.y, p.z - s.rod.length]),
        )?;
        let rot: Vec<f64> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| r[(i, j)])
            .collect();
        d.set_item("tip_rotation", matrix(py, 3, rot)?)?;
        d.set_item("s_m", array(py, &st.shape.s))?;
        let c: Vec<[f64; 3]> = st.shape.positions.iter().map(|v| [v.x, v.y, v.z]).collect();
        d.set_item("centerline_m", points(py, &c)?)?;
        d.set_item("tip_force_n", array(py, &st.loads.tip_force))?;
        d.set_item("tip_moment_nm", array(py, &st.loads.tip_moment))?;
        d.set_item("gravity_m_s2", array(py, &st.loads.gravity))?;
        Ok(d)
    })
}

/// Frequency response of tip and tube per commanded volt, linearized at rest.
#[pyfunction]
#[pyo3(signature = (scenario, f_from=1.0, f_to=5000.0, points=400, set=None))]
fn bode<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    f_from: f64,
    f_to: f64,
    points: usize,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let b = py
            .detach(|| phrod::analysis::bode(&s, f_from, f_to, points))
            .map_err(bad)?;
        let d = PyDict::new(py);
        d.set_item("frequency_hz", array(py, &b.frequencies_hz))?;
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            for (what, r) in [("tip", &b.tip[axis]), ("piezo", &b.piezo[axis])] {
                let mag: Vec<f64> = r.iter().map(|p| p.magnitude).collect();
                let ph: Vec<f64> = r.iter().map(|p| p.phase_deg).collect();
                d.set_item(format!("{what}_{name}_magnitude_m_per_v"), array(py, &mag))?;
                d.set_item(format!("{what}_{name}_phase_deg"), array(py, &ph))?;
            }
        }
        let f: Vec<f64> = b.coupled_modes.iter().map(|m| m.frequency_hz).collect();
        let z: Vec<f64> = b.coupled_modes.iter().map(|m| m.damping_ratio).collect();
        d.set_item("coupled_modes_hz", array(py, &f))?;
        d.set_item("coupled_damping_ratios", array(py, &z))?;
        Ok(d)
    })
}

// ---------------------------------------------------------------- identification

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
fn identify(
    py: Python<'_>,
    experiments: &Bound<'_, PyList>,
    parameters: &Bound<'_, PyList>,
    max_evaluations: Option<usize>,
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
        let mut params = Vec::new();
        for (i, p) in parameters.iter().enumerate() {
            let what = format!("parameters[{i}]");
            let p = p
                .cast::<PyDict>()
                .map_err(|_| bad(format!("{what}: expected a dict")))?;
            let name: String = item(p, "name", &what)?
                .extract()
                .map_err(|_| bad(format!("{what}.name: expected a string")))?;
            let kind = ParameterKind::from_name(&name).ok_or_else(|| {
                bad(format!(
                    "{what}.name: unknown parameter {}",
                    phrod::scenario::quoted(&name)
                ))
            })?;
            let num = |key: &str| -> PyResult<f64> {
                item(p, key, &what)?
                    .extract()
                    .map_err(|_| bad(format!("{what}.{key}: expected a number")))
            };
            let log = match p.get_item("scale")? {
                None => kind.is_damping(),
                Some(s) => match s.extract::<String>().as_deref() {
                    Ok("log") => true,
                    Ok("linear") => false,
                    _ => return Err(bad(format!("{what}.scale: must be \"log\" or \"linear\""))),
                },
            };
            params.push(FitParameter {
                kind,
                initial: num("initial")?,
                lower: num("lower")?,
                upper: num("upper")?,
                log,
            });
        }
        let mut settings = FitSettings::default();
        if let Some(m) = max_evaluations {
            settings.max_evaluations = m;
        }
        if let Some(h) = fd_step {
            settings.fd_step = h;
        }
        settings.check().map_err(bad)?;
        let report = py
            .detach(|| identify_with_progress(&list, &params, &settings, &|_, _| {}))
            .map_err(bad)?;
        serde_json::to_string(&report).map_err(bad)
    })
}

/// The plant linearized about rest (or the preload): dict of numpy arrays J, R, Q, G, A, B,
/// C, D, the names and units of states, pH inputs, inputs and outputs, and the structure
/// check.
#[pyfunction]
#[pyo3(signature = (scenario, preloaded=false, set=None))]
fn linearize<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    preloaded: bool,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let lin = py
            .detach(|| phrod::linear::linearize(&s, preloaded))
            .map_err(bad)?;
        let check = lin.check().map_err(bad)?;
        let d = PyDict::new(py);
        for (name, m) in [
            ("J", &lin.j),
            ("R", &lin.r),
            ("G", &lin.g),
            ("A", &lin.a),
            ("B", &lin.b),
            ("C", &lin.c),
            ("D", &lin.d),
        ] {
            let flat: Vec<f64> = (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect();
            let cols = m.ncols();
            d.set_item(
                name,
                PyArray1::from_vec(py, flat).reshape([m.nrows(), cols])?,
            )?;
        }
        d.set_item("Q", array(py, &lin.q))?;
        d.set_item("about", lin.about)?;
        for (key, signals) in [
            ("states", &lin.states),
            ("ph_inputs", &lin.ph_inputs),
            ("inputs", &lin.inputs),
            ("outputs", &lin.outputs),
        ] {
            let names: Vec<&str> = signals.iter().map(|x| x.name.as_str()).collect();
            let units: Vec<&str> = signals.iter().map(|x| x.unit.as_str()).collect();
            d.set_item(format!("{}_names", key.trim_end_matches('s')), names)?;
            d.set_item(format!("{}_units", key.trim_end_matches('s')), units)?;
        }
        let c = PyDict::new(py);
        c.set_item("skew_error", check.skew_error)?;
        c.set_item("r_min_over_max_eigenvalue", check.r_min_over_max_eigenvalue)?;
        c.set_item("q_min", check.q_min)?;
        d.set_item("structure", c)?;
        Ok(d)
    })
}

/// The sampled loop linearized at K~ = `k_tilde` N/m (default: the scenario's): the report
/// of `phrod margins` (eigenvalues, margins per axis) as a dict, and with `limit_range`
/// (lo, hi) in N/m the K~ where the loop changes stability in it.
#[pyfunction]
#[pyo3(signature = (scenario, k_tilde=None, limit_range=None, set=None))]
fn margins<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    k_tilde: Option<f64>,
    limit_range: Option<(f64, f64)>,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<String> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        py.detach(|| -> Result<String, String> {
            let lin = phrod::margins::SampledLoop::new(&s).map_err(|e| e.to_string())?;
            let k = k_tilde.unwrap_or_else(|| lin.k_tilde());
            let report = lin.report(k).map_err(|e| e.to_string())?;
            let limit = match limit_range {
                Some((lo, hi)) => {
                    if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo) {
                        return Err(format!(
                            "limit_range = ({lo}, {hi}): expected 0 < lo < hi, in N/m"
                        ));
                    }
                    lin.stability_limit(lo, hi).map_err(|e| e.to_string())?
                }
                None => None,
            };
            serde_json::to_string(&serde_json::json!({
                "loop": report,
                "stability_limit_k_tilde_n_per_m": limit,
            }))
            .map_err(|e| e.to_string())
        })
        .map_err(bad)
    })
}

// ---------------------------------------------------------------- sweeps

/// A sweep file: its points, their parameters, and the evaluation of one point (what each
/// task of `phrod sweep` runs), for mapping points over a cluster from Python.
#[pyclass(name = "Sweep", module = "phrod", frozen)]
struct PySweep {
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

/// The extension module.
#[pymodule]
fn _phrod(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PhrodError", m.py().get_type::<PhrodError>())?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PySweep>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(statics, m)?)?;
    m.add_function(wrap_pyfunction!(bode, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add_function(wrap_pyfunction!(margins, m)?)?;
    Ok(())
}
