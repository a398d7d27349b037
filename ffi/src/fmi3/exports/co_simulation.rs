//! FMI 3.0's Co-Simulation entry points (§4.2). The FMUs have no event mode
//! (hasEventMode = false), so a co-simulation instance goes from initialisation straight to step
//! mode and stays there until terminated.

use super::*;

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3EnterStepMode";
        try_status!(require_type(inst, F, FMI2_CO_SIMULATION));
        // Legal only in event mode, which a co-simulation instance of this FMU never enters.
        try_status!(inst.allow(F, EVENT));
        inst.state = STEP_COMPLETE;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: Fmi3Instance,
    _vr: *const Fmi3ValueReference,
    _n_vr: usize,
    _orders: *const i32,
    _values: *mut f64,
    _n_values: usize,
) -> Fmi3Status {
    with(c, |inst| {
        unsupported(
            inst,
            "fmi3GetOutputDerivatives",
            "maxOutputDerivativeOrder = 0",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    t: f64,
    h: f64,
    _no_prior: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3DoStep";
        try_status!(require_type(inst, F, FMI2_CO_SIMULATION));
        let outputs = [event_handling_needed, terminate_simulation, early_return];
        if outputs.iter().any(|p| p.is_null()) || last_successful_time.is_null() {
            return inst.fail(F, "an output argument is NULL");
        }
        let status = inst.do_step(F, t, h);
        for p in outputs {
            *p = false;
        }
        *last_successful_time = inst.time;
        status
    })
}
