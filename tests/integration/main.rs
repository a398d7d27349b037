//! lyra's closed-loop integration tests, one module per subject, built as one test binary (a
//! binary per file cost the test command a compile and a link each).
//!
//! Run one subject with `cargo test --release --test integration SUBJECT::`.

// Helpers shared by several subjects; not every subject uses every helper.
mod cli_run;
#[allow(dead_code)]
mod common;
mod refused;

mod actuation;
mod auto_gains;
mod bounds;
mod campaign;
mod certify;
mod cli;
mod cli_bounds;
mod cli_output;
mod cli_status;
mod conservation;
mod convergence;
mod desat;
mod desat_knowledge;
mod desat_sun;
mod designed_gains;
mod estimated;
mod flight;
mod flight_c;
mod friction;
mod keepout;
mod knowledge_bounds;
mod knowledge_keepout;
mod long_run;
mod lyapunov;
mod observers;
mod observers_only_watch;
mod plot_data;
mod plots;
mod rapier;
mod route;
mod streaming;
mod tracker_zones;
mod wheels;
