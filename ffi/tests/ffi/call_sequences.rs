//! A seeded random call-sequence fuzzer over the FMI 2.0 exports, in this process: random calls
//! in random order, with counts, value references, times and steps drawn from edges as well as
//! from sense. Whatever the order, every call returns one of the five statuses promptly, and no
//! panic or abort reaches the host (one would end the test binary). The test command runs a
//! bounded number of sequences; proptest shrinks a failing one to a short sequence.

use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use proptest::prelude::*;
use std::ffi::CString;
use std::ptr::null_mut;
use std::time::Instant;

/// One call, with its drawn arguments.
#[derive(Clone, Debug)]
enum Call {
    Setup(f64),
    EnterInit,
    ExitInit,
    Step(f64, f64),
    GetReal(u32, usize),
    SetReal(u32, usize, f64),
    SetInteger(u32, i32),
    Reset,
    Terminate,
    SaveRestore,
    Deserialize(Vec<u8>),
    ContinuousTimeMode,
    EventMode,
    NewDiscreteStates,
    SetTime(f64),
    States(usize),
    SetStates(usize, f64),
    Derivatives(usize),
    CompletedStep,
    Status(i32),
}

/// Numbers from the edges as well as from sense.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -10.0..10.0f64,
        Just(0.0),
        Just(0.1),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1e30),
        Just(1e30),
        Just(1e-300),
    ]
}

fn call() -> impl Strategy<Value = Call> {
    let vr = prop_oneof![0u32..120, Just(u32::MAX)];
    let n = prop_oneof![0usize..12, Just(1 << 20)];
    prop_oneof![
        number().prop_map(Call::Setup),
        Just(Call::EnterInit),
        Just(Call::ExitInit),
        (number(), number()).prop_map(|(t, h)| Call::Step(t, h)),
        (vr.clone(), n.clone()).prop_map(|(v, n)| Call::GetReal(v, n)),
        (vr.clone(), n.clone(), number()).prop_map(|(v, n, x)| Call::SetReal(v, n, x)),
        (vr, prop_oneof![-2i32..4, Just(i32::MAX)]).prop_map(|(v, x)| Call::SetInteger(v, x)),
        Just(Call::Reset),
        Just(Call::Terminate),
        Just(Call::SaveRestore),
        prop::collection::vec(any::<u8>(), 0..80).prop_map(Call::Deserialize),
        Just(Call::ContinuousTimeMode),
        Just(Call::EventMode),
        Just(Call::NewDiscreteStates),
        number().prop_map(Call::SetTime),
        n.clone().prop_map(Call::States),
        (n.clone(), number()).prop_map(|(n, x)| Call::SetStates(n, x)),
        n.prop_map(Call::Derivatives),
        Just(Call::CompletedStep),
        (0i32..5).prop_map(Call::Status),
    ]
}

/// Make the call; the status it returns.
unsafe fn make(c: Fmi2Component, call: &Call) -> Fmi2Status {
    // A buffer for every count drawn below 2^20; the 2^20 counts go with NULL arrays.
    let mut buf = vec![0.0f64; 16];
    let refs: Vec<u32>;
    let room = |n: usize| n <= 16;
    match *call {
        Call::Setup(t) => fmi2SetupExperiment(c, 0, 0.0, t, 0, 0.0),
        Call::EnterInit => fmi2EnterInitializationMode(c),
        Call::ExitInit => fmi2ExitInitializationMode(c),
        Call::Step(t, h) => fmi2DoStep(c, t, h, 1),
        Call::GetReal(first, n) => {
            refs = (0..n.min(16) as u32)
                .map(|k| first.wrapping_add(k))
                .collect();
            if room(n) {
                fmi2GetReal(c, refs.as_ptr(), n, buf.as_mut_ptr())
            } else {
                fmi2GetReal(c, std::ptr::null(), n, null_mut())
            }
        }
        Call::SetReal(first, n, x) => {
            refs = (0..n.min(16) as u32)
                .map(|k| first.wrapping_add(k))
                .collect();
            buf.iter_mut().for_each(|v| *v = x);
            if room(n) {
                fmi2SetReal(c, refs.as_ptr(), n, buf.as_ptr())
            } else {
                fmi2SetReal(c, std::ptr::null(), n, std::ptr::null())
            }
        }
        Call::SetInteger(vr, x) => fmi2SetInteger(c, &vr, 1, &x),
        Call::Reset => fmi2Reset(c),
        Call::Terminate => fmi2Terminate(c),
        Call::SaveRestore => {
            let mut state: Fmi2FmuState = null_mut();
            let s = fmi2GetFMUstate(c, &mut state);
            if s == FMI2_OK {
                let _ = fmi2SetFMUstate(c, state);
                let _ = fmi2FreeFMUstate(c, &mut state);
            }
            s
        }
        Call::Deserialize(ref bytes) => {
            let mut state: Fmi2FmuState = null_mut();
            let bytes: Vec<Fmi2Byte> = bytes.iter().map(|b| *b as Fmi2Byte).collect();
            let s = fmi2DeSerializeFMUstate(c, bytes.as_ptr(), bytes.len(), &mut state);
            if s == FMI2_OK {
                let _ = fmi2SetFMUstate(c, state);
                let _ = fmi2FreeFMUstate(c, &mut state);
            }
            s
        }
        Call::ContinuousTimeMode => fmi2EnterContinuousTimeMode(c),
        Call::EventMode => fmi2EnterEventMode(c),
        Call::NewDiscreteStates => {
            let mut info = Fmi2EventInfo::default();
            fmi2NewDiscreteStates(c, &mut info)
        }
        Call::SetTime(t) => fmi2SetTime(c, t),
        Call::States(n) => {
            let p = if room(n) {
                buf.as_mut_ptr()
            } else {
                null_mut()
            };
            fmi2GetContinuousStates(c, p, n)
        }
        Call::SetStates(n, x) => {
            buf.iter_mut().for_each(|v| *v = x);
            let p = if room(n) {
                buf.as_ptr()
            } else {
                std::ptr::null()
            };
            fmi2SetContinuousStates(c, p, n)
        }
        Call::Derivatives(n) => {
            let p = if room(n) {
                buf.as_mut_ptr()
            } else {
                null_mut()
            };
            fmi2GetDerivatives(c, p, n)
        }
        Call::CompletedStep => {
            let (mut event, mut stop) = (0, 0);
            fmi2CompletedIntegratorStep(c, 1, &mut event, &mut stop)
        }
        Call::Status(kind) => {
            let mut t = 0.0;
            fmi2GetRealStatus(c, kind, &mut t)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn random_call_sequences_never_crash_or_hang(
        which in 0usize..3,
        initialised in any::<bool>(),
        calls in prop::collection::vec(call(), 1..100),
    ) {
        let (fmu, kind) = [
            (Fmu::Plant, FMI2_CO_SIMULATION),
            (Fmu::Plant, FMI2_MODEL_EXCHANGE),
            (Fmu::Controller, FMI2_CO_SIMULATION),
        ][which];
        let name = CString::new("fuzz").unwrap();
        let guid = CString::new(fmu.guid()).unwrap();
        unsafe {
            let c = fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0);
            prop_assert!(!c.is_null());
            // Half the sequences start from a properly initialised instance, so that they
            // reach the states past initialisation too.
            if initialised {
                fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
                fmi2EnterInitializationMode(c);
                fmi2ExitInitializationMode(c);
            }
            for call in &calls {
                let began = Instant::now();
                let s = make(c, call);
                prop_assert!((FMI2_OK..=FMI2_FATAL).contains(&s), "{call:?} returned {s}");
                prop_assert!(s != FMI2_FATAL, "{call:?} was fatal: no misuse should be");
                prop_assert!(began.elapsed().as_secs_f64() < 2.0, "{call:?} took {:?}", began.elapsed());
            }
            fmi2FreeInstance(c);
        }
    }
}
