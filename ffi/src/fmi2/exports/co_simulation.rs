//! The 9 Co-Simulation entry points of FMI 2.0 (§4.2).

use super::*;

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _n: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| unsupported(inst, "fmi2SetRealInputDerivatives"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _n: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| unsupported(inst, "fmi2GetRealOutputDerivatives"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    t: Fmi2Real,
    h: Fmi2Real,
    _no_prior: Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(inst, "fmi2DoStep", FMI2_CO_SIMULATION));
        inst.do_step("fmi2DoStep", t, h)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        unsupported(inst, "fmi2CancelStep (steps are never asynchronous)")
    })
}

/// The states the status queries are legal in (the Co-Simulation table of §4.2.4; this slave
/// never has a step in progress).
const STATUS_STATES: u32 = STEP_COMPLETE | STEP_FAILED | TERMINATED;

/// A co-simulation status query in a legal state, or the status that refuses it.
fn status_query(inst: &mut Instance, function: &str) -> Result<(), Fmi2Status> {
    require_type(inst, function, FMI2_CO_SIMULATION)?;
    inst.allow(function, STATUS_STATES)
}

/// §2.1.3: a slave that cannot give the status asked for returns fmi2Discard, and stays as it
/// was.
fn no_such_status(inst: &Instance, function: &str) -> Fmi2Status {
    inst.log(
        FMI2_DISCARD,
        "logStatusWarning",
        &format!("{function}: this status is not available (steps are never asynchronous)"),
    );
    FMI2_DISCARD
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: Fmi2StatusKind,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(status_query(inst, "fmi2GetStatus"));
        no_such_status(inst, "fmi2GetStatus")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetRealStatus";
        try_status!(status_query(inst, F));
        if kind != FMI2_LAST_SUCCESSFUL_TIME {
            return no_such_status(inst, F);
        }
        if value.is_null() {
            return inst.fail(F, "value is NULL");
        }
        *value = inst.time;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    _kind: Fmi2StatusKind,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(status_query(inst, "fmi2GetIntegerStatus"));
        no_such_status(inst, "fmi2GetIntegerStatus")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetBooleanStatus";
        try_status!(status_query(inst, F));
        if kind != FMI2_TERMINATED {
            return no_such_status(inst, F);
        }
        if value.is_null() {
            return inst.fail(F, "value is NULL");
        }
        *value = 0;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    _kind: Fmi2StatusKind,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(status_query(inst, "fmi2GetStringStatus"));
        no_such_status(inst, "fmi2GetStringStatus")
    })
}
