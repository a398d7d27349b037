//! What a step reads and writes, and the status every call returns.

use crate::config::{
    LYRA_FLIGHT_MAX_GYRO_SAMPLES, LYRA_FLIGHT_MAX_TRACKER_SAMPLES, LYRA_FLIGHT_MAX_WHEELS,
};
use core::ffi::c_char;

/// One gyro sample: the mean body rate over the interval ending at `t`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightGyroSample {
    /// The sample's time, s.
    pub t: f64,
    /// The measured rate, body axes, rad/s.
    pub rate: [f64; 3],
}

/// One star-tracker sample as it reached the flight computer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightTrackerSample {
    /// Which tracker (the caller's index).
    pub tracker: u32,
    /// Nonzero when the tracker saw stars; zero: blinded, `q` is ignored.
    pub valid: u32,
    /// The time the attitude describes, s.
    pub epoch: f64,
    /// When it arrived, s (at least `epoch`).
    pub arrival: f64,
    /// The attitude it reports, body relative to inertial.
    pub q: [f64; 4],
    /// Its noise covariance, body axes, row-major, rad².
    pub covariance: [f64; 9],
}

/// What the flight computer measured for one step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightMeasurements {
    /// The attitude, body relative to inertial (`LYRA_FLIGHT_KNOWLEDGE_GIVEN` only).
    pub q: [f64; 4],
    /// The body rate, body axes, rad/s (`LYRA_FLIGHT_KNOWLEDGE_GIVEN` only).
    pub w: [f64; 3],
    /// Each wheel's momentum h_i relative to the body, N·m·s (its tachometer).
    pub wheel_momentum: [f64; LYRA_FLIGHT_MAX_WHEELS],
    /// The modelled external torque the law cancels, body axes, N·m.
    pub m_known: [f64; 3],
    /// The gyro samples since the previous step, in time order (MEKF only).
    pub gyro_count: u32,
    /// The gyro samples.
    pub gyro: [LyraFlightGyroSample; LYRA_FLIGHT_MAX_GYRO_SAMPLES],
    /// The tracker samples that arrived since the previous step (MEKF only).
    pub tracker_count: u32,
    /// The tracker samples.
    pub trackers: [LyraFlightTrackerSample; LYRA_FLIGHT_MAX_TRACKER_SAMPLES],
}

/// `flags`: the body torque or a wheel's torque limit scaled the command.
pub const LYRA_FLIGHT_TORQUE_SATURATED: u32 = 1;
/// `flags`: a wheel was held at its momentum limit.
pub const LYRA_FLIGHT_MOMENTUM_SATURATED: u32 = 2;
/// `flags`: the estimator has taken no tracker sample yet (it flies on the gyro alone).
pub const LYRA_FLIGHT_ESTIMATOR_NO_FIX: u32 = 4;
/// `flags`: the estimator refused a sample this step: a tracker sample older than its kept
/// intervals or out of order, or a gyro reading that would carry it past finite numbers.
pub const LYRA_FLIGHT_ESTIMATOR_REFUSED: u32 = 8;
/// `flags`: the slewed axis is within the escape radius of a spurious equilibrium.
pub const LYRA_FLIGHT_NEAR_SADDLE: u32 = 16;

/// What one step commands, and what it knows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightCommands {
    /// Each wheel's torque command ḣ_i, N·m, to hold until the next step.
    pub wheel_torque: [f64; LYRA_FLIGHT_MAX_WHEELS],
    /// Their sum Ḣ = Σ ḣ_i a_i, body axes, N·m.
    pub hdot: [f64; 3],
    /// The law's torque before the limits, body axes, N·m.
    pub m_ctrl: [f64; 3],
    /// `LYRA_FLIGHT_*` flags.
    pub flags: u32,
    /// The law's Lyapunov function, J.
    pub lyapunov: f64,
    /// The attitude (three-axis) or axis (keep-out) error angle, rad.
    pub err_angle: f64,
    /// The slewed axis's least margin to a planned zone, rad (NaN without a plan).
    pub keepout_margin: f64,
    /// The attitude the law flew on, body relative to inertial.
    pub q_est: [f64; 4],
    /// The rate the law flew on, body axes, rad/s.
    pub w_est: [f64; 3],
    /// The estimated gyro bias, rad/s (zero without the MEKF).
    pub bias_est: [f64; 3],
    /// The attitude estimate's 1σ per body axis, rad (zero without the MEKF).
    pub attitude_sigma: [f64; 3],
}

/// `code`: success.
pub const LYRA_FLIGHT_OK: i32 = 0;
/// `code`: a pointer argument is null or misaligned (`field` names it when it is not null).
pub const LYRA_FLIGHT_NULL_ARGUMENT: i32 = 1;
/// `code`: a configuration field is invalid; `field` and `index` name it.
pub const LYRA_FLIGHT_INVALID_CONFIG: i32 = 2;
/// `code`: a measurement field is invalid; `field` and `index` name it. The commands are
/// zero torque. A value that is not finite leaves the state as before the call; a finite one
/// so large that the law's torque overflows (`w`, or `gyro` for the MEKF, whose filter then
/// refuses the reading) is refused after the estimator took the step's other samples.
pub const LYRA_FLIGHT_INVALID_MEASUREMENT: i32 = 3;
/// `code`: the state was not made by a successful `lyra_flight_init`.
pub const LYRA_FLIGHT_NOT_INITIALISED: i32 = 4;

/// What a call returns.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyraFlightStatus {
    /// `LYRA_FLIGHT_OK` or an error code.
    pub code: i32,
    /// The field that failed, as a NUL-terminated string with static lifetime ("" on success).
    pub field: *const c_char,
    /// The element of an array field that failed (-1 when the field is not an array).
    pub index: i32,
}

impl LyraFlightStatus {
    /// Success.
    pub const OK: Self = Self {
        code: LYRA_FLIGHT_OK,
        field: c"".as_ptr(),
        index: -1,
    };

    /// `code` on `field` (a C string literal), element `index` (-1 for none).
    pub const fn error(code: i32, field: &'static core::ffi::CStr, index: i32) -> Self {
        Self {
            code,
            field: field.as_ptr(),
            index,
        }
    }

    /// The field as Rust text (for tests and the exporter's messages).
    pub fn field_name(&self) -> &'static str {
        if self.field.is_null() {
            return "";
        }
        // SAFETY: every status points at a static C string literal of this crate.
        unsafe { core::ffi::CStr::from_ptr(self.field) }
            .to_str()
            .unwrap_or("")
    }
}
