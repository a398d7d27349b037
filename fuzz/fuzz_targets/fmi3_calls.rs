//! Coverage-guided fuzzing of the FMI 3.0 exports: libFuzzer's bytes decide the instance, whether
//! it starts initialised, and a sequence of calls with their arguments (numbers from the edges as
//! well as from sense, value-reference arrays whose value count need not match, counts up to
//! 2^20, raw bytes to deserialize). The calls and the checks are the test command's FMI 3.0
//! call-sequence fuzzer's (`ffi/tests/ffi/calls3.rs`): every call returns a status, none fatal,
//! within 2 s. A panic, an abort, a sanitizer report or a hang (libFuzzer's -timeout) is a
//! finding.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;

#[path = "../../ffi/tests/ffi/calls3.rs"]
mod calls3;
use calls3::{run_sequence, Call};

#[path = "../common/draws.rs"]
mod draws;
use draws::number;

/// A count: small, or 2^20 (past every variable count, with a NULL array).
fn count(u: &mut Unstructured) -> Result<usize> {
    draws::count(u, 23)
}

/// A value reference: time (0), the arrays', or any other.
fn reference(u: &mut Unstructured) -> Result<u32> {
    Ok(if u.ratio(1, 8)? {
        u.arbitrary()?
    } else {
        u.int_in_range(0..=44)?
    })
}

fn references(u: &mut Unstructured) -> Result<Vec<u32>> {
    let n = u.int_in_range(0..=5usize)?;
    (0..n).map(|_| reference(u)).collect()
}

fn call(u: &mut Unstructured) -> Result<Call> {
    Ok(match u.int_in_range(0..=17u8)? {
        0 => Call::EnterInit(number(u)?, u.arbitrary()?, number(u)?),
        1 => Call::ExitInit,
        2 => Call::Step(number(u)?, number(u)?),
        3 => Call::GetFloat64(references(u)?, count(u)?),
        4 => Call::SetFloat64(references(u)?, count(u)?, number(u)?),
        5 => Call::SetInt64(reference(u)?, u.arbitrary()?),
        6 => Call::Reset,
        7 => Call::Terminate,
        8 => Call::SaveRestore,
        9 => Call::Deserialize(u.arbitrary()?),
        10 => Call::ContinuousTimeMode,
        11 => Call::EventMode,
        12 => Call::UpdateDiscreteStates,
        13 => Call::SetTime(number(u)?),
        14 => Call::States(count(u)?),
        15 => Call::SetStates(count(u)?, number(u)?),
        16 => Call::Derivatives(count(u)?),
        _ => Call::CompletedStep,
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
