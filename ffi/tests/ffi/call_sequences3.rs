//! The seeded random call-sequence fuzzer of `call_sequences.rs`, over the FMI 3.0 exports:
//! random calls in random order with counts, value references, value counts, times and steps
//! drawn from edges as well as from sense (arrays whose nValues does not match, NULL arrays,
//! counts of 2^20, time's value reference, unknown ones). Whatever the order, every call
//! returns one of the five statuses, none fatal, within 2 s, and nothing takes the process down.

use super::call_sequences::number;
use super::state_walk3::{instantiate, Interface};
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::fmi3::exports::*;
use lyra_ffi::fmi3::types::*;
use proptest::prelude::*;
use std::ptr::{null, null_mut};
use std::time::Instant;

/// One call, with its drawn arguments.
#[derive(Clone, Debug)]
enum Call {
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
unsafe fn make(c: Fmi3Instance, call: &Call) -> Fmi3Status {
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

/// The calls on a fresh instance: co-simulation of the plant or the controller, or the plant's
/// Model Exchange.
unsafe fn run(which: usize, initialised: bool, calls: &[Call]) -> Result<(), String> {
    let (fmu, interface) = [
        (Fmu::Plant, Interface::CoSimulation),
        (Fmu::Plant, Interface::ModelExchange),
        (Fmu::Controller, Interface::CoSimulation),
    ][which % 3];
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

fn call() -> impl Strategy<Value = Call> {
    // Value references: time (0), the arrays (1 … 40 or so), unknown ones.
    let vr = prop_oneof![0u32..45, Just(u32::MAX)];
    let vrs = prop::collection::vec(vr.clone(), 0..6);
    let n = prop_oneof![0usize..24, Just(1 << 20)];
    prop_oneof![
        (number(), any::<bool>(), number()).prop_map(|(t, d, s)| Call::EnterInit(t, d, s)),
        Just(Call::ExitInit),
        (number(), number()).prop_map(|(t, h)| Call::Step(t, h)),
        (vrs.clone(), n.clone()).prop_map(|(v, n)| Call::GetFloat64(v, n)),
        (vrs, n.clone(), number()).prop_map(|(v, n, x)| Call::SetFloat64(v, n, x)),
        (vr, prop_oneof![-2i64..4, Just(i64::MAX)]).prop_map(|(v, x)| Call::SetInt64(v, x)),
        Just(Call::Reset),
        Just(Call::Terminate),
        Just(Call::SaveRestore),
        prop::collection::vec(any::<u8>(), 0..80).prop_map(Call::Deserialize),
        Just(Call::ContinuousTimeMode),
        Just(Call::EventMode),
        Just(Call::UpdateDiscreteStates),
        number().prop_map(Call::SetTime),
        n.clone().prop_map(Call::States),
        (n.clone(), number()).prop_map(|(n, x)| Call::SetStates(n, x)),
        n.prop_map(Call::Derivatives),
        Just(Call::CompletedStep),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn random_fmi3_call_sequences_never_crash_or_hang(
        which in 0usize..3,
        initialised in any::<bool>(),
        calls in prop::collection::vec(call(), 1..100),
    ) {
        let outcome = unsafe { run(which, initialised, &calls) };
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }
}
