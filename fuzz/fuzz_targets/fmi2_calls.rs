//! Coverage-guided fuzzing of the FMI 2.0 exports: libFuzzer's bytes decide the instance, whether
//! it starts initialised, and a sequence of calls with their arguments (numbers from the edges as
//! well as from sense, counts up to 2^20, any value reference, raw bytes to deserialize). The
//! calls and the checks are the test command's call-sequence fuzzer's (`ffi/tests/ffi/calls.rs`):
//! every call returns a status, none fatal, within 2 s. A panic, an abort, a sanitizer report or a
//! hang (libFuzzer's -timeout) is a finding.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;

#[path = "../../ffi/tests/ffi/calls.rs"]
mod calls;
use calls::{run_sequence, Call};

#[path = "../common/draws.rs"]
mod draws;
use draws::number;

/// A count: small, or 2^20 (past every variable count, with a NULL array).
fn count(u: &mut Unstructured) -> Result<usize> {
    draws::count(u, 11)
}

fn call(u: &mut Unstructured) -> Result<Call> {
    Ok(match u.int_in_range(0..=19u8)? {
        0 => Call::Setup(number(u)?),
        1 => Call::EnterInit,
        2 => Call::ExitInit,
        3 => Call::Step(number(u)?, number(u)?),
        4 => Call::GetReal(u.arbitrary()?, count(u)?),
        5 => Call::SetReal(u.arbitrary()?, count(u)?, number(u)?),
        6 => Call::SetInteger(u.arbitrary()?, u.arbitrary()?),
        7 => Call::Reset,
        8 => Call::Terminate,
        9 => Call::SaveRestore,
        10 => Call::Deserialize(u.arbitrary()?),
        11 => Call::ContinuousTimeMode,
        12 => Call::EventMode,
        13 => Call::NewDiscreteStates,
        14 => Call::SetTime(number(u)?),
        15 => Call::States(count(u)?),
        16 => Call::SetStates(count(u)?, number(u)?),
        17 => Call::Derivatives(count(u)?),
        18 => Call::CompletedStep,
        _ => Call::Status(u.arbitrary()?),
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((which, initialised, calls)) = draws::sequence(data, call) else {
        return;
    };
    if let Err(finding) = unsafe { run_sequence(which, initialised, &calls) } {
        panic!("{finding}");
    }
});
