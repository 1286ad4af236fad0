//! `phrod.Simulation` and `phrod.State`: the stepping simulation and its checkpoints.

use crate::convert::{array, numbers, points, scenario_with};
use crate::{bad, guarded};
use numpy::PyArray1;
use phrod::simulation::Sample;
use phrod::simulation::{Checkpoint, Simulation};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A checkpoint of a simulation: restoring it continues the run bit for bit.
#[pyclass(name = "State", module = "phrod", frozen)]
pub(crate) struct PyState {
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
pub(crate) struct PySimulation {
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
        voltage: Option<&Bound<'_, PyAny>>,
        tip_force: Option<&Bound<'_, PyAny>>,
        piezo_force: Option<&Bound<'_, PyAny>>,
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
        voltage: Option<&Bound<'_, PyAny>>,
        tip_force: Option<&Bound<'_, PyAny>>,
        piezo_force: Option<&Bound<'_, PyAny>>,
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
    /// Commanded voltages over the last step (x, y), V: the schedule's, the controller's or
    /// the program's, before the amplifier's gain and saturation.
    #[getter]
    fn commanded_voltage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner.commanded_voltage())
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
        let columns = Sample::columns(sc.drive().is_some(), sc.control().is_some());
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
            s.name(),
            s.cells(),
            s.dt(),
            self.inner.time(),
            if s.drive().is_some() {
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
        voltage: Option<&Bound<'_, PyAny>>,
        tip_force: Option<&Bound<'_, PyAny>>,
        piezo_force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        // (every argument read before any is set: a bad one changes nothing)
        let voltage = voltage.map(|v| numbers::<2>(v, "voltage")).transpose()?;
        let tip_force = tip_force
            .map(|v| numbers::<3>(v, "tip_force"))
            .transpose()?;
        let piezo_force = piezo_force
            .map(|v| numbers::<2>(v, "piezo_force"))
            .transpose()?;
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
