//! The `[spacecraft]`, `[[wheels]]` and `[actuator]` sections: J, the wheels (1.7)–(1.8), their
//! bearing friction and the actuator limits.

use super::locator::{vector, Locator};
use crate::error::ScenarioError;
use lyra_controller::wheels::WheelError;
use lyra_controller::{MinimumTorque, Wheel, WheelArray};
use lyra_plant::friction::{WheelFriction, WheelFrictions};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SpacecraftFile {
    pub(super) inertia: InertiaFile,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(super) enum InertiaFile {
    Principal([f64; 3]),
    Full([[f64; 3]; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WheelFile {
    pub(super) axis: [f64; 3],
    pub(super) axial_inertia: f64,
    pub(super) max_torque: f64,
    pub(super) max_momentum: f64,
    #[serde(default)]
    pub(super) momentum0: f64,
    /// 1σ added to the wheel's commanded ḣ, N·m, constant over a control period.
    #[serde(default)]
    pub(super) torque_noise: f64,
    /// Bearing friction on the wheel's rate relative to the bus (lyra_plant::friction).
    pub(super) friction: Option<FrictionFile>,
}

/// `friction = { coulomb, viscous, static, stribeck_rate, limit_cycle_rate }`, each defaulting
/// to zero: Basilisk's fCoulomb (N·m), cViscous (N·m·s), fStatic (N·m), betaStatic (rad/s)
/// and omegaLimitCycle (rad/s).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FrictionFile {
    #[serde(default)]
    coulomb: f64,
    #[serde(default)]
    viscous: f64,
    #[serde(default, rename = "static")]
    static_torque: f64,
    #[serde(default)]
    stribeck_rate: f64,
    #[serde(default)]
    limit_cycle_rate: f64,
}

/// Each wheel's friction, validated; None when no wheel has any.
pub(super) fn frictions(
    loc: &Locator,
    files: &[WheelFile],
) -> Result<Option<WheelFrictions>, ScenarioError> {
    let models = files
        .iter()
        .map(|w| {
            w.friction.as_ref().map(|f| WheelFriction {
                coulomb: f.coulomb,
                viscous: f.viscous,
                static_torque: f.static_torque,
                stribeck_rate: f.stribeck_rate,
                limit_cycle_rate: f.limit_cycle_rate,
            })
        })
        .collect();
    WheelFrictions::new(models).map_err(|(i, e)| {
        loc.error(
            &format!("wheels[{i}].friction.{}", e.field),
            format!("{} {}", e.value, e.reason),
        )
    })
}

/// A bound on the body torque of the bearings' friction, per body axis, N·m.
///
/// The law commands each wheel's ḣ_i and the bearing takes F_i(Ω_i) of it, so the bus feels
/// `Σ a_i F_i` that the law does not cancel: an unmodelled disturbance. Each wheel's rate stays
/// within `Ω_max = h_max/I_a` (the wheels keep their momentum limits, and friction only brings
/// a wheel toward rest), so `|F_i| ≤ F_i,peak(Ω_max)` ([`WheelFriction::peak_torque`]) and axis
/// k feels at most `Σ |a_i,k| F_i,peak`; infinite for a viscous bearing on a wheel without a
/// momentum limit.
pub(super) fn friction_bound(frictions: &WheelFrictions, wheels: &WheelArray) -> Vector3<f64> {
    frictions
        .models()
        .iter()
        .zip(wheels.wheels())
        .filter_map(|(f, w)| f.map(|f| (f, w)))
        .map(|(f, w)| {
            let peak = f.peak_torque(w.max_momentum / w.axial_inertia);
            // 0·∞ would be NaN: a bearing without a peak bound leaves every axis unbounded.
            if peak.is_finite() {
                w.axis.abs() * peak
            } else {
                Vector3::repeat(f64::INFINITY)
            }
        })
        .sum()
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ActuatorFile {
    pub(super) max_torque: Option<f64>,
    pub(super) min_torque: Option<f64>,
    #[serde(default)]
    pub(super) min_torque_mode: MinTorqueMode,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
pub(super) enum MinTorqueMode {
    #[default]
    DeadBand,
    Quantum,
}

/// J from the `[spacecraft]` section: principal moments or the full matrix, validated by the
/// controller's rule (symmetric, positive definite, triangle inequalities).
pub(super) fn inertia(loc: &Locator, s: &SpacecraftFile) -> Result<Matrix3<f64>, ScenarioError> {
    let inertia = match s.inertia {
        InertiaFile::Principal(d) => Matrix3::from_diagonal(&vector(d)),
        InertiaFile::Full(m) => Matrix3::from_fn(|i, k| m[i][k]),
    };
    lyra_controller::inertia::validate(&inertia)
        .map_err(|e| loc.error("spacecraft.inertia", e.to_string()).caused_by(e))?;
    Ok(inertia)
}

/// The wheel array and each wheel's initial momentum h_i (N·m·s) from the `[[wheels]]` and
/// `[actuator]` sections.
pub(super) fn wheels(
    loc: &Locator,
    files: &[WheelFile],
    actuator: &ActuatorFile,
) -> Result<(WheelArray, Vec<f64>), ScenarioError> {
    let mut wheels = Vec::new();
    let mut momenta0 = Vec::new();
    for (i, w) in files.iter().enumerate() {
        let f = |name: &str| format!("wheels[{i}].{name}");
        // The wheels' own limits are the wheel array's to check (WheelArray::new); the initial
        // momentum is the scenario's.
        if w.momentum0.abs() > w.max_momentum {
            return Err(loc.error(
                &f("momentum0"),
                format!("{} exceeds max_momentum = {}", w.momentum0, w.max_momentum),
            ));
        }
        wheels.push(Wheel {
            axis: vector(w.axis),
            axial_inertia: w.axial_inertia,
            max_torque: w.max_torque,
            max_momentum: w.max_momentum,
        });
        momenta0.push(w.momentum0);
    }
    let m0 = actuator.max_torque.unwrap_or(f64::INFINITY);
    let minimum = match actuator.min_torque {
        None => MinimumTorque::None,
        Some(m) => match actuator.min_torque_mode {
            MinTorqueMode::DeadBand => MinimumTorque::DeadBand(m),
            MinTorqueMode::Quantum => MinimumTorque::Quantum(m),
        },
    };
    let wheels = WheelArray::new(&wheels, m0, minimum).map_err(|e| {
        let field = match &e {
            WheelError::ZeroAxis { index, .. } => format!("wheels[{index}].axis"),
            WheelError::BadLimit { index, field, .. } => format!("wheels[{index}].{field}"),
            WheelError::BadArrayLimit { field, .. } => format!("actuator.{field}"),
            WheelError::NotSpanning { .. } | WheelError::TooMany { .. } => "wheels".to_string(),
        };
        loc.error(&field, e.to_string())
    })?;
    Ok((wheels, momenta0))
}
