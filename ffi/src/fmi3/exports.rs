//! The FMI 3.0 entry points over the shared instance (`crate::fmi2::instance`): the common
//! functions here, Co-Simulation's and Model Exchange's in `exports/`. As in FMI 2.0, each
//! runs inside `catch_unwind` (through [`with`]), checks every pointer and size before reading
//! or allocating anything, and bounds counts by the model's variable count. A call that fails
//! with an error leaves the instance terminated (FMI 3.0 §2.3, super state FMU State Settable).
//!
//! Arrays: a value reference names an FMI 3.0 variable ([`super::variables`]); its values are
//! its elements, row-major. Functions for types the FMUs have none of (Float32, Int8 … UInt64,
//! Boolean, String, Binary, Clock) accept an empty request and refuse any other; those for
//! features they do not offer (clocks, configuration mode, derivatives, per-element
//! dependencies) refuse the call.
#![allow(clippy::missing_safety_doc)]

use super::description::TIME_VR;
use super::types::*;
use super::variables::{array_variables, fmi3_type, ArrayVariable, Fmi3Type};
use crate::fmi2::exports::{
    array, array_mut, deserialize_fmu_state, free_fmu_state, get_fmu_state, serialize_fmu_state,
    serialized_fmu_state_size, set_fmu_state, with,
};
use crate::fmi2::instance::{states::*, Instance, ALIVE};
use crate::fmi2::types::{FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE};
use crate::fmi2::Fmu;
use crate::try_status;
use crate::variables::Kind;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

/// Where FMI 3.0 reads variables: every state of an instance that is alive (instantiated gives
/// the start values).
const READ: u32 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED;
/// The super state Initialized.
const INITIALIZED: u32 = STEP_COMPLETE | EVENT | CONTINUOUS;

/// Each model's FMI 3.0 variables, grouped once.
fn arrays(fmu: Fmu) -> &'static [ArrayVariable] {
    static CONTROLLER: OnceLock<Vec<ArrayVariable>> = OnceLock::new();
    static PLANT: OnceLock<Vec<ArrayVariable>> = OnceLock::new();
    let cell = match fmu {
        Fmu::Controller => &CONTROLLER,
        Fmu::Plant => &PLANT,
    };
    cell.get_or_init(|| array_variables(fmu.table()))
}

/// The instance's model, known by its table.
fn fmu_of(inst: &Instance) -> Fmu {
    if inst.model.table().as_ptr() == Fmu::Plant.table().as_ptr() {
        Fmu::Plant
    } else {
        Fmu::Controller
    }
}

/// What a value of a get or set call is: the independent variable, or a table element.
#[derive(Clone, Copy, PartialEq)]
enum Value {
    Time,
    Element(u32),
}

/// The values behind `vrs` (value reference 0 is time, k > 0 the (k − 1)-th array variable),
/// checked against the call's type and `n_values`.
fn elements(
    inst: &mut Instance,
    function: &str,
    ty: Fmi3Type,
    vrs: &[u32],
    n_values: usize,
) -> Result<Vec<Value>, Fmi3Status> {
    let vars = arrays(fmu_of(inst));
    let table = inst.model.table();
    let mut out = Vec::with_capacity(n_values);
    for vr in vrs {
        if *vr == TIME_VR && ty == Fmi3Type::Float64 {
            out.push(Value::Time);
            continue;
        }
        let Some(v) = vr.checked_sub(1).and_then(|k| vars.get(k as usize)) else {
            return Err(inst.fail(function, &format!("unknown value reference {vr}")));
        };
        if fmi3_type(&table[v.first]) != ty {
            return Err(inst.fail(
                function,
                &format!("value reference {vr} ({}) is not of this type", v.name),
            ));
        }
        out.extend(v.elements().map(|e| Value::Element(e as u32)));
    }
    if out.len() != n_values {
        return Err(inst.fail(
            function,
            &format!(
                "nValues = {n_values}, but the variables asked for hold {} values",
                out.len()
            ),
        ));
    }
    Ok(out)
}

/// The table elements among `values`.
fn table_elements(values: &[Value]) -> Vec<u32> {
    values
        .iter()
        .filter_map(|v| match v {
            Value::Element(e) => Some(*e),
            Value::Time => None,
        })
        .collect()
}

/// The model's element count: no call on values needs more.
fn values_limit(inst: &Instance) -> usize {
    inst.model.table().len()
}

/// Refuse a function this FMU does not offer (its capability flag is false, or it has no
/// variables of the kind the function needs).
fn unsupported(inst: &mut Instance, function: &str, why: &str) -> Fmi3Status {
    inst.fail(function, &format!("not supported by this FMU: {why}"))
}

pub(super) fn require_type(inst: &mut Instance, function: &str, t: i32) -> Result<(), Fmi3Status> {
    if inst.fmu_type == t {
        return Ok(());
    }
    let kind = if t == FMI2_MODEL_EXCHANGE {
        "Model Exchange"
    } else {
        "Co-Simulation"
    };
    Err(inst.fail(function, &format!("only for a {kind} instance")))
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3SetDebugLogging";
        try_status!(inst.allow(F, ALIVE));
        let limit = crate::fmi2::instance::CATEGORIES.len();
        let cats: Vec<&CStr> = try_status!(array(inst, F, "categories", categories, n, limit))
            .iter()
            .filter(|p| !p.is_null())
            .map(|p| CStr::from_ptr(*p))
            .collect();
        let s = inst.set_debug_logging(logging_on, &cats);
        if s != FMI3_OK {
            inst.state = TERMINATED;
        }
        s
    })
}

/// Both instantiation functions: check the name and the token, and build the instance.
unsafe fn instantiate(
    function: &str,
    fmu_type: i32,
    instance_name: Fmi3String,
    token: Fmi3String,
    logging_on: bool,
    (environment, logger): (Fmi3InstanceEnvironment, Option<Fmi3LogMessage>),
    refusal: Option<&str>,
) -> Fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = if instance_name.is_null() {
            CString::default()
        } else {
            CStr::from_ptr(instance_name).to_owned()
        };
        let token = if token.is_null() {
            String::new()
        } else {
            CStr::from_ptr(token).to_string_lossy().into_owned()
        };
        let fmu = Fmu::from_guid(&token);
        let model = fmu.unwrap_or(Fmu::Controller).new_model();
        let blank = name.to_bytes().iter().all(|b| b.is_ascii_whitespace());
        let inst = Instance::new_fmi3(name, fmu_type, model, logger, environment, logging_on);
        let refuse = |why: String| {
            inst.log(FMI3_ERROR, "logStatusError", &format!("{function}: {why}"));
            std::ptr::null_mut()
        };
        if blank {
            return refuse("the instance name is NULL, empty or blank".into());
        }
        let Some(fmu) = fmu else {
            return refuse(format!("instantiationToken {token} is not a lyra FMU's"));
        };
        if fmu_type == FMI2_MODEL_EXCHANGE && !fmu.model_exchange() {
            return refuse(format!(
                "{} does not offer Model Exchange",
                fmu.model_identifier()
            ));
        }
        if let Some(why) = refusal {
            return refuse(why.to_string());
        }
        Box::into_raw(Box::new(inst)) as Fmi3Instance
    }));
    result.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    logger: Option<Fmi3LogMessage>,
) -> Fmi3Instance {
    instantiate(
        "fmi3InstantiateModelExchange",
        FMI2_MODEL_EXCHANGE,
        instance_name,
        token,
        logging_on,
        (environment, logger),
        None,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate: *const Fmi3ValueReference,
    n_required_intermediate: usize,
    environment: Fmi3InstanceEnvironment,
    logger: Option<Fmi3LogMessage>,
    _intermediate_update: Fmi3IntermediateUpdate,
) -> Fmi3Instance {
    // §4.2: eventModeUsed may only be true when hasEventMode is (it is false here); no
    // variable has intermediateUpdate = true.
    let refusal = if event_mode_used {
        Some("eventModeUsed = true, but this FMU has no event mode (hasEventMode = false)")
    } else if n_required_intermediate > 0 {
        Some("requiredIntermediateVariables given, but no variable has intermediateUpdate")
    } else {
        None
    };
    instantiate(
        "fmi3InstantiateCoSimulation",
        FMI2_CO_SIMULATION,
        instance_name,
        token,
        logging_on,
        (environment, logger),
        refusal,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: Fmi3String,
    _token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    logger: Option<Fmi3LogMessage>,
    _clock_update: *const std::ffi::c_void,
    _lock_preemption: *const std::ffi::c_void,
    _unlock_preemption: *const std::ffi::c_void,
) -> Fmi3Instance {
    if let Some(log) = logger {
        let _ = catch_unwind(|| {
            log(
                environment,
                FMI3_ERROR,
                c"logStatusError".as_ptr(),
                c"fmi3InstantiateScheduledExecution: this FMU offers no Scheduled Execution"
                    .as_ptr(),
            )
        });
    }
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance))));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi3Boolean,
    stop_time: f64,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3EnterInitializationMode";
        try_status!(inst.allow(F, INSTANTIATED));
        if !start_time.is_finite() {
            return inst.fail(F, &format!("startTime = {start_time} is not finite"));
        }
        if stop_time_defined && !(stop_time.is_finite() && stop_time >= start_time) {
            return inst.fail(
                F,
                &format!("stopTime = {stop_time} is not a finite time after startTime"),
            );
        }
        inst.start_time = start_time;
        inst.stop_time = stop_time_defined.then_some(stop_time);
        inst.state = INITIALIZATION;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        inst.exit_initialization("fmi3ExitInitializationMode")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3EnterEventMode";
        // Co-simulation instances never use event mode (eventModeUsed is refused).
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, CONTINUOUS));
        inst.state = EVENT;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        try_status!(inst.allow("fmi3Terminate", INITIALIZED));
        inst.state = TERMINATED;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        try_status!(inst.allow("fmi3Reset", ALIVE));
        inst.reset();
        FMI3_OK
    })
}

/// A getter: checked arrays, the elements behind the value references, the shared instance's
/// read, and `convert` into the caller's type.
unsafe fn get_values<T>(
    c: Fmi3Instance,
    (function, ty): (&'static str, Fmi3Type),
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    values: *mut T,
    n_values: usize,
    convert: fn(f64) -> T,
) -> Fmi3Status {
    with(c, |inst| {
        try_status!(inst.allow(function, READ));
        let limit = values_limit(inst);
        let vr = try_status!(array(inst, function, "valueReferences", vr, n_vr, limit));
        let values = try_status!(array_mut(inst, function, "values", values, n_values, limit));
        let asked = try_status!(elements(inst, function, ty, vr, n_values));
        let kind = if ty == Fmi3Type::Float64 {
            Kind::Real
        } else {
            Kind::Integer
        };
        let scalars = table_elements(&asked);
        let mut read = vec![0.0; scalars.len()];
        let s = inst.get(function, kind, &scalars, &mut read);
        let mut from_table = read.into_iter();
        for (o, v) in values.iter_mut().zip(&asked) {
            *o = convert(match v {
                Value::Time => inst.time,
                Value::Element(_) => from_table.next().unwrap_or_default(),
            });
        }
        s
    })
}

/// A setter, as [`get_values`].
unsafe fn set_values<T: Copy>(
    c: Fmi3Instance,
    (function, ty): (&'static str, Fmi3Type),
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    values: *const T,
    n_values: usize,
    convert: fn(T) -> f64,
) -> Fmi3Status {
    with(c, |inst| {
        let limit = values_limit(inst);
        let vr = try_status!(array(inst, function, "valueReferences", vr, n_vr, limit));
        let values = try_status!(array(inst, function, "values", values, n_values, limit));
        // The state is checked by the shared instance's set, after the references: an
        // illegal state and a bad reference both end in terminated.
        let asked = try_status!(elements(inst, function, ty, vr, n_values));
        if asked.contains(&Value::Time) {
            return inst.fail(
                function,
                "time is the independent variable; it cannot be set",
            );
        }
        let scalars = table_elements(&asked);
        let written: Vec<f64> = values.iter().map(|v| convert(*v)).collect();
        let kind = if ty == Fmi3Type::Float64 {
            Kind::Real
        } else {
            Kind::Integer
        };
        inst.set(function, kind, &scalars, &written)
    })
}

/// The getter and setter of a type the FMUs have variables of: `$value` the C type of one
/// value, `$ty` its FMI 3.0 type, and the conversions from and to the table's f64.
macro_rules! present_type {
    ($get:ident, $set:ident, $value:ty, $ty:expr, $from_table:expr, $to_table:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            n_vr: usize,
            values: *mut $value,
            n_values: usize,
        ) -> Fmi3Status {
            let call = (stringify!($get), $ty);
            get_values(c, call, vr, n_vr, values, n_values, $from_table)
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            n_vr: usize,
            values: *const $value,
            n_values: usize,
        ) -> Fmi3Status {
            let call = (stringify!($set), $ty);
            set_values(c, call, vr, n_vr, values, n_values, $to_table)
        }
    };
}

present_type!(
    fmi3GetFloat64,
    fmi3SetFloat64,
    f64,
    Fmi3Type::Float64,
    |v| v,
    |v| v
);
present_type!(
    fmi3GetInt32,
    fmi3SetInt32,
    i32,
    Fmi3Type::Int32,
    |v| v as i32,
    f64::from
);
// The enumerations hold small whole numbers; a value past ±2^53 is out of every item's range,
// which the instance checks, anyway.
present_type!(
    fmi3GetInt64,
    fmi3SetInt64,
    i64,
    Fmi3Type::Int64,
    |v| v as i64,
    |v| v as f64
);

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    get_fmu_state(c, "fmi3GetFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    set_fmu_state(c, "fmi3SetFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    free_fmu_state(c, "fmi3FreeFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    serialized_fmu_state_size(c, "fmi3SerializedFMUStateSize", state, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    bytes: *mut Fmi3Byte,
    size: usize,
) -> Fmi3Status {
    serialize_fmu_state(
        c,
        "fmi3SerializeFMUState",
        state,
        bytes as *mut c_char,
        size,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    bytes: *const Fmi3Byte,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    deserialize_fmu_state(
        c,
        "fmi3DeserializeFMUState",
        bytes as *const c_char,
        size,
        state,
    )
}

// The Co-Simulation and Model Exchange entry points, and those of what the FMUs do not have.
mod absent;
mod co_simulation;
mod model_exchange;

pub use absent::*;
pub use co_simulation::*;
pub use model_exchange::*;
