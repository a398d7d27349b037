//! The `[integrator]` section: the analytic plant's fixed-step RK4 or adaptive Dormand–Prince.

use super::locator::{positive, Locator};
use crate::error::ScenarioError;
use lyra_plant::analytic::Integrator;
use lyra_plant::integrate::DormandPrince;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum IntegratorFile {
    Rk4 {
        dt: f64,
    },
    Dopri5 {
        #[serde(default = "default_rtol")]
        rtol: f64,
        #[serde(default = "default_atol")]
        atol: f64,
        max_step: Option<f64>,
    },
}

pub(super) fn default_rtol() -> f64 {
    1e-10
}
pub(super) fn default_atol() -> f64 {
    1e-12
}

/// The integrator; a fixed step must divide the control period into whole steps.
pub(super) fn integrator(
    loc: &Locator,
    file: &IntegratorFile,
    control_period: f64,
) -> Result<Integrator, ScenarioError> {
    Ok(match *file {
        IntegratorFile::Rk4 { dt } => {
            let dt = positive(loc, "integrator.dt", dt)?;
            let n = (control_period / dt).round();
            if n < 1.0 || (n * dt - control_period).abs() > 1e-9 * control_period {
                return Err(loc.error(
                    "integrator.dt",
                    format!("{dt} s does not divide control_period = {control_period} s into whole steps"),
                ));
            }
            Integrator::Rk4 { dt }
        }
        IntegratorFile::Dopri5 {
            rtol,
            atol,
            max_step,
        } => {
            let rtol = positive(loc, "integrator.rtol", rtol)?;
            let atol = positive(loc, "integrator.atol", atol)?;
            let h_max = match max_step {
                Some(h) => positive(loc, "integrator.max_step", h)?,
                None => control_period,
            };
            Integrator::Adaptive(DormandPrince::new(rtol, atol, h_max))
        }
    })
}
