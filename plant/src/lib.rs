//! lyra-plant: the spacecraft plants, their integrators and their environment.
//!
//! - [`analytic`]: the rigid body with reaction wheels, (1.2) and (1.7);
//! - [`integrate`]: fixed-step RK4 and adaptive Dormand–Prince 5(4);
//! - [`env`]: orbits and external torques;
//! - [`friction`]: the wheels' bearing friction (Basilisk's model);
//! - [`rapier`]: the Rapier multibody plant (bus, compliant wheel platform, wheels on joints).
//!
//! Every plant implements [`Plant`], so a runner or an FMU can swap fidelity without other change.

pub mod analytic;
pub mod env;
pub mod friction;
pub mod integrate;
pub mod rapier;

use env::torque::TorqueModel;
use integrate::IntegrateError;
use lyra_controller::figure::Figure;
use lyra_controller::BodyState;
use nalgebra::Vector3;
use thiserror::Error;

/// The wheel command held over one control period.
#[derive(Clone, Copy, Debug)]
pub struct WheelCommand<'a> {
    /// Ḣ = Σ ḣ_i a_i, body axes, N·m.
    pub hdot: Vector3<f64>,
    /// Per-wheel ḣ_i, N·m (rate of each wheel's relative axial momentum).
    pub wheel_rates: &'a [f64],
}

/// Why a plant could not advance.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PlantError {
    #[error("{0} is singular")]
    Singular(&'static str),
    #[error("{what} differ in number")]
    Mismatch { what: &'static str },
    #[error(
        "the control period {period} s is not a whole number of integration steps of {step} s",
        period = Figure::of(.period),
        step = Figure::of(.step),
    )]
    StepMismatch { period: f64, step: f64 },
    #[error(
        "advancing {period} s in steps of {step} s takes more than the {limit} steps one call may run (a call must return in seconds, not hours)",
        period = Figure::of(.period),
        step = Figure::of(.step),
    )]
    TooManySteps { period: f64, step: f64, limit: u64 },
    #[error("integration failed: {0}")]
    Integration(IntegrateError),
    #[error(
        "the plant state became non-finite at t = {t} s",
        t = Figure::of(.t),
    )]
    NonFinite { t: f64 },
    #[error(transparent)]
    Scene(#[from] rapier::SceneError),
    #[error("wheel friction needs the fixed-step integrator (rk4): the adaptive one holds each wheel's momentum rate constant over a period")]
    FrictionNeedsFixedStep,
}

/// A spacecraft plant driven by wheel commands under an external torque.
pub trait Plant {
    /// Current time, s.
    fn time(&self) -> f64;
    /// Attitude, rate and total wheel momentum now.
    fn body_state(&self) -> BodyState;
    /// Each wheel's relative axial momentum h_i, N·m·s.
    fn wheel_momenta(&self) -> &[f64];
    /// Advance by `dt` seconds with the command held and `env` acting.
    fn advance(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
    ) -> Result<(), PlantError>;
    /// [`Plant::advance`], calling `on_step` with the time (s) and state at the end of every
    /// integration step, so that monitors can watch between control samples. A plant whose
    /// steps cannot be observed one by one reports the end of the hold.
    fn advance_observed(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
        on_step: StepObserver,
    ) -> Result<(), PlantError> {
        self.advance(dt, cmd, env)?;
        on_step(self.time(), &self.body_state());
        Ok(())
    }
    /// Integration steps taken so far.
    fn integration_steps(&self) -> u64;
    /// Each wheel's bearing friction torque at the end of the last advance, N·m (empty when
    /// no wheel has friction).
    fn wheel_friction(&self) -> &[f64] {
        &[]
    }
    /// The bodies a viewer can draw, with their shapes in body frames (empty for a plant
    /// without geometry, like the analytic one).
    fn scene(&self) -> Vec<SceneBody> {
        Vec::new()
    }
    /// Each scene body's origin (inertial, m) and attitude now, in [`Plant::scene`]'s order.
    fn body_poses(&self) -> Vec<(Vector3<f64>, lyra_controller::Attitude)> {
        Vec::new()
    }
}

/// What a plant calls at the end of each integration step: time (s) and state.
pub type StepObserver<'a> = &'a mut dyn FnMut(f64, &BodyState);

/// Either plant: a loop matches on it once and runs the concrete plant's statically
/// dispatched code. The analytic plant is held by value (the closed loop's hot path reads it
/// with no indirection); a simulation holds one plant, so the enum's size costs nothing.
#[allow(clippy::large_enum_variant)]
pub enum AnyPlant {
    /// The rigid body with reaction wheels.
    Analytic(analytic::AnalyticPlant),
    /// The Rapier multibody plant.
    Rapier(Box<rapier::RapierPlant>),
}

impl From<analytic::AnalyticPlant> for AnyPlant {
    fn from(p: analytic::AnalyticPlant) -> Self {
        AnyPlant::Analytic(p)
    }
}

impl From<rapier::RapierPlant> for AnyPlant {
    fn from(p: rapier::RapierPlant) -> Self {
        AnyPlant::Rapier(Box::new(p))
    }
}

impl AnyPlant {
    /// The plant as a trait object.
    pub fn as_plant(&self) -> &dyn Plant {
        match self {
            AnyPlant::Analytic(p) => p,
            AnyPlant::Rapier(p) => p.as_ref(),
        }
    }

    /// The plant as a mutable trait object.
    pub fn as_plant_mut(&mut self) -> &mut dyn Plant {
        match self {
            AnyPlant::Analytic(p) => p,
            AnyPlant::Rapier(p) => p.as_mut(),
        }
    }
}

impl Plant for AnyPlant {
    fn time(&self) -> f64 {
        self.as_plant().time()
    }
    fn body_state(&self) -> BodyState {
        self.as_plant().body_state()
    }
    fn wheel_momenta(&self) -> &[f64] {
        self.as_plant().wheel_momenta()
    }
    fn advance(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
    ) -> Result<(), PlantError> {
        self.as_plant_mut().advance(dt, cmd, env)
    }
    fn advance_observed(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
        on_step: StepObserver,
    ) -> Result<(), PlantError> {
        self.as_plant_mut().advance_observed(dt, cmd, env, on_step)
    }
    fn integration_steps(&self) -> u64 {
        self.as_plant().integration_steps()
    }
    fn wheel_friction(&self) -> &[f64] {
        self.as_plant().wheel_friction()
    }
    fn scene(&self) -> Vec<SceneBody> {
        self.as_plant().scene()
    }
    fn body_poses(&self) -> Vec<(Vector3<f64>, lyra_controller::Attitude)> {
        self.as_plant().body_poses()
    }
}

/// A body of a plant's scene, for export to viewers.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneBody {
    /// A name ("bus", "platform", "wheel1", …).
    pub name: String,
    /// Its shapes and their centres, body frame.
    pub parts: Vec<(rapier::PartShape, Vector3<f64>)>,
}
