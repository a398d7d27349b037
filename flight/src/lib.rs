//! lyra-flight: lyra's controller step as a flight library, `no_std`, allocation-free and
//! panic-free, behind a C ABI (`flight/include/lyra_flight.h`).
//!
//! - [`config`]: what an instance is built from (the law, reference or keep-out plan, the
//!   wheels, the estimator), as plain C structs;
//! - [`io`]: the measurements a step reads, the commands it writes, the status it returns;
//! - `instance`: the validated instance and its step, which is lyra-controller's sample step
//!   ([`lyra_controller::step::ControllerStep::sample`]) fed by its estimator
//!   ([`lyra_controller::estimator::Estimator`]), the code `lyra-sim`'s loop runs;
//! - [`capi`]: `lyra_flight_init` and `lyra_flight_step`.
//!
//! Build it with `cargo build --profile flight -p lyra-flight` (`panic = "abort"`): the
//! staticlib lands at `target/flight/liblyra_flight.a`. lyra-controller is then built without
//! std or an allocator, and so is everything here: no std, no alloc, on any target.
//! `examples/flight/check-symbols.sh` links a minimal C caller with `--gc-sections` and shows
//! that no panicking symbol is left (`flight/ALLOWED_SYMBOLS` lists what may be).

#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod capi;
pub mod config;
mod instance;
pub mod io;

pub use capi::{lyra_flight_init, lyra_flight_step, LyraFlightState, LYRA_FLIGHT_STATE_WORDS};
pub use config::*;
pub use io::*;

// The flight build has no std to supply a panic handler (in a workspace build, where the
// simulator gives lyra-controller std, std's stands and this expands to nothing).
lyra_controller::panic_handler_without_std!();
