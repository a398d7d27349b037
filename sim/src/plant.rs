//! The plant a run flies, from what its scenario says: the one builder behind `lyra run`
//! ([`crate::simulation::Simulation::from_scenario`]) and the plant FMU (lyra-ffi's LyraPlant,
//! whose parameters say the same things).

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::friction::WheelFrictions;
use lyra_plant::rapier::{RapierPlant, RapierSpec};
use lyra_plant::{AnyPlant, PlantError};
use nalgebra::{Matrix3, Vector3};

/// What a plant is built from.
pub struct PlantSpec<'a> {
    /// The spacecraft's inertia with the wheels locked, kg·m² (the analytic plant's; a Rapier
    /// scene carries its own).
    pub inertia: Matrix3<f64>,
    /// Attitude at the start.
    pub attitude: Attitude,
    /// Body rate at the start, rad/s.
    pub w: Vector3<f64>,
    /// Each wheel's spin axis (body axes) and axial inertia, kg·m².
    pub wheels: Vec<(Vector3<f64>, f64)>,
    /// Each wheel's momentum at the start, N·m·s.
    pub momenta: &'a [f64],
    /// The analytic plant's integrator.
    pub integrator: Integrator,
    /// The Rapier scene, for the multibody plant (None: the analytic plant).
    pub rapier: Option<&'a RapierSpec>,
    /// The wheels' bearing friction (None: frictionless).
    pub friction: Option<WheelFrictions>,
}

/// The plant `spec` describes: the analytic plant, or the Rapier plant of its scene, with the
/// bearing friction on either.
pub fn build(spec: PlantSpec) -> Result<AnyPlant, PlantError> {
    let plant = match spec.rapier {
        None => AnyPlant::Analytic(AnalyticPlant::new(
            spec.inertia,
            spec.attitude,
            spec.w,
            spec.wheels.iter().map(|(axis, _)| *axis).collect(),
            spec.wheels.iter().map(|(_, inertia)| *inertia).collect(),
            spec.momenta.to_vec(),
            spec.integrator,
        )?),
        Some(scene) => AnyPlant::Rapier(Box::new(RapierPlant::new(
            scene,
            spec.attitude,
            spec.w,
            spec.momenta,
        )?)),
    };
    with_friction(plant, spec.friction)
}

/// `plant` with the wheels' bearing `friction`, if any.
pub fn with_friction(
    plant: AnyPlant,
    friction: Option<WheelFrictions>,
) -> Result<AnyPlant, PlantError> {
    Ok(match (plant, friction) {
        (plant, None) => plant,
        (AnyPlant::Analytic(p), Some(f)) => AnyPlant::Analytic(p.with_friction(f)?),
        (AnyPlant::Rapier(p), Some(f)) => AnyPlant::Rapier(Box::new(p.with_friction(f)?)),
    })
}
