//! The root crate's benchmarks, one binary (a binary each cost the test command's build a
//! compile and a link apiece): the closed loop and its parts on the peer scenario, chapter 3's
//! route imaging, chapter 4's desaturation run, the Rapier plant against the analytic one, and writing
//! `timeseries.csv`. `cargo bench --bench lyra [-- FILTER]`.

mod closed_loop;
mod desat;
mod plant_swap;
mod route;
mod timeseries;

criterion::criterion_main!(
    closed_loop::benches,
    route::benches,
    desat::benches,
    plant_swap::benches,
    timeseries::benches
);
