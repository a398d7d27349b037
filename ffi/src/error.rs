//! What the FMU models and the C API report when a call cannot be carried out. Each message
//! names the variable and its value; the FMI layer logs it, the C API keeps it as the last
//! error.

use thiserror::Error;

/// Why a model refused a call.
#[derive(Debug, Error, PartialEq)]
pub enum ModelError {
    /// A parameter or input outside its domain: `name = value requirement`.
    #[error("{name} = {value} {requirement}")]
    OutOfDomain {
        /// The variable's name as the model description gives it.
        name: std::borrow::Cow<'static, str>,
        /// Its value, formatted.
        value: String,
        /// What it must be, as a phrase ("must be positive").
        requirement: &'static str,
    },
    /// J is not a physical inertia.
    #[error("J: {0}")]
    Inertia(#[from] lyra_controller::inertia::InertiaError),
    /// J less the Rapier wheels' and platform's inertia is not a body's.
    #[error("J less the Rapier wheels' and platform's inertia about the centre of mass is not a body's ({0}): lighter or nearer wheels, or a larger J")]
    RapierBus(lyra_controller::inertia::InertiaError),
    /// The plant refused to be built or to advance.
    #[error("{0}")]
    Plant(#[from] lyra_plant::PlantError),
    /// The wheels could not be built.
    #[error("{0}")]
    Wheels(#[from] lyra_controller::wheels::WheelError),
    /// The Rapier scene was refused.
    #[error(transparent)]
    Scene(#[from] lyra_plant::rapier::SceneError),
    /// A sensor's parameters were refused.
    #[error(transparent)]
    Sensor(#[from] lyra_sim::sensors::SensorError),
    /// The call needs what the model does not have, or does not offer.
    #[error("{0}")]
    Unavailable(&'static str),
    /// Saved model state that this model cannot take back.
    #[error("{0}")]
    State(&'static str),
}

impl ModelError {
    /// `name = value` outside its domain. The value's text is shortened as every message's
    /// is ([`lyra_controller::figure::shortened`]): an f64's `{}` runs to hundreds of digits
    /// at the ends of its range.
    pub fn out_of_domain(
        name: impl Into<std::borrow::Cow<'static, str>>,
        value: impl std::fmt::Display,
        requirement: &'static str,
    ) -> Self {
        ModelError::OutOfDomain {
            name: name.into(),
            value: lyra_controller::figure::shortened(&value.to_string()).into_owned(),
            requirement,
        }
    }
}
