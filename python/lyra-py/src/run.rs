//! `lyra.run` and its result, `lyra.Run`: `lyra run` without the files, until `Run.write`.

use crate::source::Source;
use crate::{guarded, json_to_py, Progress, SimulationError};
use lyra_sim::run::{Finished, RunError};
use lyra_writers::Outputs;
use numpy::PyArray1;
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A finished run: the recorded time series, the figures of `summary.json`, the plan of a
/// keep-out slew, and the files of `lyra run` on request.
#[pyclass(module = "lyra", name = "Run", frozen)]
pub struct Run {
    finished: Finished,
}

/// Simulate a scenario to its end, with the GIL released.
///
/// `scenario` is a path (str or os.PathLike), TOML text (a str holding a newline or `=`) or
/// a dict shaped like the TOML file; text and dicts resolve relative paths against
/// `base_dir` (default: the working directory). `progress`, if given, is called with the
/// fraction done. Raises `lyra.ScenarioError` for a bad scenario and `lyra.SimulationError`
/// when the run stops early; that exception's `run` is the `lyra.Run` of what was recorded
/// until then (`run.summary["status"] == "failed"`, with `status_reason` and `status_t_s`). A guarantee the run broke (a keep-out zone entered, the Sun
/// past its limit) is no exception: `Run.violation` says what happened.
///
/// `max_output` (bytes, default 1 GiB) bounds the records: a run whose `timeseries.csv` would
/// pass it raises `lyra.ScenarioError` before it starts, naming the key that spaces them.
#[pyfunction]
#[pyo3(signature = (scenario, *, base_dir = None, progress = None, max_output = lyra_sim::run::DEFAULT_MAX_OUTPUT))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    base_dir: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
    max_output: u64,
) -> PyResult<Run> {
    let source = Source::from_py(scenario)?;
    let loaded = source.load(py, base_dir.as_deref())?;
    let progress = Progress::new(progress);
    let outcome = py.detach(|| {
        guarded(|| {
            Ok(lyra_sim::run::simulate_keeping(
                loaded,
                max_output,
                None,
                |f| progress.report(f),
            ))
        })
    })?;
    progress.finish()?;
    let finished = outcome.map_err(|e| match e {
        // The plant refused the scenario's numbers: bad input, as `lyra run` says (exit 2).
        RunError::Build(e) => crate::scenario_error(
            py,
            &lyra_sim::error::ScenarioError {
                file: source.name(),
                line: None,
                field: String::new(),
                value: None,
                message: e.to_string(),
                cause: None,
            },
        ),
        too_large @ RunError::TooLarge { field, .. } => crate::scenario_error(
            py,
            &lyra_sim::error::ScenarioError {
                file: source.name(),
                line: None,
                field: field.to_string(),
                value: None,
                message: too_large.to_string(),
                cause: None,
            },
        ),
        failed => SimulationError::new_err(failed.to_string()),
    })?;
    // A run that failed part-way raises, and the exception's `run` holds what it recorded
    // until then (its `summary["status"]` is "failed", with the reason and the time).
    if let lyra_sim::simulation::Ending::Failed { reason, .. } = &finished.ending {
        let err = SimulationError::new_err(format!("simulation failed: {reason}"));
        err.value(py)
            .setattr("run", Py::new(py, Run { finished })?)?;
        return Err(err);
    }
    Ok(Run { finished })
}

impl Source {
    /// How errors name the scenario.
    fn name(&self) -> String {
        match self {
            Source::File(p) => p.display().to_string(),
            Source::Text { file, .. } => file.clone(),
        }
    }
}

#[pymethods]
impl Run {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.finished.name
    }

    /// The column names of `timeseries.csv`, in its order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.finished.recording.columns.clone()
    }

    /// Column name → numpy array of the recorded samples: the numbers `timeseries.csv` holds,
    /// bit for bit.
    #[getter]
    fn timeseries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rec = &self.finished.recording;
        let out = PyDict::new(py);
        for name in &rec.columns {
            let column = rec.column(name).unwrap_or_default();
            out.set_item(name, PyArray1::from_vec(py, column))?;
        }
        Ok(out)
    }

    /// `summary.json`'s content as a dict (its `plots` list stays empty until `write`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let summary = self
            .finished
            .summary()
            .map_err(|e| crate::InternalError::new_err(e.to_string()))?;
        json_to_py(py, &summary)
    }

    /// A keep-out slew's plan (V(0), the zones' heights, merged zones, saddles, the
    /// certificate for the sampled, saturating loop), as `summary.json` holds it; None for
    /// other runs.
    #[getter]
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let summary = self
            .finished
            .summary()
            .map_err(|e| crate::InternalError::new_err(e.to_string()))?;
        match summary.get("slew").and_then(|s| s.get("plan")) {
            Some(plan) => json_to_py(py, plan).map(Some),
            None => Ok(None),
        }
    }

    /// The guarantee the run broke, in `lyra run`'s words (exit code 3 there), or None.
    #[getter]
    fn violation(&self) -> Option<String> {
        self.finished.violation()
    }

    /// Write the files `lyra run` writes (timeseries.csv, summary.json, plots, and as the
    /// run has them route GeoJSON and scene.glb) into `dir`, all or nothing. Raises OSError.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| {
            guarded(|| {
                self.finished
                    .write(&dir)
                    .map_err(|e| PyOSError::new_err(format!("writing {}: {e}", dir.display())))
            })
        })
    }

    /// The time series as a pandas DataFrame (pandas must be installed).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", self.columns())?;
        pandas.call_method("DataFrame", (self.timeseries(py)?,), Some(&kwargs))
    }

    fn __repr__(&self) -> String {
        let rec = &self.finished.recording;
        format!(
            "<lyra.Run {:?}: {} samples of {} columns{}>",
            &self.finished.name,
            rec.rows(),
            rec.columns.len(),
            if self.finished.violation().is_some() {
                ", with a violation"
            } else {
                ""
            }
        )
    }
}
