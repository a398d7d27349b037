//! `lyra.campaign`: a campaign's runs, or any part of them, on this machine's cores; and
//! `lyra.campaign_outputs`, which makes `runs.csv` and `report.json` from runs made anywhere
//! (the Dask driver's workers). A run depends on the seed and its index only, so the parts
//! make the whole campaign whatever the chunking.

use crate::{guarded, scenario_error, ArgumentError, Progress};
use lyra_sim::campaign::{self as lyra_campaign, Row};
use lyra_sim::error::CampaignError;
use lyra_sim::scenario::campaign::CampaignSpec;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

fn load(py: Python<'_>, spec: &std::path::Path) -> PyResult<CampaignSpec> {
    lyra_sim::scenario::campaign::load(spec).map_err(|e| scenario_error(py, &e))
}

fn campaign_error(py: Python<'_>, e: CampaignError) -> PyErr {
    match e {
        CampaignError::Base(e) => scenario_error(py, &e),
        other => ArgumentError::new_err(other.to_string()),
    }
}

/// A row as a dict keyed by `runs.csv`'s header: index, status, redraws, each dispersed
/// field's drawn value, each metric (None for a rejected run) and reason (None for a run
/// that ran).
fn row_dict<'py>(py: Python<'py>, spec: &CampaignSpec, row: &Row) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", row.index)?;
    d.set_item(
        "status",
        if row.outcome.is_ok() {
            "ok"
        } else {
            "rejected"
        },
    )?;
    d.set_item("redraws", row.redraws)?;
    for (dispersion, v) in spec.dispersions.iter().zip(&row.values) {
        d.set_item(&dispersion.field, v)?;
    }
    for (k, name) in lyra_campaign::metric_names(spec).iter().enumerate() {
        d.set_item(*name, row.outcome.as_ref().ok().and_then(|m| m.get(k)))?;
    }
    d.set_item("reason", row.outcome.as_ref().err())?;
    Ok(d)
}

/// A row back from its dict.
fn row_from(spec: &CampaignSpec, d: &Bound<'_, PyAny>) -> PyResult<Row> {
    let get = |key: &str| {
        d.get_item(key)
            .map_err(|_| ArgumentError::new_err(format!("rows: a row has no {key:?}")))
    };
    let index: usize = get("index")?.extract()?;
    let status: String = get("status")?.extract()?;
    let values = spec
        .dispersions
        .iter()
        .map(|disp| get(&disp.field)?.extract::<f64>())
        .collect::<PyResult<Vec<f64>>>()?;
    let outcome = if status == "ok" {
        lyra_campaign::metric_names(spec)
            .iter()
            .map(|name| get(name)?.extract::<f64>())
            .collect::<PyResult<Vec<f64>>>()
            .map(Ok)?
    } else {
        Err(get("reason")?
            .extract::<Option<String>>()?
            .unwrap_or_default())
    };
    Ok(Row {
        index,
        redraws: get("redraws")?.extract()?,
        values,
        outcome,
    })
}

/// Run the campaign `spec` (a campaign TOML path), or the runs `runs` of it (any iterable
/// of indices below its `runs`), on `threads` threads (0: all cores), with the GIL
/// released. Returns one dict per run in the order asked, keyed by `runs.csv`'s header
/// with the values it holds. `progress`, if given, is called with the fraction done.
#[pyfunction]
#[pyo3(signature = (spec, runs = None, *, threads = 0, progress = None))]
pub fn campaign<'py>(
    py: Python<'py>,
    spec: PathBuf,
    runs: Option<&Bound<'py, PyAny>>,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let spec = load(py, &spec)?;
    let indices: Vec<usize> = match runs {
        None => (0..spec.runs).collect(),
        Some(r) => r
            .try_iter()?
            .map(|i| i?.extract::<usize>())
            .collect::<PyResult<_>>()
            .map_err(|e| ArgumentError::new_err(format!("runs: indices from 0 on: {e}")))?,
    };
    let total = indices.len().max(1) as f64;
    let progress = Progress::new(progress);
    let outcome = py.detach(|| {
        guarded(|| {
            Ok(lyra_campaign::run_some(&spec, &indices, threads, |n| {
                progress.report(n as f64 / total)
            }))
        })
    })?;
    progress.finish()?;
    let (results, _) = outcome.map_err(|e| campaign_error(py, e))?;
    lyra_campaign::rows(&results)
        .iter()
        .map(|row| row_dict(py, &spec, row))
        .collect()
}

/// `runs.csv`'s text and `report.json`'s dict for the campaign `spec` from `rows` (dicts as
/// `lyra.campaign` returns them, in any order: they are written by index), run on
/// `threads` workers in `wall_s` seconds. Every run of the campaign must be there once.
#[pyfunction]
#[pyo3(signature = (spec, rows, *, threads, wall_s))]
pub fn campaign_outputs<'py>(
    py: Python<'py>,
    spec: PathBuf,
    rows: &Bound<'py, PyAny>,
    threads: usize,
    wall_s: f64,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let spec = load(py, &spec)?;
    let mut all = rows
        .try_iter()?
        .map(|d| row_from(&spec, &d?))
        .collect::<PyResult<Vec<Row>>>()?;
    all.sort_by_key(|r| r.index);
    let indices: Vec<usize> = all.iter().map(|r| r.index).collect();
    if indices != (0..spec.runs).collect::<Vec<_>>() {
        let missing = (0..spec.runs).find(|i| indices.binary_search(i).is_err());
        return Err(ArgumentError::new_err(match missing {
            Some(i) => format!("rows: run {i} of {} is missing", spec.runs),
            None => format!(
                "rows: {} rows for a campaign of {} runs (an index twice, or beyond)",
                all.len(),
                spec.runs
            ),
        }));
    }
    let report = lyra_campaign::report(&spec, &all, threads, wall_s);
    Ok((
        lyra_campaign::runs_csv(&spec, &all),
        crate::json_to_py(py, &report)?,
    ))
}

/// The number of runs the campaign `spec` holds (what to split into chunks).
#[pyfunction]
pub fn campaign_runs(py: Python<'_>, spec: PathBuf) -> PyResult<usize> {
    Ok(load(py, &spec)?.runs)
}
