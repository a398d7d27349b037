//! The scene a Rapier plant is built from: parts, mass models, the mount and the wheels, with
//! their validation.

use ::nalgebra::{Matrix3, Vector3};
use lyra_controller::figure::Figure;
use thiserror::Error;

/// A solid piece of a body, its mass from a density.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The shape.
    pub shape: PartShape,
    /// Centre of the shape in the body's frame, m.
    pub position: Vector3<f64>,
    /// Density, kg/m³.
    pub density: f64,
}

/// The shapes a part can have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PartShape {
    /// A box with these half-extents, m.
    Cuboid {
        /// Half-extents along the body's x, y, z, m.
        half_extents: Vector3<f64>,
    },
    /// A cylinder about `axis` (body frame), m.
    Cylinder {
        /// Axis direction.
        axis: Vector3<f64>,
        /// Radius, m.
        radius: f64,
        /// Half of the length, m.
        half_height: f64,
    },
    /// A ball, m.
    Ball {
        /// Radius, m.
        radius: f64,
    },
}

/// How a body's mass properties are given.
#[derive(Clone, Debug, PartialEq)]
pub enum MassModel {
    /// Computed from parry3d shapes and densities.
    Parts(Vec<Part>),
    /// Explicit: mass, centre of mass and the inertia tensor about that centre (body frame).
    Explicit {
        /// kg.
        mass: f64,
        /// The centre of mass in the body's frame, m.
        com: Vector3<f64>,
        /// About `com`, kg·m².
        inertia: Matrix3<f64>,
    },
}

/// How the wheels are attached to the bus.
#[derive(Clone, Debug, PartialEq)]
pub enum Mount {
    /// Directly on the bus.
    Rigid,
    /// On a platform joined to the bus by a spring–damper on all six degrees of freedom.
    Spring {
        /// The platform's mass properties (its origin is the joint's anchor, at `position`).
        platform: Box<MassModel>,
        /// Where the platform's origin sits in the bus frame, m.
        position: Vector3<f64>,
        /// Translational stiffness per axis, N/m.
        linear_stiffness: Vector3<f64>,
        /// Rotational stiffness per axis, N·m/rad.
        angular_stiffness: Vector3<f64>,
        /// Translational damping per axis, N·s/m.
        linear_damping: Vector3<f64>,
        /// Rotational damping per axis, N·m·s/rad.
        angular_damping: Vector3<f64>,
    },
}

/// A reaction wheel of the Rapier scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RapierWheel {
    /// Spin axis in the mount's frame (any length > 0).
    pub axis: Vector3<f64>,
    /// Centre in the mount's frame, m.
    pub position: Vector3<f64>,
    /// Mass, kg.
    pub mass: f64,
    /// Axial moment of inertia I_a, kg·m².
    pub axial_inertia: f64,
    /// Transverse moment of inertia, kg·m² (a thin disc has I_a/2).
    pub transverse_inertia: f64,
    /// Static imbalance: a point mass (kg) at this distance from the axis (m).
    pub static_imbalance: Option<(f64, f64)>,
    /// Dynamic imbalance: the product of inertia between the axis and a transverse direction,
    /// kg·m².
    pub dynamic_imbalance: f64,
}

/// How wheel commands reach the joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WheelDrive {
    /// The exact motor torque τ_i = ḣ_i + I_a a_iᵀω̇ through each wheel's revolute-joint motor
    /// (the default): a velocity motor whose target is out of reach, so that it always pushes at
    /// its force limit, set to |τ_i| every step.
    JointMotor,
    /// The same τ_i as equal and opposite torques on wheel and mount, bypassing the joints; the
    /// reference the joint motors are tested against.
    Torque,
    /// Rapier's joint velocity motor, tracking Ω_i(t) with this gain (1/s).
    SpeedServo {
        /// Motor velocity gain.
        gain: f64,
    },
}

/// Everything the Rapier plant is built from.
#[derive(Clone, Debug, PartialEq)]
pub struct RapierSpec {
    /// The bus.
    pub bus: MassModel,
    /// The wheels' mount.
    pub mount: Mount,
    /// The wheels.
    pub wheels: Vec<RapierWheel>,
    /// Rapier's step, s.
    pub dt: f64,
    /// Solver iterations (substeps) per step.
    pub substeps: usize,
    /// How the wheels are driven.
    pub drive: WheelDrive,
}

/// Why a Rapier scene is refused. Each names the field.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SceneError {
    /// A zero-length or non-finite wheel axis.
    #[error("wheels[{index}].axis {axis:?} has zero length")]
    ZeroAxis {
        /// Wheel index.
        index: usize,
        /// The axis.
        axis: [f64; 3],
    },
    /// A negative, zero or non-finite size, density or mass.
    #[error(
        "{field} = {value} must be positive",
        value = Figure::of(.value),
    )]
    NotPositive {
        /// Field name.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A mount stiffness or damping that is NaN or negative.
    #[error(
        "{field} = {value} must be zero or positive",
        value = Figure::of(.value),
    )]
    Negative {
        /// Field name.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A setting past the range the plant accepts.
    #[error(
        "{field} = {value} is more than {limit}: {why}",
        value = Figure::of(.value),
        limit = Figure::of(.limit),
    )]
    TooLarge {
        /// Field name.
        field: String,
        /// Its value.
        value: f64,
        /// The largest value accepted.
        limit: f64,
        /// Why the limit is there.
        why: &'static str,
    },
    /// A step too coarse for the mount's frequency.
    #[error(
        "dt = {dt} s is too large for the mount's natural frequency of {frequency_hz:.3} Hz (period {period:.4} s): use dt ≤ {suggested:.3e} s (a twentieth of the period)",
        dt = Figure::of(.dt),
    )]
    StepTooLarge {
        /// The step, s.
        dt: f64,
        /// Highest mount frequency, Hz.
        frequency_hz: f64,
        /// Its period, s.
        period: f64,
        /// The suggested step, s.
        suggested: f64,
    },
    /// An inertia that is not physical.
    #[error("{field}: {source}")]
    Inertia {
        /// Field name.
        field: String,
        /// Why (boxed: a non-finite tensor is carried whole, and every plant error would be
        /// that large).
        source: Box<lyra_controller::inertia::InertiaError>,
    },
    /// The bodies assembled have a singular locked inertia (no body's mass is spread in 3-D).
    #[error("{field}: the assembled inertia is singular")]
    SingularAssembly {
        /// Field name.
        field: String,
    },
}

pub(super) fn positive(field: impl Into<String>, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SceneError::NotPositive {
            field: field.into(),
            value,
        })
    }
}

pub(super) fn non_negative(field: impl Into<String>, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SceneError::Negative {
            field: field.into(),
            value,
        })
    }
}

pub(super) fn validate_mass(field: &str, m: &MassModel) -> Result<(), SceneError> {
    match m {
        MassModel::Parts(parts) => {
            if parts.is_empty() {
                return Err(SceneError::NotPositive {
                    field: format!("{field}.parts (count)"),
                    value: 0.0,
                });
            }
            for (i, p) in parts.iter().enumerate() {
                let f = |n: &str| format!("{field}.parts[{i}].{n}");
                positive(f("density"), p.density)?;
                match p.shape {
                    PartShape::Cuboid { half_extents: h } => {
                        for (k, v) in h.iter().enumerate() {
                            positive(f(&format!("size[{k}]")), 2.0 * v)?;
                        }
                    }
                    PartShape::Cylinder {
                        axis,
                        radius,
                        half_height,
                    } => {
                        positive(f("radius"), radius)?;
                        positive(f("length"), 2.0 * half_height)?;
                        if axis.norm().is_nan() || axis.norm() <= 1e-12 {
                            return Err(SceneError::NotPositive {
                                field: f("axis (length)"),
                                value: axis.norm(),
                            });
                        }
                    }
                    PartShape::Ball { radius } => {
                        positive(f("radius"), radius)?;
                    }
                }
            }
        }
        MassModel::Explicit { mass, com, inertia } => {
            positive(format!("{field}.mass"), *mass)?;
            if !com.iter().all(|x| x.is_finite()) {
                return Err(SceneError::NotPositive {
                    field: format!("{field}.com (finite)"),
                    value: com.norm(),
                });
            }
            lyra_controller::inertia::validate(inertia).map_err(|source| SceneError::Inertia {
                field: format!("{field}.inertia"),
                source: Box::new(source),
            })?;
        }
    }
    Ok(())
}
