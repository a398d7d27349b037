//! The FMI 2.0 walk's functions: each with valid arguments, the states the standard's tables
//! make it legal in (Co-Simulation §4.2.4, Model Exchange §3.2.3, as amended up to FMI 2.0.4),
//! and its answer there.

use super::State::{self, *};
use super::{
    donor_bytes, donor_state, first, Call, Function, Interface, ANY, INITIALIZED,
    MODEL_EXCHANGE_STATES, NEVER,
};
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::variables::{Causality, Kind, Variability};
use std::ptr::{null, null_mut};

const UNIT_STATES: [f64; 10] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// A function answering fmi2OK where legal.
fn f(name: &'static str, interface: Interface, legal: &'static [State], call: Call) -> Function {
    Function {
        name,
        interface,
        legal,
        answer: FMI2_OK,
        call,
    }
}

/// A status query this slave cannot answer: fmi2Discard where legal (§2.1.3).
fn discard(name: &'static str, call: Call) -> Function {
    Function {
        name,
        interface: Interface::CoSimulation,
        legal: &[StepComplete, Terminated],
        answer: FMI2_DISCARD,
        call,
    }
}

/// Every function the walk calls, with where the standard allows it.
pub(super) fn functions() -> Vec<Function> {
    use Interface::*;
    const WRITABLE: &[State] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
    ];
    // Integer, Boolean and String values change only at events, never in continuous time.
    const WRITABLE_DISCRETE: &[State] =
        &[Instantiated, InitializationMode, StepComplete, EventMode];
    const ME_READ: &[State] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    vec![
        f("fmi2SetDebugLogging", Both, ANY, |c, _, _| unsafe {
            fmi2SetDebugLogging(c, 1, 0, null())
        }),
        f(
            "fmi2SetupExperiment",
            Both,
            &[Instantiated],
            |c, _, _| unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) },
        ),
        f(
            "fmi2EnterInitializationMode",
            Both,
            &[Instantiated],
            |c, _, _| unsafe { fmi2EnterInitializationMode(c) },
        ),
        f(
            "fmi2ExitInitializationMode",
            Both,
            &[InitializationMode],
            |c, _, _| unsafe { fmi2ExitInitializationMode(c) },
        ),
        f(
            "fmi2Terminate",
            Both,
            &[StepComplete, EventMode, ContinuousTimeMode],
            |c, _, _| unsafe { fmi2Terminate(c) },
        ),
        f("fmi2Reset", Both, ANY, |c, _, _| unsafe { fmi2Reset(c) }),
        f("fmi2GetReal", Both, INITIALIZED, |c, fmu, _| unsafe {
            let (vr, _) = first(fmu, |v| v.causality == Causality::Output);
            let mut v = 0.0;
            fmi2GetReal(c, &vr, 1, &mut v)
        }),
        f("fmi2GetInteger", Both, INITIALIZED, |c, fmu, _| unsafe {
            let (vr, _) = first(fmu, |v| v.kind == Kind::Integer);
            let mut v = 0;
            fmi2GetInteger(c, &vr, 1, &mut v)
        }),
        f("fmi2GetBoolean", Both, INITIALIZED, |c, _, _| unsafe {
            fmi2GetBoolean(c, null(), 0, null_mut())
        }),
        f("fmi2GetString", Both, INITIALIZED, |c, _, _| unsafe {
            fmi2GetString(c, null(), 0, null_mut())
        }),
        f("fmi2SetReal", Both, WRITABLE, |c, fmu, _| unsafe {
            let (vr, start) = first(fmu, |v| v.causality == Causality::Input);
            fmi2SetReal(c, &vr, 1, &start)
        }),
        f(
            "fmi2SetInteger",
            Both,
            WRITABLE_DISCRETE,
            |c, _, _| unsafe { fmi2SetInteger(c, null(), 0, null()) },
        ),
        // With a reference: an Integer parameter (fixed, so only before initialisation ends),
        // a Real's reference (never an Integer), and a fixed Real parameter (§2.2.7: fixed
        // parameters only in instantiated and initialization mode).
        f(
            "fmi2SetInteger (a fixed Integer parameter)",
            Both,
            &[Instantiated, InitializationMode],
            |c, fmu, _| unsafe {
                let (vr, start) = first(fmu, |v| {
                    v.kind == Kind::Integer && v.variability == Variability::Fixed
                });
                fmi2SetInteger(c, &vr, 1, &(start as i32))
            },
        ),
        f(
            "fmi2SetInteger (a Real's reference)",
            Both,
            NEVER,
            |c, fmu, _| unsafe {
                let (vr, _) = first(fmu, |v| v.kind == Kind::Real);
                fmi2SetInteger(c, &vr, 1, &0)
            },
        ),
        f(
            "fmi2SetReal (a fixed Real parameter)",
            Both,
            &[Instantiated, InitializationMode],
            |c, fmu, _| unsafe {
                let (vr, start) = first(fmu, |v| {
                    v.kind == Kind::Real
                        && v.causality == Causality::Parameter
                        && v.variability == Variability::Fixed
                });
                fmi2SetReal(c, &vr, 1, &start)
            },
        ),
        f(
            "fmi2SetBoolean",
            Both,
            WRITABLE_DISCRETE,
            |c, _, _| unsafe { fmi2SetBoolean(c, null(), 0, null()) },
        ),
        f("fmi2SetString", Both, WRITABLE_DISCRETE, |c, _, _| unsafe {
            fmi2SetString(c, null(), 0, null())
        }),
        f("fmi2GetFMUstate", Both, ANY, |c, _, _| unsafe {
            let mut state: Fmi2FmuState = null_mut();
            let status = fmi2GetFMUstate(c, &mut state);
            if !state.is_null() {
                assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
            }
            status
        }),
        f("fmi2SetFMUstate", Both, ANY, |c, fmu, kind| unsafe {
            let (donor, mut state) = donor_state(fmu, kind);
            let status = fmi2SetFMUstate(c, state);
            assert_eq!(fmi2FreeFMUstate(donor, &mut state), FMI2_OK);
            fmi2FreeInstance(donor);
            status
        }),
        f("fmi2FreeFMUstate", Both, ANY, |c, _, _| unsafe {
            let mut none: Fmi2FmuState = null_mut();
            fmi2FreeFMUstate(c, &mut none)
        }),
        f(
            "fmi2SerializedFMUstateSize",
            Both,
            ANY,
            |c, fmu, kind| unsafe {
                let (donor, mut state) = donor_state(fmu, kind);
                let mut size = 0;
                let status = fmi2SerializedFMUstateSize(c, state, &mut size);
                assert_eq!(fmi2FreeFMUstate(donor, &mut state), FMI2_OK);
                fmi2FreeInstance(donor);
                status
            },
        ),
        f("fmi2SerializeFMUstate", Both, ANY, |c, fmu, kind| unsafe {
            let (donor, mut state) = donor_state(fmu, kind);
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(donor, state, &mut size), FMI2_OK);
            let mut bytes = vec![0u8; size];
            let status = fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr().cast(), size);
            assert_eq!(fmi2FreeFMUstate(donor, &mut state), FMI2_OK);
            fmi2FreeInstance(donor);
            status
        }),
        f(
            "fmi2DeSerializeFMUstate",
            Both,
            ANY,
            |c, fmu, kind| unsafe {
                let bytes = donor_bytes(fmu, kind);
                let mut state: Fmi2FmuState = null_mut();
                let status =
                    fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), bytes.len(), &mut state);
                if !state.is_null() {
                    assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
                }
                status
            },
        ),
        // providesDirectionalDerivative = false.
        f(
            "fmi2GetDirectionalDerivative",
            Both,
            NEVER,
            |c, _, _| unsafe {
                fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut())
            },
        ),
        // canInterpolateInputs = false, maxOutputDerivativeOrder = 0.
        f(
            "fmi2SetRealInputDerivatives",
            CoSimulation,
            NEVER,
            |c, _, _| unsafe { fmi2SetRealInputDerivatives(c, null(), 0, null(), null()) },
        ),
        f(
            "fmi2GetRealOutputDerivatives",
            CoSimulation,
            NEVER,
            |c, _, _| unsafe { fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()) },
        ),
        f(
            "fmi2DoStep",
            CoSimulation,
            &[StepComplete],
            |c, _, _| unsafe { fmi2DoStep(c, 0.0, 0.1, 1) },
        ),
        // Legal in stepInProgress only, which a synchronous doStep never leaves the slave in.
        f("fmi2CancelStep", CoSimulation, NEVER, |c, _, _| unsafe {
            fmi2CancelStep(c)
        }),
        discard("fmi2GetStatus", |c, _, _| unsafe {
            let mut s = 0;
            fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut s)
        }),
        f(
            "fmi2GetRealStatus",
            CoSimulation,
            &[StepComplete, Terminated],
            |c, _, _| unsafe {
                let mut t = 0.0;
                fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t)
            },
        ),
        discard("fmi2GetIntegerStatus", |c, _, _| unsafe {
            let mut i = 0;
            fmi2GetIntegerStatus(c, FMI2_DO_STEP_STATUS, &mut i)
        }),
        f(
            "fmi2GetBooleanStatus",
            CoSimulation,
            &[StepComplete, Terminated],
            |c, _, _| unsafe {
                let mut b = 0;
                fmi2GetBooleanStatus(c, FMI2_TERMINATED, &mut b)
            },
        ),
        discard("fmi2GetStringStatus", |c, _, _| unsafe {
            let mut s: Fmi2String = null();
            fmi2GetStringStatus(c, FMI2_PENDING_STATUS, &mut s)
        }),
        f(
            "fmi2EnterEventMode",
            ModelExchange,
            &[EventMode, ContinuousTimeMode],
            |c, _, _| unsafe { fmi2EnterEventMode(c) },
        ),
        f(
            "fmi2NewDiscreteStates",
            ModelExchange,
            &[EventMode],
            |c, _, _| unsafe {
                let mut info = Fmi2EventInfo::default();
                fmi2NewDiscreteStates(c, &mut info)
            },
        ),
        f(
            "fmi2EnterContinuousTimeMode",
            ModelExchange,
            &[EventMode],
            |c, _, _| unsafe { fmi2EnterContinuousTimeMode(c) },
        ),
        f(
            "fmi2CompletedIntegratorStep",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe {
                let (mut event, mut stop) = (0, 0);
                fmi2CompletedIntegratorStep(c, 1, &mut event, &mut stop)
            },
        ),
        f(
            "fmi2SetTime",
            ModelExchange,
            &[EventMode, ContinuousTimeMode],
            |c, _, _| unsafe { fmi2SetTime(c, 0.0) },
        ),
        f(
            "fmi2SetContinuousStates",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe { fmi2SetContinuousStates(c, UNIT_STATES.as_ptr(), 10) },
        ),
        f(
            "fmi2GetEventIndicators",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe { fmi2GetEventIndicators(c, null_mut(), 0) },
        ),
        f(
            "fmi2GetContinuousStates",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe {
                let mut x = [0.0; 10];
                fmi2GetContinuousStates(c, x.as_mut_ptr(), 10)
            },
        ),
        f(
            "fmi2GetDerivatives",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe {
                let mut dx = [0.0; 10];
                fmi2GetDerivatives(c, dx.as_mut_ptr(), 10)
            },
        ),
        f(
            "fmi2GetNominalsOfContinuousStates",
            ModelExchange,
            &MODEL_EXCHANGE_STATES,
            |c, _, _| unsafe {
                let mut x = [0.0; 10];
                fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), 10)
            },
        ),
    ]
}
