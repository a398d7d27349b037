//! What a flight instance is built from: plain C structs, filled once by the caller (or
//! written by `lyra flight-config` from a scenario) and validated by `lyra_flight_init`.
//!
//! Every enumeration is a `uint32_t` with named constants, so that a value the caller got
//! wrong is an error naming its field, never undefined behaviour. Units are SI; attitudes
//! are scalar-first quaternions of body relative to inertial (`controller/src/attitude.rs`).

/// The most wheels an instance drives (lyra-controller's `MAX_WHEELS`).
pub const LYRA_FLIGHT_MAX_WHEELS: usize = 8;
/// The most keep-out zones a loaded plan holds (lyra-controller's `MAX_ZONES`).
pub const LYRA_FLIGHT_MAX_ZONES: usize = 8;
/// The most spurious equilibria a loaded plan's escape holds (`MAX_SADDLES`).
pub const LYRA_FLIGHT_MAX_SADDLES: usize = 32;
/// The most gyro samples one step takes (those since the previous step).
pub const LYRA_FLIGHT_MAX_GYRO_SAMPLES: usize = 16;
/// The most star-tracker samples one step takes (those that arrived since the previous step).
pub const LYRA_FLIGHT_MAX_TRACKER_SAMPLES: usize = 8;

/// `law`: the quaternion law (1.6).
pub const LYRA_FLIGHT_LAW_QUATERNION: u32 = 0;
/// `law`: the DCM law (1.5).
pub const LYRA_FLIGHT_LAW_DCM: u32 = 1;
/// `law`: the MRP law (Basilisk's mrpFeedback).
pub const LYRA_FLIGHT_LAW_MRP: u32 = 2;
/// `law`: the keep-out slew of sec. 2.4 on the plan in `keepout`.
pub const LYRA_FLIGHT_LAW_KEEPOUT: u32 = 3;

/// `unwinding` of the quaternion law: Q as given.
pub const LYRA_FLIGHT_UNWINDING_NONE: u32 = 0;
/// `unwinding`: `k_q sign(q0) q`.
pub const LYRA_FLIGHT_UNWINDING_SIGN_Q0: u32 = 1;
/// `unwinding`: the q0 ≥ 0 representative (lyra's default).
pub const LYRA_FLIGHT_UNWINDING_POSITIVE_SCALAR: u32 = 2;

/// `reference.kind`: a reference given whole (q, ω_ref, ω̇_ref constant).
pub const LYRA_FLIGHT_REFERENCE_FIXED: u32 = 0;
/// `reference.kind`: a turn about a reference-fixed axis, `θ = rate·t + amplitude·sin(2πt/period)`.
pub const LYRA_FLIGHT_REFERENCE_AXIS_PROFILE: u32 = 1;

/// `zones[i].kind`: a cone (2.4.1).
pub const LYRA_FLIGHT_ZONE_CONE: u32 = 0;
/// `zones[i].kind`: a spherical ellipse (2.4.4).
pub const LYRA_FLIGHT_ZONE_ELLIPSE: u32 = 1;

/// `min_torque_kind`: every wheel torque is realisable.
pub const LYRA_FLIGHT_MIN_TORQUE_NONE: u32 = 0;
/// `min_torque_kind`: |ḣ_i| below `min_torque` is realised as zero.
pub const LYRA_FLIGHT_MIN_TORQUE_DEAD_BAND: u32 = 1;
/// `min_torque_kind`: ḣ_i in whole multiples of `min_torque`, rounded toward zero.
pub const LYRA_FLIGHT_MIN_TORQUE_QUANTUM: u32 = 2;

/// `estimator.kind`: the measurements carry the attitude and rate (truth knowledge, or an
/// estimator outside this library).
pub const LYRA_FLIGHT_KNOWLEDGE_GIVEN: u32 = 0;
/// `estimator.kind`: the MEKF, fed by the gyro and star-tracker samples of each step.
pub const LYRA_FLIGHT_KNOWLEDGE_MEKF: u32 = 1;

/// One reaction wheel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightWheel {
    /// Spin axis, body axes (normalised at init).
    pub axis: [f64; 3],
    /// Axial moment of inertia, kg·m².
    pub axial_inertia: f64,
    /// Largest |ḣ_i|, N·m (`INFINITY` for none).
    pub max_torque: f64,
    /// Largest |h_i|, N·m·s (`INFINITY` for none).
    pub max_momentum: f64,
}

/// The three-axis reference.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightReference {
    /// `LYRA_FLIGHT_REFERENCE_*`.
    pub kind: u32,
    /// The reference attitude (fixed), or its attitude at t = 0 (axis profile).
    pub q: [f64; 4],
    /// ω_ref, reference axes, rad/s (fixed only).
    pub w: [f64; 3],
    /// ω̇_ref, reference axes, rad/s² (fixed only).
    pub dw: [f64; 3],
    /// The turn's axis, reference axes (axis profile only).
    pub axis: [f64; 3],
    /// Its constant rate, rad/s.
    pub rate: f64,
    /// Its harmonic amplitude, rad.
    pub amplitude: f64,
    /// Its harmonic period, s (ignored when the amplitude is zero).
    pub period: f64,
}

/// One keep-out zone of a plan, with its planned height.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightZone {
    /// `LYRA_FLIGHT_ZONE_*`.
    pub kind: u32,
    /// The cone's axis, or the ellipse's first focus, inertial, at t = 0.
    pub axis: [f64; 3],
    /// The ellipse's second focus, inertial, at t = 0 (cones: unused).
    pub focus2: [f64; 3],
    /// The cone's half-angle α, or the ellipse's size A, rad.
    pub size: f64,
    /// The cone's influence radius β, or the ellipse's influence size B, rad.
    pub influence: f64,
    /// The potential's height H inside.
    pub height: f64,
    /// Nonzero for a zone turning about `motion_axis` at `motion_rate`.
    pub moving: u32,
    /// Its rotation axis, inertial.
    pub motion_axis: [f64; 3],
    /// Its rotation rate, rad/s.
    pub motion_rate: f64,
}

/// One spurious equilibrium of a plan's potential, for the escape torque.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightSaddle {
    /// Its direction at t = 0, inertial (it turns with its zone).
    pub direction: [f64; 3],
    /// The zone whose meridian it lies on (an index into `zones`).
    pub zone: u32,
    /// Nonzero when it is a minimum of the potential (stable).
    pub stable: u32,
    /// The potential P there.
    pub potential: f64,
}

/// A keep-out slew's plan, as `lyra design --keepout` or `lyra flight-config` make it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightKeepOut {
    /// The slewed body axis n, body axes.
    pub body_axis: [f64; 3],
    /// Its target n_ref, inertial.
    pub target: [f64; 3],
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// The zones in use.
    pub zone_count: u32,
    /// The planned zones (after merging and any inflation by the knowledge bound).
    pub zones: [LyraFlightZone; LYRA_FLIGHT_MAX_ZONES],
    /// Nonzero when the escape torque M_add is on.
    pub escape: u32,
    /// Largest |M_add|, N·m.
    pub escape_torque: f64,
    /// Radius d around each saddle, rad.
    pub escape_radius: f64,
    /// M_add acts only while V is below this, J.
    pub escape_gate: f64,
    /// The saddles in use.
    pub saddle_count: u32,
    /// The saddles.
    pub saddles: [LyraFlightSaddle; LYRA_FLIGHT_MAX_SADDLES],
    /// Nonzero for the antipode's escape.
    pub antipode: u32,
    /// Its axis e ⊥ n_ref, inertial.
    pub antipode_axis: [f64; 3],
    /// Its gate, J.
    pub antipode_gate: f64,
}

/// The estimator.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightEstimator {
    /// `LYRA_FLIGHT_KNOWLEDGE_*`.
    pub kind: u32,
    /// The gyro's angle random walk, rad/√s.
    pub arw: f64,
    /// Its rate random walk, rad/s/√s.
    pub rrw: f64,
    /// The initial attitude estimate, at t = 0.
    pub q0: [f64; 4],
    /// The initial bias estimate, rad/s.
    pub bias0: [f64; 3],
    /// The initial attitude 1σ, each axis, rad.
    pub attitude_sigma: f64,
    /// The initial bias 1σ, each axis, rad/s.
    pub bias_sigma: f64,
}

/// Everything an instance is built from.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LyraFlightConfig {
    /// The controller's model of the inertia J, row-major, kg·m².
    pub inertia: [f64; 9],
    /// The control period the momentum limit plans for (the hold), s.
    pub period: f64,
    /// `LYRA_FLIGHT_LAW_*`.
    pub law: u32,
    /// `LYRA_FLIGHT_UNWINDING_*` (quaternion law).
    pub unwinding: u32,
    /// Quaternion attitude gain, N·m.
    pub k_q: f64,
    /// DCM attitude gain, N·m.
    pub k_a: f64,
    /// Rate gain of the quaternion and DCM laws, N·m·s.
    pub k_w: f64,
    /// MRP attitude gain, N·m.
    pub k: f64,
    /// MRP rate gain, N·m·s.
    pub p: f64,
    /// The reference of the three-axis laws.
    pub reference: LyraFlightReference,
    /// The plan of the keep-out slew.
    pub keepout: LyraFlightKeepOut,
    /// The wheels in use (3 to `LYRA_FLIGHT_MAX_WHEELS`).
    pub wheel_count: u32,
    /// The wheels.
    pub wheels: [LyraFlightWheel; LYRA_FLIGHT_MAX_WHEELS],
    /// M0, the bound on |Ḣ|, N·m (`INFINITY` for none).
    pub body_torque_limit: f64,
    /// `LYRA_FLIGHT_MIN_TORQUE_*`.
    pub min_torque_kind: u32,
    /// The dead band or quantum, N·m.
    pub min_torque: f64,
    /// The estimator.
    pub estimator: LyraFlightEstimator,
}
