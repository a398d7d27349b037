//! The calls of the FMI 3.0 call-sequence fuzzers, and how each is made: shared by the seeded
//! proptest fuzzer of the test command (`call_sequences3.rs`) and the cargo-fuzz target
//! (`fuzz/fuzz_targets/fmi3_calls.rs`, which includes this file), so that both drive the
//! exports through the same calls.

use lyra_ffi::fmi2::Fmu;
use lyra_ffi::fmi3::exports::*;
use lyra_ffi::fmi3::types::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::time::Instant;

/// The interface an instance is made for.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// A fresh instance of `fmu` for `interface` (NULL if instantiation fails), also the state
/// walk's (`state_walk3.rs`).
pub unsafe fn instantiate(fmu: Fmu, interface: Interface) -> Fmi3Instance {
    let name = CString::new("fuzz").unwrap();
    let token = CString::new(fmu.guid()).unwrap();
    match interface {
        Interface::CoSimulation => fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            null_mut(),
            None,
            None,
        ),
        Interface::ModelExchange => fmi3InstantiateModelExchange(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            null_mut(),
            None,
        ),
    }
}

/// One call, with its drawn arguments.
#[derive(Clone, Debug)]
pub enum Call {
    EnterInit(f64, bool, f64),
    ExitInit,
    Step(f64, f64),
    GetFloat64(Vec<u32>, usize),
    SetFloat64(Vec<u32>, usize, f64),
    SetInt64(u32, i64),
    Reset,
    Terminate,
    SaveRestore,
    Deserialize(Vec<u8>),
    ContinuousTimeMode,
    EventMode,
    UpdateDiscreteStates,
    SetTime(f64),
    States(usize),
    SetStates(usize, f64),
    Derivatives(usize),
    CompletedStep,
}

/// Make the call; the status it returns. Arrays of up to 64 values have room; a larger count
/// goes with NULL arrays.
pub unsafe fn make(c: Fmi3Instance, call: &Call) -> Fmi3Status {
    let mut buf = [0.0f64; 64];
    let room = |n: usize| n <= 64;
    match call {
        Call::EnterInit(t, stop_defined, stop) => {
            fmi3EnterInitializationMode(c, false, 0.0, *t, *stop_defined, *stop)
        }
        Call::ExitInit => fmi3ExitInitializationMode(c),
        Call::Step(t, h) => {
            let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
            fmi3DoStep(c, *t, *h, false, &mut a, &mut b, &mut e, &mut last)
        }
        Call::GetFloat64(vrs, n) => {
            let p = if room(*n) {
                buf.as_mut_ptr()
            } else {
                null_mut()
            };
            fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), p, *n)
        }
        Call::SetFloat64(vrs, n, x) => {
            buf.iter_mut().for_each(|v| *v = *x);
            let p = if room(*n) { buf.as_ptr() } else { null() };
            fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), p, *n)
        }
        Call::SetInt64(vr, x) => fmi3SetInt64(c, vr, 1, x, 1),
        Call::Reset => fmi3Reset(c),
        Call::Terminate => fmi3Terminate(c),
        Call::SaveRestore => {
            let mut state: Fmi3FmuState = null_mut();
            let s = fmi3GetFMUState(c, &mut state);
            if s == FMI3_OK {
                let _ = fmi3SetFMUState(c, state);
                let _ = fmi3FreeFMUState(c, &mut state);
            }
            s
        }
        Call::Deserialize(bytes) => {
            let mut state: Fmi3FmuState = null_mut();
            let s = fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut state);
            if s == FMI3_OK {
                let _ = fmi3SetFMUState(c, state);
                let _ = fmi3FreeFMUState(c, &mut state);
            }
            s
        }
        Call::ContinuousTimeMode => fmi3EnterContinuousTimeMode(c),
        Call::EventMode => fmi3EnterEventMode(c),
        Call::UpdateDiscreteStates => {
            let mut flags = [false; 5];
            let mut next = 0.0;
            let [a, b, d, e, f] = &mut flags;
            fmi3UpdateDiscreteStates(c, a, b, d, e, f, &mut next)
        }
        Call::SetTime(t) => fmi3SetTime(c, *t),
        Call::States(n) => {
            let p = if room(*n) {
                buf.as_mut_ptr()
            } else {
                null_mut()
            };
            fmi3GetContinuousStates(c, p, *n)
        }
        Call::SetStates(n, x) => {
            buf.iter_mut().for_each(|v| *v = *x);
            let p = if room(*n) { buf.as_ptr() } else { null() };
            fmi3SetContinuousStates(c, p, *n)
        }
        Call::Derivatives(n) => {
            let p = if room(*n) {
                buf.as_mut_ptr()
            } else {
                null_mut()
            };
            fmi3GetContinuousStateDerivatives(c, p, *n)
        }
        Call::CompletedStep => {
            let (mut event, mut stop) = (false, false);
            fmi3CompletedIntegratorStep(c, true, &mut event, &mut stop)
        }
    }
}

/// The instances a sequence may drive: `which` indexes these.
pub const INSTANCES: [(Fmu, Interface); 3] = [
    (Fmu::Plant, Interface::CoSimulation),
    (Fmu::Plant, Interface::ModelExchange),
    (Fmu::Controller, Interface::CoSimulation),
];

/// Make `calls` on a fresh instance `INSTANCES[which]`, initialised first if `initialised`.
/// Every call must return one of the five statuses, none fatal, within 2 s; the first that
/// does not is the error.
pub unsafe fn run_sequence(which: usize, initialised: bool, calls: &[Call]) -> Result<(), String> {
    let (fmu, interface) = INSTANCES[which % INSTANCES.len()];
    let c = instantiate(fmu, interface);
    if c.is_null() {
        return Err("instantiation returned NULL".into());
    }
    if initialised {
        fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0);
        fmi3ExitInitializationMode(c);
    }
    let mut outcome = Ok(());
    for call in calls {
        let began = Instant::now();
        let s = make(c, call);
        let took = began.elapsed();
        if !(FMI3_OK..=FMI3_FATAL).contains(&s) || s == FMI3_FATAL {
            outcome = Err(format!("{call:?} returned {s}"));
        } else if took.as_secs_f64() >= 2.0 {
            outcome = Err(format!("{call:?} took {took:?}"));
        }
        if outcome.is_err() {
            break;
        }
    }
    fmi3FreeInstance(c);
    outcome
}
