//! The C ABI: init once into caller-owned memory, then one step per control sample.
//!
//! No globals: everything an instance needs lives in its `LyraFlightState`, so instances are
//! independent and a caller may run several side by side (one thread per instance at a time).

use crate::config::LyraFlightConfig;
use crate::instance::{Instance, MAGIC};
use crate::io::*;

/// The 64-bit words a `LyraFlightState` holds: an instance with the largest arrays (8 wheels,
/// 8 zones, 32 saddles, the MEKF's 64 kept intervals and 32 samples in flight) fits.
pub const LYRA_FLIGHT_STATE_WORDS: usize = 6144;

/// One instance's memory, owned by the caller (static, stack or heap). Its contents are
/// private; `lyra_flight_init` fills it. Words, so that any C declaration aligns it.
#[repr(C)]
pub struct LyraFlightState {
    /// Opaque.
    pub opaque: [u64; LYRA_FLIGHT_STATE_WORDS],
}

const _: () = assert!(core::mem::size_of::<Instance>() <= 8 * LYRA_FLIGHT_STATE_WORDS);
const _: () = assert!(core::mem::align_of::<Instance>() <= core::mem::align_of::<u64>());

/// Validate `config` whole and build an instance in `state`.
///
/// On failure the status names the first field that failed (and its element for arrays), and
/// `state` is marked as not initialised.
///
/// # Safety
/// `config` must be null or point at a `LyraFlightConfig`; `state` null or at a writable
/// `LyraFlightState` that no other call uses meanwhile.
#[no_mangle]
pub unsafe extern "C" fn lyra_flight_init(
    config: *const LyraFlightConfig,
    state: *mut LyraFlightState,
) -> LyraFlightStatus {
    if config.is_null() || state.is_null() {
        return LyraFlightStatus::error(LYRA_FLIGHT_NULL_ARGUMENT, c"", -1);
    }
    if !state.cast::<u64>().is_aligned() {
        return LyraFlightStatus::error(LYRA_FLIGHT_NULL_ARGUMENT, c"state", -1);
    }
    let slot = state.cast::<Instance>();
    // SAFETY: `config` points at a config (caller's contract).
    match Instance::build(unsafe { &*config }) {
        Ok(instance) => {
            // SAFETY: the state is large and aligned enough for an instance (checked above at
            // compile time), writable, and not in use.
            unsafe { slot.write(instance) };
            LyraFlightStatus::OK
        }
        Err(refusal) => {
            // Whatever the memory held, a later step sees no instance in it.
            // SAFETY: `magic` is the first field's place of a writable, aligned state.
            unsafe { state.cast::<u64>().write(0) };
            refusal
        }
    }
}

/// One control sample at time `t` (s): the estimator takes the sensor samples (MEKF), and the
/// law and the wheel distribution give the torque commands to hold until the next step.
///
/// An invalid measurement leaves the state as it was and commands zero torque.
///
/// # Safety
/// `state` must be null or a state `lyra_flight_init` built; `measurements` and `commands` null
/// or valid, and not overlapping the state.
#[no_mangle]
pub unsafe extern "C" fn lyra_flight_step(
    state: *mut LyraFlightState,
    measurements: *const LyraFlightMeasurements,
    t: f64,
    commands: *mut LyraFlightCommands,
) -> LyraFlightStatus {
    if state.is_null() || measurements.is_null() || commands.is_null() {
        return LyraFlightStatus::error(LYRA_FLIGHT_NULL_ARGUMENT, c"", -1);
    }
    if !(state.cast::<u64>().is_aligned() && measurements.is_aligned() && commands.is_aligned()) {
        return LyraFlightStatus::error(LYRA_FLIGHT_NULL_ARGUMENT, c"state", -1);
    }
    // SAFETY: the first word of a state is an instance's `magic` (`#[repr(C)]`, first field)
    // once init succeeded, and zero after a failed init.
    if unsafe { state.cast::<u64>().read() } != MAGIC {
        return LyraFlightStatus::error(LYRA_FLIGHT_NOT_INITIALISED, c"state", -1);
    }
    // SAFETY: init built an instance here; the caller does not share it meanwhile.
    let instance = unsafe { &mut *state.cast::<Instance>() };
    // SAFETY: valid, non-overlapping pointers (caller's contract).
    let (m, out) = unsafe { (&*measurements, &mut *commands) };
    *out = LyraFlightCommands::default();
    match instance.step(m, t, out) {
        Ok(()) => LyraFlightStatus::OK,
        Err(refusal) => {
            *out = LyraFlightCommands::default();
            refusal
        }
    }
}
