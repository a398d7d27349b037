//! The `plant = "rapier"` choice and its `[rapier]` section.
//!
//! ```toml
//! plant = "rapier"          # or "analytic" (the default)
//!
//! [rapier]                  # optional: every key has a default
//! dt = 0.025                # Rapier's step, s, dividing control_period; by default the
//!                           # longest ≤ 0.025 s and ≤ 1/20 of a spring mount's fastest period
//! substeps = 20               # a substep of 1.25 ms at dt = 0.025 s (the accuracy it gives: README)
//! drive = "joint_motor"     # (the default) τ_i = ḣ_i + I_a a_iᵀω̇ through each joint's motor;
//!                           # "torque": the same τ_i as body torques; or "speed_servo"
//! wheel_mass = 1.0          # kg per wheel (a thin disc: transverse inertia I_a/2)
//! bus_mass = 100.0          # kg, when the bus has no parts
//!
//! [[rapier.bus_parts]]      # the bus from shapes and densities; without parts the bus's
//! shape = "box"             # J about the centre of mass is spacecraft.inertia
//! size = [1.0, 1.2, 1.4]    # full extents, m ("cylinder": radius, length, axis; "ball": radius)
//! position = [0, 0, 0]
//! density = 100.0
//!
//! [rapier.mount]            # kind = "rigid" (default) or "spring"
//! kind = "spring"
//! position = [0, 0, 0.3]
//! platform_mass = 5.0
//! platform_inertia = [0.05, 0.06, 0.07]
//! linear_stiffness = [2e4, 2e4, 2e4]     # N/m
//! angular_stiffness = [50, 50, 50]       # N·m/rad
//! linear_damping = [0, 0, 0]             # N·s/m
//! angular_damping = [0, 0, 0]            # N·m·s/rad
//!
//! [[rapier.wheels]]         # optional, one per [[wheels]] entry, in order
//! position = [0, 0, 0]
//! static_imbalance_mass = 0.002     # kg
//! static_imbalance_radius = 0.05    # m
//! dynamic_imbalance = 1e-6          # kg·m²
//! ```

use super::{positive, vector, Locator};
use crate::error::ScenarioError;
use lyra_controller::{Attitude, WheelArray};
use lyra_plant::rapier::{
    bus_for_locked_inertia, default_step, MassModel, Mount, Part, PartShape, RapierPlant,
    RapierSpec, RapierWheel, SceneError, WheelDrive, DEFAULT_SUBSTEPS,
};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

#[derive(Debug, Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(super) enum PlantName {
    #[default]
    Analytic,
    Rapier,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RapierFile {
    dt: Option<f64>,
    substeps: Option<usize>,
    #[serde(default)]
    drive: DriveName,
    servo_gain: Option<f64>,
    wheel_mass: Option<f64>,
    bus_mass: Option<f64>,
    #[serde(default)]
    bus_parts: Vec<PartFile>,
    mount: Option<MountFile>,
    #[serde(default)]
    wheels: Vec<WheelExtraFile>,
}

#[derive(Debug, Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum DriveName {
    #[default]
    JointMotor,
    Torque,
    SpeedServo,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartFile {
    shape: ShapeName,
    size: Option<[f64; 3]>,
    radius: Option<f64>,
    length: Option<f64>,
    axis: Option<[f64; 3]>,
    #[serde(default)]
    position: [f64; 3],
    density: f64,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum ShapeName {
    Box,
    Cylinder,
    Ball,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MountFile {
    kind: MountName,
    #[serde(default)]
    position: [f64; 3],
    platform_mass: Option<f64>,
    platform_inertia: Option<[f64; 3]>,
    #[serde(default)]
    linear_stiffness: [f64; 3],
    #[serde(default)]
    angular_stiffness: [f64; 3],
    #[serde(default)]
    linear_damping: [f64; 3],
    #[serde(default)]
    angular_damping: [f64; 3],
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum MountName {
    Rigid,
    Spring,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct WheelExtraFile {
    #[serde(default)]
    position: [f64; 3],
    static_imbalance_mass: Option<f64>,
    static_imbalance_radius: Option<f64>,
    #[serde(default)]
    dynamic_imbalance: f64,
}

fn part(loc: &Locator, i: usize, p: &PartFile) -> Result<Part, ScenarioError> {
    let f = |n: &str| format!("rapier.bus_parts[{i}].{n}");
    let density = positive(loc, &f("density"), p.density)?;
    let shape = match p.shape {
        ShapeName::Box => {
            let s = p
                .size
                .ok_or_else(|| loc.error(&f("shape"), "a box needs `size`".into()))?;
            for (k, v) in s.iter().enumerate() {
                positive(loc, &format!("{}[{k}]", f("size")), *v)?;
            }
            PartShape::Cuboid {
                half_extents: vector(s) / 2.0,
            }
        }
        ShapeName::Cylinder => {
            let r = p
                .radius
                .ok_or_else(|| loc.error(&f("shape"), "a cylinder needs `radius`".into()))?;
            let l = p
                .length
                .ok_or_else(|| loc.error(&f("shape"), "a cylinder needs `length`".into()))?;
            let axis = vector(p.axis.unwrap_or([0.0, 0.0, 1.0]));
            if axis.norm() < 1e-9 {
                return Err(loc.error(&f("axis"), format!("{axis:?} has zero length")));
            }
            PartShape::Cylinder {
                axis,
                radius: positive(loc, &f("radius"), r)?,
                half_height: positive(loc, &f("length"), l)? / 2.0,
            }
        }
        ShapeName::Ball => PartShape::Ball {
            radius: positive(
                loc,
                &f("radius"),
                p.radius
                    .ok_or_else(|| loc.error(&f("shape"), "a ball needs `radius`".into()))?,
            )?,
        },
    };
    Ok(Part {
        shape,
        position: vector(p.position),
        density,
    })
}

/// The Rapier scene a scenario describes. Without bus parts, the bus is chosen by
/// [`bus_for_locked_inertia`]: with the wheels (thin discs at their positions) and the platform
/// locked, the spacecraft has exactly the analytic plant's J about its centre of mass, and that
/// centre is the body origin.
/// A scene built at the run's start state.
pub(super) struct Built {
    /// The plant a Rapier run flies.
    pub plant: RapierPlant,
    /// The inertia the analytic plant takes: the scene's locked inertia when the bus is built
    /// from parts (None: the scene was made to have the `[spacecraft]` inertia).
    pub inertia: Option<Matrix3<f64>>,
    /// For an analytic run, the note that the section is ignored (and what it still gives).
    pub note: Option<String>,
}

/// The scene of `spec` built at the start state (attitude, rate rad/s, wheel momenta N·m·s),
/// its errors named by the field they come from.
pub(super) fn built(
    loc: &Locator,
    spec: &RapierSpec,
    plant: PlantName,
    attitude0: Attitude,
    w0: Vector3<f64>,
    wheel_momenta0: &[f64],
) -> Result<Built, ScenarioError> {
    let built = RapierPlant::new(spec, attitude0, w0, wheel_momenta0).map_err(|e| {
        let field = match &e {
            SceneError::ZeroAxis { index, .. } => format!("wheels[{index}].axis"),
            SceneError::NotPositive { field, .. }
            | SceneError::Negative { field, .. }
            | SceneError::Inertia { field, .. }
            | SceneError::SingularAssembly { field }
            | SceneError::TooLarge { field, .. } => field.clone(),
            SceneError::StepTooLarge { .. } => "rapier.dt".into(),
        };
        loc.error(&field, e.to_string()).caused_by(e)
    })?;
    let from_parts = matches!(spec.bus, MassModel::Parts(_));
    let note = (plant == PlantName::Analytic).then(|| {
        if from_parts {
            let (j, c) = (built.inertia(), built.centre_of_mass());
            format!(
                "the [rapier] section is ignored: plant = \"analytic\", except that the analytic plant takes the scene's locked inertia about its centre of mass, J = [[{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}]] kg·m², centre of mass ({:.4}, {:.4}, {:.4}) m in bus axes",
                j[(0, 0)], j[(0, 1)], j[(0, 2)], j[(1, 0)], j[(1, 1)], j[(1, 2)],
                j[(2, 0)], j[(2, 1)], j[(2, 2)], c.x, c.y, c.z
            )
        } else {
            "the [rapier] section is ignored: plant = \"analytic\"".to_string()
        }
    });
    Ok(Built {
        inertia: from_parts.then(|| built.inertia()),
        plant: built,
        note,
    })
}

pub(super) fn build(
    loc: &Locator,
    file: Option<&RapierFile>,
    inertia: &Matrix3<f64>,
    wheels: &WheelArray,
    control_period: f64,
) -> Result<RapierSpec, ScenarioError> {
    let empty = RapierFile {
        dt: None,
        substeps: None,
        drive: DriveName::JointMotor,
        servo_gain: None,
        wheel_mass: None,
        bus_mass: None,
        bus_parts: Vec::new(),
        mount: None,
        wheels: Vec::new(),
    };
    let r = file.unwrap_or(&empty);
    let substeps = r.substeps.unwrap_or(DEFAULT_SUBSTEPS);
    if substeps == 0 {
        return Err(loc.error("rapier.substeps", "0 must be at least 1".into()));
    }
    let wheel_mass = positive(loc, "rapier.wheel_mass", r.wheel_mass.unwrap_or(1.0))?;
    if !r.wheels.is_empty() && r.wheels.len() != wheels.len() {
        return Err(loc.error(
            "rapier.wheels",
            format!(
                "{} entries for {} wheels: give one per [[wheels]] or none",
                r.wheels.len(),
                wheels.len()
            ),
        ));
    }
    let mut rapier_wheels = Vec::new();
    for (i, w) in wheels.wheels().iter().enumerate() {
        let extra = r.wheels.get(i);
        let f = |n: &str| format!("rapier.wheels[{i}].{n}");
        let position = extra.map_or(Vector3::zeros(), |e| vector(e.position));
        let static_imbalance =
            match extra.map(|e| (e.static_imbalance_mass, e.static_imbalance_radius)) {
                None | Some((None, None)) => None,
                Some((Some(m), Some(rr))) => Some((
                    positive(loc, &f("static_imbalance_mass"), m)?,
                    positive(loc, &f("static_imbalance_radius"), rr)?,
                )),
                _ => {
                    return Err(loc.error(
                        &f("static_imbalance_mass"),
                        "give both static_imbalance_mass and static_imbalance_radius".into(),
                    ))
                }
            };
        let ia = w.axial_inertia;
        rapier_wheels.push(RapierWheel {
            axis: w.axis,
            position,
            mass: wheel_mass,
            axial_inertia: ia,
            transverse_inertia: ia / 2.0,
            static_imbalance,
            dynamic_imbalance: extra.map_or(0.0, |e| e.dynamic_imbalance),
        });
    }
    let mount = match &r.mount {
        None => Mount::Rigid,
        Some(m) if m.kind == MountName::Rigid => Mount::Rigid,
        Some(m) => {
            let mass = positive(
                loc,
                "rapier.mount.platform_mass",
                m.platform_mass.unwrap_or(5.0),
            )?;
            let pi = m.platform_inertia.unwrap_or([0.05, 0.05, 0.05]);
            let pi = Matrix3::from_diagonal(&vector(pi));
            lyra_controller::inertia::validate(&pi).map_err(|e| {
                loc.error("rapier.mount.platform_inertia", e.to_string())
                    .caused_by(e)
            })?;
            Mount::Spring {
                platform: Box::new(MassModel::Explicit {
                    mass,
                    com: Vector3::zeros(),
                    inertia: pi,
                }),
                position: vector(m.position),
                linear_stiffness: vector(m.linear_stiffness),
                angular_stiffness: vector(m.angular_stiffness),
                linear_damping: vector(m.linear_damping),
                angular_damping: vector(m.angular_damping),
            }
        }
    };
    let dt = match r.dt {
        Some(dt) => positive(loc, "rapier.dt", dt)?,
        None => default_step(&mount, control_period),
    };
    let n = (control_period / dt).round();
    if n < 1.0 || (n * dt - control_period).abs() > 1e-9 * control_period {
        return Err(loc.error(
            "rapier.dt",
            format!("{dt} s does not divide control_period = {control_period} s into whole steps"),
        ));
    }
    let bus = if r.bus_parts.is_empty() {
        let bus_mass = positive(loc, "rapier.bus_mass", r.bus_mass.unwrap_or(100.0))?;
        let bus = bus_for_locked_inertia(inertia, bus_mass, &mount, &rapier_wheels);
        if let MassModel::Explicit {
            inertia: bus_inertia,
            ..
        } = &bus
        {
            lyra_controller::inertia::validate(bus_inertia).map_err(|m| {
                loc.error(
                    "spacecraft.inertia",
                    format!("less the wheels' and the platform's inertia about the centre of mass it is not a body's ({m}): give [[rapier.bus_parts]], or lighter or nearer wheels"),
                )
                .caused_by(m)
            })?;
        }
        bus
    } else {
        let parts = r
            .bus_parts
            .iter()
            .enumerate()
            .map(|(i, p)| part(loc, i, p))
            .collect::<Result<Vec<_>, _>>()?;
        MassModel::Parts(parts)
    };
    let drive = match r.drive {
        DriveName::JointMotor => WheelDrive::JointMotor,
        DriveName::Torque => WheelDrive::Torque,
        DriveName::SpeedServo => WheelDrive::SpeedServo {
            gain: positive(loc, "rapier.servo_gain", r.servo_gain.unwrap_or(50.0))?,
        },
    };
    Ok(RapierSpec {
        bus,
        mount,
        wheels: rapier_wheels,
        dt,
        substeps,
        drive,
    })
}
