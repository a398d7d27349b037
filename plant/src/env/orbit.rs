//! Orbits: position and velocity of the centre of mass in inertial axes.

use super::MU_EARTH;
use lyra_controller::figure::Figure;
use nalgebra::{Rotation3, Vector3};

/// Anything that gives the spacecraft's inertial position (m) and velocity (m/s) at time t (s).
pub trait Orbit: Send + Sync {
    /// Position, inertial axes, m.
    fn position(&self, t: f64) -> Vector3<f64>;
    /// Velocity, inertial axes, m/s.
    fn velocity(&self, t: f64) -> Vector3<f64>;
    /// Position and velocity together (the same values as the two calls; an orbit that must
    /// solve for its place, as a Keplerian one solves Kepler's equation, solves once).
    fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        (self.position(t), self.velocity(t))
    }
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

/// A Keplerian orbit about a point mass: elements at epoch t = 0, validated by
/// [`KeplerOrbit::new`], with the orbital plane's rotation and the mean motion formed once
/// (the loop asks for the position at every integrator stage).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerOrbit {
    /// Semi-major axis a, m.
    semi_major_axis: f64,
    /// Eccentricity e, 0 ≤ e < 1.
    eccentricity: f64,
    /// Mean anomaly at t = 0, rad.
    mean_anomaly0: f64,
    /// Mean motion n = √(μ/a³), rad/s.
    mean_motion: f64,
    /// Perifocal axes to inertial: R_z(Ω) R_x(i) R_z(ω).
    plane: Rotation3<f64>,
}

/// Why an orbit is refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OrbitError {
    /// Not an ellipse.
    #[error(
        "eccentricity {v0} must be in [0, 1)",
        v0 = Figure::of(.0),
    )]
    Eccentricity(f64),
    /// Perigee inside the body.
    #[error(
        "perigee radius {perigee} m is under the body's radius {radius} m",
        perigee = Figure::of(.perigee),
        radius = Figure::of(.radius),
    )]
    Perigee {
        /// r_p = a(1 − e), m.
        perigee: f64,
        /// The body's radius, m.
        radius: f64,
    },
    /// A non-finite or non-positive size.
    #[error("{0} must be a positive finite number")]
    Value(&'static str),
}

impl KeplerOrbit {
    /// An Earth orbit from its perigee and apogee radii (m), validated against `body_radius`.
    pub fn from_radii(
        perigee: f64,
        apogee: f64,
        inclination: f64,
        body_radius: f64,
    ) -> Result<Self, OrbitError> {
        if !(perigee.is_finite() && apogee.is_finite() && perigee > 0.0 && apogee >= perigee) {
            return Err(OrbitError::Value("perigee ≤ apogee radii"));
        }
        let a = 0.5 * (perigee + apogee);
        Self::new(
            a,
            (apogee - perigee) / (apogee + perigee),
            inclination,
            0.0,
            0.0,
            0.0,
            body_radius,
        )
    }

    /// A validated orbit about the Earth (μ = [`MU_EARTH`]).
    pub fn new(
        semi_major_axis: f64,
        eccentricity: f64,
        inclination: f64,
        raan: f64,
        arg_perigee: f64,
        mean_anomaly0: f64,
        body_radius: f64,
    ) -> Result<Self, OrbitError> {
        if !(semi_major_axis.is_finite() && semi_major_axis > 0.0) {
            return Err(OrbitError::Value("semi-major axis"));
        }
        if !(0.0..1.0).contains(&eccentricity) {
            return Err(OrbitError::Eccentricity(eccentricity));
        }
        let perigee = semi_major_axis * (1.0 - eccentricity);
        if perigee <= body_radius {
            return Err(OrbitError::Perigee {
                perigee,
                radius: body_radius,
            });
        }
        Ok(Self {
            semi_major_axis,
            eccentricity,
            mean_anomaly0,
            mean_motion: (MU_EARTH / semi_major_axis.powi(3)).sqrt(),
            plane: Rotation3::from_axis_angle(&Vector3::z_axis(), raan)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), inclination)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), arg_perigee),
        })
    }

    /// Mean motion n = √(μ/a³), rad/s.
    pub fn mean_motion(&self) -> f64 {
        self.mean_motion
    }

    /// Period, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.mean_motion()
    }

    /// The eccentric anomaly E from Kepler's equation M = E − e sin E: Halley's method from
    /// Danby's start E0 = M + 0.85 e sign(sin M), which converges for every e < 1 (exact at
    /// e = 0) in about three steps where Newton's takes six; the loop asks for the orbit at
    /// every integrator stage. Convergence is cubic, so the step after one under 1e-8 rad would
    /// be under 1e-20: the last step taken leaves E at machine precision. The test module holds
    /// it to plain Newton's method.
    pub fn eccentric_anomaly(&self, mean_anomaly: f64) -> f64 {
        self.kepler(mean_anomaly).0
    }

    /// E with its sine and cosine: those of the last iterate, turned by the last step δ to
    /// second order (sin(E − δ) = s(1 − δ²/2) − cδ, within δ³ < 1e-24 of the truth).
    fn kepler(&self, mean_anomaly: f64) -> (f64, f64, f64) {
        let e = self.eccentricity;
        let m = mean_anomaly.rem_euclid(std::f64::consts::TAU);
        // sin M ≥ 0 exactly where M ≤ π, for M in [0, 2π).
        let mut ea = m + if m <= std::f64::consts::PI {
            0.85 * e
        } else {
            -0.85 * e
        };
        let (mut sin, mut cos) = ea.sin_cos();
        for _ in 0..50 {
            let f = ea - e * sin - m;
            let (f1, f2) = (1.0 - e * cos, e * sin);
            let step = 2.0 * f * f1 / (2.0 * f1 * f1 - f * f2);
            ea -= step;
            if step.abs() < 1e-8 {
                let half_square = 0.5 * step * step;
                return (
                    ea,
                    sin * (1.0 - half_square) - cos * step,
                    cos * (1.0 - half_square) + sin * step,
                );
            }
            (sin, cos) = ea.sin_cos();
        }
        (ea, sin, cos)
    }

    fn perifocal(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (a, e) = (self.semi_major_axis, self.eccentricity);
        let (_, s, c) = self.kepler(self.mean_anomaly0 + self.mean_motion * t);
        let b = a * (1.0 - e * e).sqrt();
        let r = a * (1.0 - e * c);
        let n = self.mean_motion;
        (
            Vector3::new(a * (c - e), b * s, 0.0),
            Vector3::new(-a * s, b * c, 0.0) * (n * a / r),
        )
    }
}

impl Orbit for KeplerOrbit {
    fn position(&self, t: f64) -> Vector3<f64> {
        self.plane * self.perifocal(t).0
    }

    fn velocity(&self, t: f64) -> Vector3<f64> {
        self.plane * self.perifocal(t).1
    }

    fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (r, v) = self.perifocal(t);
        (self.plane * r, self.plane * v)
    }
}

#[cfg(test)]
mod kepler_tests {
    use super::*;

    /// Plain Newton's method from E0 = π (the reference form of `eccentric_anomaly`).
    fn newton(e: f64, m: f64) -> f64 {
        let mut ea = std::f64::consts::PI;
        for _ in 0..100 {
            let step = (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
            ea -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        ea
    }

    /// Halley's E solves Kepler's equation as well as Newton's to the last bits: their
    /// residuals are both at rounding level, and their E agree within rounding times the
    /// condition number dE/dM = 1/(1 − e cos E).
    #[test]
    fn halleys_eccentric_anomaly_is_newtons() {
        for e in [0.0, 0.1, 0.5, 0.8, 0.89, 0.95, 0.99] {
            let orbit = KeplerOrbit::new(7.0e7, e, 0.0, 0.0, 0.0, 0.0, 1.0).unwrap();
            for i in 0..4000 {
                let m = i as f64 * std::f64::consts::TAU / 4000.0;
                let (h, n) = (orbit.eccentric_anomaly(m), newton(e, m));
                let residual = |ea: f64| (ea - e * ea.sin() - m).abs();
                assert!(
                    residual(h) <= 4.0 * f64::EPSILON * std::f64::consts::TAU,
                    "e {e}, M {m}"
                );
                let condition = 1.0 / (1.0 - e * h.cos());
                let (_, sin, cos) = orbit.kepler(m);
                assert!(
                    (sin - h.sin()).abs() <= 2.0 * f64::EPSILON
                        && (cos - h.cos()).abs() <= 2.0 * f64::EPSILON
                );
                assert!(
                    (h - n).abs() <= 8.0 * f64::EPSILON * std::f64::consts::TAU * condition,
                    "e {e}, M {m}: {h} against {n}"
                );
            }
        }
    }

    /// `state` is `position` and `velocity` to the bit (it only solves Kepler's equation once).
    #[test]
    fn state_is_position_and_velocity() {
        let o =
            KeplerOrbit::from_radii(9.0e6, 1.5e8, std::f64::consts::FRAC_PI_3, 6.371e6).unwrap();
        for k in 0..100 {
            let t = k as f64 * 2345.6;
            assert_eq!(o.state(t), (o.position(t), o.velocity(t)));
        }
    }

    /// Energy and angular momentum are constant, the velocity is the position's derivative,
    /// and the period is 2π√(a³/μ): errata 5's 61.97 h for 9000 × 150000 km.
    #[test]
    fn kepler_orbit_conserves_energy_and_matches_errata_5() {
        let o =
            KeplerOrbit::from_radii(9.0e6, 1.5e8, std::f64::consts::FRAC_PI_3, 6.371e6).unwrap();
        assert!(
            (o.period() / 3600.0 - 61.97).abs() < 0.01,
            "{} h",
            o.period() / 3600.0
        );
        let energy = |t: f64| 0.5 * o.velocity(t).norm_squared() - MU_EARTH / o.position(t).norm();
        let h = |t: f64| o.position(t).cross(&o.velocity(t));
        let (e0, h0) = (energy(0.0), h(0.0));
        for k in 0..200 {
            let t = k as f64 * o.period() / 37.0;
            assert!(((energy(t) - e0) / e0).abs() < 1e-12);
            assert!((h(t) - h0).norm() / h0.norm() < 1e-12);
            let d = 0.01;
            let fd = (o.position(t + d) - o.position(t - d)) / (2.0 * d);
            assert!((fd - o.velocity(t)).norm() / o.velocity(t).norm() < 1e-8);
        }
        // Near-circular: e = 1e-12 behaves like the circular orbit.
        let c = KeplerOrbit::new(7.0e6, 1e-12, 0.3, 0.0, 0.0, 0.0, 6.371e6).unwrap();
        assert!((c.position(1234.0).norm() - 7.0e6).abs() < 1e-3);
    }

    #[test]
    fn bad_orbits_are_refused() {
        assert_eq!(
            KeplerOrbit::new(7.0e6, 1.0, 0.0, 0.0, 0.0, 0.0, 6.371e6),
            Err(OrbitError::Eccentricity(1.0))
        );
        assert!(matches!(
            KeplerOrbit::new(7.0e6, 0.2, 0.0, 0.0, 0.0, 0.0, 6.371e6),
            Err(OrbitError::Perigee { .. })
        ));
        assert!(matches!(
            KeplerOrbit::new(f64::NAN, 0.2, 0.0, 0.0, 0.0, 0.0, 6.371e6),
            Err(OrbitError::Value(_))
        ));
    }
}

/// Either kind of orbit, by value: what scenarios build, so every torque model and the
/// route's ephemeris can hold their own copy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EarthOrbit {
    /// A circular orbit.
    Circular(CircularOrbit),
    /// A Keplerian ellipse.
    Kepler(KeplerOrbit),
}

impl EarthOrbit {
    /// The least distance from the Earth's centre, m: the radius, or the perigee `a(1 − e)`.
    pub fn perigee_radius(&self) -> f64 {
        match self {
            Self::Circular(o) => o.radius,
            Self::Kepler(o) => o.semi_major_axis * (1.0 - o.eccentricity),
        }
    }

    /// The greatest distance from the Earth's centre, m: the radius, or the apogee `a(1 + e)`.
    pub fn apogee_radius(&self) -> f64 {
        match self {
            Self::Circular(o) => o.radius,
            Self::Kepler(o) => o.semi_major_axis * (1.0 + o.eccentricity),
        }
    }

    /// The greatest speed, m/s: `n r` on a circle, and at perigee `n a √((1 + e)/(1 − e))` on
    /// an ellipse (vis-viva, `v² = μ(2/r − 1/a)` at `r = a(1 − e)` with `μ = n² a³`).
    pub fn max_speed(&self) -> f64 {
        match self {
            Self::Circular(o) => o.mean_motion() * o.radius,
            Self::Kepler(o) => {
                let e = o.eccentricity;
                o.mean_motion * o.semi_major_axis * ((1.0 + e) / (1.0 - e)).sqrt()
            }
        }
    }

    /// The fastest the direction to the Earth's centre turns, rad/s: `|r × v|/r²` at perigee,
    /// the angular momentum `√(μ a (1 − e²))` over `r_p²`, which is `n √((1 + e)/(1 − e)³)`
    /// (n for a circle). The angular momentum is constant and r least at perigee.
    pub fn max_turn_rate(&self) -> f64 {
        match self {
            Self::Circular(o) => o.mean_motion(),
            Self::Kepler(o) => {
                let e = o.eccentricity;
                o.mean_motion * ((1.0 + e) / (1.0 - e).powi(3)).sqrt()
            }
        }
    }
}

impl Orbit for EarthOrbit {
    fn position(&self, t: f64) -> Vector3<f64> {
        match self {
            Self::Circular(o) => o.position(t),
            Self::Kepler(o) => o.position(t),
        }
    }

    fn velocity(&self, t: f64) -> Vector3<f64> {
        match self {
            Self::Circular(o) => o.velocity(t),
            Self::Kepler(o) => o.velocity(t),
        }
    }

    fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Self::Circular(o) => o.state(t),
            Self::Kepler(o) => o.state(t),
        }
    }
}

#[cfg(test)]
mod earth_orbit_tests {
    use super::*;

    /// The perigee, the apogee, the greatest speed and the fastest turn of the direction to the
    /// Earth are those the orbit flies: the least and the greatest |r|, the greatest |v| and
    /// the largest |r × v|/r² over a dense sampling of one period.
    #[test]
    fn the_perigee_and_the_fastest_turn_are_the_flown_orbits() {
        let orbits = [
            EarthOrbit::Circular(CircularOrbit::earth(7.0e6, 0.5)),
            EarthOrbit::Kepler(KeplerOrbit::new(2.6e7, 0.7, 1.1, 0.3, 0.2, 0.4, 6.371e6).unwrap()),
        ];
        for orbit in orbits {
            let period = match orbit {
                EarthOrbit::Circular(o) => std::f64::consts::TAU / o.mean_motion(),
                EarthOrbit::Kepler(o) => o.period(),
            };
            let (mut least, mut fastest) = (f64::INFINITY, 0.0_f64);
            let (mut greatest, mut speed) = (0.0_f64, 0.0_f64);
            for k in 0..200_000 {
                let (r, v) = orbit.state(period * k as f64 / 200_000.0);
                least = least.min(r.norm());
                greatest = greatest.max(r.norm());
                speed = speed.max(v.norm());
                fastest = fastest.max(r.cross(&v).norm() / r.norm_squared());
            }
            let (rp, rate) = (orbit.perigee_radius(), orbit.max_turn_rate());
            let (ra, vmax) = (orbit.apogee_radius(), orbit.max_speed());
            // Within the sampling's second-order miss of the extremes.
            assert!((least / rp - 1.0).abs() < 1e-8, "{rp} {least}");
            assert!((greatest / ra - 1.0).abs() < 1e-8, "{ra} {greatest}");
            assert!((speed / vmax - 1.0).abs() < 1e-8, "{vmax} {speed}");
            assert!((fastest / rate - 1.0).abs() < 1e-8, "{rate} {fastest}");
        }
    }

    /// With e = 0 the Keplerian path is the circular one when the argument of latitude is the
    /// mean anomaly plus the argument of perigee: two independent formulas agree.
    #[test]
    fn kepler_with_zero_eccentricity_is_the_circular_orbit() {
        let circular = EarthOrbit::Circular(CircularOrbit {
            radius: 7.0e6,
            inclination: 1.2,
            raan: 2.0,
            arg_latitude0: 0.7,
            mu: MU_EARTH,
        });
        let kepler =
            EarthOrbit::Kepler(KeplerOrbit::new(7.0e6, 0.0, 1.2, 2.0, 0.3, 0.4, 6.371e6).unwrap());
        for t in [0.0, 100.0, 3000.0, 86400.0] {
            assert!((circular.position(t) - kepler.position(t)).norm() < 1e-6);
            assert!((circular.velocity(t) - kepler.velocity(t)).norm() < 1e-9);
        }
    }
}
