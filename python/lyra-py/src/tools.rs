//! `lyra.bounds`, `lyra.design` and `lyra.desat_solve`: the CLI's design tools, answering
//! with the dicts `lyra bounds`, `lyra design` and `lyra desat solve` print as JSON.

use crate::{json_to_py, ArgumentError};
use lyra_sim::answers::{self, ArgError, Law};
use pyo3::prelude::*;

fn answer<'py>(
    py: Python<'py>,
    a: Result<serde_json::Value, ArgError>,
) -> PyResult<Bound<'py, PyAny>> {
    match a {
        Ok(v) => json_to_py(py, &v),
        Err(e) => Err(ArgumentError::new_err(e.to_string())),
    }
}

/// The most numbers a figure's sequence (`inertia`, a per-axis `m_max`) is read with; the tools
/// check the exact count. A sequence is extracted into a buffer sized from its `len()`, so
/// `range(10**12)` would otherwise abort the process on an allocation of terabytes.
const MOST_FIGURES: usize = 16;

/// A short sequence of numbers, its length checked before anything is read.
fn figures(ob: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    match ob.len() {
        Ok(n) if n > MOST_FIGURES => Err(ArgumentError::new_err(format!(
            "{name} takes one value for each principal axis; got a sequence of {n}"
        ))),
        _ => ob.extract::<Vec<f64>>(),
    }
}

/// Principal inertias, kg·m²: a short sequence of numbers (how many is the tools' to check).
pub struct Inertia(Vec<f64>);

impl<'a, 'py> FromPyObject<'a, 'py> for Inertia {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        figures(&ob, "inertia").map(Self)
    }
}

/// A disturbance bound, N·m: one number for every axis, or a sequence of them, one for each
/// principal axis (how many is the tools' to check).
pub struct DisturbanceBound(Vec<f64>);

impl<'a, 'py> FromPyObject<'a, 'py> for DisturbanceBound {
    type Error = PyErr;

    fn extract(ob: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(m) = ob.extract::<f64>() {
            return Ok(Self(vec![m]));
        }
        if ob.len().is_ok_and(|n| n > MOST_FIGURES) {
            return figures(&ob, "m_max").map(Self);
        }
        ob.extract::<Vec<f64>>().map(Self).map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "m_max must be a number or a sequence of numbers, one for each principal axis; got {}",
                ob.get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            ))
        })
    }
}

impl DisturbanceBound {
    fn values(&self) -> Vec<f64> {
        self.0.clone()
    }
}

/// The accuracy bounds under a disturbance bounded by `m_max` N·m (sec. 1.5–1.6; one bound for
/// every axis, or one for each principal axis) for the
/// principal inertias `inertia` (A, B, C in kg·m²): `attitude_rad` and `rate_rad_s` per
/// axis, each axis loop's `damping`, and `k_a_equivalent`. The DCM law (`law="dcm"`) takes
/// `k_a` and `k_w`, the quaternion law (`law="quaternion"`) `k_q` and `k_w`, the MRP law
/// (`law="mrp"`) `k` and `p`, as the scenario's `[controller]` names them. With any of
/// `knowledge_deg`, `bias_deg_h` (3σ knowledge errors) and `arw_deg_rt_h` (the gyro's angle
/// random walk), `pointing_rad` is the bound with the law acting on the estimate. With
/// `period_s` (and `delay_s`), `held_attitude_rad`, `held_rate_rad_s`, `hold_factor` (and
/// `held_pointing_rad`) are the sampled loop's: the command held over each control period,
/// the law taking the gyro's last reading (`gyro_hz`; default one reading a sample).
#[pyfunction]
#[pyo3(signature = (inertia, *, m_max, law = "dcm", k_a = None, k_q = None, k_w = None, k = None, p = None, knowledge_deg = None, bias_deg_h = None, arw_deg_rt_h = None, gyro_hz = None, period_s = None, delay_s = None))]
#[allow(clippy::too_many_arguments)]
pub fn bounds<'py>(
    py: Python<'py>,
    inertia: Inertia,
    m_max: DisturbanceBound,
    law: &str,
    k_a: Option<f64>,
    k_q: Option<f64>,
    k_w: Option<f64>,
    k: Option<f64>,
    p: Option<f64>,
    knowledge_deg: Option<f64>,
    bias_deg_h: Option<f64>,
    arw_deg_rt_h: Option<f64>,
    gyro_hz: Option<f64>,
    period_s: Option<f64>,
    delay_s: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let law = match law {
        "dcm" => Law::Dcm,
        "quaternion" => Law::Quaternion,
        "mrp" => Law::Mrp,
        other => {
            return Err(ArgumentError::new_err(format!(
                "law = {other:?} must be \"dcm\", \"quaternion\" or \"mrp\""
            )))
        }
    };
    let gains = answers::Gains {
        k_a,
        k_q,
        k,
        k_w,
        p,
    };
    let knowledge = answers::KnowledgeArgs {
        attitude_deg: knowledge_deg,
        bias_deg_h,
        arw_deg_rt_h,
        gyro_hz,
    };
    let hold = answers::HoldArgs { period_s, delay_s };
    answer(
        py,
        answers::bounds(&inertia.0, law, gains, &m_max.values(), knowledge, hold),
    )
}

/// The smallest gains (`k_a`, `k_q`, `k_w`) that keep each axis within `attitude_rad` and
/// `rate_rad_s` under a disturbance bounded by `m_max` N·m (one bound for every axis, or three,
/// one for each principal axis: each axis is held to its own), with the bounds they reach. With
/// `period_s` (and `delay_s`) the gains certify the sampled loop, the command held over each
/// control period: `held_attitude_rad`, `held_rate_rad_s` and `hold_factor` are its bounds.
/// With `knowledge_deg`, `bias_deg_h`, `arw_deg_rt_h` (and `gyro_hz`) too, the law acts on an
/// estimate and `attitude_rad` is required of the true error, `held_pointing_rad`.
#[pyfunction]
#[pyo3(signature = (inertia, *, m_max, attitude_rad, rate_rad_s, period_s = None, delay_s = None, knowledge_deg = None, bias_deg_h = None, arw_deg_rt_h = None, gyro_hz = None))]
#[allow(clippy::too_many_arguments)]
pub fn design<'py>(
    py: Python<'py>,
    inertia: Inertia,
    m_max: DisturbanceBound,
    attitude_rad: f64,
    rate_rad_s: f64,
    period_s: Option<f64>,
    delay_s: Option<f64>,
    knowledge_deg: Option<f64>,
    bias_deg_h: Option<f64>,
    arw_deg_rt_h: Option<f64>,
    gyro_hz: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    answer(
        py,
        answers::design(
            &inertia.0,
            &m_max.values(),
            attitude_rad,
            rate_rad_s,
            answers::KnowledgeArgs {
                attitude_deg: knowledge_deg,
                bias_deg_h,
                arw_deg_rt_h,
                gyro_hz,
            },
            answers::HoldArgs { period_s, delay_s },
        ),
    )
}

/// Both solutions of (4.9), minimising f sin(φ+ψ) + θ(g sin φ − h sin ψ) over |θ| ≤ θ_max:
/// `exact` (Appendix A) and `approx` (4.11), each with `phi`, `psi`, `theta` (rad) and
/// `value`. `theta_max_deg` in (0, 90).
#[pyfunction]
#[pyo3(signature = (*, f, g, h, theta_max_deg))]
pub fn desat_solve<'py>(
    py: Python<'py>,
    f: f64,
    g: f64,
    h: f64,
    theta_max_deg: f64,
) -> PyResult<Bound<'py, PyAny>> {
    answer(py, answers::desat_solve(f, g, h, theta_max_deg))
}
