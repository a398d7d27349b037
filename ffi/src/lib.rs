//! lyra-ffi: lyra's C ABI, one thin layer over `lyra-controller` and `lyra-plant`.
//!
//! - [`capi`]: the native C API (opaque handles; header `ffi/include/lyra.h`);
//! - [`fmi2`]: FMI 2.0 exports for two FMUs, **LyraController** (Co-Simulation) and
//!   **LyraPlant** (Co-Simulation and Model Exchange), served by this one shared library;
//! - [`models`]: the two models, which only call the core crates;
//! - [`error`]: what the models report when a call cannot be carried out;
//! - [`variables`]: the one variable table per model, from which `modelDescription.xml` is
//!   generated.
//!
//! No mathematics is written here.

pub mod capi;
pub mod error;
pub mod fmi2;
pub mod fmi3;
pub mod models;
pub mod ssp;
pub mod variables;
