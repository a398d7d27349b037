//! FMI 3.0 (Co-Simulation, and Model Exchange for the plant) over the same models, variable
//! tables and instance as FMI 2.0 ([`crate::fmi2`]); the same shared library exports both
//! generations' symbols, so one binary serves four FMUs.
//!
//! - [`types`]: the C types;
//! - [`variables`]: the tables seen as FMI 3.0 arrays (q[4], ω[3], h[n], J[3,3]);
//! - [`exports`]: the `fmi3…` symbols;
//! - [`description`]: the FMI 3.0 `modelDescription.xml`.

pub mod description;
pub mod exports;
pub mod types;
pub mod variables;
