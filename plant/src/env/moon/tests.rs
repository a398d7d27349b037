//! The lunar ephemeris against published events (USNO's Moon phases and NASA's eclipse
//! catalogue, UTC to the minute; TT is about a minute later, 0.01° of the Moon's motion), and
//! its bounds against the motion it gives.

use super::*;
use crate::env::orbit::{CircularOrbit, KeplerOrbit};
use crate::env::sun::SunModel;

/// Julian date of a UTC calendar minute of the Gregorian calendar (Meeus, ch. 7).
fn jd(year: i32, month: i32, day: i32, hour: i32, minute: i32) -> f64 {
    let (y, m) = if month <= 2 {
        (year - 1, month + 12)
    } else {
        (year, month)
    };
    let a = y / 100;
    let b = 2 - a + a / 4;
    (365.25 * (y as f64 + 4716.0)).floor()
        + (30.6001 * (m as f64 + 1.0)).floor()
        + day as f64
        + b as f64
        - 1524.5
        + (hour as f64 + minute as f64 / 60.0) / 24.0
}

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

/// The Moon's longitude less the Sun's, °, in (−180°, 180°].
fn elongation(epoch_jd: f64) -> f64 {
    let moon = MoonEphemeris { epoch_jd }.ecliptic(0.0).0;
    let sun = SunModel::Ephemeris { epoch_jd }.ecliptic(0.0).0;
    let d = deg(moon - sun).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

#[test]
fn julian_dates_are_meeus_examples() {
    // Meeus, Astronomical Algorithms, example 7.a (1957 October 4.81) and J2000.
    assert!((jd(1957, 10, 4, 19, 26) - 2_436_116.31).abs() < 0.001);
    assert_eq!(jd(2000, 1, 1, 12, 0), J2000_JD);
}

/// New and full Moons are the instants the two longitudes agree or oppose. The Moon gains
/// 0.5° an hour on the Sun, so 0.1° (the two models' few arcminutes) is 12 minutes.
#[test]
fn new_and_full_moons_fall_when_the_almanac_has_them() {
    let new_moons = [
        jd(2024, 4, 8, 18, 21),
        jd(2017, 8, 21, 18, 30),
        jd(2024, 1, 11, 11, 57),
    ];
    let full_moons = [
        jd(2022, 11, 8, 11, 2),
        jd(2000, 1, 21, 4, 40),
        jd(2024, 1, 25, 17, 54),
    ];
    for at in new_moons {
        let e = elongation(at);
        assert!(e.abs() < 0.1, "new Moon at JD {at}: elongation {e}°");
    }
    for at in full_moons {
        let e = elongation(at);
        assert!(
            180.0 - e.abs() < 0.1,
            "full Moon at JD {at}: elongation {e}°"
        );
    }
    // A day off, the elongation is some 12°: the test tells the instant.
    assert!(elongation(jd(2024, 4, 9, 18, 21)).abs() > 10.0);
}

/// At an eclipse's greatest phase the catalogue's γ is how far (in Earth radii) the shadow's
/// axis passes from the Earth's centre, or the Moon's centre from the Earth's shadow axis: the
/// Moon lies `γ R⊕` from the Earth–Sun line, at latitude `asin(γ R⊕/r)`, north for γ > 0.
/// The total solar eclipses of 2017 August 21 (18:25, γ = 0.4367) and 2024 April 8 (18:17,
/// 0.3431) and the total lunar eclipses of 2000 January 21 (04:43, −0.2957) and 2022
/// November 8 (10:59, 0.2570). Between them the latitude reaches the orbit's inclination,
/// 5.1° ± 0.2°.
#[test]
fn the_latitude_at_eclipses_is_the_catalogues_and_reaches_the_inclination_between() {
    for (at, gamma) in [
        (jd(2017, 8, 21, 18, 25), 0.4367),
        (jd(2024, 4, 8, 18, 17), 0.3431),
        (jd(2000, 1, 21, 4, 43), -0.2957),
        (jd(2022, 11, 8, 10, 59), 0.2570),
    ] {
        let (_, beta, r) = MoonEphemeris { epoch_jd: at }.ecliptic(0.0);
        let expected = (gamma * crate::env::sun::EARTH_EQUATORIAL_RADIUS / r).asin();
        assert!(
            (deg(beta) - deg(expected)).abs() < 0.05,
            "eclipse at JD {at}: latitude {}° against {}°",
            deg(beta),
            deg(expected)
        );
    }
    let year = MoonEphemeris {
        epoch_jd: jd(2024, 1, 1, 0, 0),
    };
    let highest = (0..365 * 24)
        .map(|h| deg(year.ecliptic(h as f64 * 3600.0).1).abs())
        .fold(0.0, f64::max);
    assert!((4.9..5.4).contains(&highest), "{highest}°");
}

/// The closest perigee of 2016, on November 14 at 11:23 UTC, was 356 509 km (the series
/// carries some hundreds of km).
#[test]
fn the_2016_perigee_is_where_it_was() {
    let r = MoonEphemeris {
        epoch_jd: jd(2016, 11, 14, 11, 23),
    }
    .ecliptic(0.0)
    .2;
    assert!((r / 1e3 - 356_509.0).abs() < 1_000.0, "{} km", r / 1e3);
}

/// The position is the ecliptic coordinates turned by the obliquity: at the same distance, in
/// the ecliptic plane's coordinates, and on the equator's side the obliquity puts it.
#[test]
fn the_equatorial_position_is_the_ecliptic_one_turned() {
    let moon = MoonEphemeris { epoch_jd: J2000_JD };
    for k in 0..50 {
        let t = k as f64 * 5.3e5;
        let (lambda, beta, r) = moon.ecliptic(t);
        let p = moon.position(t);
        assert!((p.norm() / r - 1.0).abs() < 1e-14);
        let eps = mean_obliquity(t / 86_400.0);
        // The ecliptic's north pole in equatorial axes.
        let pole = Vector3::new(0.0, -eps.sin(), eps.cos());
        assert!((p.dot(&pole) / r - beta.sin()).abs() < 1e-14);
        let x = Vector3::x();
        assert!((p.dot(&x) / r - beta.cos() * lambda.cos()).abs() < 1e-14);
    }
}

/// Over two centuries, sampled every two hours, the direction's rate, the speed and the
/// distance stay within their bounds, which are within half again of the largest seen.
#[test]
fn the_rate_speed_and_distance_bounds_hold_and_are_tight() {
    let moon = MoonEphemeris {
        epoch_jd: jd(1900, 1, 1, 0, 0),
    };
    let (least, greatest) = moon.distance_range();
    let (mut rate, mut speed) = (0.0_f64, 0.0_f64);
    let (mut near, mut far) = (f64::INFINITY, 0.0_f64);
    let dt = 30.0;
    for k in 0..(200 * 365 * 12) {
        let t = k as f64 * 7200.0;
        let (a, b) = (moon.position(t), moon.position(t + dt));
        let turned = a.normalize().cross(&b.normalize()).norm().asin();
        rate = rate.max(turned / dt);
        speed = speed.max((b - a).norm() / dt);
        near = near.min(a.norm());
        far = far.max(a.norm());
    }
    assert!(
        rate <= moon.max_rate() && moon.max_rate() < 1.5 * rate,
        "{rate} {}",
        moon.max_rate()
    );
    assert!(
        speed <= moon.max_speed() && moon.max_speed() < 1.5 * speed,
        "{speed} {}",
        moon.max_speed()
    );
    assert!(least <= near && far <= greatest, "{near} {far}");
    assert!(near - least < 2e6 && greatest - far < 1e7, "{near} {far}");
}

fn orbits() -> [EarthOrbit; 3] {
    [
        EarthOrbit::Circular(CircularOrbit::earth(7.078e6, 0.9)),
        EarthOrbit::Circular(CircularOrbit::earth(4.2164e7, 0.0)),
        EarthOrbit::Kepler(KeplerOrbit::new(2.6e7, 0.7, 1.1, 0.3, 0.2, 0.4, 6.371e6).unwrap()),
    ]
}

/// Seen from an orbit the Moon is within the parallax `asin(|r|/|m|)` of its geocentric
/// direction, and the parallax is what tells the two apart (from GEO it exceeds 5° at times).
#[test]
fn from_an_orbit_the_moon_is_displaced_by_its_parallax() {
    let moon = MoonEphemeris {
        epoch_jd: jd(2025, 3, 1, 0, 0),
    };
    let geocentric = MoonSight { moon, from: None };
    for orbit in orbits() {
        let seen = MoonSight {
            moon,
            from: Some(orbit),
        };
        let mut widest = 0.0_f64;
        for k in 0..20_000 {
            let t = k as f64 * 97.0;
            let (u, g) = (seen.direction(t), geocentric.direction(t));
            let apart = u.cross(&g).norm().asin();
            let parallax = (orbit.position(t).norm() / moon.position(t).norm()).asin();
            assert!(apart <= parallax * (1.0 + 1e-12), "{apart} {parallax}");
            widest = widest.max(apart);
            let disc = seen.angular_radius(t);
            let farthest = moon.distance_range().1 + orbit.apogee_radius();
            assert!(disc <= seen.max_angular_radius() && disc >= (MOON_RADIUS / farthest).asin());
        }
        assert!(
            widest > 0.5 * (orbit.perigee_radius() / 4.07e8).asin(),
            "{widest}"
        );
    }
}

/// The turn bound holds for intervals from a second to a day, from the Earth's centre and
/// from each orbit.
#[test]
fn the_turn_bound_holds_from_anywhere() {
    let moon = MoonEphemeris {
        epoch_jd: jd(2030, 6, 1, 0, 0),
    };
    let mut sights = vec![MoonSight { moon, from: None }];
    sights.extend(orbits().map(|o| MoonSight {
        moon,
        from: Some(o),
    }));
    for sight in sights {
        for duration in [1.0, 60.0, 600.0, 6_000.0, 86_400.0] {
            let mut most = 0.0_f64;
            for k in 0..2_000 {
                let t = k as f64 * 1_303.0;
                let (a, b) = (sight.direction(t), sight.direction(t + duration));
                most = most.max(a.cross(&b).norm().atan2(a.dot(&b)));
            }
            let bound = sight.max_turn(duration);
            assert!(most <= bound, "{duration} s: {most} > {bound}");
        }
    }
}

/// An orbit that may reach the Moon's distance bounds nothing: the turn is π and the disc a
/// right angle, so a planner given them keeps no cone.
#[test]
fn an_orbit_out_to_the_moon_bounds_nothing() {
    let sight = MoonSight {
        moon: MoonEphemeris { epoch_jd: J2000_JD },
        from: Some(EarthOrbit::Kepler(
            KeplerOrbit::from_radii(7.0e6, 4.0e8, 0.3, 6.371e6).unwrap(),
        )),
    };
    assert_eq!(sight.max_turn(1.0), std::f64::consts::PI);
    assert_eq!(sight.max_angular_radius(), std::f64::consts::FRAC_PI_2);
    assert!(sight.direction(0.0).norm().is_finite());
}
