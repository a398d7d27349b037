//! The plant FMU's own state for FMU states: the analytic plant's state vector, or a Rapier
//! plant's start and Rapier's snapshot of its world (see the parent module's doc), or the
//! Model Exchange states before initialisation ended.

use super::PlantModel;
use crate::error::ModelError;
use crate::models::{Model, ModelState};
use lyra_plant::analytic::StateVector;
use lyra_plant::rapier::SavedStateError;
use lyra_plant::{AnyPlant, Plant};

impl PlantModel {
    /// The plant's own state, for FMU states (the sensors' aside).
    pub(super) fn plant_state(&self) -> Result<ModelState, ModelError> {
        let me_states: [f64; 10] = self.me_states.into();
        Ok(match &self.plant {
            Some(AnyPlant::Rapier(r)) => ModelState::Rapier {
                start: self.start_time,
                world: ciborium::Value::Bytes(r.save().map_err(|_| {
                    ModelError::State("the Rapier world could not be written as an FMU state")
                })?),
            },
            Some(AnyPlant::Analytic(p)) => {
                let mut wheel_momenta = [0.0; 3];
                for (to, h) in wheel_momenta.iter_mut().zip(p.wheel_momenta()) {
                    *to = *h;
                }
                ModelState::Analytic {
                    time: p.time(),
                    x: (*p.state_vector()).into(),
                    wheel_momenta,
                    me_states,
                }
            }
            None => ModelState::PlantIdle { me_states },
        })
    }

    /// Restore what [`PlantModel::plant_state`] returned.
    pub(super) fn restore_plant(&mut self, state: &ModelState) -> Result<(), ModelError> {
        match state {
            ModelState::Analytic {
                time,
                x,
                wheel_momenta,
                me_states,
            } => {
                self.initialise(*time)?;
                let x = StateVector::from_column_slice(x);
                let Some(AnyPlant::Analytic(p)) = self.plant.as_mut() else {
                    return Err(ModelError::State(
                        "the saved state is the analytic plant's, and plant is not 0",
                    ));
                };
                p.restore(*time, &x, wheel_momenta);
                self.me_states = StateVector::from_column_slice(me_states);
                Ok(())
            }
            ModelState::PlantIdle { me_states } => {
                self.plant = None;
                self.me_states = StateVector::from_column_slice(me_states);
                Ok(())
            }
            ModelState::Rapier { start, world } => {
                self.initialise(*start)?;
                let Some(AnyPlant::Rapier(r)) = self.plant.as_mut() else {
                    return Err(ModelError::State(
                        "the saved state is a Rapier plant's, and plant is not 1",
                    ));
                };
                const NOT_SAVED: &str =
                    "the saved Rapier world is not a Rapier plant's saved state";
                let ciborium::Value::Bytes(saved) = world else {
                    return Err(ModelError::State(NOT_SAVED));
                };
                r.resume(saved).map_err(|e| {
                    ModelError::State(match e {
                        SavedStateError::OtherScene => {
                            "the saved Rapier world is not of the scene the parameters give"
                        }
                        _ => NOT_SAVED,
                    })
                })?;
                Ok(())
            }
            ModelState::Controller { .. } | ModelState::Sensed { .. } => {
                Err(ModelError::State("the saved state is not a plant's"))
            }
        }
    }
}
