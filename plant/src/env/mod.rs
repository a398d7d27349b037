//! The spacecraft's environment: orbits and external torques.
//!
//! Chapter 1 needs constant, harmonic, tabulated and gravity-gradient torques on a circular orbit.
//! Keplerian orbits, the Sun, the Moon and the rotating Earth (chapters 3–4) implement the same
//! [`orbit::Orbit`] and [`torque::TorqueModel`] traits.

pub mod moon;
pub mod orbit;
pub mod sun;
pub mod torque;

/// Earth's gravitational parameter μ, m³/s² (WGS-84).
pub const MU_EARTH: f64 = 3.986_004_418e14;
