//! lyra-plant: the spacecraft plants, their integrators and their environment.
//!
//! - [`analytic`]: the rigid body with reaction wheels, (1.2) and (1.7);
//! - [`integrate`]: fixed-step RK4 and adaptive Dormand–Prince 5(4);
//! - [`env`]: orbits and external torques;
//! - [`rapier`]: the Rapier multibody plant (bus, compliant wheel platform, wheels on joints).
//!
//! Every plant implements [`Plant`], so a runner or an FMU can swap fidelity without other change.

pub mod analytic;
pub mod env;
pub mod integrate;
pub mod rapier;

use env::torque::TorqueModel;
use integrate::IntegrateError;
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
#[derive(Debug, Error, PartialEq)]
pub enum PlantError {
    #[error("{0} is singular")]
    Singular(&'static str),
    #[error("{what} differ in number")]
    Mismatch { what: &'static str },
    #[error(
        "the control period {period} s is not a whole number of integration steps of {step} s"
    )]
    StepMismatch { period: f64, step: f64 },
    #[error("integration failed: {0}")]
    Integration(IntegrateError),
    #[error("the plant state became non-finite at t = {t} s")]
    NonFinite { t: f64 },
    #[error("{0}")]
    Scene(String),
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
    /// Integration steps taken so far.
    fn integration_steps(&self) -> u64;
    /// This plant as `Any`, so a caller can reach a concrete plant's statically dispatched
    /// methods (the closed loop's hot path).
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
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

/// A body of a plant's scene, for export to viewers.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneBody {
    /// A name ("bus", "platform", "wheel1", …).
    pub name: String,
    /// Its shapes and their centres, body frame.
    pub parts: Vec<(rapier::PartShape, Vector3<f64>)>,
}
