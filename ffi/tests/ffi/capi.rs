//! The native C API (`ffi/src/capi.rs`) called as C calls it: its version, and a bad
//! configuration refused with a message that names the field, with no handle made.

use lyra_ffi::capi::*;
use std::ffi::CStr;

#[test]
fn version_is_the_crate_version() {
    let s = unsafe { CStr::from_ptr(lyra_version()) };
    assert_eq!(s.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
}

#[test]
fn bad_config_is_refused_with_a_message_naming_the_field() {
    let mut c = lyra_controller_default_config();
    c.k_q = f64::NAN;
    let mut h = std::ptr::null_mut();
    assert_eq!(
        unsafe { lyra_controller_create(&c, &mut h) },
        LyraStatus::LyraInvalidArgument
    );
    let msg = unsafe { CStr::from_ptr(lyra_last_error()) }
        .to_string_lossy()
        .into_owned();
    assert!(msg.contains("k_q") && msg.contains("NaN"), "{msg}");
    c.k_q = -1.0;
    assert_eq!(
        unsafe { lyra_controller_create(&c, &mut h) },
        LyraStatus::LyraInvalidArgument
    );
    let msg = unsafe { CStr::from_ptr(lyra_last_error()) }
        .to_string_lossy()
        .into_owned();
    assert!(msg.contains("k_q = -1"), "{msg}");
    assert!(h.is_null());
    assert_eq!(
        unsafe {
            lyra_controller_step(
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        },
        LyraStatus::LyraInvalidArgument
    );
}
