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
        inst.do_step(t, h)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        unsupported(inst, "fmi2CancelStep (steps are never asynchronous)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: Fmi2StatusKind,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with(c, |inst| {
        unsupported(inst, "fmi2GetStatus (steps are never asynchronous)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(
            "fmi2GetRealStatus",
            STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR
        ));
        if kind != FMI2_LAST_SUCCESSFUL_TIME || value.is_null() {
            return unsupported(inst, "fmi2GetRealStatus for this status kind");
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
    with(c, |inst| unsupported(inst, "fmi2GetIntegerStatus"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(
            "fmi2GetBooleanStatus",
            STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR
        ));
        if kind != FMI2_TERMINATED || value.is_null() {
            return unsupported(inst, "fmi2GetBooleanStatus for this status kind");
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
    with(c, |inst| unsupported(inst, "fmi2GetStringStatus"))
}
