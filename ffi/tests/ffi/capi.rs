//! The native C API (`ffi/src/capi.rs`) called as C calls it: its version, and a bad
//! configuration refused with a message that names the field, with no handle made, and a
//! state whose command would overflow refused likewise.

use lyra_ffi::capi::*;
use std::ffi::CStr;

#[test]
fn version_is_the_crate_version() {
    let s = unsafe { CStr::from_ptr(lyra_version()) };
    assert_eq!(s.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
}

/// `config` refused by `lyra_controller_create` with no handle made, and its message.
fn refused_config(config: &LyraControllerConfig) -> String {
    let mut h = std::ptr::null_mut();
    assert_eq!(
        unsafe { lyra_controller_create(config, &mut h) },
        LyraStatus::LyraInvalidArgument
    );
    assert!(h.is_null());
    unsafe { CStr::from_ptr(lyra_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn bad_config_is_refused_with_a_message_naming_the_field() {
    let mut c = lyra_controller_default_config();
    c.k_q = f64::NAN;
    let msg = refused_config(&c);
    assert!(msg.contains("k_q") && msg.contains("NaN"), "{msg}");
    c.k_q = -1.0;
    let msg = refused_config(&c);
    assert!(msg.contains("k_q = -1"), "{msg}");
    // A figure at the end of f64's range is named as short as it was set.
    c.k_q = -1e300;
    let msg = refused_config(&c);
    assert!(msg.contains("k_q = -1e300"), "{msg}");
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

/// A finite rate so large that the law's torque overflows (the quaternion law's gyroscopic
/// term ω × (Jω + h) at 7.3e307 rad/s passes f64's range) commands nothing: the step is refused
/// naming `w`, where it used to answer OK with NaN commands. Found by the C API's fuzz target
/// (`fuzz/fuzz_targets/capi_steps.rs`). The controller then steps on as before.
#[test]
fn a_rate_whose_torque_overflows_is_refused_by_name() {
    let config = lyra_controller_default_config();
    let mut ctrl = std::ptr::null_mut();
    assert_eq!(
        unsafe { lyra_controller_create(&config, &mut ctrl) },
        LyraStatus::LyraOk
    );
    let mut state = LyraBodyState {
        q: [
            std::f64::consts::FRAC_1_SQRT_2,
            0.408248290463863,
            0.408248290463863,
            0.0,
        ],
        w: [0.0, 0.0, -7.303128360378158e307],
        h: [0.0; 3],
    };
    let null = std::ptr::null();
    let mut out = LyraControllerOutput::default();
    let step = |state: &LyraBodyState, out: &mut LyraControllerOutput| unsafe {
        lyra_controller_step(ctrl, state, null, null, null, null, out)
    };
    assert_eq!(step(&state, &mut out), LyraStatus::LyraInvalidArgument);
    let msg = unsafe { CStr::from_ptr(lyra_last_error()) }
        .to_string_lossy()
        .into_owned();
    assert!(
        msg.contains(
            "w = [0e0, 0e0, -7.303128360378158e307] is so large that the law's torque overflows"
        ),
        "{msg}"
    );
    assert_eq!(out, LyraControllerOutput::default());
    state.w = [0.0, 0.0, 0.01];
    assert_eq!(step(&state, &mut out), LyraStatus::LyraOk);
    assert!(out.hdot.iter().all(|v| v.is_finite()) && out.hdot != [0.0; 3]);
    unsafe { lyra_controller_destroy(ctrl) };
}
