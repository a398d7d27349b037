//! lyra-ffi: lyra's C ABI, one thin layer over `lyra-controller` and `lyra-plant`.
//!
//! - [`fmi2`]: FMI 2.0 exports for two FMUs, **LyraController** (Co-Simulation) and
//!   **LyraPlant** (Co-Simulation and Model Exchange), served by this one shared library;
//! - [`models`]: the two models, which only call the core crates;
//! - [`variables`]: the one variable table per model, from which `modelDescription.xml` is
//!   generated.
//!
//! No mathematics is written here.

pub mod fmi2;
pub mod models;
pub mod variables;

use std::ffi::c_char;

/// lyra's version as a NUL-terminated string with static lifetime (never free it).
#[no_mangle]
pub extern "C" fn lyra_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_is_the_crate_version() {
        let s = unsafe { std::ffi::CStr::from_ptr(lyra_version()) };
        assert_eq!(s.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    }
}
