//! The calls of the FMI call-sequence fuzzers, and how each is made: shared by the seeded
//! proptest fuzzer of the test command (`call_sequences.rs`) and the cargo-fuzz target
//! (`fuzz/fuzz_targets/fmi2_calls.rs`, which includes this file), so that both drive the
//! exports through the same calls.

use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use std::ffi::CString;
use std::ptr::null_mut;
use std::time::Instant;

/// The instances a sequence may drive: `which` indexes these.
pub const INSTANCES: [(Fmu, Fmi2Type); 3] = [
    (Fmu::Plant, FMI2_CO_SIMULATION),
    (Fmu::Plant, FMI2_MODEL_EXCHANGE),
    (Fmu::Controller, FMI2_CO_SIMULATION),
];

/// Make `calls` on a fresh instance `INSTANCES[which]`, set up and initialised first if
/// `initialised` (so that sequences reach the states past initialisation too). Every call must
/// return one of the five statuses, none fatal (no misuse should be), within 2 s; the first
/// that does not is the error.
pub unsafe fn run_sequence(which: usize, initialised: bool, calls: &[Call]) -> Result<(), String> {
    let (fmu, kind) = INSTANCES[which % INSTANCES.len()];
    let name = CString::new("fuzz").unwrap();
    let guid = CString::new(fmu.guid()).unwrap();
    let c = fmi2Instantiate(
        name.as_ptr(),
        kind,
        guid.as_ptr(),
        std::ptr::null(),
        std::ptr::null(),
        0,
        0,
    );
    if c.is_null() {
        return Err("fmi2Instantiate returned NULL".into());
    }
    if initialised {
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
    }
    let mut outcome = Ok(());
    for call in calls {
        let began = Instant::now();
        let s = make(c, call);
        let took = began.elapsed();
        if !(FMI2_OK..=FMI2_FATAL).contains(&s) {
            outcome = Err(format!("{call:?} returned {s}"));
        } else if s == FMI2_FATAL {
            outcome = Err(format!("{call:?} was fatal: no misuse should be"));
        } else if took.as_secs_f64() >= 2.0 {
            outcome = Err(format!("{call:?} took {took:?}"));
        }
        if outcome.is_err() {
            break;
        }
    }
    fmi2FreeInstance(c);
    outcome
}

/// One call, with its drawn arguments.
#[derive(Clone, Debug)]
pub enum Call {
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

/// Make the call; the status it returns.
pub unsafe fn make(c: Fmi2Component, call: &Call) -> Fmi2Status {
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
