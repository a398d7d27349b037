//! What `lyra.run` accepts as a scenario: a path (str or os.PathLike), TOML text, or a dict
//! in the TOML file's shape. Text and dicts resolve relative paths (torque tables, GeoJSON
//! routes) against `base_dir`, or the working directory.

use crate::scenario_error;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

/// A scenario as the core reads it.
pub(crate) enum Source {
    /// A file.
    File(PathBuf),
    /// TOML text, named `file` in errors.
    Text { text: String, file: String },
}

impl Source {
    /// The scenario argument: a dict is written as TOML; a str holding a newline or `=` is
    /// TOML text; any other str or os.PathLike is a path.
    pub(crate) fn from_py(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(dict) = scenario.cast::<PyDict>() {
            let table = table(dict, "", 0)?;
            let text = toml::to_string(&table)
                .map_err(|e| refused(scenario, "", format!("cannot be written as TOML: {e}")))?;
            return Ok(Source::Text {
                text,
                file: "<dict>".into(),
            });
        }
        if let Ok(s) = scenario.cast::<PyString>() {
            let s: String = s.extract()?;
            if s.contains('\n') || s.contains('=') {
                return Ok(Source::Text {
                    text: s.to_string(),
                    file: "<string>".into(),
                });
            }
        }
        match scenario.extract::<PathBuf>() {
            Ok(path) => Ok(Source::File(path)),
            Err(_) => Err(refused_in(
                "<argument>",
                scenario,
                "scenario",
                format!(
                    "a path, TOML text or a dict, not {}",
                    scenario.get_type().name()?
                ),
            )),
        }
    }

    /// Read and validate it.
    pub(crate) fn load(
        &self,
        py: Python<'_>,
        base_dir: Option<&Path>,
    ) -> PyResult<lyra_sim::scenario::Scenario> {
        let loaded = match self {
            // A file that is not there is Python's FileNotFoundError, as open() raises.
            Source::File(path) if !path.exists() => {
                return Err(pyo3::exceptions::PyFileNotFoundError::new_err((
                    2,
                    "No such file or directory",
                    path.display().to_string(),
                )))
            }
            Source::File(path) => lyra_sim::run::load_file(path),
            Source::Text { text, file } => {
                let base = match base_dir {
                    Some(b) => b.to_path_buf(),
                    None => std::env::current_dir().unwrap_or_default(),
                };
                lyra_sim::run::load_text(text, file, &base)
            }
        };
        loaded.map_err(|e| scenario_error(py, &e))
    }
}

/// The deepest a dict's containers may nest. A scenario's deepest field is a few levels down
/// (`star_tracker[0].exclusions[0].direction[2]`); a dict or list that holds itself, or one
/// nested thousands deep, would otherwise recurse until the stack overflows and the process
/// dies, which no error handler can catch. A TOML file is held to a like limit by its parser.
const MAX_NESTING: usize = 64;

/// A Python dict as a TOML table; `path` names the field in errors, `depth` the containers
/// it lies in.
fn table(dict: &Bound<'_, PyDict>, path: &str, depth: usize) -> PyResult<toml::Table> {
    if depth >= MAX_NESTING {
        return Err(too_deep(dict, path));
    }
    let mut t = toml::Table::new();
    for (k, v) in dict.iter() {
        let key: String = k
            .extract()
            .map_err(|_| refused(&k, path, format!("the key {k} is not a string")))?;
        let field = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        t.insert(key, value(&v, &field, depth + 1)?);
    }
    Ok(t)
}

/// A Python value as a TOML value: bool, int, float, str, list or tuple, dict (numpy scalars
/// through their float or int value); `depth` is the containers it lies in.
fn value(v: &Bound<'_, PyAny>, field: &str, depth: usize) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(refused(
                v,
                field,
                format!("{v} does not fit a 64-bit integer"),
            )),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table(d, field, depth)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        if depth >= MAX_NESTING {
            return Err(too_deep(v, field));
        }
        let items: PyResult<Vec<toml::Value>> = v
            .try_iter()?
            .enumerate()
            .map(|(i, item)| value(&item?, &format!("{field}[{i}]"), depth + 1))
            .collect();
        return Ok(toml::Value::Array(items?));
    }
    // numpy scalars and other numbers.
    if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(refused(
        v,
        field,
        format!("a {} has no TOML form", v.get_type().name()?),
    ))
}

/// The refusal of a container nested past [`MAX_NESTING`], named by its field. Without its
/// value: the repr of what lies below could be as deep, or as large, as what is refused.
fn too_deep(v: &Bound<'_, PyAny>, field: &str) -> PyErr {
    let e = lyra_sim::error::ScenarioError {
        file: "<dict>".into(),
        line: None,
        field: field.to_string(),
        value: None,
        message: format!(
            "nests containers more than {MAX_NESTING} deep (a scenario needs a few; does a dict \
             or list hold itself?)"
        ),
        cause: None,
    };
    scenario_error(v.py(), &e)
}

/// `lyra.ScenarioError` for a dict that has no TOML form: the field, the value's repr.
fn refused(v: &Bound<'_, PyAny>, field: &str, message: String) -> PyErr {
    refused_in("<dict>", v, field, message)
}

/// [`refused`], for a value from `file` (`<dict>`, or `<argument>` for the argument itself).
fn refused_in(file: &str, v: &Bound<'_, PyAny>, field: &str, message: String) -> PyErr {
    let e = lyra_sim::error::ScenarioError {
        file: file.into(),
        line: None,
        field: field.to_string(),
        value: v.repr().ok().map(|r| r.to_string()),
        message,
        cause: None,
    };
    scenario_error(v.py(), &e)
}
