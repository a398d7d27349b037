//! The 10 Model Exchange entry points of FMI 2.0 (§3.2), served by LyraPlant only.

use super::*;

/// Where the states, their derivatives and the event indicators can be read (FMI 2.0.4
/// §3.2.3): from initialization mode on, in the error state too.
const ME_READ: u32 = INITIALIZATION | EVENT | CONTINUOUS | TERMINATED | ERROR;

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(
            inst,
            "fmi2EnterEventMode",
            FMI2_MODEL_EXCHANGE
        ));
        try_status!(inst.allow("fmi2EnterEventMode", EVENT | CONTINUOUS));
        inst.state = EVENT;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: Fmi2Component,
    info: *mut Fmi2EventInfo,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(
            inst,
            "fmi2NewDiscreteStates",
            FMI2_MODEL_EXCHANGE
        ));
        try_status!(inst.allow("fmi2NewDiscreteStates", EVENT));
        let changed = match inst.model.event_update() {
            Ok(changed) => changed,
            Err(m) => return inst.fail("fmi2NewDiscreteStates", &m.to_string()),
        };
        if changed {
            inst.mark_dirty();
        }
        if let Some(info) = info.as_mut() {
            *info = Fmi2EventInfo {
                values_of_continuous_states_changed: Fmi2Boolean::from(changed),
                ..Fmi2EventInfo::default()
            };
        }
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(
            inst,
            "fmi2EnterContinuousTimeMode",
            FMI2_MODEL_EXCHANGE
        ));
        try_status!(inst.allow("fmi2EnterContinuousTimeMode", EVENT));
        inst.state = CONTINUOUS;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Fmi2Component,
    _no_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate: *mut Fmi2Boolean,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(
            inst,
            "fmi2CompletedIntegratorStep",
            FMI2_MODEL_EXCHANGE
        ));
        try_status!(inst.allow("fmi2CompletedIntegratorStep", CONTINUOUS));
        let event = inst.model.completed_integrator_step();
        if let Some(e) = enter_event_mode.as_mut() {
            *e = Fmi2Boolean::from(event);
        }
        if let Some(t) = terminate.as_mut() {
            *t = 0;
        }
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, t: Fmi2Real) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(inst, "fmi2SetTime", FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow("fmi2SetTime", EVENT | CONTINUOUS));
        if let Some(why) = inst.time_refusal(t) {
            return inst.fail("fmi2SetTime", &why);
        }
        inst.time = t;
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: Fmi2Component,
    x: *const Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2SetContinuousStates";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, CONTINUOUS));
        if nx != inst.model.continuous_states() {
            return inst.fail(
                F,
                &format!(
                    "{nx} states given, the model has {}",
                    inst.model.continuous_states()
                ),
            );
        }
        let x = try_status!(array(inst, F, "x", x, nx, nx));
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return inst.fail(F, &format!("state value {bad} is not finite"));
        }
        match inst.model.set_states(x) {
            Ok(()) => {
                inst.mark_dirty();
                FMI2_OK
            }
            Err(m) => inst.fail(F, &m.to_string()),
        }
    })
}

unsafe fn read_states(
    c: Fmi2Component,
    function: &'static str,
    out: *mut Fmi2Real,
    n: usize,
    derivative: bool,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(inst, function, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(function, ME_READ));
        if n != inst.model.continuous_states() {
            return inst.fail(
                function,
                &format!(
                    "{n} states asked for, the model has {}",
                    inst.model.continuous_states()
                ),
            );
        }
        let what = if derivative { "derivatives" } else { "x" };
        let out = try_status!(array_mut(inst, function, what, out, n, n));
        let r = if derivative {
            inst.model.derivatives(out)
        } else {
            inst.model.get_states(out)
        };
        match r {
            Ok(()) => FMI2_OK,
            Err(m) => inst.fail(function, &m.to_string()),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: Fmi2Component,
    dx: *mut Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    read_states(c, "fmi2GetDerivatives", dx, nx, true)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: Fmi2Component,
    x: *mut Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    read_states(c, "fmi2GetContinuousStates", x, nx, false)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: Fmi2Component,
    _z: *mut Fmi2Real,
    ni: usize,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(require_type(
            inst,
            "fmi2GetEventIndicators",
            FMI2_MODEL_EXCHANGE
        ));
        try_status!(inst.allow("fmi2GetEventIndicators", ME_READ));
        if ni == 0 {
            FMI2_OK
        } else {
            inst.fail(
                "fmi2GetEventIndicators",
                &format!("{ni} event indicators asked for, the model has none"),
            )
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: Fmi2Component,
    x: *mut Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    with(c, |inst| {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, INSTANTIATED | ME_READ));
        if nx != inst.model.continuous_states() {
            return inst.fail(
                F,
                &format!(
                    "{nx} states asked for, the model has {}",
                    inst.model.continuous_states()
                ),
            );
        }
        let table = inst.model.table();
        try_status!(array_mut(inst, F, "x_nominal", x, nx, nx))
            .iter_mut()
            .zip(crate::models::state_nominals(table))
            .for_each(|(v, nominal)| *v = nominal);
        FMI2_OK
    })
}
