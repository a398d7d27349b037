//! Every FMI 3.0 function in every state an instance of these FMUs can reach, for each FMU and
//! interface, against the standard's lists of allowed calls per state (FMI 3.0 §2.3 for the
//! common states, §3.2 for continuous-time mode, §4.2 for step mode), transcribed here, not
//! read from the exports' masks. Each case is a fresh instance driven into the state, one call
//! with valid arguments, and a free. A legal call answers fmi3OK; an illegal one fmi3Error,
//! after which the instance is terminated (§2.3: an error in the super state FMU State
//! Settable ends there), and no call may take the process down.
//!
//! Not reachable here: configuration and reconfiguration mode (no structural parameters),
//! intermediate update mode (no intermediate updates), event mode of a co-simulation instance
//! (hasEventMode = false), and fatal. Functions of capabilities the model description declares
//! false answer fmi3Error everywhere.

use super::calls3::Interface;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::fmi3::exports::*;
use lyra_ffi::fmi3::types::*;
use std::ptr::{null, null_mut};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    /// Co-Simulation.
    StepMode,
    /// Model Exchange.
    EventMode,
    /// Model Exchange.
    ContinuousTimeMode,
    Terminated,
}
use State::*;

use Interface::*;

const CO_SIMULATION_STATES: [State; 4] = [Instantiated, InitializationMode, StepMode, Terminated];
const MODEL_EXCHANGE_STATES: [State; 5] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
const ANY: &[State] = &[
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
/// fmi3Get{VariableType}: §2.3 lists it in every state here (instantiated: start values).
const GET: &[State] = ANY;
/// fmi3Set{VariableType} of a type that can be continuous (Float32, Float64).
const SET_CONTINUOUS: &[State] = &[
    Instantiated,
    InitializationMode,
    StepMode,
    EventMode,
    ContinuousTimeMode,
];
/// fmi3Set{VariableType} of the other types: not in continuous-time mode.
const SET_DISCRETE: &[State] = &[Instantiated, InitializationMode, StepMode, EventMode];
/// The states and derivatives (Model Exchange).
const ME_READ: &[State] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
const NEVER: &[State] = &[];

type Call = unsafe fn(Fmi3Instance, Fmu, Interface) -> Fmi3Status;

struct Function {
    name: &'static str,
    /// None: both interfaces.
    interface: Option<Interface>,
    legal: &'static [State],
    call: Call,
}

fn both(name: &'static str, legal: &'static [State], call: Call) -> Function {
    Function {
        name,
        interface: None,
        legal,
        call,
    }
}

fn only(name: &'static str, interface: Interface, legal: &'static [State], call: Call) -> Function {
    Function {
        name,
        interface: Some(interface),
        legal,
        call,
    }
}

/// The FMI 3.0 value reference of the variable `name` and its value count.
fn variable(fmu: Fmu, name: &str) -> (u32, usize) {
    let vars = lyra_ffi::fmi3::variables::array_variables(fmu.table());
    let k = vars.iter().position(|v| v.name == name).unwrap();
    (
        lyra_ffi::fmi3::description::value_reference(k),
        vars[k].value_count(),
    )
}

/// An output and an input of each FMU.
fn output(fmu: Fmu) -> (u32, usize) {
    variable(fmu, if fmu == Fmu::Plant { "q" } else { "hdot" })
}
/// An enumeration (an Int64 in FMI 3.0) of each FMU.
fn enumeration(fmu: Fmu) -> (u32, usize) {
    variable(
        fmu,
        if fmu == Fmu::Plant {
            "integrator"
        } else {
            "law"
        },
    )
}
fn input(fmu: Fmu) -> (u32, usize) {
    variable(fmu, if fmu == Fmu::Plant { "hdot" } else { "w" })
}

/// A fresh instance (`calls3::instantiate`), which must not be NULL.
unsafe fn instantiate(fmu: Fmu, interface: Interface) -> Fmi3Instance {
    let c = super::calls3::instantiate(fmu, interface);
    assert!(!c.is_null());
    c
}

unsafe fn reach(fmu: Fmu, interface: Interface, state: State) -> Fmi3Instance {
    let c = instantiate(fmu, interface);
    if state == Instantiated {
        return c;
    }
    assert_eq!(
        fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
        FMI3_OK
    );
    if state == InitializationMode {
        return c;
    }
    assert_eq!(fmi3ExitInitializationMode(c), FMI3_OK);
    match state {
        ContinuousTimeMode => assert_eq!(fmi3EnterContinuousTimeMode(c), FMI3_OK),
        Terminated => assert_eq!(fmi3Terminate(c), FMI3_OK),
        _ => {}
    }
    c
}

/// Serialized bytes of a running instance of the same FMU and interface.
unsafe fn donor_bytes(fmu: Fmu, interface: Interface) -> Vec<u8> {
    let running = if interface == CoSimulation {
        StepMode
    } else {
        EventMode
    };
    let donor = reach(fmu, interface, running);
    let mut state: Fmi3FmuState = null_mut();
    assert_eq!(fmi3GetFMUState(donor, &mut state), FMI3_OK);
    let mut size = 0;
    assert_eq!(fmi3SerializedFMUStateSize(donor, state, &mut size), FMI3_OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(
        fmi3SerializeFMUState(donor, state, bytes.as_mut_ptr(), size),
        FMI3_OK
    );
    assert_eq!(fmi3FreeFMUState(donor, &mut state), FMI3_OK);
    fmi3FreeInstance(donor);
    bytes
}

const UNIT_STATES: [f64; 10] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

fn functions() -> Vec<Function> {
    vec![
        both("fmi3SetDebugLogging", ANY, |c, _, _| unsafe {
            fmi3SetDebugLogging(c, true, 0, null())
        }),
        both(
            "fmi3EnterInitializationMode",
            &[Instantiated],
            |c, _, _| unsafe { fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0) },
        ),
        both(
            "fmi3ExitInitializationMode",
            &[InitializationMode],
            |c, _, _| unsafe { fmi3ExitInitializationMode(c) },
        ),
        only(
            "fmi3EnterEventMode",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe { fmi3EnterEventMode(c) },
        ),
        both(
            "fmi3Terminate",
            &[StepMode, EventMode, ContinuousTimeMode],
            |c, _, _| unsafe { fmi3Terminate(c) },
        ),
        both("fmi3Reset", ANY, |c, _, _| unsafe { fmi3Reset(c) }),
        both("fmi3GetFloat64", GET, |c, fmu, _| unsafe {
            let (vr, n) = output(fmu);
            let mut v = [0.0; 4];
            fmi3GetFloat64(c, &vr, 1, v.as_mut_ptr(), n)
        }),
        both("fmi3GetFloat64 (time)", GET, |c, _, _| unsafe {
            let mut t = f64::NAN;
            fmi3GetFloat64(c, &0, 1, &mut t, 1)
        }),
        both("fmi3SetFloat64", SET_CONTINUOUS, |c, fmu, _| unsafe {
            let (vr, n) = input(fmu);
            let v = [0.0; 3];
            fmi3SetFloat64(c, &vr, 1, v.as_ptr(), n)
        }),
        both("fmi3GetInt64", GET, |c, fmu, _| unsafe {
            let (vr, _) = enumeration(fmu);
            let mut v = -1;
            fmi3GetInt64(c, &vr, 1, &mut v, 1)
        }),
        both("fmi3SetInt64", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetInt64(c, null(), 0, null(), 0)
        }),
        both("fmi3GetInt32", GET, |c, _, _| unsafe {
            fmi3GetInt32(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetInt32", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetInt32(c, null(), 0, null(), 0)
        }),
        both("fmi3GetFloat32", GET, |c, _, _| unsafe {
            fmi3GetFloat32(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetFloat32", SET_CONTINUOUS, |c, _, _| unsafe {
            fmi3SetFloat32(c, null(), 0, null(), 0)
        }),
        both("fmi3GetInt8", GET, |c, _, _| unsafe {
            fmi3GetInt8(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetInt8", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetInt8(c, null(), 0, null(), 0)
        }),
        both("fmi3GetUInt8", GET, |c, _, _| unsafe {
            fmi3GetUInt8(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetUInt8", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetUInt8(c, null(), 0, null(), 0)
        }),
        both("fmi3GetInt16", GET, |c, _, _| unsafe {
            fmi3GetInt16(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetInt16", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetInt16(c, null(), 0, null(), 0)
        }),
        both("fmi3GetUInt16", GET, |c, _, _| unsafe {
            fmi3GetUInt16(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetUInt16", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetUInt16(c, null(), 0, null(), 0)
        }),
        both("fmi3GetUInt32", GET, |c, _, _| unsafe {
            fmi3GetUInt32(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetUInt32", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetUInt32(c, null(), 0, null(), 0)
        }),
        both("fmi3GetUInt64", GET, |c, _, _| unsafe {
            fmi3GetUInt64(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetUInt64", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetUInt64(c, null(), 0, null(), 0)
        }),
        both("fmi3GetBoolean", GET, |c, _, _| unsafe {
            fmi3GetBoolean(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetBoolean", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetBoolean(c, null(), 0, null(), 0)
        }),
        both("fmi3GetString", GET, |c, _, _| unsafe {
            fmi3GetString(c, null(), 0, null_mut(), 0)
        }),
        both("fmi3SetString", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetString(c, null(), 0, null(), 0)
        }),
        both("fmi3GetBinary", GET, |c, _, _| unsafe {
            fmi3GetBinary(c, null(), 0, null_mut(), null_mut(), 0)
        }),
        both("fmi3SetBinary", SET_DISCRETE, |c, _, _| unsafe {
            fmi3SetBinary(c, null(), 0, null(), null(), 0)
        }),
        // Clocks: event mode only (§2.3's event-mode list).
        both("fmi3GetClock", &[EventMode], |c, _, _| unsafe {
            fmi3GetClock(c, null(), 0, null_mut())
        }),
        both("fmi3SetClock", &[EventMode], |c, _, _| unsafe {
            fmi3SetClock(c, null(), 0, null())
        }),
        both("fmi3GetFMUState", ANY, |c, _, _| unsafe {
            let mut state: Fmi3FmuState = null_mut();
            let s = fmi3GetFMUState(c, &mut state);
            if !state.is_null() {
                assert_eq!(fmi3FreeFMUState(c, &mut state), FMI3_OK);
            }
            s
        }),
        both("fmi3SetFMUState", ANY, |c, _, _| unsafe {
            // A state of this very instance, taken just before: legal wherever both are.
            let mut state: Fmi3FmuState = null_mut();
            assert_eq!(fmi3GetFMUState(c, &mut state), FMI3_OK);
            let s = fmi3SetFMUState(c, state);
            let _ = fmi3FreeFMUState(c, &mut state);
            s
        }),
        both("fmi3FreeFMUState", ANY, |c, _, _| unsafe {
            let mut state: Fmi3FmuState = null_mut();
            fmi3FreeFMUState(c, &mut state)
        }),
        both("fmi3DeserializeFMUState", ANY, |c, fmu, interface| unsafe {
            let bytes = donor_bytes(fmu, interface);
            let mut state: Fmi3FmuState = null_mut();
            let s = fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut state);
            if !state.is_null() {
                let _ = fmi3FreeFMUState(c, &mut state);
            }
            s
        }),
        both(
            "fmi3GetNumberOfVariableDependencies",
            NEVER,
            |c, _, _| unsafe {
                let mut n = 0;
                fmi3GetNumberOfVariableDependencies(c, 1, &mut n)
            },
        ),
        both("fmi3GetDirectionalDerivative", NEVER, |c, _, _| unsafe {
            fmi3GetDirectionalDerivative(c, null(), 0, null(), 0, null(), 0, null_mut(), 0)
        }),
        both("fmi3EnterConfigurationMode", NEVER, |c, _, _| unsafe {
            fmi3EnterConfigurationMode(c)
        }),
        both("fmi3GetIntervalDecimal", NEVER, |c, _, _| unsafe {
            fmi3GetIntervalDecimal(c, null(), 0, null_mut(), null_mut())
        }),
        both("fmi3EvaluateDiscreteStates", NEVER, |c, _, _| unsafe {
            fmi3EvaluateDiscreteStates(c)
        }),
        // Co-Simulation.
        only("fmi3EnterStepMode", CoSimulation, NEVER, |c, _, _| unsafe {
            fmi3EnterStepMode(c)
        }),
        only(
            "fmi3GetOutputDerivatives",
            CoSimulation,
            NEVER,
            |c, _, _| unsafe { fmi3GetOutputDerivatives(c, null(), 0, null(), null_mut(), 0) },
        ),
        only("fmi3DoStep", CoSimulation, &[StepMode], |c, _, _| unsafe {
            let (mut a, mut b, mut e, mut t) = (true, true, true, 0.0);
            fmi3DoStep(c, 0.0, 0.1, false, &mut a, &mut b, &mut e, &mut t)
        }),
        // Model Exchange.
        only(
            "fmi3EnterContinuousTimeMode",
            ModelExchange,
            &[EventMode],
            |c, _, _| unsafe { fmi3EnterContinuousTimeMode(c) },
        ),
        only(
            "fmi3UpdateDiscreteStates",
            ModelExchange,
            &[EventMode],
            |c, _, _| unsafe {
                let mut flags = [true; 5];
                let mut next = 0.0;
                let [a, b, d, e, f] = &mut flags;
                fmi3UpdateDiscreteStates(c, a, b, d, e, f, &mut next)
            },
        ),
        only(
            "fmi3CompletedIntegratorStep",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe {
                let (mut event, mut stop) = (true, true);
                fmi3CompletedIntegratorStep(c, false, &mut event, &mut stop)
            },
        ),
        only(
            "fmi3SetTime",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe { fmi3SetTime(c, 0.0) },
        ),
        only(
            "fmi3SetContinuousStates",
            ModelExchange,
            &[ContinuousTimeMode],
            |c, _, _| unsafe { fmi3SetContinuousStates(c, UNIT_STATES.as_ptr(), 10) },
        ),
        only(
            "fmi3GetContinuousStates",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe {
                let mut x = [0.0; 10];
                fmi3GetContinuousStates(c, x.as_mut_ptr(), 10)
            },
        ),
        only(
            "fmi3GetContinuousStateDerivatives",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe {
                let mut dx = [0.0; 10];
                fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), 10)
            },
        ),
        only(
            "fmi3GetNominalsOfContinuousStates",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe {
                let mut n = [0.0; 10];
                fmi3GetNominalsOfContinuousStates(c, n.as_mut_ptr(), 10)
            },
        ),
        only(
            "fmi3GetEventIndicators",
            ModelExchange,
            ME_READ,
            |c, _, _| unsafe { fmi3GetEventIndicators(c, null_mut(), 0) },
        ),
        only(
            "fmi3GetNumberOfContinuousStates",
            ModelExchange,
            &[Instantiated, EventMode],
            |c, _, _| unsafe {
                let mut n = 0;
                fmi3GetNumberOfContinuousStates(c, &mut n)
            },
        ),
        only(
            "fmi3GetNumberOfEventIndicators",
            ModelExchange,
            &[Instantiated, EventMode],
            |c, _, _| unsafe {
                let mut n = 0;
                fmi3GetNumberOfEventIndicators(c, &mut n)
            },
        ),
    ]
}

#[test]
fn every_fmi3_function_in_every_state_answers_as_the_standard_says() {
    let functions = functions();
    let mut wrong = Vec::new();
    let mut cases = 0;
    for (fmu, interface) in [
        (Fmu::Controller, CoSimulation),
        (Fmu::Plant, CoSimulation),
        (Fmu::Plant, ModelExchange),
    ] {
        let states: &[State] = if interface == CoSimulation {
            &CO_SIMULATION_STATES
        } else {
            &MODEL_EXCHANGE_STATES
        };
        for &state in states {
            for function in &functions {
                let serves = function.interface.is_none_or(|i| i == interface);
                let legal = serves && function.legal.contains(&state);
                let expected = if legal { FMI3_OK } else { FMI3_ERROR };
                let (got, after) = unsafe {
                    let c = reach(fmu, interface, state);
                    let got = (function.call)(c, fmu, interface);
                    // After an error the instance is terminated: exiting or entering
                    // initialisation and terminating are all refused, reading time is not.
                    let mut t = 0.0;
                    let after = if got == FMI3_ERROR {
                        (
                            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                            fmi3Terminate(c),
                            fmi3GetFloat64(c, &0, 1, &mut t, 1),
                        )
                    } else {
                        (FMI3_ERROR, FMI3_ERROR, FMI3_OK)
                    };
                    fmi3FreeInstance(c);
                    (got, after)
                };
                cases += 1;
                if got != expected {
                    wrong.push(format!(
                        "{} of {fmu:?} ({interface:?}) in {state:?}: {got}, the standard's answer is {expected}",
                        function.name
                    ));
                } else if after != (FMI3_ERROR, FMI3_ERROR, FMI3_OK) {
                    wrong.push(format!(
                        "{} of {fmu:?} ({interface:?}) in {state:?} failed, but left the instance outside terminated: {after:?}",
                        function.name
                    ));
                }
            }
        }
    }
    let n = functions.len();
    assert_eq!(cases, n * (4 + 4 + 5));
    assert!(
        wrong.is_empty(),
        "{} of {cases} calls:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

/// FMI 3.0 §2.3.2: "If the environment tries to compute past stopTime, the FMU has to return
/// fmi3Error". A step that ends at stopTime is fine; the one past it is refused, and (as after
/// any error) the instance is terminated.
#[test]
fn a_step_past_the_declared_stop_time_is_an_error() {
    for fmu in [Fmu::Controller, Fmu::Plant] {
        unsafe {
            let c = instantiate(fmu, CoSimulation);
            assert_eq!(
                fmi3EnterInitializationMode(c, false, 0.0, 1.0, true, 1.2),
                FMI3_OK
            );
            assert_eq!(fmi3ExitInitializationMode(c), FMI3_OK);
            let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
            let mut step = |c, t, h| {
                fmi3DoStep(
                    c,
                    t,
                    h,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                )
            };
            // Two steps of 0.1 from 1.0 land on 1.2 up to rounding: both allowed.
            assert_eq!(step(c, 1.0, 0.1), FMI3_OK, "{fmu:?}");
            assert_eq!(step(c, 1.1, 0.1), FMI3_OK, "{fmu:?}");
            assert_eq!(step(c, 1.2, 0.1), FMI3_ERROR, "{fmu:?}");
            assert_eq!(fmi3Terminate(c), FMI3_ERROR, "{fmu:?} is terminated");
            fmi3FreeInstance(c);
        }
    }
}

/// FMI 3.0 §3.2.1: the time a Model Exchange master sets is at least startTime. Past stopTime
/// it is answered: a variable-step integrator probes there and interpolates back.
#[test]
fn model_exchange_time_starts_at_the_start_time() {
    for (t, answer) in [
        (0.5, FMI3_ERROR),
        (1.0, FMI3_OK),
        (2.0, FMI3_OK),
        (2.5, FMI3_OK),
    ] {
        unsafe {
            let c = instantiate(Fmu::Plant, ModelExchange);
            assert_eq!(
                fmi3EnterInitializationMode(c, false, 0.0, 1.0, true, 2.0),
                FMI3_OK
            );
            assert_eq!(fmi3ExitInitializationMode(c), FMI3_OK);
            assert_eq!(fmi3EnterContinuousTimeMode(c), FMI3_OK);
            assert_eq!(fmi3SetTime(c, t), answer, "fmi3SetTime({t}) in [1, 2]");
            fmi3FreeInstance(c);
        }
    }
}
