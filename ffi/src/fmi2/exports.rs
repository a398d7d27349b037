//! The 44 FMI 2.0 entry points: the 25 common ones, the 9 of Co-Simulation and the 10 of Model
//! Exchange. Each one converts C arguments, runs inside `catch_unwind` (a panic becomes
//! fmi2Fatal and the instance is marked fatal, so no panic ever unwinds into the host), and calls
//! [`Instance`]. No mathematics here.
#![allow(clippy::missing_safety_doc)]

use super::instance::{states::*, Instance, ALIVE};
use super::types::*;
use super::Fmu;
use crate::variables::Kind;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

fn panic_message(payload: &Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run `f` on the instance behind `c`, turning a panic into fmi2Fatal.
pub(crate) unsafe fn with(
    c: Fmi2Component,
    f: impl FnOnce(&mut Instance) -> Fmi2Status,
) -> Fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    let p = c as *mut Instance;
    if (*p).state == FATAL {
        return FMI2_FATAL;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *p))) {
        Ok(s) => s,
        Err(payload) => {
            let inst = &mut *p;
            inst.state = FATAL;
            inst.log(
                FMI2_FATAL,
                "logStatusError",
                &format!("internal error (panic): {}", panic_message(&payload)),
            );
            FMI2_FATAL
        }
    }
}

/// The caller's array of `n` elements at `p`, checked before anything reads it or allocates for
/// it: `n` at most `limit`, and `p` not NULL when n > 0. The error is logged, naming `what`.
#[inline]
pub(crate) unsafe fn array<'a, T>(
    inst: &mut Instance,
    function: &str,
    what: &str,
    p: *const T,
    n: usize,
    limit: usize,
) -> Result<&'a [T], Fmi2Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if n > limit || p.is_null() {
        return Err(refuse_array(inst, function, what, p.is_null(), n, limit));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

/// Why [`array`] refused an array, logged; out of line, so that the check stays a test and a
/// branch on every call.
#[cold]
#[inline(never)]
fn refuse_array(
    inst: &mut Instance,
    function: &str,
    what: &str,
    null: bool,
    n: usize,
    limit: usize,
) -> Fmi2Status {
    if n > limit {
        inst.fail(
            function,
            &format!("{what}: {n} elements, more than the {limit} this FMU can take"),
        )
    } else {
        debug_assert!(null);
        inst.fail(function, &format!("{what} is NULL with n = {n}"))
    }
}

/// [`array`] for an array the FMU writes.
pub(crate) unsafe fn array_mut<'a, T>(
    inst: &mut Instance,
    function: &str,
    what: &str,
    p: *mut T,
    n: usize,
    limit: usize,
) -> Result<&'a mut [T], Fmi2Status> {
    array(inst, function, what, p as *const T, n, limit)?;
    Ok(if n == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, n)
    })
}

/// The model's variable count: no call on value references needs more.
#[inline]
fn variables(inst: &Instance) -> usize {
    inst.variable_count()
}

fn unsupported(inst: &Instance, function: &str) -> Fmi2Status {
    inst.log(
        FMI2_ERROR,
        "logStatusError",
        &format!("{function} is not supported by this FMU"),
    );
    FMI2_ERROR
}

#[inline]
fn require_type(inst: &Instance, function: &str, t: Fmi2Type) -> Result<(), Fmi2Status> {
    if inst.fmu_type == t {
        Ok(())
    } else {
        Err(wrong_type(inst, function, t))
    }
}

/// A function of the other interface, refused; out of line, as every refusal.
#[cold]
#[inline(never)]
fn wrong_type(inst: &Instance, function: &str, t: Fmi2Type) -> Fmi2Status {
    let kind = if t == FMI2_MODEL_EXCHANGE {
        "Model Exchange"
    } else {
        "Co-Simulation"
    };
    inst.log(
        FMI2_ERROR,
        "logStatusError",
        &format!("{function}: only for a {kind} instance"),
    );
    FMI2_ERROR
}

/// The value of a `Result<_, status>`, or return the status.
#[macro_export]
#[doc(hidden)]
macro_rules! try_status {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(s) => return s,
        }
    };
}

// ---------------------------------------------------------------------------------------------
// Common functions.

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetDebugLogging";
        try_status!(inst.allow(F, ALIVE));
        let limit = super::instance::CATEGORIES.len();
        let cats: Vec<&CStr> = try_status!(array(inst, F, "categories", categories, n, limit))
            .iter()
            .filter(|p| !p.is_null())
            .map(|p| CStr::from_ptr(*p))
            .collect();
        inst.set_debug_logging(logging_on != 0, &cats)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    _resource_location: Fmi2String,
    callbacks: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let callbacks = callbacks.as_ref();
        let name = if instance_name.is_null() {
            CString::default()
        } else {
            CStr::from_ptr(instance_name).to_owned()
        };
        let guid = if guid.is_null() {
            String::new()
        } else {
            CStr::from_ptr(guid).to_string_lossy().into_owned()
        };
        let fmu = Fmu::from_guid(&guid);
        // An instance to log through, even when instantiation is refused.
        let model = fmu.unwrap_or(Fmu::Controller).new_model();
        let blank = name.to_bytes().iter().all(|b| b.is_ascii_whitespace());
        let inst = Instance::new(name, fmu_type, model, callbacks, logging_on != 0);
        // §2.1.5: the name identifies the instance in every message, so it must say something.
        if blank {
            inst.log(
                FMI2_ERROR,
                "logStatusError",
                "fmi2Instantiate: the instance name is NULL, empty or blank",
            );
            return std::ptr::null_mut();
        }
        let Some(fmu) = fmu else {
            inst.log(
                FMI2_ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: GUID {guid} is not a lyra FMU's"),
            );
            return std::ptr::null_mut();
        };
        let type_ok = fmu_type == FMI2_CO_SIMULATION
            || (fmu_type == FMI2_MODEL_EXCHANGE && fmu.model_exchange());
        if !type_ok {
            inst.log(
                FMI2_ERROR,
                "logStatusError",
                &format!(
                    "fmi2Instantiate: {} does not offer FMU type {fmu_type}",
                    fmu.model_identifier()
                ),
            );
            return std::ptr::null_mut();
        }
        Box::into_raw(Box::new(inst)) as Fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance))));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetupExperiment";
        try_status!(inst.allow(F, INSTANTIATED));
        if !start_time.is_finite() {
            return inst.fail(F, &format!("startTime = {start_time} is not finite"));
        }
        let stop_time_defined = stop_time_defined != 0;
        if stop_time_defined && !(stop_time.is_finite() && stop_time >= start_time) {
            return inst.fail(
                F,
                &format!("stopTime = {stop_time} is not a finite time after startTime"),
            );
        }
        inst.start_time = start_time;
        inst.stop_time = stop_time_defined.then_some(stop_time);
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow("fmi2EnterInitializationMode", INSTANTIATED));
        inst.state = INITIALIZATION;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        inst.exit_initialization("fmi2ExitInitializationMode")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(
            "fmi2Terminate",
            STEP_COMPLETE | STEP_FAILED | EVENT | CONTINUOUS
        ));
        inst.state = TERMINATED;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow("fmi2Reset", ALIVE));
        inst.reset();
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetReal";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        let value = try_status!(array_mut(inst, F, "value", value, n, limit));
        inst.get(F, Kind::Real, vr, value)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetInteger";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        let value = try_status!(array_mut(inst, F, "value", value, n, limit));
        let mut tmp = vec![0.0; n];
        let s = inst.get(F, Kind::Integer, vr, &mut tmp);
        for (o, v) in value.iter_mut().zip(&tmp) {
            *o = *v as Fmi2Integer;
        }
        s
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetBoolean";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        no_variables(inst, F, n, vr)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetString";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        no_variables(inst, F, n, vr)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetReal";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        let value = try_status!(array(inst, F, "value", value, n, limit));
        inst.set(F, Kind::Real, vr, value)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const Fmi2Integer,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetInteger";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        let value = try_status!(array(inst, F, "value", value, n, limit));
        let tmp: Vec<f64> = value.iter().map(|v| *v as f64).collect();
        inst.set(F, Kind::Integer, vr, &tmp)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetBoolean";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        no_variables(inst, F, n, vr)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *const Fmi2String,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetString";
        let limit = variables(inst);
        let vr = try_status!(array(inst, F, "vr", vr, n, limit));
        no_variables(inst, F, n, vr)
    })
}

/// Neither FMU has Boolean or String variables: an empty request is fine, any other an error.
fn no_variables(inst: &mut Instance, function: &str, n: usize, vrs: &[u32]) -> Fmi2Status {
    let mask = if function.starts_with("fmi2Get") {
        super::instance::READABLE
    } else {
        super::instance::WRITABLE_DISCRETE
    };
    try_status!(inst.allow(function, mask));
    if n == 0 {
        FMI2_OK
    } else {
        inst.fail(
            function,
            &format!(
                "value reference {} is not of this type (the FMU has none)",
                vrs[0]
            ),
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| unsupported(inst, "fmi2GetDirectionalDerivative"))
}

// The Co-Simulation and Model Exchange entry points, after `try_status!` (macros are scoped by
// their place in the text).
mod co_simulation;
mod fmu_state;
mod model_exchange;

pub use co_simulation::*;
pub use fmu_state::*;
pub use model_exchange::*;
