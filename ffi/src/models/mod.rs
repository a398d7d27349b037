//! The two FMU models over lyra's core. Each holds its variable values in table order and calls
//! `lyra-controller` or `lyra-plant` for every computation.

pub mod controller;
pub mod plant;

use crate::error::ModelError;
use crate::variables::{Causality, Variability, Variable};

/// What an FMU model must offer the FMI layer.
pub trait Model: Send {
    /// The variable table (value reference = index).
    fn table(&self) -> &'static [Variable];
    /// Current values, table order.
    fn values(&self) -> &[f64];
    /// Mutable values, table order (the FMI layer checks type, causality and finiteness).
    fn values_mut(&mut self) -> &mut [f64];
    /// Called after inputs or parameters change, before any output is read.
    fn refresh_outputs(&mut self) -> Result<(), ModelError>;
    /// Build the core objects from the parameters (exit of initialisation mode).
    fn initialise(&mut self, start_time: f64) -> Result<(), ModelError>;
    /// Rebuild what depends on the tunable parameters after the master set some of them
    /// outside initialisation. An error refuses the values (the FMI layer restores the old
    /// ones). Models without tunable parameters are never asked.
    fn retune(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    /// Advance from `t` by `h` seconds (co-simulation).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;
    /// Internal state beyond the values (for FMU state save and restore).
    fn internal_state(&self) -> Vec<f64>;
    /// Restore what [`Model::internal_state`] returned.
    fn restore_internal_state(&mut self, state: &[f64]) -> Result<(), ModelError>;
    /// Model Exchange: number of continuous states (0 for co-simulation only).
    fn continuous_states(&self) -> usize {
        0
    }
    /// Model Exchange: read the continuous states.
    fn get_states(&self, _x: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::Unavailable(
            "this model has no continuous states",
        ))
    }
    /// Model Exchange: set the continuous states.
    fn set_states(&mut self, _x: &[f64]) -> Result<(), ModelError> {
        Err(ModelError::Unavailable(
            "this model has no continuous states",
        ))
    }
    /// Model Exchange: after the master's integrator completed a step, whether the model needs
    /// an event (fmi2CompletedIntegratorStep's enterEventMode).
    fn completed_integrator_step(&mut self) -> bool {
        false
    }
    /// Model Exchange: the event update (fmi2NewDiscreteStates); true when it changed the
    /// continuous states' values, which the master must then read back.
    fn event_update(&mut self) -> Result<bool, ModelError> {
        Ok(false)
    }
    /// Model Exchange: the state derivatives at the current states and inputs.
    fn derivatives(&self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::Unavailable(
            "this model has no continuous states",
        ))
    }
}

/// The nominal value of each continuous state, in the order of the state vector (the order of
/// the table's derivatives): what `fmi2GetNominalsOfContinuousStates` reports.
pub fn state_nominals(table: &[Variable]) -> impl Iterator<Item = f64> + '_ {
    table
        .iter()
        .filter_map(|d| d.derivative_of)
        .map(|state| table[state].nominal.unwrap_or(1.0))
}

/// Start values of a table.
pub fn start_values(table: &[Variable]) -> Vec<f64> {
    table.iter().map(|v| v.start).collect()
}

/// Where an instance is, as far as setting a variable goes (FMI 2.0 §2.2.7's table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated or initialization mode: any parameter or input.
    Initialising,
    /// Co-simulation between steps, or Model Exchange event mode: inputs and tunable
    /// parameters.
    BetweenSteps,
    /// Model Exchange continuous-time mode: inputs only.
    Continuous,
}

/// True if the variable may be set in `phase`.
pub fn settable(v: &Variable, phase: Phase) -> bool {
    match v.causality {
        Causality::Input => true,
        Causality::Parameter => {
            phase == Phase::Initialising
                || (phase == Phase::BetweenSteps && v.variability == Variability::Tunable)
        }
        Causality::Output | Causality::Local => false,
    }
}
