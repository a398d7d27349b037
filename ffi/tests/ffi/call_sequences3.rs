//! The seeded random call-sequence fuzzer of `call_sequences.rs`, over the FMI 3.0 exports:
//! random calls in random order with counts, value references, value counts, times and steps
//! drawn from edges as well as from sense (arrays whose nValues does not match, NULL arrays,
//! counts of 2^20, time's value reference, unknown ones). Whatever the order, every call
//! returns one of the five statuses, none fatal, within 2 s, and nothing takes the process down.

use super::call_sequences::number;
use super::calls3::{run_sequence, Call};
use proptest::prelude::*;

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
        let outcome = unsafe { run_sequence(which, initialised, &calls) };
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }
}
