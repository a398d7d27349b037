//! One FMU instance: its state machine, logging, and the checks every call makes before the
//! model sees it. The `extern "C"` entry points in `exports.rs` are one line each over these
//! methods. The FMI 3.0 front (`crate::fmi3`) uses the same instance: the two generations'
//! states map one to one onto the bits below (FMI 3.0's step mode is FMI 2.0's stepComplete),
//! and they differ in the logger's signature and in where an error leaves the instance
//! ([`Instance::new_fmi3`]).

use super::types::*;
use crate::error::ModelError;
use crate::models::{settable, Access, Model, Phase};
use crate::variables::{Kind, Variable};
use std::ffi::{CStr, CString};

pub use super::snapshot::{model_fingerprint, Snapshot};

pub use super::states::{self, state_name, ALIVE, READABLE, WRITABLE, WRITABLE_DISCRETE};
use states::*;

/// Log categories declared in the model description.
pub const CATEGORIES: [&str; 3] = ["logStatusError", "logStatusWarning", "logCalls"];

/// A value reference the call cannot use.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReferenceError {
    /// No variable has it.
    #[error("unknown value reference {0}")]
    Unknown(u32),
    /// Its variable is of another type than the call's.
    #[error("value reference {vr} ({name}) is not of this type")]
    WrongType {
        /// The value reference.
        vr: u32,
        /// Its variable.
        name: &'static str,
    },
}

/// The host's logging callback: FMI 2.0's variadic one with the instance name, or FMI 3.0's
/// `fmi3LogMessageCallback(instanceEnvironment, status, category, message)`.
#[derive(Clone, Copy)]
enum Logger {
    None,
    Fmi2(Fmi2CallbackLogger, Fmi2ComponentEnvironment),
    Fmi3(crate::fmi3::types::Fmi3LogMessage, *mut std::ffi::c_void),
}

/// One instance.
pub struct Instance {
    pub name: CString,
    pub fmu_type: Fmi2Type,
    pub model: Box<dyn Model>,
    /// The checks of the getters and setters on the model's table, packed ([`Access`]).
    access: Access,
    pub state: u32,
    pub time: f64,
    pub start_time: f64,
    /// The experiment's declared end, when the master gave one: no step or time past it
    /// (FMI 3.0 §2.3.2 requires the refusal; FMI 2.0 §2.1.6 allows it).
    pub stop_time: Option<f64>,
    logger: Logger,
    /// Where a call that fails with an error leaves the instance: FMI 2.0's error state, or
    /// terminated in FMI 3.0 (§2.3's super state FMU State Settable).
    error_state: u32,
    /// Where variables can be read: FMI 3.0 adds the instantiated state (start values).
    readable: u32,
    logging_on: bool,
    enabled: [bool; 3],
    /// Inputs or parameters changed since the outputs were last computed.
    dirty: bool,
}

impl Instance {
    pub fn new(
        name: CString,
        fmu_type: Fmi2Type,
        model: Box<dyn Model>,
        callbacks: Option<&Fmi2CallbackFunctions>,
        logging_on: bool,
    ) -> Self {
        Self {
            name,
            fmu_type,
            access: Access::of(model.table()),
            model,
            state: INSTANTIATED,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            logger: match callbacks {
                Some(Fmi2CallbackFunctions {
                    logger: Some(logger),
                    component_environment,
                    ..
                }) => Logger::Fmi2(*logger, *component_environment),
                _ => Logger::None,
            },
            error_state: ERROR,
            readable: READABLE,
            logging_on,
            enabled: [true; 3],
            dirty: true,
        }
    }

    /// An FMI 3.0 instance (`fmi3Instantiate…`): the FMI 3.0 logger, and errors leave it
    /// terminated.
    pub fn new_fmi3(
        name: CString,
        fmu_type: Fmi2Type,
        model: Box<dyn Model>,
        logger: Option<crate::fmi3::types::Fmi3LogMessage>,
        environment: *mut std::ffi::c_void,
        logging_on: bool,
    ) -> Self {
        let mut inst = Self::new(name, fmu_type, model, None, logging_on);
        inst.logger = logger.map_or(Logger::None, |l| Logger::Fmi3(l, environment));
        inst.error_state = TERMINATED;
        inst.readable = READABLE | INSTANTIATED;
        inst
    }

    /// Send one message to the host's logger. FMI 2.0's format is always "%s", so a message
    /// holding '%' is never read as a format.
    pub fn log(&self, status: Fmi2Status, category: &str, message: &str) {
        if let Logger::None = self.logger {
            return;
        }
        let k = CATEGORIES.iter().position(|c| *c == category);
        let wanted = status >= FMI2_ERROR || (self.logging_on && k.is_none_or(|k| self.enabled[k]));
        if !wanted {
            return;
        }
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the host gave this logger with this environment; all strings are NUL-terminated
        // and outlive the call.
        match self.logger {
            Logger::None => {}
            Logger::Fmi2(logger, environment) => unsafe {
                logger(
                    environment,
                    self.name.as_ptr(),
                    status,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            },
            Logger::Fmi3(logger, environment) => unsafe {
                logger(environment, status, category.as_ptr(), message.as_ptr())
            },
        }
    }

    /// Check that `function` may be called now; otherwise log and return fmi2Error (an FMI 3.0
    /// instance is then terminated, as after any error).
    #[inline]
    pub fn allow(&mut self, function: &str, mask: u32) -> Result<(), Fmi2Status> {
        if self.state & mask != 0 {
            if self.logging_on {
                self.log(FMI2_OK, "logCalls", function);
            }
            Ok(())
        } else {
            Err(self.illegal_call(function))
        }
    }

    /// The refusal of a call in a state that does not allow it: kept out of line, so that the
    /// checks every call makes stay a test and a branch.
    #[cold]
    #[inline(never)]
    fn illegal_call(&mut self, function: &str) -> Fmi2Status {
        self.log(
            FMI2_ERROR,
            "logStatusError",
            &format!(
                "{function}: illegal call sequence (state {})",
                state_name(self.state)
            ),
        );
        if self.error_state == TERMINATED && self.state != FATAL {
            self.state = TERMINATED;
        }
        FMI2_ERROR
    }

    /// The model's variable count (the length of its table).
    #[inline]
    pub fn variable_count(&self) -> usize {
        self.access.len()
    }

    /// The outputs must be recomputed before they are next read.
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// Log an error, enter the state an error leaves the instance in (error in FMI 2.0,
    /// terminated in FMI 3.0), and return fmi2Error.
    pub fn fail(&mut self, function: &str, message: &str) -> Fmi2Status {
        self.log(
            FMI2_ERROR,
            "logStatusError",
            &format!("{function}: {message}"),
        );
        self.state = self.error_state;
        FMI2_ERROR
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&CStr]) -> Fmi2Status {
        self.logging_on = on;
        if categories.is_empty() {
            self.enabled = [on; 3];
            return FMI2_OK;
        }
        for c in categories {
            let c = c.to_string_lossy();
            match CATEGORIES.iter().position(|k| *k == c) {
                Some(k) => self.enabled[k] = on,
                None => {
                    self.log(
                        FMI2_ERROR,
                        "logStatusError",
                        &format!("fmi2SetDebugLogging: unknown category {c}"),
                    );
                    return FMI2_ERROR;
                }
            }
        }
        FMI2_OK
    }

    fn lookup(
        table: &'static [Variable],
        vr: u32,
        kind: Kind,
    ) -> Result<&'static Variable, ReferenceError> {
        match table.get(vr as usize) {
            Some(v) if v.kind == kind => Ok(v),
            Some(v) => Err(ReferenceError::WrongType { vr, name: &v.name }),
            None => Err(ReferenceError::Unknown(vr)),
        }
    }

    #[inline(always)]
    pub fn get(&mut self, function: &str, kind: Kind, vrs: &[u32], out: &mut [f64]) -> Fmi2Status {
        if let Err(s) = self.allow(function, self.readable) {
            return s;
        }
        // Before initialisation the values are the start values (FMI 3.0 §2.3.2): nothing to
        // compute.
        if self.dirty && self.state != INSTANTIATED {
            if let Err(m) = self.model.refresh_outputs() {
                return self.model_failed(function, m);
            }
            self.dirty = false;
        }
        if !self.access.all_are(vrs, kind) {
            let bad = vrs.iter().find(|vr| !self.access.is(**vr, kind));
            return self.refuse_reference(function, bad.copied().unwrap_or_default(), kind);
        }
        let values = self.model.values();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = values[*vr as usize];
        }
        FMI2_OK
    }

    #[inline(always)]
    pub fn set(&mut self, function: &str, kind: Kind, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        let mask = match kind {
            Kind::Real => WRITABLE,
            Kind::Integer => WRITABLE_DISCRETE,
        };
        if let Err(s) = self.allow(function, mask) {
            return s;
        }
        let phase = if self.state & (INSTANTIATED | INITIALIZATION) != 0 {
            Phase::Initialising
        } else if self.state & (STEP_COMPLETE | EVENT) != 0 {
            Phase::BetweenSteps
        } else {
            Phase::Continuous
        };
        // Check everything first, so a refused call changes nothing. The common case (valid
        // inputs, no enumeration) takes one pass over the packed access bytes; the table's
        // variables are read, and messages built, only otherwise.
        let parameter = match self.access.check_set(vrs, values, kind, phase) {
            Some(parameter) => parameter,
            None => {
                if let Err(status) = self.check_each(function, kind, phase, vrs, values) {
                    return status;
                }
                vrs.iter().any(|vr| self.access.is_parameter(*vr))
            }
        };
        // Tunable parameters set between steps: the model rebuilds its law with them.
        if phase == Phase::BetweenSteps && parameter {
            return self.set_and_retune(function, vrs, values);
        }
        let store = self.model.values_mut();
        for (vr, value) in vrs.iter().zip(values) {
            store[*vr as usize] = *value;
        }
        self.dirty = true;
        FMI2_OK
    }

    /// Set tunable parameters between steps and have the model rebuild what depends on them;
    /// if it refuses them, the old values come back (a refused call changes nothing). Out of
    /// line: a master does this rarely, and inputs every step.
    #[cold]
    #[inline(never)]
    fn set_and_retune(&mut self, function: &str, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        let store = self.model.values_mut();
        let before: Vec<(usize, f64)> = vrs
            .iter()
            .map(|vr| (*vr as usize, store[*vr as usize]))
            .collect();
        for (vr, value) in vrs.iter().zip(values) {
            store[*vr as usize] = *value;
        }
        if let Err(m) = self.model.retune() {
            let store = self.model.values_mut();
            for (at, old) in before.into_iter().rev() {
                store[at] = old;
            }
            return self.model_failed(function, m);
        }
        self.dirty = true;
        FMI2_OK
    }

    /// A refused reference of a getter: unknown, or of another type.
    #[cold]
    #[inline(never)]
    fn refuse_reference(&mut self, function: &str, vr: u32, kind: Kind) -> Fmi2Status {
        let e = Self::lookup(self.model.table(), vr, kind)
            .err()
            .unwrap_or(ReferenceError::Unknown(vr));
        self.fail(function, &e.to_string())
    }

    /// The plain form of a setter's checks, variable by variable from the table: run when the
    /// packed ones did not pass everything at once (an enumeration to check, or something
    /// wrong, which it names). Ok when every value may be set.
    #[cold]
    #[inline(never)]
    fn check_each(
        &mut self,
        function: &str,
        kind: Kind,
        phase: Phase,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<(), Fmi2Status> {
        let table = self.model.table();
        for (vr, value) in vrs.iter().zip(values) {
            let v = match Self::lookup(table, *vr, kind) {
                Ok(v) => v,
                Err(e) => return Err(self.fail(function, &e.to_string())),
            };
            if !settable(v, phase) {
                let m = format!(
                    "{} cannot be set in state {}",
                    v.name,
                    state_name(self.state)
                );
                return Err(self.fail(function, &m));
            }
            if !value.is_finite() {
                return Err(self.fail(function, &format!("{} = {value} is not finite", v.name)));
            }
            if let Some(e) = v.enumeration.filter(|e| !e.admits(*value)) {
                let names: Vec<String> = e
                    .items
                    .iter()
                    .enumerate()
                    .map(|(k, (n, _))| format!("{k} = {n}"))
                    .collect();
                let m = format!("{} = {value} is none of {}", v.name, names.join(", "));
                return Err(self.fail(function, &m));
            }
        }
        Ok(())
    }

    /// `function` is the caller's name for the call (fmi2… or fmi3…), for messages.
    pub fn exit_initialization(&mut self, function: &str) -> Fmi2Status {
        if let Err(s) = self.allow(function, INITIALIZATION) {
            return s;
        }
        if self.fmu_type == FMI2_MODEL_EXCHANGE {
            if let Some(m) = self.model.model_exchange_refusal() {
                return self.fail(function, &m.to_string());
            }
        }
        if let Err(m) = self.model.initialise(self.start_time) {
            return self.fail(function, &m.to_string());
        }
        self.time = self.start_time;
        self.dirty = true;
        self.state = if self.fmu_type == FMI2_MODEL_EXCHANGE {
            EVENT
        } else {
            STEP_COMPLETE
        };
        FMI2_OK
    }

    /// One communication step; `function` names the call in messages.
    #[inline(always)]
    pub fn do_step(&mut self, function: &str, t: f64, h: f64) -> Fmi2Status {
        if let Err(s) = self.allow(function, STEP_COMPLETE) {
            return s;
        }
        let on_time = (t - self.time).abs() <= 1e-9 * (1.0 + self.time.abs());
        if !(h.is_finite() && h > 0.0 && t.is_finite() && on_time) || self.past_stop(t + h) {
            return self.refuse_step(function, t, h);
        }
        match self.model.do_step(t, h) {
            Ok(()) => {
                self.dirty = true;
                self.time = t + h;
                FMI2_OK
            }
            // §4.2.4: a doStep that returns fmi2Error leaves the slave in the error state,
            // from which only the getters, fmi2Reset and fmi2FreeInstance are legal.
            Err(m) => self.model_failed(function, m),
        }
    }

    /// The model refused a call: log why and enter the error state; out of line.
    #[cold]
    #[inline(never)]
    fn model_failed(&mut self, function: &str, error: ModelError) -> Fmi2Status {
        self.fail(function, &error.to_string())
    }

    /// Why a communication step is refused before the model sees it.
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, function: &str, t: f64, h: f64) -> Fmi2Status {
        let why = if !(h.is_finite() && h > 0.0) {
            format!("communication step {h} must be positive")
        } else if !t.is_finite() {
            format!("communication point {t} must be finite")
        } else if self.past_stop(t + h) {
            format!(
                "a step to {} would compute past stopTime = {}",
                t + h,
                self.stop_time.unwrap_or_default()
            )
        } else {
            format!(
                "current communication point {t} is not the FMU time {}",
                self.time
            )
        };
        self.fail(function, &why)
    }

    /// True if `t` lies past the declared stopTime (beyond the rounding of a sum of steps,
    /// the same relative 1e-9 a communication point is matched with).
    #[inline]
    pub fn past_stop(&self, t: f64) -> bool {
        self.stop_time
            .is_some_and(|stop| t > stop + 1e-9 * (1.0 + stop.abs()))
    }

    /// Why a time set by a Model Exchange master cannot be used: not finite, or before
    /// startTime (FMI 3.0 §3.2.1). A time past stopTime is answered: a variable-step
    /// integrator (fmpy's CVode among them) evaluates the derivatives past its output time and
    /// interpolates back, which computes no result past stopTime.
    pub fn time_refusal(&self, t: f64) -> Option<String> {
        if !t.is_finite() {
            Some(format!("time {t} is not finite"))
        } else if t < self.start_time {
            Some(format!(
                "time {t} is before startTime = {}",
                self.start_time
            ))
        } else {
            None
        }
    }

    pub fn snapshot(&self) -> Result<Snapshot, ModelError> {
        Ok(Snapshot {
            state: self.state,
            time: self.time,
            values: self.model.values().to_vec(),
            internal: self.model.internal_state()?,
        })
    }

    pub fn restore(&mut self, s: &Snapshot) -> Result<(), ModelError> {
        if s.values.len() != self.model.values().len() {
            return Err(ModelError::State("the FMU state belongs to another model"));
        }
        self.model.values_mut().copy_from_slice(&s.values);
        self.model.restore_internal_state(&s.internal)?;
        self.model.values_mut().copy_from_slice(&s.values);
        self.state = s.state;
        self.time = s.time;
        self.dirty = true;
        Ok(())
    }

    pub fn reset(&mut self) {
        self.model.reset();
        self.state = INSTANTIATED;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.dirty = true;
    }
}
