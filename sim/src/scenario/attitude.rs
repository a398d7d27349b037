//! Attitudes in files: the `[initial]` section and every attitude or rotation a section
//! gives, as a quaternion, an axis and angle, or a body axis pointed at a direction.

use super::locator::{vector, Locator};
use crate::error::ScenarioError;
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct AttitudeFile {
    pub(super) quaternion: Option<[f64; 4]>,
    pub(super) axis: Option<[f64; 3]>,
    pub(super) angle_deg: Option<f64>,
    /// The shortest turn taking the body axis (`body_axis`, default the slew's axis or z) to
    /// this inertial direction.
    pub(super) points_to: Option<[f64; 3]>,
    /// The same with the direction as (θ, φ), deg: `(cos φ sin θ, sin φ sin θ, cos θ)`.
    pub(super) points_to_polar_deg: Option<[f64; 2]>,
    pub(super) body_axis: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InitialFile {
    #[serde(default = "AttitudeFile::none")]
    pub(super) attitude: AttitudeFile,
    /// Start exactly on the reference (attitude and rate); chapter 3's worked example does.
    #[serde(default)]
    pub(super) on_reference: bool,
    #[serde(default)]
    pub(super) w_deg_s: [f64; 3],
}

impl AttitudeFile {
    fn none() -> Self {
        Self::default()
    }
}

/// A proper rotation matrix from its rows, refused unless orthonormal (to 1e-9) with det +1.
pub(super) fn rotation_matrix(
    loc: &Locator,
    field: &str,
    rows: &[[f64; 3]; 3],
) -> Result<Matrix3<f64>, ScenarioError> {
    let m = Matrix3::from_fn(|i, j| rows[i][j]);
    if !m.iter().all(|x| x.is_finite()) {
        return Err(loc.error(field, format!("{rows:?} must be finite")));
    }
    let defect = (m * m.transpose() - Matrix3::identity()).abs().max();
    if defect > 1e-9 {
        return Err(loc.error(
            field,
            format!("{rows:?} is not orthonormal (|G Gᵀ − E| = {defect:.1e})"),
        ));
    }
    if m.determinant() < 0.0 {
        return Err(loc.error(field, format!("{rows:?} is a reflection (det = −1)")));
    }
    Ok(m)
}

/// `(cos φ sin θ, sin φ sin θ, cos θ)` for (θ, φ) in degrees (errata 2's corrected form).
pub fn polar_deg(theta_phi: [f64; 2]) -> Vector3<f64> {
    let (t, p) = (theta_phi[0].to_radians(), theta_phi[1].to_radians());
    Vector3::new(p.cos() * t.sin(), p.sin() * t.sin(), t.cos())
}

/// The shortest turn taking body vector `from` to inertial `to` (both non-zero).
pub fn shortest_turn(from: &Vector3<f64>, to: &Vector3<f64>) -> Attitude {
    let (a, b) = (from.normalize(), to.normalize());
    let axis = a.cross(&b);
    let angle = axis.norm().atan2(a.dot(&b));
    if axis.norm() > 1e-12 {
        return Attitude::from_axis_angle(&axis, angle).unwrap_or_else(Attitude::identity);
    }
    if a.dot(&b) > 0.0 {
        return Attitude::identity();
    }
    let other = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    Attitude::from_axis_angle(&a.cross(&other), std::f64::consts::PI)
        .unwrap_or_else(Attitude::identity)
}

pub(super) fn attitude(
    loc: &Locator,
    field: &str,
    a: &AttitudeFile,
) -> Result<Attitude, ScenarioError> {
    attitude_with_axis(loc, field, a, &Vector3::z())
}

pub(super) fn attitude_with_axis(
    loc: &Locator,
    field: &str,
    a: &AttitudeFile,
    default_axis: &Vector3<f64>,
) -> Result<Attitude, ScenarioError> {
    let pointing = match (a.points_to, a.points_to_polar_deg) {
        (Some(v), None) => Some(("points_to", vector(v))),
        (None, Some(tp)) => Some(("points_to_polar_deg", polar_deg(tp))),
        (None, None) => None,
        _ => {
            return Err(loc.error(
                field,
                "give `points_to` or `points_to_polar_deg`, not both".into(),
            ))
        }
    };
    if let Some((name, to)) = pointing {
        if a.quaternion.is_some() || a.axis.is_some() || a.angle_deg.is_some() {
            return Err(loc.error(
                field,
                format!("`{name}` cannot be combined with `quaternion`, `axis` or `angle_deg`"),
            ));
        }
        if to.norm() < 1e-9 {
            return Err(loc.error(
                &format!("{field}.{name}"),
                format!("{to:?} has zero length"),
            ));
        }
        let from = match a.body_axis {
            Some(b) if vector(b).norm() < 1e-9 => {
                return Err(loc.error(
                    &format!("{field}.body_axis"),
                    format!("{b:?} has zero length"),
                ))
            }
            Some(b) => vector(b),
            None => *default_axis,
        };
        return Ok(shortest_turn(&from, &to));
    }
    if a.body_axis.is_some() {
        return Err(loc.error(
            &format!("{field}.body_axis"),
            "`body_axis` only goes with `points_to` or `points_to_polar_deg`".into(),
        ));
    }
    match (a.quaternion, a.axis, a.angle_deg) {
        (Some(q), None, None) => Attitude::from_scalar_first(q).ok_or_else(|| {
            loc.error(
                &format!("{field}.quaternion"),
                format!("{q:?} has zero norm"),
            )
        }),
        (None, Some(axis), Some(angle)) => {
            Attitude::from_axis_angle(&vector(axis), angle.to_radians()).ok_or_else(|| {
                loc.error(
                    &format!("{field}.axis"),
                    format!("{axis:?} has zero length"),
                )
            })
        }
        (None, None, None) => Ok(Attitude::identity()),
        _ => Err(loc.error(
            field,
            "give either `quaternion = [q0, q1, q2, q3]` or both `axis` and `angle_deg`".into(),
        )),
    }
}
