//! A keep-out slew's star-tracker exclusions planned as keep-out zones of the slewed axis, so
//! that the plan keeps each tracker out of its exclusions for the whole slew and the knowledge
//! bound may count it as working (`knowledge_bound::derived_bound`).
//!
//! The single-axis law (sec. 2.4) steers the body axis n and leaves the rotation about it free,
//! so a tracker's boresight b, at γ = ∠(n, b) from n, may be anywhere on the circle of radius γ
//! about n. On the sphere ∠(b, s) ≥ ∠(n, s) − ∠(n, b) (the triangle inequality), so an axis
//! kept more than α + γ from a bright direction s keeps the boresight more than α from s,
//! whatever the rotation about n: the tracker's exclusion cone of half-angle α about s is, for
//! n, a keep-out cone of half-angle α + γ about s. Where s moves:
//! - the Sun: the cone is centred on the Sun at the slew's middle and grown by the most its
//!   direction can turn in half the slew (`SunModel::max_rate`);
//! - a keep-out zone's direction: the cone turns with the zone;
//! - the Earth: the cone is centred on nadir at the slew's middle and grown by the most nadir
//!   can turn in half the slew (`EarthOrbit::max_turn_rate`) and by the Earth's angular radius
//!   at perigee, the widest its disc gets;
//! - the Moon: the cone is centred where it is seen at the slew's middle and grown by the most
//!   its direction can turn in half the slew (`MoonSight::max_turn`, its parallax included)
//!   and by its widest disc.
//!
//! Each cone's potential reaches a band beyond it (the β − α of sec. 2.4): the slew tries the
//! [`INFLUENCE_BANDS`] widest first, as a wider ring asks less of the control period and the
//! torque. A tracker is kept clear when every one of its exclusions gives a cone that can be
//! planned: a half-angle with its band under 180°, the start and target axes outside the band.
//! Otherwise it stays counted as blinded all the slew.

use crate::sensors::{Bright, StarTrackerSpec};
use lyra_controller::keepout::plan::ZoneSpec;
use lyra_controller::keepout::Region;
use lyra_controller::Attitude;
use lyra_plant::env::sun::EARTH_EQUATORIAL_RADIUS;
use nalgebra::{Unit, Vector3};

/// How far beyond a tracker cone its potential may reach (β − α), rad, widest first: 20°, 15°
/// and 10°.
pub const INFLUENCE_BANDS: [f64; 3] = [
    20.0 * std::f64::consts::PI / 180.0,
    15.0 * std::f64::consts::PI / 180.0,
    10.0 * std::f64::consts::PI / 180.0,
];

/// The cones that keep the trackers clear, and which trackers they keep clear.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackerZones {
    /// The zones to plan, named `st<i>_exclusion<j>` (from 1).
    pub zones: Vec<ZoneSpec>,
    /// The trackers (by index from 0) every exclusion of which has a zone.
    pub kept_clear: Vec<usize>,
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The zones of the trackers' exclusions, each reaching `band` (rad) beyond its cone, for a
/// slew of `duration` s of the body axis `body_axis` from `start` to the inertial `target`;
/// `taken` are the names already used.
pub fn tracker_zones(
    trackers: &[StarTrackerSpec],
    body_axis: &Unit<Vector3<f64>>,
    start: &Attitude,
    target: &Unit<Vector3<f64>>,
    duration: f64,
    band: f64,
    taken: &[String],
) -> TrackerZones {
    let start_axis = start.to_inertial(body_axis);
    let mut out = TrackerZones::default();
    for (i, t) in trackers.iter().enumerate() {
        if t.exclusions.is_empty() {
            continue;
        }
        let boresight = t.boresight.normalize();
        let gamma = angle(body_axis, &boresight);
        let mut cones = Vec::with_capacity(t.exclusions.len());
        for (j, e) in t.exclusions.iter().enumerate() {
            let (axis, grow, motion) = match e.direction {
                Bright::Inertial(s) => (s, 0.0, None),
                Bright::Sun(sun) => (
                    sun.direction(duration / 2.0).into_inner(),
                    sun.max_rate() * duration / 2.0,
                    None,
                ),
                Bright::Zone { direction, motion } => (direction, 0.0, motion),
                // Nadir at the slew's middle, grown by the most it turns in half the slew and
                // by the Earth's widest disc (from perigee).
                Bright::Earth(orbit) => (
                    e.direction.at(duration / 2.0),
                    orbit.max_turn_rate() * duration / 2.0
                        + (EARTH_EQUATORIAL_RADIUS / orbit.perigee_radius())
                            .min(1.0)
                            .asin(),
                    None,
                ),
                // The Moon where it is seen at the slew's middle, grown the same way.
                Bright::Moon(moon) => (
                    e.direction.at(duration / 2.0),
                    moon.max_turn(duration / 2.0) + moon.max_angular_radius(),
                    None,
                ),
            };
            let alpha = e.half_angle + gamma + grow;
            let beta = alpha + band;
            let name = format!("st{}_exclusion{}", i + 1, j + 1);
            if beta >= std::f64::consts::PI || taken.contains(&name) {
                break;
            }
            let Ok(region) = Region::cone(axis, alpha, beta) else {
                break;
            };
            // The axis starts and ends outside the cone's band, where the potential is flat
            // (a moving cone is tested where it is at each end).
            let at = |t: f64| match motion {
                Some(m) => m.at(t).inverse(),
                None => nalgebra::Rotation3::identity(),
            };
            let outside = |x: &Vector3<f64>, t: f64| {
                let axis0 = axis.normalize();
                angle(&(at(t) * x), &axis0) > beta
            };
            if !outside(&start_axis, 0.0) || !outside(target, duration) {
                break;
            }
            cones.push(ZoneSpec {
                name,
                region,
                height: None,
                motion,
            });
        }
        if cones.len() == t.exclusions.len() {
            out.zones.extend(cones);
            out.kept_clear.push(i);
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sensors::Exclusion;

    /// A 5 Hz tracker without latency along `boresight`, with the one exclusion of
    /// `half_angle` (rad) about `direction`.
    pub(crate) fn tracker(
        boresight: Vector3<f64>,
        direction: Bright,
        half_angle: f64,
    ) -> StarTrackerSpec {
        StarTrackerSpec {
            boresight,
            x_axis: None,
            noise_cross: 1e-5,
            noise_about: 1e-4,
            rate_hz: 5.0,
            latency: 0.0,
            exclusions: vec![Exclusion {
                direction,
                half_angle,
            }],
        }
    }

    /// The cone is the exclusion grown by the boresight's angle from the slewed axis: any body
    /// attitude whose axis is outside it keeps the boresight outside the exclusion, and some
    /// attitude with the axis just inside puts the boresight inside (the bound is tight).
    #[test]
    fn outside_the_cone_the_boresight_is_outside_the_exclusion_whatever_the_roll() {
        let deg = std::f64::consts::PI / 180.0;
        let n = Vector3::z_axis();
        let b = Vector3::new((30.0 * deg).sin(), 0.0, (30.0 * deg).cos());
        let sun = Vector3::new(1.0, 0.0, 0.0);
        let t = tracker(b, Bright::Inertial(sun), 20.0 * deg);
        let start = Attitude::from_rotation_vector(&(Vector3::x() * 0.1));
        let planned = tracker_zones(&[t], &n, &start, &n, 100.0, INFLUENCE_BANDS[2], &[]);
        assert_eq!(planned.kept_clear, vec![0]);
        let cone = &planned.zones[0];
        assert_eq!(cone.name, "st1_exclusion1");
        let half = 50.0 * deg;
        for k in 0..2000 {
            // Attitudes from a deterministic spread of rotation vectors.
            let r = Vector3::new(
                (k as f64 * 0.7).sin(),
                (k as f64 * 1.3).cos(),
                (k as f64 * 0.31).sin(),
            ) * (k as f64 * 0.0021);
            let q = Attitude::from_rotation_vector(&r);
            let axis = q.to_inertial(&n);
            let bore = q.to_inertial(&Unit::new_normalize(b));
            if angle(&axis, &sun) > half {
                assert!(angle(&bore, &sun) > 20.0 * deg - 1e-12, "{k}");
            }
        }
        // Tight: the axis turned 40.1° about y from z, 49.9° from the Sun (0.1° inside the
        // cone), carries the boresight to 19.9° from it, inside the exclusion.
        let q = Attitude::from_rotation_vector(&(Vector3::y() * (40.1 * deg)));
        let axis = q.to_inertial(&n);
        let bore = q.to_inertial(&Unit::new_normalize(b));
        assert!((angle(&axis, &sun) - 49.9 * deg).abs() < 1e-9);
        assert!((angle(&bore, &sun) - 19.9 * deg).abs() < 1e-9);
        assert!(matches!(cone.region, Region::Cone { .. }));
    }

    /// No cone where the start or target is inside one, or a cone would cover too much of the
    /// sky: the tracker stays counted as blinded.
    #[test]
    fn a_tracker_whose_cone_cannot_be_planned_is_not_kept_clear() {
        let deg = std::f64::consts::PI / 180.0;
        let n = Vector3::z_axis();
        let sun = Vector3::new(1.0, 0.0, 0.0);
        let start = Attitude::identity();
        // The target 30° from the Sun, inside the 20° + 30° cone.
        let target = Unit::new_normalize(Vector3::new((60.0 * deg).cos(), 0.0, (60.0 * deg).sin()));
        let b = Vector3::new((30.0 * deg).sin(), 0.0, (30.0 * deg).cos());
        let t = tracker(b, Bright::Inertial(sun), 20.0 * deg);
        assert!(tracker_zones(
            std::slice::from_ref(&t),
            &n,
            &start,
            &target,
            100.0,
            INFLUENCE_BANDS[2],
            &[]
        )
        .kept_clear
        .is_empty());
        // A boresight opposite the axis: α + γ ≥ 180°.
        let back = tracker(-Vector3::z(), Bright::Inertial(sun), 20.0 * deg);
        assert!(
            tracker_zones(&[back], &n, &start, &n, 100.0, INFLUENCE_BANDS[2], &[])
                .zones
                .is_empty()
        );
        // A name a user zone has taken.
        assert!(tracker_zones(
            &[t],
            &n,
            &start,
            &n,
            100.0,
            INFLUENCE_BANDS[2],
            &["st1_exclusion1".into()]
        )
        .zones
        .is_empty());
    }

    /// A Sun exclusion's cone is centred on the Sun at the slew's middle and grown by the
    /// most the Sun turns in half the slew: over ten days of the uniform Sun, 4.93°.
    #[test]
    fn a_sun_exclusion_is_centred_mid_slew_and_grown_by_its_turn() {
        let deg = std::f64::consts::PI / 180.0;
        let sun = lyra_plant::env::sun::SunModel::uniform(0.0);
        let n = Vector3::z_axis();
        let days = 10.0 * 86_400.0;
        let t = tracker(Vector3::z(), Bright::Sun(sun), 20.0 * deg);
        let planned = tracker_zones(
            &[t],
            &n,
            &Attitude::identity(),
            &n,
            days,
            INFLUENCE_BANDS[0],
            &[],
        );
        let Region::Cone { axis, alpha, beta } = planned.zones[0].region else {
            panic!("a cone")
        };
        let turn = sun.max_rate() * days / 2.0;
        assert!((turn / deg - 360.0 * 5.0 / 365.256_363).abs() < 1e-9);
        assert!((alpha - (20.0 * deg + turn)).abs() < 1e-12);
        assert!((beta - alpha - INFLUENCE_BANDS[0]).abs() < 1e-12);
        assert!((axis.into_inner() - sun.direction(days / 2.0).into_inner()).norm() < 1e-12);
        // Every Sun direction of the slew lies within `turn` of the centre.
        for k in 0..=100 {
            let s = sun.direction(days * k as f64 / 100.0);
            assert!(angle(&s, &axis) <= turn + 1e-12);
        }
    }

    /// An Earth exclusion's cone is centred on nadir at the slew's middle and grown by the
    /// most nadir turns in half the slew and by the Earth's disc: on the geostationary radius,
    /// n·T/2 with n = √(μ/r³), and asin(6378.137/42164). Every nadir of the slew lies
    /// within that turn of the centre, so an axis outside the cone keeps the boresight the
    /// exclusion's angle beyond the limb.
    #[test]
    fn an_earth_exclusion_is_centred_mid_slew_and_grown_by_its_turn_and_disc() {
        use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit, Orbit};
        let deg = std::f64::consts::PI / 180.0;
        let r: f64 = 4.2164e7;
        let orbit = EarthOrbit::Circular(CircularOrbit::earth(r, 1.0));
        let z = Vector3::z_axis();
        let slew = 300.0;
        let t = tracker(Vector3::z(), Bright::Earth(orbit), 20.0 * deg);
        // Start and target along the orbit's normal, far from every nadir.
        let normal = Unit::new_normalize(orbit.position(0.0).cross(&orbit.velocity(0.0)));
        let start =
            Attitude::from_rotation_vector(&(z.cross(&normal).normalize() * z.angle(&normal)));
        let planned = tracker_zones(&[t], &z, &start, &normal, slew, INFLUENCE_BANDS[0], &[]);
        assert_eq!(planned.kept_clear, vec![0]);
        let Region::Cone { axis, alpha, .. } = planned.zones[0].region else {
            panic!("a cone")
        };
        let turn = (lyra_plant::env::MU_EARTH / r.powi(3)).sqrt() * slew / 2.0;
        let disc = (6.378_137e6 / r).asin();
        assert!((alpha - (20.0 * deg + turn + disc)).abs() < 1e-12);
        let nadir = |t: f64| -orbit.position(t).normalize();
        assert!((axis.into_inner() - nadir(slew / 2.0)).norm() < 1e-12);
        for k in 0..=100 {
            assert!(angle(&nadir(slew * k as f64 / 100.0), &axis) <= turn + 1e-12);
        }
    }

    /// A Moon exclusion's cone is centred where the Moon is seen at the slew's middle and grown
    /// by the most its sight can turn in half the slew and by its widest disc. Seen from the
    /// geostationary radius the orbit's 3 km/s adds to the Moon's own 1 km/s: every sight of a
    /// 600 s slew lies within the turn of the centre, and every disc within the widest.
    #[test]
    fn a_moon_exclusion_is_centred_mid_slew_and_grown_by_its_turn_and_disc() {
        use lyra_plant::env::moon::{MoonEphemeris, MoonSight};
        use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
        let deg = std::f64::consts::PI / 180.0;
        let sight = MoonSight {
            moon: MoonEphemeris {
                epoch_jd: 2_461_000.5,
            },
            from: Some(EarthOrbit::Circular(CircularOrbit::earth(4.2164e7, 0.0))),
        };
        let slew = 600.0;
        let z = Vector3::z_axis();
        let t = tracker(Vector3::z(), Bright::Moon(sight), 20.0 * deg);
        // Start and target away from the Moon's band of declinations.
        let planned = tracker_zones(
            &[t],
            &z,
            &Attitude::identity(),
            &z,
            slew,
            INFLUENCE_BANDS[0],
            &[],
        );
        assert_eq!(planned.kept_clear, vec![0]);
        let Region::Cone { axis, alpha, .. } = planned.zones[0].region else {
            panic!("a cone")
        };
        let (turn, disc) = (sight.max_turn(slew / 2.0), sight.max_angular_radius());
        assert!((alpha - (20.0 * deg + turn + disc)).abs() < 1e-12);
        assert!((axis.into_inner() - sight.direction(slew / 2.0).into_inner()).norm() < 1e-12);
        let mut widest = 0.0_f64;
        for k in 0..=600 {
            let at = slew * k as f64 / 600.0;
            let apart = angle(&sight.direction(at), &axis);
            assert!(apart <= turn + 1e-12, "{apart} {turn}");
            assert!(sight.angular_radius(at) <= disc);
            widest = widest.max(apart);
        }
        // The parallax's turn is there, and the bound is within three times of it.
        assert!(widest > 0.1 * deg && turn < 3.0 * widest, "{widest} {turn}");
    }
}
