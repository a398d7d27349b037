//! A three-axis law's "auto" gains: the least that certify `controller.requirement` in the
//! loop the scenario flies (`lyra_controller::bounds::held_design`), from the figures the
//! scenario already holds: its principal inertias, the bounds of the torques the law does not
//! know (its unmodelled disturbances and the bearings' friction at its peak), its control
//! period and command delay, and on estimated knowledge the filter's steady 3σ errors and the
//! gyro. What cannot be certified is refused naming the limit (`controller.requirement`).

use super::controller::RequirementFile;
use super::locator::Locator;
use crate::control::GainDesign;
use crate::error::ScenarioError;
use crate::knowledge_bound::SteadyKnowledge;
use crate::sensors::GyroSpec;
use lyra_controller::bounds::{held_design, AxisKnowledge};
use nalgebra::{Matrix3, Vector3};

/// The loop the gains are designed for.
pub(super) struct DesignedLoop<'a> {
    pub inertia: &'a Matrix3<f64>,
    /// Each axis's bound of the torques the law does not know, N·m (None: some has none).
    pub m_max: Option<Vector3<f64>>,
    pub period: f64,
    pub delay: f64,
    /// Whether the run is a desaturation run (whose law is given its gains).
    pub desaturation: bool,
    /// On estimated knowledge, the filter's steady state (None: it has none) and the gyro.
    pub knowledge: Option<(Option<SteadyKnowledge>, &'a GyroSpec)>,
}

/// The design for `requirement` on `flown`.
pub(super) fn design(
    loc: &Locator,
    requirement: RequirementFile,
    flown: &DesignedLoop,
) -> Result<GainDesign, ScenarioError> {
    let field = "controller.requirement";
    if flown.desaturation {
        return Err(loc.error(
            field,
            "a desaturation run's law flies the planner's attitude with the gains it is given: \"auto\" gains are designed for tracking runs".into(),
        ));
    }
    let Some(inertia) = crate::knowledge_bound::principal_moments(flown.inertia) else {
        return Err(loc.error(
            field,
            "\"auto\" gains are designed axis by axis (sec. 1.5): spacecraft.inertia must be principal (diagonal)".into(),
        ));
    };
    let m_max = match flown.m_max {
        Some(m) if m.iter().all(|v| v.is_finite()) => [m.x, m.y, m.z],
        _ => {
            return Err(loc.error(
                field,
                "\"auto\" gains certify under the bounds of the torques the law does not know, and one of them has none (a state-dependent disturbance, or a viscous bearing on a wheel without a momentum limit): give the gains".into(),
            ))
        }
    };
    if m_max.iter().all(|m| *m <= 0.0) {
        return Err(loc.error(
            field,
            "nothing the law does not know acts (no unmodelled [[disturbance]], no bearing friction): every pair of gains meets the requirement, so give the gains".into(),
        ));
    }
    let deg = std::f64::consts::PI / 180.0;
    let (attitude, rate) = (requirement.attitude_deg * deg, requirement.rate_deg_s * deg);
    // Each axis's own figures: the design holds every axis to its own disturbance bound and
    // knowledge errors.
    let knowledge = match &flown.knowledge {
        None => [AxisKnowledge::default(); 3],
        Some((None, _)) => {
            return Err(loc.error(
                field,
                "on estimated knowledge the design takes the filter's steady errors, and this run's filter has no steady state (a tracker that can be blinded all run): give the gains".into(),
            ))
        }
        Some((Some(steady), gyro)) => core::array::from_fn(|i| AxisKnowledge {
            attitude: steady.attitude_3sigma_rad[i],
            bias: steady.bias_3sigma_rad_s[i],
            arw: gyro.arw,
            gyro_period: 1.0 / gyro.rate_hz,
        }),
    };
    let d = held_design(
        inertia,
        m_max,
        attitude,
        rate,
        flown.period,
        flown.delay,
        &knowledge,
    )
    .map_err(|e| loc.error(field, e.to_string()).caused_by(e))?;
    Ok(GainDesign {
        k_a: d.k_a,
        k_w: d.k_w,
        attitude_rad: attitude,
        rate_rad_s: rate,
        m_max_n_m: m_max,
        period_s: flown.period,
        delay_s: flown.delay,
        held_attitude_rad: d.held.attitude_rad,
        held_rate_rad_s: d.held.rate_rad_s,
        pointing_rad: d.pointing_rad,
        hold_factor: d.hold_factor,
        damping: d.damping.map(|d| d.name()),
    })
}
