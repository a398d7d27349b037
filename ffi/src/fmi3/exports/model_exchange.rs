//! FMI 3.0's Model Exchange entry points (§3.2), for the plant: its continuous states are q, ω
//! and the wheel momenta, with the same step event that renormalises q as in FMI 2.0.

use super::*;

/// Where the states and derivatives can be read (§2.3: initialization, event, continuous-time
/// and terminated states).
const ME_READ: u32 = INITIALIZATION | EVENT | CONTINUOUS | TERMINATED;

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: Fmi3Instance) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3EnterContinuousTimeMode";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, EVENT));
        inst.state = CONTINUOUS;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: Fmi3Instance,
    discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    nominals_changed: *mut Fmi3Boolean,
    values_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean,
    next_event_time: *mut f64,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3UpdateDiscreteStates";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, EVENT));
        let flags = [
            discrete_states_need_update,
            terminate_simulation,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ];
        if flags.iter().any(|p| p.is_null()) || next_event_time.is_null() {
            return inst.fail(F, "an output argument is NULL");
        }
        let changed = match inst.model.event_update() {
            Ok(changed) => changed,
            Err(m) => return inst.fail(F, &m.to_string()),
        };
        if changed {
            inst.mark_dirty();
        }
        for p in flags {
            *p = false;
        }
        *values_changed = changed;
        *next_event_time = 0.0;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: Fmi3Instance,
    _no_prior: Fmi3Boolean,
    enter_event_mode: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3CompletedIntegratorStep";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, CONTINUOUS));
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return inst.fail(F, "an output argument is NULL");
        }
        *enter_event_mode = inst.model.completed_integrator_step();
        *terminate_simulation = false;
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(c: Fmi3Instance, t: f64) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3SetTime";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, CONTINUOUS));
        if let Some(why) = inst.time_refusal(t) {
            return inst.fail(F, &why);
        }
        inst.time = t;
        FMI3_OK
    })
}

/// The count the caller gave, checked against the model's states.
fn state_count(inst: &mut Instance, function: &str, n: usize) -> Result<(), Fmi3Status> {
    let nx = inst.model.continuous_states();
    if n == nx {
        Ok(())
    } else {
        Err(inst.fail(
            function,
            &format!("nContinuousStates = {n}, the model has {nx}"),
        ))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    c: Fmi3Instance,
    x: *const f64,
    n: usize,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3SetContinuousStates";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, CONTINUOUS));
        try_status!(state_count(inst, F, n));
        let x = try_status!(array(inst, F, "continuousStates", x, n, n));
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return inst.fail(F, &format!("state value {bad} is not finite"));
        }
        match inst.model.set_states(x) {
            Ok(()) => {
                inst.mark_dirty();
                FMI3_OK
            }
            Err(m) => inst.fail(F, &m.to_string()),
        }
    })
}

/// The states, their derivatives or their nominals into the caller's array.
#[derive(Clone, Copy, PartialEq)]
enum Read {
    States,
    Derivatives,
    Nominals,
}

unsafe fn read(
    c: Fmi3Instance,
    function: &'static str,
    what: Read,
    out: *mut f64,
    n: usize,
) -> Fmi3Status {
    with(c, |inst| {
        try_status!(require_type(inst, function, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(function, ME_READ));
        try_status!(state_count(inst, function, n));
        let out = try_status!(array_mut(inst, function, "values", out, n, n));
        let r = match what {
            Read::States => inst.model.get_states(out),
            Read::Derivatives => inst.model.derivatives(out),
            Read::Nominals => {
                let table = inst.model.table();
                out.iter_mut()
                    .zip(crate::models::state_nominals(table))
                    .for_each(|(v, nominal)| *v = nominal);
                Ok(())
            }
        };
        match r {
            Ok(()) => FMI3_OK,
            Err(m) => inst.fail(function, &m.to_string()),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    c: Fmi3Instance,
    x: *mut f64,
    n: usize,
) -> Fmi3Status {
    read(c, "fmi3GetContinuousStates", Read::States, x, n)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: Fmi3Instance,
    dx: *mut f64,
    n: usize,
) -> Fmi3Status {
    read(
        c,
        "fmi3GetContinuousStateDerivatives",
        Read::Derivatives,
        dx,
        n,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: Fmi3Instance,
    nominals: *mut f64,
    n: usize,
) -> Fmi3Status {
    read(
        c,
        "fmi3GetNominalsOfContinuousStates",
        Read::Nominals,
        nominals,
        n,
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    c: Fmi3Instance,
    _z: *mut f64,
    n: usize,
) -> Fmi3Status {
    with(c, |inst| {
        const F: &str = "fmi3GetEventIndicators";
        try_status!(require_type(inst, F, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(F, ME_READ));
        if n == 0 {
            FMI3_OK
        } else {
            inst.fail(
                F,
                &format!("{n} event indicators asked for, the model has none"),
            )
        }
    })
}

/// The two counts, legal where §2.3 lists them: instantiated and event mode.
unsafe fn count(
    c: Fmi3Instance,
    function: &'static str,
    out: *mut usize,
    states: bool,
) -> Fmi3Status {
    with(c, |inst| {
        try_status!(require_type(inst, function, FMI2_MODEL_EXCHANGE));
        try_status!(inst.allow(function, INSTANTIATED | EVENT));
        if out.is_null() {
            return inst.fail(function, "the output argument is NULL");
        }
        *out = if states {
            inst.model.continuous_states()
        } else {
            0
        };
        FMI3_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    c: Fmi3Instance,
    n: *mut usize,
) -> Fmi3Status {
    count(c, "fmi3GetNumberOfContinuousStates", n, true)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    c: Fmi3Instance,
    n: *mut usize,
) -> Fmi3Status {
    count(c, "fmi3GetNumberOfEventIndicators", n, false)
}
