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

/// The FMI 2.0 states (standard, sec. 3.2.3 and 4.2.4), one bit each so a function's legal
/// states are a mask.
pub mod states {
    pub const INSTANTIATED: u32 = 1 << 0;
    pub const INITIALIZATION: u32 = 1 << 1;
    /// Co-simulation: between steps.
    pub const STEP_COMPLETE: u32 = 1 << 2;
    /// Model Exchange: event mode.
    pub const EVENT: u32 = 1 << 3;
    /// Model Exchange: continuous-time mode.
    pub const CONTINUOUS: u32 = 1 << 4;
    pub const TERMINATED: u32 = 1 << 5;
    pub const ERROR: u32 = 1 << 6;
    pub const FATAL: u32 = 1 << 7;
    /// Co-simulation: a step failed.
    pub const STEP_FAILED: u32 = 1 << 8;
}
use states::*;

/// Everything but FATAL.
pub const ALIVE: u32 = INSTANTIATED
    | INITIALIZATION
    | STEP_COMPLETE
    | EVENT
    | CONTINUOUS
    | TERMINATED
    | ERROR
    | STEP_FAILED;
/// Where variables can be read.
pub const READABLE: u32 =
    INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED | ERROR | STEP_FAILED;
/// Where Real variables can be written (in continuous-time mode, only continuous Real inputs
/// change: FMI 2.0 §3.2.3).
pub const WRITABLE: u32 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS;
/// Where Integer, Boolean and String variables can be written: not in continuous-time mode.
pub const WRITABLE_DISCRETE: u32 = WRITABLE & !CONTINUOUS;

/// Log categories declared in the model description.
pub const CATEGORIES: [&str; 3] = ["logStatusError", "logStatusWarning", "logCalls"];

/// A saved FMU state (fmi2GetFMUstate).
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub state: u32,
    pub time: f64,
    pub values: Vec<f64>,
    pub internal: Vec<f64>,
}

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

    pub fn get(&mut self, function: &str, kind: Kind, vrs: &[u32], out: &mut [f64]) -> Fmi2Status {
        if let Err(s) = self.allow(function, self.readable) {
            return s;
        }
        // Before initialisation the values are the start values (FMI 3.0 §2.3.2): nothing to
        // compute.
        if self.dirty && self.state != INSTANTIATED {
            if let Err(m) = self.model.refresh_outputs() {
                return self.fail(function, &m.to_string());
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
        // Tunable parameters set between steps: the model rebuilds its law with them, and if
        // it refuses them, the old values come back (a refused call changes nothing).
        let retuning = phase == Phase::BetweenSteps && parameter;
        let store = self.model.values_mut();
        let before: Vec<(usize, f64)> = if retuning {
            vrs.iter()
                .map(|vr| (*vr as usize, store[*vr as usize]))
                .collect()
        } else {
            Vec::new()
        };
        for (vr, value) in vrs.iter().zip(values) {
            store[*vr as usize] = *value;
        }
        if retuning {
            if let Err(m) = self.model.retune() {
                let store = self.model.values_mut();
                for (at, old) in before.into_iter().rev() {
                    store[at] = old;
                }
                return self.fail(function, &m.to_string());
            }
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
    pub fn do_step(&mut self, function: &str, t: f64, h: f64) -> Fmi2Status {
        if let Err(s) = self.allow(function, STEP_COMPLETE) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.fail(
                function,
                &format!("communication step {h} must be positive"),
            );
        }
        if !t.is_finite() {
            return self.fail(function, &format!("communication point {t} must be finite"));
        }
        if (t - self.time).abs() > 1e-9 * (1.0 + self.time.abs()) {
            return self.fail(
                function,
                &format!(
                    "current communication point {t} is not the FMU time {}",
                    self.time
                ),
            );
        }
        match self.model.do_step(t, h) {
            Ok(()) => {
                self.dirty = true;
                self.time = t + h;
                FMI2_OK
            }
            // §4.2.4: a doStep that returns fmi2Error leaves the slave in the error state,
            // from which only the getters, fmi2Reset and fmi2FreeInstance are legal.
            Err(m) => self.fail(function, &m.to_string()),
        }
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state,
            time: self.time,
            values: self.model.values().to_vec(),
            internal: self.model.internal_state(),
        }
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
        let table = self.model.table();
        let fresh: Vec<f64> = table.iter().map(|v| v.start).collect();
        self.model.values_mut().copy_from_slice(&fresh);
        let _ = self
            .model
            .restore_internal_state(&self.model_initial_internal());
        self.state = INSTANTIATED;
        self.time = 0.0;
        self.start_time = 0.0;
        self.dirty = true;
    }

    fn model_initial_internal(&self) -> Vec<f64> {
        let mut v = vec![0.0];
        v.extend(std::iter::repeat_n(0.0, self.model.continuous_states()));
        v
    }
}

/// The states a snapshot may hold: those a call can leave an instance in and still continue
/// from. Error and fatal are not among them, nor is any word that is not exactly one state.
const RESTORABLE: u32 =
    INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED | STEP_FAILED;

/// 64-bit FNV-1a: the snapshot's checksum and the model's fingerprint, made to catch a damaged
/// or foreign byte string, not an adversary.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A fingerprint of a model's variable table (names, in order): states of another model, or of
/// another version of this one, carry another.
pub fn model_fingerprint(table: &[crate::variables::Variable]) -> u64 {
    let names: Vec<u8> = table
        .iter()
        .flat_map(|v| v.name.bytes().chain(std::iter::once(0)))
        .collect();
    fnv1a(&names)
}

impl Snapshot {
    /// Little-endian bytes: the format word `LYRAFMU2`, the model's fingerprint, the state, the
    /// time, the two f64 arrays with their lengths, and the FNV-1a checksum of all before it.
    pub fn to_bytes(&self, model: u64) -> Vec<u8> {
        let mut b = Vec::with_capacity(48 + 8 * (self.values.len() + self.internal.len()));
        b.extend_from_slice(b"LYRAFMU2");
        b.extend_from_slice(&model.to_le_bytes());
        b.extend_from_slice(&u64::from(self.state).to_le_bytes());
        b.extend_from_slice(&self.time.to_le_bytes());
        for part in [&self.values, &self.internal] {
            b.extend_from_slice(&(part.len() as u64).to_le_bytes());
            for v in part.iter() {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parse [`Snapshot::to_bytes`] for the model with fingerprint `model`, checking the format,
    /// the checksum, the model, the state word and the time before anything is used.
    pub fn from_bytes(b: &[u8], model: u64) -> Result<Self, &'static str> {
        const NOT_OURS: &str = "the bytes are not a serialized lyra FMU state (format LYRAFMU2)";
        let word = |k: usize| -> Option<[u8; 8]> { b.get(k..k + 8)?.try_into().ok() };
        if b.get(..8) != Some(b"LYRAFMU2".as_slice()) || b.len() < 48 {
            return Err(NOT_OURS);
        }
        let (body, sum) = b.split_at(b.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err("the serialized FMU state is damaged (its checksum does not match)");
        }
        if u64::from_le_bytes(word(8).ok_or(NOT_OURS)?) != model {
            return Err("the serialized FMU state belongs to another model or version");
        }
        let state = u64::from_le_bytes(word(16).ok_or(NOT_OURS)?);
        let restorable = state.count_ones() == 1 && state & u64::from(RESTORABLE) != 0;
        if !restorable {
            return Err("the serialized FMU state holds no state an instance can continue from");
        }
        let time = f64::from_le_bytes(word(24).ok_or(NOT_OURS)?);
        if !time.is_finite() {
            return Err("the serialized FMU state's time is not finite");
        }
        let mut at = 32;
        let mut parts = Vec::new();
        for _ in 0..2 {
            let n = u64::from_le_bytes(word(at).ok_or(NOT_OURS)?) as usize;
            at += 8;
            // The checksum covers the lengths, so a length past the bytes is damage too.
            if n > (body.len() - at) / 8 {
                return Err(NOT_OURS);
            }
            let v: Vec<f64> = (0..n)
                .map(|k| f64::from_le_bytes(word(at + 8 * k).unwrap_or_default()))
                .collect();
            at += 8 * n;
            parts.push(v);
        }
        if at != body.len() {
            return Err(NOT_OURS);
        }
        Ok(Snapshot {
            state: state as u32,
            time,
            internal: parts.pop().unwrap_or_default(),
            values: parts.pop().unwrap_or_default(),
        })
    }
}

/// Name of a state bit, for messages.
pub fn state_name(state: u32) -> &'static str {
    match state {
        INSTANTIATED => "instantiated",
        INITIALIZATION => "initializationMode",
        STEP_COMPLETE => "stepComplete",
        EVENT => "eventMode",
        CONTINUOUS => "continuousTimeMode",
        TERMINATED => "terminated",
        ERROR => "error",
        FATAL => "fatal",
        STEP_FAILED => "stepFailed",
        _ => "unknown",
    }
}
