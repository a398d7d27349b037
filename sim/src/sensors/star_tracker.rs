//! A star tracker: the attitude, with its noise in the tracker's own frame (small angles
//! across the boresight, a larger one about it), describing the instant `latency` before the
//! sample arrives, and nothing while a bright body lies inside one of its exclusion cones (for
//! the Earth and the Moon, a cone the exclusion's angle beyond the limb).
//!
//! Noise: the tracker measures `C_tb D` (inertial → tracker) turned by a small rotation ν_t of
//! its frame, `ν_t ~ N(0, diag(σ_c², σ_c², σ_a²))`. Through the mounting `C_bt` (tracker →
//! body, whose columns are the tracker's axes in body axes) the body attitude it reports is
//! `Λ_m = Λ∘exp(ν_b)` with `ν_b = C_bt ν_t`, so its covariance in body axes is
//! `R = C_bt diag(σ_c², σ_c², σ_a²) C_btᵀ`, which the MEKF takes.

use super::{at_least, SensorError};
use lyra_controller::keepout::ZoneMotion;
use lyra_controller::Attitude;
use lyra_plant::env::moon::MoonSight;
use lyra_plant::env::orbit::{EarthOrbit, Orbit};
use lyra_plant::env::sun::{SunModel, EARTH_EQUATORIAL_RADIUS};
use nalgebra::{Matrix3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use rand_distr::StandardNormal;

/// A cone about a bright body's direction that blinds the tracker while its boresight is
/// inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exclusion {
    /// The bright body's direction.
    pub direction: Bright,
    /// The cone's half-angle, rad, from the body's edge: for the Earth and the Moon, the cone
    /// is this beyond the limb ([`Bright::sight`]); every other body is a point.
    pub half_angle: f64,
}

impl Exclusion {
    /// The cone at time `t` (s): its axis, the body's direction (unit), and its whole
    /// half-angle, rad: `half_angle` plus the body's angular radius then.
    pub fn cone(&self, t: f64) -> (Vector3<f64>, f64) {
        let (axis, radius) = self.direction.sight(t);
        (axis, self.half_angle + radius)
    }
}

/// Where a bright body is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bright {
    /// A fixed inertial direction (unit once validated).
    Inertial(Vector3<f64>),
    /// The Sun, moving as the scenario's `[sun]` model says.
    Sun(SunModel),
    /// A keep-out zone's direction: `direction` (unit once validated) at t = 0, turning with
    /// the zone's motion.
    Zone {
        /// The direction at t = 0.
        direction: Vector3<f64>,
        /// How it turns (None: fixed).
        motion: Option<ZoneMotion>,
    },
    /// The Earth, seen from the scenario's `[orbit]`: nadir, a disc of angular radius
    /// `asin(R⊕/|r|)` with R⊕ the equatorial radius (the larger, so the disc is never
    /// smaller than the Earth's).
    Earth(EarthOrbit),
    /// The Moon, by the lunar ephemeris on the scenario's date, seen from its `[orbit]` (or
    /// from the Earth's centre without one): a disc of the Moon's mean radius.
    Moon(MoonSight),
}

impl Bright {
    /// Its inertial direction at time `t` (s), unit.
    pub fn at(&self, t: f64) -> Vector3<f64> {
        self.sight(t).0
    }

    /// Its inertial direction (unit) and its angular radius seen from the spacecraft (rad) at
    /// time `t` (s), from one evaluation of where it is: the Earth's radius `asin(R⊕/|r|)`,
    /// the Moon's, and zero for the rest.
    pub fn sight(&self, t: f64) -> (Vector3<f64>, f64) {
        match self {
            Bright::Inertial(v) => (*v, 0.0),
            Bright::Sun(sun) => (sun.direction(t).into_inner(), 0.0),
            Bright::Zone { direction, motion } => match motion {
                Some(m) => (m.at(t) * direction, 0.0),
                None => (*direction, 0.0),
            },
            Bright::Earth(orbit) => {
                let r = orbit.position(t);
                let distance = r.norm();
                (
                    -r / distance,
                    (EARTH_EQUATORIAL_RADIUS / distance).min(1.0).asin(),
                )
            }
            Bright::Moon(moon) => {
                let (direction, radius) = moon.sight(t);
                (direction.into_inner(), radius)
            }
        }
    }
}

/// A star tracker as a datasheet and a mounting give it, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct StarTrackerSpec {
    /// The boresight (the tracker frame's z) in body axes.
    pub boresight: Vector3<f64>,
    /// The tracker frame's x in body axes, made orthogonal to the boresight; None: the body
    /// axis least aligned with the boresight.
    pub x_axis: Option<Vector3<f64>>,
    /// 1σ of each angle across the boresight, rad.
    pub noise_cross: f64,
    /// 1σ of the angle about the boresight, rad.
    pub noise_about: f64,
    /// Samples per second.
    pub rate_hz: f64,
    /// How long before its arrival the attitude of a sample was taken, s.
    pub latency: f64,
    /// The cones that blind it.
    pub exclusions: Vec<Exclusion>,
}

/// One tracker with its noise stream.
#[derive(Clone, Debug)]
pub struct StarTracker {
    spec: StarTrackerSpec,
    /// Tracker → body: the tracker's x, y, z (boresight) in body axes, as columns.
    body_from_tracker: Matrix3<f64>,
    rng: Xoshiro256PlusPlus,
}

fn unit(field: &'static str, v: &Vector3<f64>) -> Result<Vector3<f64>, SensorError> {
    let n = v.norm();
    if n.is_finite() && n > 1e-12 {
        Ok(v / n)
    } else {
        Err(SensorError {
            tracker: None,
            field,
            value: format!("{:?}", v.as_slice()),
            why: "must be a finite, non-zero direction",
        })
    }
}

impl StarTracker {
    /// A tracker of `spec` drawing its noise from `rng` (see [`super::stream`]).
    pub fn new(spec: StarTrackerSpec, rng: Xoshiro256PlusPlus) -> Result<Self, SensorError> {
        let z = unit("star_tracker.boresight", &spec.boresight)?;
        let x_hint = match spec.x_axis {
            Some(x) => unit("star_tracker.x_axis", &x)?,
            None => {
                let k = z.iamin();
                Vector3::ith(k, 1.0)
            }
        };
        let x = x_hint - z * z.dot(&x_hint);
        let x = unit("star_tracker.x_axis", &x).map_err(|mut e| {
            e.why = "must not lie along the boresight";
            e
        })?;
        let y = z.cross(&x);
        at_least(
            "star_tracker.noise_cross",
            spec.noise_cross,
            f64::MIN_POSITIVE,
        )?;
        at_least(
            "star_tracker.noise_about",
            spec.noise_about,
            f64::MIN_POSITIVE,
        )?;
        at_least("star_tracker.rate_hz", spec.rate_hz, f64::MIN_POSITIVE)?;
        at_least("star_tracker.latency", spec.latency, 0.0)?;
        let mut exclusions = Vec::with_capacity(spec.exclusions.len());
        for e in &spec.exclusions {
            let direction = match e.direction {
                Bright::Inertial(v) => {
                    Bright::Inertial(unit("star_tracker.exclusions.direction", &v)?)
                }
                moving @ (Bright::Sun(_) | Bright::Earth(_) | Bright::Moon(_)) => moving,
                Bright::Zone { direction, motion } => Bright::Zone {
                    direction: unit("star_tracker.exclusions.zone", &direction)?,
                    motion,
                },
            };
            let half_angle = at_least("star_tracker.exclusions.half_angle", e.half_angle, 0.0)?;
            if half_angle >= std::f64::consts::PI {
                return Err(SensorError {
                    tracker: None,
                    field: "star_tracker.exclusions.half_angle",
                    value: lyra_controller::figure::Figure(half_angle).to_string(),
                    why: "must be under 180°",
                });
            }
            exclusions.push(Exclusion {
                direction,
                half_angle,
            });
        }
        Ok(Self {
            spec: StarTrackerSpec { exclusions, ..spec },
            body_from_tracker: Matrix3::from_columns(&[x, y, z]),
            rng,
        })
    }

    /// Seconds between samples.
    pub fn period(&self) -> f64 {
        1.0 / self.spec.rate_hz
    }

    /// How long before its arrival a sample's attitude was taken, s.
    pub fn latency(&self) -> f64 {
        self.spec.latency
    }

    /// Its noise stream as it stands.
    pub fn stream(&self) -> &Xoshiro256PlusPlus {
        &self.rng
    }

    /// Carry on with the noise stream `rng` (a saved state's).
    pub fn restore(&mut self, rng: Xoshiro256PlusPlus) {
        self.rng = rng;
    }

    /// Tracker → body: the tracker's axes in body axes, as columns.
    pub fn body_from_tracker(&self) -> &Matrix3<f64> {
        &self.body_from_tracker
    }

    /// The covariance of a sample's error in body axes, rad² (`R`, module documentation).
    pub fn covariance(&self) -> Matrix3<f64> {
        let (c, a) = (self.spec.noise_cross.powi(2), self.spec.noise_about.powi(2));
        let d = Matrix3::from_diagonal(&Vector3::new(c, c, a));
        self.body_from_tracker * d * self.body_from_tracker.transpose()
    }

    /// True while the boresight, at the attitude `truth` at time `t` (s), lies inside an
    /// exclusion cone: where its [`Self::margin`] is negative.
    pub fn blinded(&self, truth: &Attitude, t: f64) -> bool {
        self.margin(truth, t).is_some_and(|m| m < 0.0)
    }

    /// How far the boresight is outside its nearest exclusion cone at the true attitude `truth`
    /// and time `t` (s), rad: the least over the cones of the angle to the bright body less
    /// the cone's half-angle, negative inside one. None without exclusions.
    pub fn margin(&self, truth: &Attitude, t: f64) -> Option<f64> {
        let boresight = truth.to_inertial(&self.body_from_tracker.column(2).into_owned());
        self.spec
            .exclusions
            .iter()
            .map(|e| {
                let (axis, half_angle) = e.cone(t);
                boresight.cross(&axis).norm().atan2(boresight.dot(&axis)) - half_angle
            })
            .reduce(f64::min)
    }

    /// The sample of the true attitude `truth` at the sample's epoch `t` (s), or None while
    /// blinded. The noise is drawn either way, so that a sample's noise does not depend on
    /// whether earlier ones were blinded.
    pub fn measure(&mut self, truth: &Attitude, t: f64) -> Option<Attitude> {
        let in_tracker = Vector3::new(
            self.spec.noise_cross * self.rng.sample::<f64, _>(StandardNormal),
            self.spec.noise_cross * self.rng.sample::<f64, _>(StandardNormal),
            self.spec.noise_about * self.rng.sample::<f64, _>(StandardNormal),
        );
        let in_body = self.body_from_tracker * in_tracker;
        (!self.blinded(truth, t)).then(|| truth.compose(&Attitude::from_rotation_vector(&in_body)))
    }
}
