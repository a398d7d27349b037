//! A seeded random call-sequence fuzzer over the FMI 2.0 exports, in this process: random calls
//! in random order, with counts, value references, times and steps drawn from edges as well as
//! from sense. Whatever the order, every call returns one of the five statuses promptly, and no
//! panic or abort reaches the host (one would end the test binary). The test command runs a
//! bounded number of sequences; proptest shrinks a failing one to a short sequence.

use super::calls::{run_sequence, Call};
use proptest::prelude::*;

/// Numbers from the edges as well as from sense (the FMI 3.0 fuzzer draws them too).
pub(super) fn number() -> impl Strategy<Value = f64> {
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn random_call_sequences_never_crash_or_hang(
        which in 0usize..3,
        initialised in any::<bool>(),
        calls in prop::collection::vec(call(), 1..100),
    ) {
        let outcome = unsafe { run_sequence(which, initialised, &calls) };
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }
}
