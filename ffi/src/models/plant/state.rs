//! The plant FMU's own state for FMU states: the analytic plant's state vector, or a Rapier
//! plant's start and steps to replay (see the parent module's doc), or the Model Exchange
//! states before initialisation ended.

use super::{PlantModel, MAX_REPLAY_STEPS};
use crate::error::ModelError;
use crate::models::{Model, ModelState, RapierStep};
use lyra_plant::analytic::StateVector;
use lyra_plant::{AnyPlant, Plant};
use nalgebra::Vector3;

impl PlantModel {
    /// The plant's own state, for FMU states (the sensors' aside).
    pub(super) fn plant_state(&self) -> ModelState {
        let me_states: [f64; 10] = self.me_states.into();
        match &self.plant {
            Some(AnyPlant::Rapier(_)) => {
                let (start, steps) = &self.rapier_history;
                ModelState::Rapier {
                    start: *start,
                    steps: steps
                        .iter()
                        .map(|s| RapierStep {
                            duration: s[0],
                            hdot: [s[1], s[2], s[3]],
                            m_dist: [s[4], s[5], s[6]],
                        })
                        .collect(),
                }
            }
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
        }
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
            ModelState::Rapier { start, steps } => {
                self.initialise(*start)?;
                if !matches!(self.plant, Some(AnyPlant::Rapier(_))) {
                    return Err(ModelError::State(
                        "the saved state is a Rapier plant's, and plant is not 1",
                    ));
                }
                for step in steps {
                    self.advance_held(
                        step.duration,
                        Vector3::from(step.hdot),
                        Vector3::from(step.m_dist),
                    )?;
                    let replayed = self.plant.as_ref().map_or(0, |p| p.integration_steps());
                    if replayed > MAX_REPLAY_STEPS {
                        return Err(ModelError::State(
                            "the saved Rapier state is more than 10^6 Rapier steps from its \
                             start, too long to replay within one call",
                        ));
                    }
                }
                Ok(())
            }
            ModelState::Controller { .. } | ModelState::Sensed { .. } => {
                Err(ModelError::State("the saved state is not a plant's"))
            }
        }
    }
}
