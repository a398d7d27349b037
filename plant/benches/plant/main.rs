//! The plant crate's benchmarks, one binary: the analytic plant's integrators, and the Rapier
//! plant against the analytic one. `cargo bench -p lyra-plant --bench plant [-- FILTER]`.

mod integrators;
mod plants;

criterion::criterion_main!(integrators::benches, plants::benches);
