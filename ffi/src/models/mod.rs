//! The two FMU models over lyra's core. Each holds its variable values in table order and calls
//! `lyra-controller` or `lyra-plant` for every computation.

pub mod controller;
pub mod plant;

use crate::error::ModelError;
use crate::variables::{Causality, Variable};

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
    /// Model Exchange: the state derivatives at the current states and inputs.
    fn derivatives(&self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Err(ModelError::Unavailable(
            "this model has no continuous states",
        ))
    }
}

/// Start values of a table.
pub fn start_values(table: &[Variable]) -> Vec<f64> {
    table.iter().map(|v| v.start).collect()
}

/// True if the variable may be set in the current phase.
pub fn settable(v: &Variable, initialising: bool) -> bool {
    match v.causality {
        Causality::Input => true,
        Causality::Parameter => initialising,
        Causality::Output | Causality::Local => false,
    }
}
