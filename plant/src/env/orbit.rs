//! Orbits: position and velocity of the centre of mass in inertial axes.

use super::MU_EARTH;
use nalgebra::{Rotation3, Vector3};

/// Anything that gives the spacecraft's inertial position (m) and velocity (m/s) at time t (s).
pub trait Orbit: Send + Sync {
    /// Position, inertial axes, m.
    fn position(&self, t: f64) -> Vector3<f64>;
    /// Velocity, inertial axes, m/s.
    fn velocity(&self, t: f64) -> Vector3<f64>;
}

/// A circular orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircularOrbit {
    /// Radius, m.
    pub radius: f64,
    /// Inclination, rad.
    pub inclination: f64,
    /// Right ascension of the ascending node, rad.
    pub raan: f64,
    /// Argument of latitude at t = 0, rad.
    pub arg_latitude0: f64,
    /// Gravitational parameter, m³/s².
    pub mu: f64,
}

impl CircularOrbit {
    /// An Earth orbit of the given radius (m) and inclination (rad), node and phase zero.
    pub fn earth(radius: f64, inclination: f64) -> Self {
        Self {
            radius,
            inclination,
            raan: 0.0,
            arg_latitude0: 0.0,
            mu: MU_EARTH,
        }
    }

    /// Mean motion n = √(μ/r³), rad/s.
    pub fn mean_motion(&self) -> f64 {
        (self.mu / self.radius.powi(3)).sqrt()
    }

    fn plane(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.raan)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.inclination)
    }
}

impl Orbit for CircularOrbit {
    fn position(&self, t: f64) -> Vector3<f64> {
        let u = self.arg_latitude0 + self.mean_motion() * t;
        self.plane() * Vector3::new(u.cos(), u.sin(), 0.0) * self.radius
    }

    fn velocity(&self, t: f64) -> Vector3<f64> {
        let n = self.mean_motion();
        let u = self.arg_latitude0 + n * t;
        self.plane() * Vector3::new(-u.sin(), u.cos(), 0.0) * (self.radius * n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_orbit_is_circular_and_keplerian() {
        let o = CircularOrbit {
            radius: 7.0e6,
            inclination: 1.0,
            raan: 0.4,
            arg_latitude0: 0.2,
            mu: MU_EARTH,
        };
        for t in [0.0, 123.0, 4000.0] {
            let (r, v) = (o.position(t), o.velocity(t));
            assert!((r.norm() - 7.0e6).abs() < 1e-6);
            assert!(r.dot(&v).abs() < 1e-3);
            assert!((v.norm_squared() - MU_EARTH / 7.0e6).abs() < 1e-6 * v.norm_squared());
            let h = 1e-3;
            let fd = (o.position(t + h) - o.position(t - h)) / (2.0 * h);
            assert!((fd - v).norm() < 1e-6);
        }
    }
}
