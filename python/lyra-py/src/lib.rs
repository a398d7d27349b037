//! `lyra._lyra`, the extension module of the Python package `lyra`: the same core as the CLI
//! (`lyra_sim::run`, `lyra_sim::answers`, `lyra_sim::campaign`), with no physics of its own.
//!
//! Every function releases the GIL while it simulates, so two Python threads run two
//! simulations at once; progress callbacks take the GIL back only to be called. No panic
//! crosses into Python: a panic in the core becomes `lyra.InternalError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

mod campaign;
mod run;
mod source;
mod tools;

create_exception!(
    lyra,
    ScenarioError,
    PyValueError,
    "A scenario or campaign is invalid. `file`, `line`, `field` and `value` locate the fault \
     (`line` and `value` may be None), and the message is the CLI's."
);
create_exception!(
    lyra,
    ArgumentError,
    PyValueError,
    "An argument is out of its domain; the message names it and its value."
);
create_exception!(
    lyra,
    SimulationError,
    PyRuntimeError,
    "A validated scenario stopped before its end (the message says why)."
);
create_exception!(
    lyra,
    InternalError,
    PyRuntimeError,
    "lyra's core failed where it should not have (a bug): please report the message."
);

/// A `lyra_sim` scenario error as `lyra.ScenarioError`, with its attributes.
pub(crate) fn scenario_error(py: Python<'_>, e: &lyra_sim::error::ScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    let set = || -> PyResult<()> {
        value.setattr("file", &e.file)?;
        value.setattr("line", e.line)?;
        value.setattr("field", &e.field)?;
        value.setattr("value", e.value.as_deref())?;
        value.setattr("reason", &e.message)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// Run `f`, turning a panic into `lyra.InternalError`.
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("a panic");
        Err(InternalError::new_err(format!(
            "lyra's core panicked: {what}"
        )))
    })
}

/// A JSON value as the Python object `json.loads` makes of it.
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    value: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    let text =
        serde_json::to_string(value).map_err(|e| InternalError::new_err(format!("JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// An optional progress callback, called with the fraction done (0 to 1) from whichever
/// thread simulates: at most about a hundred times, and always at the end. The first
/// exception it raises is kept and raised when the run returns.
pub(crate) struct Progress {
    callback: Option<Py<PyAny>>,
    last: Mutex<f64>,
    error: Mutex<Option<PyErr>>,
}

impl Progress {
    pub(crate) fn new(callback: Option<Py<PyAny>>) -> Self {
        Progress {
            callback,
            last: Mutex::new(f64::NEG_INFINITY),
            error: Mutex::new(None),
        }
    }

    pub(crate) fn report(&self, fraction: f64) {
        let Some(callback) = &self.callback else {
            return;
        };
        {
            let Ok(mut last) = self.last.lock() else {
                return;
            };
            if fraction < 1.0 && fraction - *last < 0.01 {
                return;
            }
            *last = fraction;
        }
        Python::attach(|py| {
            if let Err(e) = callback.call1(py, (fraction,)) {
                if let Ok(mut kept) = self.error.lock() {
                    kept.get_or_insert(e);
                }
            }
        });
    }

    /// The callback's first exception, if it raised one.
    pub(crate) fn finish(self) -> PyResult<()> {
        match self.error.into_inner() {
            Ok(Some(e)) => Err(e),
            _ => Ok(()),
        }
    }
}

/// lyra: Lyapunov-based spacecraft attitude control, from Python.
#[pymodule]
fn _lyra(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("METRICS", lyra_sim::campaign::METRICS.to_vec())?;
    m.add("DESAT_METRICS", lyra_sim::campaign::DESAT_METRICS.to_vec())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ArgumentError", py.get_type::<ArgumentError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add_class::<run::Run>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_columns, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_outputs, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_runs, m)?)?;
    m.add_function(wrap_pyfunction!(tools::bounds, m)?)?;
    m.add_function(wrap_pyfunction!(tools::design, m)?)?;
    m.add_function(wrap_pyfunction!(tools::desat_solve, m)?)?;
    Ok(())
}
