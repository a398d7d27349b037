//! Reference attitude for a push-broom camera imaging a ground route (chapter 3).
//!
//! Frames and matrices, as in the seed: Greenwich (Earth-fixed) axes; N takes Greenwich to
//! inertial components (a turn by `λ0 + Ω_E t` about Z); the reference frame OSK has rows
//! e1, e2, e3 (inertial components), so B (inertial → OSK) is the matrix with those rows; the
//! camera frame coincides with OSK on the reference, and G takes camera to body, so the body's
//! reference matrix is `D_ref = G B`.
//!
//! With the route point `r_p(p)` (Greenwich), `τ = dr_p/dp`, the satellite at `r_s`, `V_s`:
//!
//! ```text
//! ρ = N r_p − r_s,  e1 = ρ/|ρ|,  e3 = e1 × Nτ/|e1 × Nτ|,  e2 = e3 × e1        (3.4)
//! ṗ = ρ V / (f (Nτ, e2))                                                       (route ODE)
//! ω1 = (ė2, e3),  ω2 = −(ė1, e3),  ω3 = (ė1, e2)                                (kinematics)
//! ```
//!
//! The derivatives ė_i are computed in closed form from ρ̇ = Ṅ r_p + N τ ṗ − V_s and
//! `d(Nτ)/dt = Ṅτ + N ∂τ/∂p ṗ`, with τ and ∂τ/∂p exact from [`Jet`]s of the route. The
//! image-motion conditions (3.2) then hold on the reference (tested to 1e-9), and ω agrees
//! with (3.3). ω̇_ref is the central difference of ω along the reference (a feed-forward term;
//! its truncation error is O(δ²) with δ = 1 ms).

//! - [`ellipsoid`]: the Earth's shape;
//! - [`shape`]: the route (3.10) and waypoint routes;
//! - [`reference`]: the reference (3.4) and the route ODE;
//! - [`imaging`]: the imaging conditions and limits (3.2), (3.3), (3.9).

mod ellipsoid;
mod gaussian_fit;
mod imaging;
mod reference;
mod shape;
#[cfg(test)]
mod tests;

pub use ellipsoid::Ellipsoid;
pub use imaging::{curvature_limit, ground_point_map, max_rate, Imaging, ROUTE_COLUMNS};
pub use reference::{Ephemeris, RoutePoint, RouteReference};
pub use shape::{Route, SeedRoute, Waypoint, WaypointError, WaypointRoute};

use crate::figure::Figure;
use nalgebra::Matrix3;
use thiserror::Error;

/// Earth's rotation rate Ω_E, rad/s.
pub const EARTH_RATE: f64 = 7.292_115_855_3e-5;

/// The push-broom camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Focal length f, m.
    pub focal_length: f64,
    /// Required image speed V on the focal plane, m/s.
    pub image_speed: f64,
    /// G: camera to body.
    pub to_body: Matrix3<f64>,
    /// Largest off-nadir angle allowed, rad.
    pub max_off_nadir: f64,
}

/// Why a route cannot be imaged, with where it happens.
#[derive(Debug, Error, PartialEq)]
pub enum RouteError {
    /// A bad camera or orbit number.
    #[error(
        "{field} = {value} {why}",
        value = Figure::of(.value),
    )]
    Input {
        /// Field.
        field: &'static str,
        /// Value.
        value: f64,
        /// Why.
        why: &'static str,
    },
    /// The line of sight meets the Earth before the route point (or misses it).
    #[error(
        "at t = {t} s, p = {p}: the route point is not visible from the satellite (the line of sight meets the Earth {short_by:.0} m short of it)",
        t = Figure::of(.t),
        p = Figure::of(.p),
    )]
    NotVisible {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// How far short, m.
        short_by: f64,
    },
    /// The off-nadir angle is over its limit.
    #[error(
        "at t = {t} s, p = {p}: off-nadir angle {angle_deg:.2}° exceeds the limit {limit_deg:.2}°",
        t = Figure::of(.t),
        p = Figure::of(.p),
    )]
    OffNadir {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// deg.
        angle_deg: f64,
        /// deg.
        limit_deg: f64,
    },
    /// (Nτ, e2) → 0: the route runs across the image-motion direction, ṗ is unbounded.
    #[error(
        "at t = {t} s, p = {p}: (Nτ, e2)/|Nτ| = {value:.2e}: the route turns across the image motion",
        t = Figure::of(.t),
        p = Figure::of(.p),
    )]
    Degenerate {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// The normalised projection.
        value: f64,
    },
    /// sin ζ → 0: the route runs along the line of sight.
    #[error(
        "at t = {t} s, p = {p}: sin ζ = {value:.2e}: the route runs along the line of sight",
        t = Figure::of(.t),
        p = Figure::of(.p),
    )]
    AlongSight {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// sin ζ.
        value: f64,
    },
}
