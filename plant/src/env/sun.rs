//! The Sun's direction in inertial axes, and the Earth's cylindrical shadow.
//!
//! Inertial axes are the Earth's equator and equinox (x to the vernal equinox, z to the north
//! pole), as everywhere in lyra. Two models:
//! - [`SunModel::Uniform`]: the seed's (sec. 4.7), the Sun turning uniformly in the ecliptic,
//!   one turn a sidereal year;
//! - [`SunModel::Ephemeris`]: the low-precision analytic solar ephemeris (mean longitude and
//!   anomaly with a two-term equation of centre, obliquity of date), good to about 0.01° for
//!   dates within a century of J2000.

use nalgebra::{Unit, Vector3};

/// The astronomical unit, m.
pub const AU: f64 = 1.495_978_707e11;
/// The mean obliquity of the ecliptic at J2000, rad (23.439291°).
pub const OBLIQUITY_J2000: f64 = 0.409_092_6;
/// The sidereal year, s.
pub const SIDEREAL_YEAR: f64 = 365.256_363 * 86_400.0;
/// Julian date of J2000.0 (2000-01-01 12:00 TT).
pub const J2000_JD: f64 = 2_451_545.0;
/// The Earth's equatorial radius, m (the shadow cylinder's radius).
pub const EARTH_EQUATORIAL_RADIUS: f64 = 6.378_137e6;

/// The Julian dates (TT) the analytic ephemerides of the Sun and the Moon are held to: 1900 to
/// 2100.
pub const EPHEMERIS_SPAN_JD: std::ops::RangeInclusive<f64> = 2_415_020.0..=2_488_070.0;

/// How fast the mean obliquity of the ecliptic drifts, rad/s (4e-7° a day).
pub const OBLIQUITY_RATE: f64 = 0.000_000_4 * std::f64::consts::PI / 180.0 / 86_400.0;

/// The mean obliquity of the ecliptic `days` days after J2000, rad: 23.439° − 4e-7° a day.
pub fn mean_obliquity(days: f64) -> f64 {
    (23.439 - 0.000_000_4 * days).to_radians()
}

/// Where the Sun is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SunModel {
    /// Uniform rotation in the ecliptic.
    Uniform {
        /// Ecliptic longitude at t = 0, rad.
        longitude0: f64,
        /// Rate, rad/s (2π per sidereal year in the seed).
        rate: f64,
        /// Obliquity of the ecliptic, rad.
        obliquity: f64,
    },
    /// The low-precision analytic ephemeris, t = 0 at the given epoch.
    Ephemeris {
        /// Julian date of t = 0 (TT; UTC differs by about a minute, far below the model's
        /// accuracy).
        epoch_jd: f64,
    },
}

impl SunModel {
    /// The seed's uniform Sun from an ecliptic longitude at t = 0 (rad).
    pub fn uniform(longitude0: f64) -> Self {
        Self::Uniform {
            longitude0,
            rate: std::f64::consts::TAU / SIDEREAL_YEAR,
            obliquity: OBLIQUITY_J2000,
        }
    }

    /// Ecliptic longitude (rad), obliquity (rad) and distance (AU) at time t (s).
    pub fn ecliptic(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Self::Uniform {
                longitude0,
                rate,
                obliquity,
            } => (longitude0 + rate * t, obliquity, 1.0),
            Self::Ephemeris { epoch_jd } => {
                let n = epoch_jd - J2000_JD + t / 86_400.0;
                let mean_longitude = (280.460 + 0.985_647_4 * n).to_radians();
                let g = (357.528 + 0.985_600_3 * n).to_radians();
                let longitude = mean_longitude
                    + 1.915f64.to_radians() * g.sin()
                    + 0.020f64.to_radians() * (2.0 * g).sin();
                let obliquity = mean_obliquity(n);
                let distance = 1.000_14 - 0.016_71 * g.cos() - 0.000_14 * (2.0 * g).cos();
                (longitude, obliquity, distance)
            }
        }
    }

    /// Unit vector from the Earth to the Sun, inertial axes, at time t (s).
    pub fn direction(&self, t: f64) -> Unit<Vector3<f64>> {
        let (lambda, eps, _) = self.ecliptic(t);
        let (sl, cl) = lambda.sin_cos();
        Unit::new_unchecked(Vector3::new(cl, eps.cos() * sl, eps.sin() * sl))
    }

    /// Sun distance, AU.
    pub fn distance_au(&self, t: f64) -> f64 {
        self.ecliptic(t).2
    }

    /// A bound on how fast the Sun's direction turns, rad/s: the angle it moves in any
    /// interval of length T is at most `max_rate() · T`. Uniform: its rate. Ephemeris: the
    /// direction moves along the ecliptic at dλ/dt, which the model's terms bound by
    /// 0.9856474 + (1.915 + 2·0.020)·0.9856003·π/180 °/day (the mean motion and the equation
    /// of centre's derivative at its largest), plus the obliquity's drift, 4e-7 °/day, which
    /// turns the direction by no more than it changes.
    pub fn max_rate(&self) -> f64 {
        match *self {
            Self::Uniform { rate, .. } => rate.abs(),
            Self::Ephemeris { .. } => {
                let deg_per_day = 0.985_647_4
                    + (1.915 + 2.0 * 0.020) * 0.985_600_3_f64.to_radians()
                    + 0.000_000_4;
                deg_per_day.to_radians() / 86_400.0
            }
        }
    }

    /// ω_sun, rad/s, inertial axes: `d r_s/dt = ω_sun × r_s` (the component along r_s is zero).
    pub fn rate(&self, t: f64) -> Vector3<f64> {
        match *self {
            Self::Uniform {
                rate, obliquity, ..
            } => Vector3::new(0.0, -obliquity.sin(), obliquity.cos()) * rate,
            Self::Ephemeris { .. } => {
                let d = 60.0;
                let s = self.direction(t);
                let ds = (self.direction(t + d).into_inner() - self.direction(t - d).into_inner())
                    / (2.0 * d);
                s.cross(&ds)
            }
        }
    }
}

/// True when `position` (inertial, m) is in the Earth's cylindrical shadow for the Sun along
/// `sun` (unit): behind the Earth and within its equatorial radius of the Earth–Sun line.
pub fn in_shadow(position: &Vector3<f64>, sun: &Unit<Vector3<f64>>) -> bool {
    let along = position.dot(sun);
    along < 0.0 && (position - sun.into_inner() * along).norm() < EARTH_EQUATORIAL_RADIUS
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound holds over a year of hours and is tight: the largest hourly turn of the
    /// ephemeris's Sun comes within 0.1 % of it (near perihelion).
    #[test]
    fn the_suns_rate_bound_holds_and_is_tight() {
        for sun in [
            SunModel::Ephemeris { epoch_jd: J2000_JD },
            SunModel::uniform(0.3),
        ] {
            let bound = sun.max_rate();
            let mut largest: f64 = 0.0;
            for k in 0..(366 * 24) {
                let (a, b) = (
                    sun.direction(k as f64 * 3600.0),
                    sun.direction((k + 1) as f64 * 3600.0),
                );
                let turned = a.cross(&b).norm().atan2(a.dot(&b)) / 3600.0;
                // (The uniform Sun turns at exactly its bound: rounding of the angle aside.)
                assert!(turned <= bound * (1.0 + 1e-9), "{turned} > {bound}");
                largest = largest.max(turned);
            }
            assert!(largest > 0.999 * bound, "{largest} against {bound}");
        }
    }

    fn longitude_deg(s: &SunModel, t: f64) -> f64 {
        s.ecliptic(t).0.to_degrees().rem_euclid(360.0)
    }

    /// The ephemeris against published events: the 2024 March equinox (2024-03-20 03:06 UTC)
    /// at longitude 0 and the June solstice (2024-06-20 20:51 UTC) at 90° with the declination
    /// at the obliquity, to 0.02°.
    #[test]
    fn ephemeris_puts_the_2024_equinox_and_solstice_where_they_were() {
        let jd = |day: f64, h: f64, m: f64| 2_460_310.5 + day + (h + m / 60.0) / 24.0;
        let equinox = SunModel::Ephemeris {
            epoch_jd: jd(79.0, 3.0, 6.0),
        };
        let l = longitude_deg(&equinox, 0.0);
        assert!(l.min(360.0 - l) < 0.02, "{l}");
        let solstice = SunModel::Ephemeris {
            epoch_jd: jd(171.0, 20.0, 51.0),
        };
        assert!((longitude_deg(&solstice, 0.0) - 90.0).abs() < 0.02);
        let dec = solstice.direction(0.0).z.asin().to_degrees();
        assert!((dec - 23.44).abs() < 0.02, "{dec}");
    }

    /// Over a year the uniform Sun started on the ephemeris stays within the equation of
    /// centre (1.92° + 0.02°) of it, and the rate ω_sun gives ṙ_s = ω_sun × r_s.
    #[test]
    fn uniform_sun_tracks_the_ephemeris_within_the_equation_of_centre() {
        let ephemeris = SunModel::Ephemeris {
            epoch_jd: 2_460_400.5,
        };
        let perihelion_offset = {
            // Start the uniform Sun at the ephemeris' mean longitude, so both share the mean.
            let n = 2_460_400.5 - J2000_JD;
            (280.460 + 0.985_647_4 * n).to_radians()
        };
        let uniform = SunModel::uniform(perihelion_offset);
        let mut worst: f64 = 0.0;
        for day in 0..366 {
            let t = day as f64 * 86_400.0;
            worst = worst.max(uniform.direction(t).angle(&ephemeris.direction(t)));
            for s in [uniform, ephemeris] {
                let d = 10.0;
                let fd =
                    (s.direction(t + d).into_inner() - s.direction(t - d).into_inner()) / (2.0 * d);
                let predicted = s.rate(t).cross(&s.direction(t));
                assert!(
                    (fd - predicted).norm() < 1e-6 * fd.norm(),
                    "{fd} {predicted}"
                );
            }
        }
        assert!(
            worst.to_degrees() < 1.94 && worst.to_degrees() > 1.5,
            "{}",
            worst.to_degrees()
        );
    }

    #[test]
    fn shadow_is_the_cylinder_behind_the_earth() {
        let sun = Vector3::x_axis();
        assert!(in_shadow(&Vector3::new(-7e6, 6.0e6, 0.0), &sun));
        assert!(!in_shadow(&Vector3::new(-7e6, 6.5e6, 0.0), &sun));
        assert!(!in_shadow(&Vector3::new(7e6, 0.0, 0.0), &sun));
        assert!(in_shadow(&Vector3::new(-4.2e7, 0.0, 1.0e6), &sun));
    }
}

#[cfg(test)]
mod pressure_tests {
    use super::*;
    use crate::env::orbit::{CircularOrbit, EarthOrbit};
    use crate::env::torque::{SolarPressureTorque, TorqueModel};
    use lyra_controller::solar_pressure::Panel;
    use lyra_controller::Attitude;

    /// With the shadow on, the pressure is zero exactly while the orbit is behind the Earth
    /// (a 7000 km equatorial orbit with the Sun in its plane: asin(R_E/r)/π = 36.4 % of the orbit), and the
    /// torque with it; with the shadow off it never is.
    #[test]
    fn eclipse_switches_solar_pressure_off_in_the_shadow() {
        let orbit = CircularOrbit::earth(7.0e6, 0.0);
        let panel = Panel::new(1.0, Vector3::new(0.0, 0.5, 0.0), Vector3::x(), 0.2, 0.5).unwrap();
        let model = |eclipse| SolarPressureTorque {
            panels: vec![panel],
            sun: SunModel::uniform(0.0),
            orbit: Box::new(EarthOrbit::Circular(orbit)),
            eclipse,
        };
        let (on, off) = (model(true), model(false));
        let period = std::f64::consts::TAU / orbit.mean_motion();
        let n = 10_000;
        let mut dark = 0;
        for k in 0..n {
            let t = period * k as f64 / n as f64;
            let m = on.torque(t, &Attitude::identity(), &Vector3::zeros());
            if on.pressure(t) == 0.0 {
                dark += 1;
                assert_eq!(m, Vector3::zeros());
            } else {
                assert!(m.norm() > 0.0);
            }
            assert!(off.pressure(t) > 0.0);
        }
        // Shadow half-width asin(R_E / r): fraction asin(6378.137/7000)/π.
        let expected = (EARTH_EQUATORIAL_RADIUS / 7.0e6).asin() / std::f64::consts::PI;
        let fraction = dark as f64 / n as f64;
        assert!(
            (fraction - expected).abs() < 2e-4,
            "{fraction} vs {expected}"
        );
    }
}
