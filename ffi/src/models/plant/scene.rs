//! The Rapier scene of the plant FMU's `rapier_*` parameters.

use super::{slots, v3};
use crate::error::ModelError;
use lyra_plant::rapier::{
    bus_for_locked_inertia, MassModel, Mount, RapierSpec, RapierWheel, WheelDrive,
};
use nalgebra::{Matrix3, Vector3};

/// The Rapier scene the `rapier_*` parameters describe: three thin-disc wheels along the body
/// axes at their positions, on the bus or on a spring-mounted platform, and a bus whose inertia
/// [`bus_for_locked_inertia`] chooses so that the locked spacecraft has exactly `J` about its
/// centre of mass, wherever the wheels and the platform sit.
pub(super) fn rapier_scene(
    v: &[f64],
    j: Matrix3<f64>,
    ia: f64,
    substeps: usize,
) -> Result<RapierSpec, ModelError> {
    let s = slots();
    let positive = |name: &'static str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(ModelError::out_of_domain(name, x, "must be positive"))
        }
    };
    let finite3 = |name: &'static str, at: usize| {
        let x = v3(v, at);
        if x.iter().all(|c| c.is_finite()) {
            Ok(x)
        } else {
            Err(ModelError::out_of_domain(
                name,
                format!("{x:?}"),
                "must be finite",
            ))
        }
    };
    let wheel_mass = positive("rapier_wheel_mass", v[s.rapier_wheel_mass])?;
    let wheels = (0..3)
        .map(|k| {
            Ok(RapierWheel {
                axis: Vector3::ith(k, 1.0),
                position: finite3("rapier_wheel_position", s.rapier_wheel_position + 3 * k)?,
                mass: wheel_mass,
                axial_inertia: ia,
                transverse_inertia: ia / 2.0,
                static_imbalance: None,
                dynamic_imbalance: 0.0,
            })
        })
        .collect::<Result<Vec<_>, ModelError>>()?;
    let mount = match v[s.rapier_mount] as i32 {
        0 => Mount::Rigid,
        1 => Mount::Spring {
            platform: Box::new(MassModel::Explicit {
                mass: positive("rapier_platform_mass", v[s.rapier_platform_mass])?,
                com: Vector3::zeros(),
                inertia: Matrix3::identity()
                    * positive("rapier_platform_inertia", v[s.rapier_platform_inertia])?,
            }),
            position: finite3("rapier_platform_position", s.rapier_platform_position)?,
            linear_stiffness: finite3(
                "rapier_mount_linear_stiffness",
                s.rapier_mount_linear_stiffness,
            )?,
            angular_stiffness: finite3(
                "rapier_mount_angular_stiffness",
                s.rapier_mount_angular_stiffness,
            )?,
            linear_damping: finite3("rapier_mount_linear_damping", s.rapier_mount_linear_damping)?,
            angular_damping: finite3(
                "rapier_mount_angular_damping",
                s.rapier_mount_angular_damping,
            )?,
        },
        other => {
            return Err(ModelError::out_of_domain(
                "rapier_mount",
                other,
                "must be 0 (rigid) or 1 (spring)",
            ))
        }
    };
    let bus_mass = positive("rapier_bus_mass", v[s.rapier_bus_mass])?;
    let bus = bus_for_locked_inertia(&j, bus_mass, &mount, &wheels);
    if let MassModel::Explicit { inertia, .. } = &bus {
        lyra_controller::inertia::validate(inertia).map_err(ModelError::RapierBus)?;
    }
    Ok(RapierSpec {
        bus,
        mount,
        wheels,
        dt: v[s.rapier_dt],
        substeps,
        drive: WheelDrive::JointMotor,
    })
}
