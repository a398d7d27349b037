//! `lyra.campaign`: a campaign's runs, or any part of them, on this machine's cores; and
//! `lyra.campaign_outputs`, which makes `runs.csv` and `report.json` from runs made anywhere
//! (the Dask driver's workers). A run depends on the seed and its index only, so the parts
//! make the whole campaign whatever the chunking.

use crate::{guarded, scenario_error, ArgumentError, Progress};
use lyra_sim::campaign::{self as lyra_campaign, Row};
use lyra_sim::error::CampaignError;
use lyra_sim::scenario::campaign::CampaignSpec;
use numpy::{PyArray1, PyReadonlyArray1};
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

/// The rows of the runs `runs` of the campaign `spec` (all of them if None), on `threads`
/// threads with the GIL released.
fn run_rows(
    py: Python<'_>,
    spec: &CampaignSpec,
    runs: Option<&Bound<'_, PyAny>>,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<Row>> {
    // Parts of a campaign are gathered into its whole (`campaign_outputs`), so the whole must
    // be one that can be held, whichever part is asked for.
    lyra_campaign::check_size(spec).map_err(|e| campaign_error(py, e))?;
    let indices: Vec<usize> = match runs {
        None => (0..spec.runs).collect(),
        Some(r) => asked_runs(py, spec, r)?,
    };
    let total = indices.len().max(1) as f64;
    let progress = Progress::new(progress);
    let outcome = py.detach(|| {
        guarded(|| {
            Ok(lyra_campaign::run_some(spec, &indices, threads, |n| {
                progress.report(n as f64 / total)
            }))
        })
    })?;
    progress.finish()?;
    let (results, _) = outcome.map_err(|e| campaign_error(py, e))?;
    Ok(lyra_campaign::rows(&results))
}

/// The run indices `runs` yields, each checked as it comes: below the campaign's runs, and no
/// more of them than it holds. An endless or huge iterable (`itertools.count()`,
/// `range(10**12)`) is then refused at its first index past the campaign, instead of being
/// read into memory until the process is killed.
fn asked_runs(
    py: Python<'_>,
    spec: &CampaignSpec,
    runs: &Bound<'_, PyAny>,
) -> PyResult<Vec<usize>> {
    let mut indices = Vec::new();
    for item in runs.try_iter()? {
        let index = item
            .and_then(|i| i.extract::<usize>())
            .map_err(|e| ArgumentError::new_err(format!("runs: indices from 0 on: {e}")))?;
        if index >= spec.runs {
            let e = CampaignError::RunIndex {
                index,
                runs: spec.runs,
            };
            return Err(campaign_error(py, e));
        }
        if indices.len() == spec.runs {
            return Err(ArgumentError::new_err(format!(
                "runs: more indices than the campaign's {} runs (an index asked twice)",
                spec.runs
            )));
        }
        indices.push(index);
    }
    Ok(indices)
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
    run_rows(py, &spec, runs, threads, progress)?
        .iter()
        .map(|row| row_dict(py, &spec, row))
        .collect()
}

/// The same runs as [`campaign`], by column: a dict keyed by `runs.csv`'s header, with
/// `index` and `redraws` as int64 arrays, each drawn field and metric as a float64 array
/// (NaN for a rejected run's metrics), and `status` and `reason` as lists. It is what
/// `pandas.DataFrame` takes, and what a Dask worker sends back: a few arrays pickle in a
/// fraction of the time of a dict per run.
#[pyfunction]
#[pyo3(signature = (spec, runs = None, *, threads = 0, progress = None))]
pub fn campaign_columns<'py>(
    py: Python<'py>,
    spec: PathBuf,
    runs: Option<&Bound<'py, PyAny>>,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = load(py, &spec)?;
    let rows = run_rows(py, &spec, runs, threads, progress)?;
    let d = PyDict::new(py);
    let ints = |f: fn(&Row) -> usize| rows.iter().map(|r| f(r) as i64).collect::<Vec<i64>>();
    d.set_item("index", PyArray1::from_vec(py, ints(|r| r.index)))?;
    let status: Vec<&str> = rows
        .iter()
        .map(|r| if r.outcome.is_ok() { "ok" } else { "rejected" })
        .collect();
    d.set_item("status", status)?;
    d.set_item("redraws", PyArray1::from_vec(py, ints(|r| r.redraws)))?;
    for (k, dispersion) in spec.dispersions.iter().enumerate() {
        let column: Vec<f64> = rows.iter().map(|r| r.values[k]).collect();
        d.set_item(&dispersion.field, PyArray1::from_vec(py, column))?;
    }
    for (k, name) in lyra_campaign::metric_names(&spec).iter().enumerate() {
        let column: Vec<f64> = rows
            .iter()
            .map(|r| r.outcome.as_ref().map_or(f64::NAN, |m| m[k]))
            .collect();
        d.set_item(*name, PyArray1::from_vec(py, column))?;
    }
    let reasons: Vec<Option<&str>> = rows
        .iter()
        .map(|r| r.outcome.as_ref().err().map(String::as_str))
        .collect();
    d.set_item("reason", reasons)?;
    Ok(d)
}

/// The rows of a part in columns, as [`campaign_columns`] makes it.
fn rows_from_columns(spec: &CampaignSpec, d: &Bound<'_, PyAny>) -> PyResult<Vec<Row>> {
    let get = |key: &str| {
        d.get_item(key)
            .map_err(|_| ArgumentError::new_err(format!("rows: a part has no {key:?} column")))
    };
    let floats = |key: &str| -> PyResult<Vec<f64>> {
        let column = get(key)?;
        match column.extract::<PyReadonlyArray1<f64>>() {
            Ok(array) => Ok(array.as_array().to_vec()),
            Err(_) => column.extract(),
        }
    };
    let ints = |key: &str| -> PyResult<Vec<usize>> {
        let column = get(key)?;
        match column.extract::<PyReadonlyArray1<i64>>() {
            Ok(array) => array
                .as_array()
                .iter()
                .map(|&v| {
                    usize::try_from(v)
                        .map_err(|_| ArgumentError::new_err(format!("rows: {key} {v}: from 0 on")))
                })
                .collect(),
            Err(_) => column.extract(),
        }
    };
    let index = ints("index")?;
    let n = index.len();
    let status: Vec<String> = get("status")?.extract()?;
    let reasons: Vec<Option<String>> = get("reason")?.extract()?;
    let redraws = ints("redraws")?;
    let drawn = spec
        .dispersions
        .iter()
        .map(|disp| floats(&disp.field))
        .collect::<PyResult<Vec<_>>>()?;
    let metrics = lyra_campaign::metric_names(spec)
        .iter()
        .map(|name| floats(name))
        .collect::<PyResult<Vec<_>>>()?;
    let lengths = [status.len(), reasons.len(), redraws.len()]
        .into_iter()
        .chain(drawn.iter().chain(&metrics).map(Vec::len));
    if let Some(other) = lengths.into_iter().find(|&len| len != n) {
        return Err(ArgumentError::new_err(format!(
            "rows: a part's columns differ in length ({n} indices, a column of {other})"
        )));
    }
    Ok((0..n)
        .map(|i| Row {
            index: index[i],
            redraws: redraws[i],
            values: drawn.iter().map(|c| c[i]).collect(),
            outcome: if status[i] == "ok" {
                Ok(metrics.iter().map(|c| c[i]).collect())
            } else {
                Err(reasons[i].clone().unwrap_or_default())
            },
        })
        .collect())
}

/// `runs.csv`'s text and `report.json`'s dict for the campaign `spec` from `rows`, run on
/// `threads` workers in `wall_s` seconds. Each item of `rows` is a run's dict as
/// `lyra.campaign` returns it, or a part in columns as `lyra.campaign_columns` returns it;
/// in any order, since they are written by index. Every run of the campaign must be there
/// once.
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
    let mut all = Vec::new();
    for item in rows.try_iter()? {
        let item = item?;
        // A run's dict has an integer index; a part in columns, an array of them.
        let is_row = item
            .get_item("index")
            .is_ok_and(|index| index.extract::<usize>().is_ok());
        if is_row {
            all.push(row_from(&spec, &item)?);
        } else {
            all.extend(rows_from_columns(&spec, &item)?);
        }
        // Refused as soon as there are more rows than runs, so that an endless iterable of
        // rows is not held until the process is killed.
        if all.len() > spec.runs {
            return Err(ArgumentError::new_err(format!(
                "rows: more than the campaign's {} runs (an index twice, or beyond)",
                spec.runs
            )));
        }
    }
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
    let spec = load(py, &spec)?;
    lyra_campaign::check_size(&spec).map_err(|e| campaign_error(py, e))?;
    Ok(spec.runs)
}
