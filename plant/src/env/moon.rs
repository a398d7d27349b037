//! The Moon's position in inertial axes, and its direction seen from the spacecraft.
//!
//! The ephemeris is the low-precision lunar theory of Montenbruck and Gill (Satellite Orbits,
//! sec. 3.3.2): the largest periodic terms of Brown's theory in the Moon's longitude, latitude
//! and distance, with the mean arguments of Meeus (Astronomical Algorithms, ch. 47). Like the
//! Sun's ephemeris (`sun.rs`) it is referred to the ecliptic and equinox of date and turned
//! into the equatorial axes by the mean obliquity of date. It is good to a few arcminutes in
//! direction and some hundreds of kilometres in distance, far inside any star tracker's Moon
//! exclusion.
//!
//! From an orbit r the Moon is seen along `m − r`: up to `asin(|r|/|m|)` from its geocentric
//! direction (about 1° from low orbit, 7° from geostationary).

use super::orbit::{EarthOrbit, Orbit};
use super::sun::{mean_obliquity, J2000_JD, OBLIQUITY_RATE};
use nalgebra::{Unit, Vector3};

/// The Moon's mean radius, m.
pub const MOON_RADIUS: f64 = 1.737_4e6;

const ARCSEC: f64 = std::f64::consts::PI / (180.0 * 3600.0);
/// A Julian century, s.
const CENTURY: f64 = 36_525.0 * 86_400.0;

/// The mean arguments at J2000 (°) and their rates (° per Julian century), in the order
/// D (the Moon's mean elongation from the Sun), M (the Sun's mean anomaly), M' (the Moon's
/// mean anomaly), F (the Moon's mean argument of latitude).
const ARGUMENTS: [(f64, f64); 4] = [
    (297.850_192_1, 445_267.111_403_4),
    (357.529_109_2, 35_999.050_290_9),
    (134.963_396_4, 477_198.867_505_5),
    (93.272_095_0, 483_202.017_523_3),
];
/// The Moon's mean longitude L', ° and ° per Julian century.
const MEAN_LONGITUDE: (f64, f64) = (218.316_447_7, 481_267.881_234_21);

/// A periodic term: its coefficient and the multiples of (D, M, M', F) in its argument.
type Term = (f64, [f64; 4]);

/// λ − L', arcsec, each a coefficient of the sine of its argument.
const LONGITUDE: [Term; 14] = [
    (22_640.0, [0.0, 0.0, 1.0, 0.0]),
    (769.0, [0.0, 0.0, 2.0, 0.0]),
    (-4_586.0, [-2.0, 0.0, 1.0, 0.0]),
    (2_370.0, [2.0, 0.0, 0.0, 0.0]),
    (-668.0, [0.0, 1.0, 0.0, 0.0]),
    (-412.0, [0.0, 0.0, 0.0, 2.0]),
    (-212.0, [-2.0, 0.0, 2.0, 0.0]),
    (-206.0, [-2.0, 1.0, 1.0, 0.0]),
    (192.0, [2.0, 0.0, 1.0, 0.0]),
    (-165.0, [-2.0, 1.0, 0.0, 0.0]),
    (148.0, [0.0, -1.0, 1.0, 0.0]),
    (-125.0, [1.0, 0.0, 0.0, 0.0]),
    (-110.0, [0.0, 1.0, 1.0, 0.0]),
    (-55.0, [-2.0, 0.0, 0.0, 2.0]),
];

/// The latitude's leading term, arcsec: `18520″ sin(F + λ − L' + 412″ sin 2F + 541″ sin M)`.
const LATITUDE_LEADING: f64 = 18_520.0;
/// The corrections inside the leading term's argument, arcsec.
const LATITUDE_ARGUMENT: [Term; 2] = [(412.0, [0.0, 0.0, 0.0, 2.0]), (541.0, [0.0, 1.0, 0.0, 0.0])];
/// The latitude's other terms, arcsec, sines.
const LATITUDE: [Term; 7] = [
    (-526.0, [-2.0, 0.0, 0.0, 1.0]),
    (44.0, [-2.0, 0.0, 1.0, 1.0]),
    (-31.0, [-2.0, 0.0, -1.0, 1.0]),
    (-25.0, [0.0, 0.0, -2.0, 1.0]),
    (-23.0, [-2.0, 1.0, 0.0, 1.0]),
    (21.0, [0.0, 0.0, -1.0, 1.0]),
    (11.0, [-2.0, -1.0, 0.0, 1.0]),
];

/// The mean distance, km.
const DISTANCE_MEAN: f64 = 385_000.0;
/// The distance's terms, km, cosines.
const DISTANCE: [Term; 8] = [
    (-20_905.0, [0.0, 0.0, 1.0, 0.0]),
    (-3_699.0, [2.0, 0.0, -1.0, 0.0]),
    (-2_956.0, [2.0, 0.0, 0.0, 0.0]),
    (-570.0, [0.0, 0.0, 2.0, 0.0]),
    (246.0, [-2.0, 0.0, 2.0, 0.0]),
    (-205.0, [-2.0, 1.0, 0.0, 0.0]),
    (-171.0, [2.0, 0.0, 1.0, 0.0]),
    (-152.0, [-2.0, 1.0, 1.0, 0.0]),
];

/// A term's argument (rad) at the mean arguments `args` (rad).
fn argument(term: &Term, args: &[f64; 4]) -> f64 {
    term.1.iter().zip(args).map(|(n, a)| n * a).sum()
}

/// How fast a term's argument turns, rad/s (its multiples against the mean arguments' rates).
fn argument_rate(term: &Term) -> f64 {
    let per_century: f64 = term.1.iter().zip(&ARGUMENTS).map(|(n, a)| n * a.1).sum();
    per_century.abs().to_radians() / CENTURY
}

/// The most a sum of terms changes per second: `Σ |c| |θ̇|`, in the terms' unit per second.
fn series_rate(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.0.abs() * argument_rate(t)).sum()
}

fn series_amplitude(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.0.abs()).sum()
}

/// The analytic lunar ephemeris, t = 0 at the given epoch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoonEphemeris {
    /// Julian date of t = 0 (TT, as the Sun's ephemeris).
    pub epoch_jd: f64,
}

impl MoonEphemeris {
    /// Ecliptic longitude and latitude (rad), equinox of date, and distance (m) at time t (s).
    pub fn ecliptic(&self, t: f64) -> (f64, f64, f64) {
        let centuries = (self.epoch_jd - J2000_JD + t / 86_400.0) / 36_525.0;
        let args = ARGUMENTS.map(|(at, rate)| (at + rate * centuries).to_radians());
        let sines =
            |terms: &[Term]| -> f64 { terms.iter().map(|t| t.0 * argument(t, &args).sin()).sum() };
        let from_mean = sines(&LONGITUDE) * ARCSEC;
        let mean_longitude = (MEAN_LONGITUDE.0 + MEAN_LONGITUDE.1 * centuries).to_radians();
        let latitude = (LATITUDE_LEADING
            * (args[3] + from_mean + sines(&LATITUDE_ARGUMENT) * ARCSEC).sin()
            + sines(&LATITUDE))
            * ARCSEC;
        let distance_km = DISTANCE_MEAN
            + DISTANCE
                .iter()
                .map(|t| t.0 * argument(t, &args).cos())
                .sum::<f64>();
        (mean_longitude + from_mean, latitude, distance_km * 1e3)
    }

    /// The Moon's position from the Earth's centre, inertial axes, m.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        let (lambda, beta, r) = self.ecliptic(t);
        let eps = mean_obliquity(self.epoch_jd - J2000_JD + t / 86_400.0);
        let (sl, cl) = lambda.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let (se, ce) = eps.sin_cos();
        Vector3::new(cb * cl, ce * cb * sl - se * sb, se * cb * sl + ce * sb) * r
    }

    /// The least and the greatest distance the series can give, m: the mean distance less and
    /// plus the sum of its terms' amplitudes.
    pub fn distance_range(&self) -> (f64, f64) {
        let spread = series_amplitude(&DISTANCE);
        (
            (DISTANCE_MEAN - spread) * 1e3,
            (DISTANCE_MEAN + spread) * 1e3,
        )
    }

    /// The fastest the longitude and the latitude can change, rad/s: each series' rate bound
    /// `Σ |c| |θ̇|`, the latitude's leading term taking the longitude's bound inside its
    /// argument.
    fn angle_rates(&self) -> (f64, f64) {
        let mean = MEAN_LONGITUDE.1.to_radians() / CENTURY;
        let periodic = series_rate(&LONGITUDE) * ARCSEC;
        let f_rate = ARGUMENTS[3].1.to_radians() / CENTURY;
        let leading_argument = f_rate + periodic + series_rate(&LATITUDE_ARGUMENT) * ARCSEC;
        let latitude = (LATITUDE_LEADING * leading_argument + series_rate(&LATITUDE)) * ARCSEC;
        (mean + periodic, latitude)
    }

    /// A bound on how fast the Moon's direction from the Earth's centre turns, rad/s. The unit
    /// vector `(cos β cos λ, cos β sin λ, sin β)` moves at `√(cos²β λ̇² + β̇²) ≤ |λ̇| + |β̇|`,
    /// and the obliquity's drift turns it by no more than it changes.
    pub fn max_rate(&self) -> f64 {
        let (longitude, latitude) = self.angle_rates();
        longitude + latitude + OBLIQUITY_RATE
    }

    /// A bound on the Moon's speed about the Earth's centre, m/s: the direction's turn at the
    /// greatest distance plus the distance's own rate bound.
    pub fn max_speed(&self) -> f64 {
        self.max_rate() * self.distance_range().1 + series_rate(&DISTANCE) * 1e3
    }
}

/// The Moon as the spacecraft sees it: from its orbit, or from the Earth's centre when the
/// scenario has no orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoonSight {
    /// Where the Moon is.
    pub moon: MoonEphemeris,
    /// Where the spacecraft is (None: at the Earth's centre).
    pub from: Option<EarthOrbit>,
}

impl MoonSight {
    /// From the spacecraft to the Moon, inertial axes, m.
    fn line_of_sight(&self, t: f64) -> Vector3<f64> {
        let m = self.moon.position(t);
        match &self.from {
            Some(orbit) => m - orbit.position(t),
            None => m,
        }
    }

    /// The Moon's direction (unit) and angular radius (rad) at time t (s), from one evaluation
    /// of the ephemeris.
    pub fn sight(&self, t: f64) -> (Unit<Vector3<f64>>, f64) {
        let (direction, distance) = Unit::new_and_get(self.line_of_sight(t));
        (direction, (MOON_RADIUS / distance).min(1.0).asin())
    }

    /// The Moon's direction at time t (s), unit.
    pub fn direction(&self, t: f64) -> Unit<Vector3<f64>> {
        self.sight(t).0
    }

    /// The Moon's angular radius at time t (s), rad.
    pub fn angular_radius(&self, t: f64) -> f64 {
        self.sight(t).1
    }

    /// The least distance from the spacecraft to the Moon, m: negative for an orbit that may
    /// reach the Moon's distance, where no bound below holds.
    fn least_distance(&self) -> f64 {
        self.moon.distance_range().0 - self.from.map_or(0.0, |o| o.apogee_radius())
    }

    /// The widest the Moon's disc gets, rad: its radius at [`Self::least_distance`]; a right
    /// angle (the whole half-sky) for an orbit that may reach the Moon's distance.
    pub fn max_angular_radius(&self) -> f64 {
        let least = self.least_distance();
        if least > MOON_RADIUS {
            (MOON_RADIUS / least).asin()
        } else {
            std::f64::consts::FRAC_PI_2
        }
    }

    /// A bound on the angle the Moon's direction turns in any interval of `duration` s, rad.
    /// From the Earth's centre, `max_rate · duration`. From an orbit r the line of sight is
    /// `d = m − r`, which turns at `|ḋ⊥|/|d| ≤ (|ṁ| + |ṙ|)/(|m| − |r|)`; over a long interval
    /// the bound through the geocentric direction is tighter: that direction's own turn plus,
    /// at each end, the parallax `asin(|r|/|m|)` between the two. An orbit that may reach the
    /// Moon's distance can see it anywhere: π.
    pub fn max_turn(&self, duration: f64) -> f64 {
        let geocentric = self.moon.max_rate() * duration;
        match &self.from {
            None => geocentric,
            Some(_) if self.least_distance() <= 0.0 => std::f64::consts::PI,
            Some(orbit) => {
                let rate = (self.moon.max_speed() + orbit.max_speed()) / self.least_distance();
                let parallax = (orbit.apogee_radius() / self.moon.distance_range().0)
                    .min(1.0)
                    .asin();
                (rate * duration).min(geocentric + 2.0 * parallax)
            }
        }
    }
}

#[cfg(test)]
mod tests;
