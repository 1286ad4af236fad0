//! `phrod._phrod`: the Python extension module of phrod. The Python package `phrod`
//! (`python/phrod/__init__.py`) wraps it; its API is documented in `docs/python.md` and in
//! the type stubs `python/phrod/_phrod.pyi`.
//!
//! Every entry point validates through the library (one-line messages that name the field and
//! the value), raises `phrod.PhrodError` (a `ValueError`) on bad input, converts a Rust panic
//! into a `RuntimeError` instead of letting it cross into Python, and releases the GIL while it
//! simulates.

mod analysis;
mod convert;
mod identify;
mod run;
mod simulation;
mod sweep;

use analysis::{bode, linearize, margins, modes, statics};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use simulation::{PySimulation, PyState};
use std::panic::{catch_unwind, AssertUnwindSafe};
use sweep::PySweep;

pyo3::create_exception!(
    _phrod,
    PhrodError,
    PyValueError,
    "Bad input to phrod, or a computation that failed on it; the message names the field and the value."
);

pub(crate) fn bad(e: impl std::fmt::Display) -> PyErr {
    PhrodError::new_err(phrod::message::compact_numbers(&e.to_string()))
}

/// Run `f`, turning a panic (a bug of phrod) into a RuntimeError.
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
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

/// The extension module.
#[pymodule]
fn _phrod(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PhrodError", m.py().get_type::<PhrodError>())?;
    // the version of the Rust crates the extension was built from
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // how a run can end, for the documentation's check
    m.add("RUN_STATUSES", phrod::run::RunStatus::NAMES.to_vec())?;
    m.add_class::<PySimulation>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PySweep>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(statics, m)?)?;
    m.add_function(wrap_pyfunction!(bode, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add_function(wrap_pyfunction!(margins, m)?)?;
    Ok(())
}
