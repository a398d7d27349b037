//! The two FMU models over lyra's core. Each holds its variable values in table order and calls
//! `lyra-controller` or `lyra-plant` for every computation.

pub mod controller;
pub mod plant;
pub mod samples;

use crate::error::ModelError;
use crate::variables::{Causality, Kind, Variability, Variable};

/// What a model keeps beyond its variables, for FMU state save and restore: serialized whole
/// with the snapshot (`fmi2::snapshot`), so its bytes come from these types.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ModelState {
    /// The controller: whether its law is built (initialisation has ended).
    Controller {
        /// The law is built.
        built: bool,
        /// The estimator, on estimated knowledge.
        onboard: Option<controller::OnboardState>,
    },
    /// The plant before initialisation ended: the Model Exchange states the master set.
    PlantIdle {
        /// The continuous states (q, ω, H).
        me_states: [f64; 10],
    },
    /// The analytic plant.
    Analytic {
        /// Its time, s.
        time: f64,
        /// Its state vector (q, ω, H).
        x: [f64; 10],
        /// Each wheel's momentum, N·m·s.
        wheel_momenta: [f64; 3],
        /// The Model Exchange states the master set.
        me_states: [f64; 10],
    },
    /// A plant with its sensors on: the plant's own state, and the sensors'.
    Sensed {
        /// The plant's state (analytic or Rapier).
        plant: Box<ModelState>,
        /// The sensors' draws, clock and samples in flight.
        sensors: Box<plant::SensorsState>,
    },
    /// The Rapier plant: its start time (the scene is built from the parameters again) and
    /// its saved state (`RapierPlant::save`: Rapier's snapshot of its world, as CBOR bytes), a
    /// CBOR byte string.
    Rapier {
        /// Its start time, s.
        start: f64,
        /// The world, its clock and the bearings' states: the size of the scene, whatever the
        /// time flown.
        world: ciborium::Value,
    },
}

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
    /// Forget everything since instantiation (fmi2Reset, fmi3Reset): the model as it was made,
    /// start values and all.
    fn reset(&mut self);
    /// Advance from `t` by `h` seconds (co-simulation).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;
    /// Internal state beyond the values (for FMU state save and restore).
    fn internal_state(&self) -> Result<ModelState, ModelError>;
    /// Restore what [`Model::internal_state`] returned.
    fn restore_internal_state(&mut self, state: &ModelState) -> Result<(), ModelError>;
    /// Why these parameters ask for what Model Exchange cannot give (None: nothing), checked
    /// when a Model Exchange instance leaves initialisation.
    fn model_exchange_refusal(&self) -> Option<ModelError> {
        None
    }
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

/// What setting or getting each variable of a table needs, one byte per value reference: its
/// kind, the phases it may be set in, whether it is a parameter and whether it picks an
/// enumeration item. `Instance::set` and `Instance::get` check every value of every call
/// against it; the plain form is the table's [`Variable`]s with [`settable`], which the
/// instance falls back on to name what is wrong, and a test (`ffi/tests/ffi/description.rs`)
/// holds the two equal for every variable, kind and phase.
#[derive(Clone, Debug)]
pub struct Access(Vec<u8>);

impl Access {
    const REAL: u8 = 1 << 0;
    const INTEGER: u8 = 1 << 1;
    const INITIALISING: u8 = 1 << 2;
    const BETWEEN_STEPS: u8 = 1 << 3;
    const CONTINUOUS: u8 = 1 << 4;
    const PARAMETER: u8 = 1 << 5;
    const ENUMERATION: u8 = 1 << 6;

    const fn kind_bit(kind: Kind) -> u8 {
        match kind {
            Kind::Real => Self::REAL,
            Kind::Integer => Self::INTEGER,
        }
    }

    const fn phase_bit(phase: Phase) -> u8 {
        match phase {
            Phase::Initialising => Self::INITIALISING,
            Phase::BetweenSteps => Self::BETWEEN_STEPS,
            Phase::Continuous => Self::CONTINUOUS,
        }
    }

    /// The access bytes of `table`, from the plain form.
    pub fn of(table: &[Variable]) -> Self {
        let byte = |v: &Variable| {
            let phases = [Phase::Initialising, Phase::BetweenSteps, Phase::Continuous]
                .into_iter()
                .filter(|p| settable(v, *p))
                .fold(0, |b, p| b | Self::phase_bit(p));
            let parameter = (v.causality == Causality::Parameter) as u8 * Self::PARAMETER;
            let enumeration = v.enumeration.is_some() as u8 * Self::ENUMERATION;
            Self::kind_bit(v.kind) | phases | parameter | enumeration
        };
        Access(table.iter().map(byte).collect())
    }

    /// How many variables the table has.
    #[inline]
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True for an empty table.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The byte of `vr`; 0 (nothing allowed) for an unknown reference.
    #[inline]
    fn byte(&self, vr: u32) -> u8 {
        self.0.get(vr as usize).copied().unwrap_or(0)
    }

    /// True if value reference `vr` exists and is of `kind`.
    #[inline]
    pub fn is(&self, vr: u32, kind: Kind) -> bool {
        self.byte(vr) & Self::kind_bit(kind) != 0
    }

    /// True if `vr` exists, is of `kind` and may be set in `phase`.
    #[inline]
    pub fn allows(&self, vr: u32, kind: Kind, phase: Phase) -> bool {
        let need = Self::kind_bit(kind) | Self::phase_bit(phase);
        self.byte(vr) & need == need
    }

    /// True if `vr` is a parameter (setting it between steps retunes the model).
    #[inline]
    pub fn is_parameter(&self, vr: u32) -> bool {
        self.byte(vr) & Self::PARAMETER != 0
    }

    /// The setter's checks on a whole call in one pass: `Some(any parameter)` when every value
    /// reference may be set as `kind` in `phase`, none picks an enumeration item (those go
    /// to the plain form, which checks the item) and every value is finite; `None` otherwise.
    #[inline]
    pub fn check_set(&self, vrs: &[u32], values: &[f64], kind: Kind, phase: Phase) -> Option<bool> {
        let need = Self::kind_bit(kind) | Self::phase_bit(phase);
        // The bits every reference has, and those any has: one AND and one OR per value, no
        // branch (an unknown reference has no bits, so `every` loses the needed ones).
        let (every, some) = vrs
            .iter()
            .map(|vr| self.byte(*vr))
            .fold((u8::MAX, 0), |(every, some), a| (every & a, some | a));
        let finite = values.iter().fold(true, |all, v| all & v.is_finite());
        let pass = every & need == need && some & Self::ENUMERATION == 0 && finite;
        pass.then_some(some & Self::PARAMETER != 0)
    }

    /// True if every reference in `vrs` exists and is of `kind` (the getters' check).
    #[inline]
    pub fn all_are(&self, vrs: &[u32], kind: Kind) -> bool {
        let every = vrs.iter().fold(u8::MAX, |every, vr| every & self.byte(*vr));
        every & Self::kind_bit(kind) != 0
    }

    /// True if `vr` picks an enumeration item (its value must be one of the items').
    #[inline]
    pub fn is_enumeration(&self, vr: u32) -> bool {
        self.byte(vr) & Self::ENUMERATION != 0
    }
}
