//! lyra-ffi: lyra's C ABI.
//!
//! This crate is the thin layer that FMI 2.0 exports and the native C API sit in (issue 3); every
//! function here calls `lyra-controller` and `lyra-plant` and writes no mathematics of its own.
//! Today it exports the library's version, so that a C program can check what it linked.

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
