//! The plant FMU's sensors: one gyro and up to three star trackers (`trackers`) on the plant's
//! clock, the suite the simulation flies (`lyra_sim::sensors::Suite`), so a seed gives the
//! same measurements as `lyra run` on the same scenario.
//!
//! Within a communication step the plant is advanced from sensor event to sensor event. The
//! outputs hold the last gyro sample (`gyro`, its time `gyro_t`) and each tracker's last
//! sample to arrive (the first tracker's `st_valid`, `st_q`, the time it describes
//! `st_epoch`, its arrival `st_arrival`, its noise covariance `st_R` in body axes, row-major;
//! the others' the same as `st2_…` and `st3_…`): the inputs a flight computer's estimator takes, as the controller FMU's are. A
//! sample is new when its time is; so that none is lost, a step may hold at most one sample of
//! each sensor (a step no longer than any sensor's period). Sensor times are the master's: the
//! suite's clock starts at the start time.

use super::super::ModelState;
use crate::error::ModelError;
use crate::models::samples::{self, tracker_variable, SampleSlots, TRACKERS};
use crate::variables::{index, Causality as C, Enumeration, TableBuilder};
use lyra_controller::estimator::TrackerSample;
use lyra_controller::{Attitude, BodyState};
use lyra_plant::env::moon::{MoonEphemeris, MoonSight};
use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
use lyra_plant::env::sun::{SunModel, EARTH_EQUATORIAL_RADIUS, EPHEMERIS_SPAN_JD, J2000_JD};
use lyra_plant::PlantError;
use lyra_sim::clock::same_time;
use lyra_sim::sensors::{
    Bright, Exclusion, GyroSpec, Measurement, StarTrackerSpec, Suite, SuiteState,
};
use nalgebra::Vector3;
use std::sync::OnceLock;

const DEG: f64 = std::f64::consts::PI / 180.0;
const ARCSEC: f64 = DEG / 3600.0;

/// The defaults, shared with the controller FMU's estimator: a 5″ tracker (40″ about its
/// boresight) at 5 Hz, 0.05 s late; a 0.005°/√h, 0.02°/h/√h gyro at 10 Hz. In SI units, by the
/// conversions of the scenario's `[gyro]` and `[[star_tracker]]` keys.
pub mod defaults {
    use super::{ARCSEC, DEG};
    /// Angle random walk, rad/√s (0.005 °/√h).
    pub const GYRO_ARW: f64 = 0.005 * DEG / 60.0;
    /// Rate random walk, rad/s/√s (0.02 °/h/√h).
    pub const GYRO_RRW: f64 = 0.02 * DEG / 3600.0 / 60.0;
    /// Samples per second.
    pub const GYRO_RATE: f64 = 10.0;
    /// The initial bias, rad/s (1, −0.5, 0.3 °/h).
    pub const GYRO_BIAS: [f64; 3] = [
        1.0 * (DEG / 3600.0),
        -0.5 * (DEG / 3600.0),
        0.3 * (DEG / 3600.0),
    ];
    /// Scale-factor errors (100, −50, 20 ppm).
    pub const GYRO_SCALE: [f64; 3] = [100.0 * 1e-6, -50.0 * 1e-6, 20.0 * 1e-6];
    /// 1σ across the boresight, rad (5″).
    pub const ST_CROSS: f64 = 5.0 * ARCSEC;
    /// 1σ about the boresight, rad (40″).
    pub const ST_ABOUT: f64 = 40.0 * ARCSEC;
    /// Samples per second.
    pub const ST_RATE: f64 = 5.0;
    /// Latency, s.
    pub const ST_LATENCY: f64 = 0.05;
}

/// The `sensors` parameter's choices.
const SENSORS_KIND: Enumeration = Enumeration {
    type_name: "Sensors",
    items: &[
        ("off", "no sensor outputs are formed"),
        ("on", "the gyro and the star tracker sample the plant"),
    ],
};

/// Each tracker's default boresight: three orthogonal heads, the first along body z.
const BORESIGHTS: [[f64; 3]; TRACKERS] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];

/// The sensors' variables, appended to the plant's table.
pub(super) fn variables(b: TableBuilder) -> TableBuilder {
    use defaults::*;
    let mut b = b
        .enumeration(
            "sensors",
            0,
            SENSORS_KIND,
            "0 = off, 1 = the gyro and star trackers sample the plant (co-simulation)",
        )
        .integer(
            "seed",
            7,
            "every noise stream of the sensors derives from it (lyra run's `seed`)",
        )
        .integer(
            "trackers",
            1,
            "how many star trackers sample the plant, 0 to 3 (st_, st2_, st3_)",
        )
        .scalar(
            "epoch_jd",
            J2000_JD,
            C::Parameter,
            None,
            "the Julian date (TT, days) at the start time, 1900 to 2100: where the Sun and the Moon are for the trackers' exclusions of them (lyra run's [sun] epoch_jd)",
        )
        .scalar(
            "orbit_radius",
            0.0,
            C::Parameter,
            Some("m"),
            "the circular orbit the trackers see the Earth and the Moon from (lyra run's [orbit] radius); 0: none, the Moon seen from the Earth's centre",
        )
        .scalar(
            "orbit_inclination",
            0.0,
            C::Parameter,
            Some("rad"),
            "that orbit's inclination (node and phase zero at the start time)",
        )
        .scalar(
            "gyro_rate",
            GYRO_RATE,
            C::Parameter,
            Some("1/s"),
            "gyro samples per second",
        )
        .scalar(
            "gyro_arw",
            GYRO_ARW,
            C::Parameter,
            None,
            "gyro angle random walk, rad/s^0.5",
        )
        .scalar(
            "gyro_rrw",
            GYRO_RRW,
            C::Parameter,
            None,
            "gyro rate random walk, rad/s^1.5",
        )
        .vector(
            "gyro_bias",
            &GYRO_BIAS,
            C::Parameter,
            Some("rad/s"),
            "gyro bias at the start, body axes",
        )
        .vector(
            "gyro_scale_factor",
            &GYRO_SCALE,
            C::Parameter,
            None,
            "gyro scale-factor error per body axis",
        );
    for (k, boresight) in BORESIGHTS.iter().enumerate() {
        let (i, name) = (k + 1, |what: &str| tracker_variable(k, what));
        b = b
            .vector(&name("boresight"), boresight, C::Parameter, None, &format!("star tracker {i}'s boresight (its frame's z), body axes"))
            .vector(&name("x_axis"), &[0.0; 3], C::Parameter, None, &format!("star tracker {i}'s frame's x, body axes (made orthogonal; zero: the body axis least aligned with the boresight)"))
            .scalar(&name("noise_cross"), ST_CROSS, C::Parameter, Some("rad"), &format!("star tracker {i}'s 1 sigma of each angle across the boresight"))
            .scalar(&name("noise_about"), ST_ABOUT, C::Parameter, Some("rad"), &format!("star tracker {i}'s 1 sigma of the angle about the boresight"))
            .scalar(&name("rate"), ST_RATE, C::Parameter, Some("1/s"), &format!("star tracker {i}'s samples per second"))
            .scalar(&name("latency"), ST_LATENCY, C::Parameter, Some("s"), &format!("how long before its arrival a sample of star tracker {i} was taken"))
            .vector(&name("exclusion"), &[1.0, 0.0, 0.0], C::Parameter, None, &format!("a bright body's inertial direction that blinds star tracker {i}"))
            .scalar(&name("exclusion_half_angle"), 0.0, C::Parameter, Some("rad"), &format!("the half-angle of star tracker {i}'s exclusion cone about that direction (0: none)"))
            .scalar(&name("sun_exclusion"), 0.0, C::Parameter, Some("rad"), &format!("star tracker {i}'s exclusion half-angle about the Sun, on epoch_jd (0: none)"))
            .scalar(&name("earth_exclusion"), 0.0, C::Parameter, Some("rad"), &format!("star tracker {i}'s exclusion angle beyond the Earth's limb, seen from the orbit (0: none)"))
            .scalar(&name("moon_exclusion"), 0.0, C::Parameter, Some("rad"), &format!("star tracker {i}'s exclusion angle beyond the Moon's limb, on epoch_jd, seen from the orbit if any (0: none)"));
    }
    samples::variables(b, C::Output)
}

/// Where one tracker's parameters sit.
struct TrackerSlots {
    boresight: usize,
    x_axis: usize,
    noise_cross: usize,
    noise_about: usize,
    rate: usize,
    latency: usize,
    exclusion: usize,
    exclusion_half_angle: usize,
    sun_exclusion: usize,
    earth_exclusion: usize,
    moon_exclusion: usize,
}

struct Slots {
    sensors: usize,
    seed: usize,
    trackers: usize,
    epoch_jd: usize,
    orbit_radius: usize,
    orbit_inclination: usize,
    gyro_rate: usize,
    gyro_arw: usize,
    gyro_rrw: usize,
    gyro_bias: usize,
    gyro_scale_factor: usize,
    tracker: [TrackerSlots; TRACKERS],
    samples: SampleSlots,
}

fn slots() -> &'static Slots {
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    SLOTS.get_or_init(|| {
        let t = super::table();
        Slots {
            sensors: index(t, "sensors"),
            seed: index(t, "seed"),
            trackers: index(t, "trackers"),
            epoch_jd: index(t, "epoch_jd"),
            orbit_radius: index(t, "orbit_radius"),
            orbit_inclination: index(t, "orbit_inclination"),
            gyro_rate: index(t, "gyro_rate"),
            gyro_arw: index(t, "gyro_arw"),
            gyro_rrw: index(t, "gyro_rrw"),
            gyro_bias: index(t, "gyro_bias[1]"),
            gyro_scale_factor: index(t, "gyro_scale_factor[1]"),
            tracker: std::array::from_fn(|k| {
                let at = |what: &str| index(t, &tracker_variable(k, what));
                TrackerSlots {
                    boresight: at("boresight[1]"),
                    x_axis: at("x_axis[1]"),
                    noise_cross: at("noise_cross"),
                    noise_about: at("noise_about"),
                    rate: at("rate"),
                    latency: at("latency"),
                    exclusion: at("exclusion[1]"),
                    exclusion_half_angle: at("exclusion_half_angle"),
                    sun_exclusion: at("sun_exclusion"),
                    earth_exclusion: at("earth_exclusion"),
                    moon_exclusion: at("moon_exclusion"),
                }
            }),
            samples: SampleSlots::of(t),
        }
    })
}

/// Tracker `k`'s exclusions: the cone about its direction, and those about the Sun, the
/// Earth and the Moon, from the plant's date and orbit, each where its angle is not zero. Each
/// angle is checked here, by its own name, as the suite checks the scenario's.
fn exclusions(v: &[f64], k: usize, p: &TrackerSlots) -> Result<Vec<Exclusion>, ModelError> {
    let s = slots();
    let angle = |at: usize, what: &str| {
        let a = v[at];
        if a.is_finite() && (0.0..std::f64::consts::PI).contains(&a) {
            Ok(a)
        } else {
            Err(ModelError::out_of_domain(
                tracker_variable(k, what),
                a,
                "must be at least 0 (none) and under pi",
            ))
        }
    };
    let (direction, sun, earth, moon) = (
        angle(p.exclusion_half_angle, "exclusion_half_angle")?,
        angle(p.sun_exclusion, "sun_exclusion")?,
        angle(p.earth_exclusion, "earth_exclusion")?,
        angle(p.moon_exclusion, "moon_exclusion")?,
    );
    let epoch_jd = || {
        let jd = v[s.epoch_jd];
        if EPHEMERIS_SPAN_JD.contains(&jd) {
            Ok(jd)
        } else {
            Err(ModelError::out_of_domain(
                "epoch_jd",
                jd,
                "must be a Julian date from 1900 to 2100 (2415020 to 2488070), where the ephemerides hold, for an exclusion of the Sun or the Moon",
            ))
        }
    };
    let radius = v[s.orbit_radius];
    if !(radius == 0.0 || radius.is_finite() && radius > EARTH_EQUATORIAL_RADIUS) {
        return Err(ModelError::out_of_domain(
            "orbit_radius",
            radius,
            "must be 0 (no orbit) or above the Earth's equatorial radius, 6378137 m",
        ));
    }
    let inclination = v[s.orbit_inclination];
    if !inclination.is_finite() {
        return Err(ModelError::out_of_domain(
            "orbit_inclination",
            inclination,
            "must be finite",
        ));
    }
    let orbit =
        (radius > 0.0).then(|| EarthOrbit::Circular(CircularOrbit::earth(radius, inclination)));
    let mut out = Vec::new();
    let mut cone = |direction: Bright, half_angle: f64| {
        out.push(Exclusion {
            direction,
            half_angle,
        })
    };
    if direction > 0.0 {
        cone(Bright::Inertial(v3(v, p.exclusion)), direction);
    }
    if sun > 0.0 {
        let epoch_jd = epoch_jd()?;
        cone(Bright::Sun(SunModel::Ephemeris { epoch_jd }), sun);
    }
    if earth > 0.0 {
        let Some(orbit) = orbit else {
            return Err(ModelError::out_of_domain(
                tracker_variable(k, "earth_exclusion"),
                earth,
                "the Earth needs the orbit it is seen from: set orbit_radius",
            ));
        };
        cone(Bright::Earth(orbit), earth);
    }
    if moon > 0.0 {
        let moon_at = MoonEphemeris {
            epoch_jd: epoch_jd()?,
        };
        cone(
            Bright::Moon(MoonSight {
                moon: moon_at,
                from: orbit,
            }),
            moon,
        );
    }
    Ok(out)
}

fn v3(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

/// A tracker sample in flight, as an FMU state keeps it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedSample {
    /// Which tracker, from 0.
    pub tracker: usize,
    /// The time it describes, s (the suite's clock).
    pub epoch: f64,
    /// The attitude it reports, scalar first; None: blinded.
    pub q: Option<[f64; 4]>,
}

/// What the sensors keep beyond the variables, for FMU states.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorsState {
    /// The master's start time, the suite's t = 0.
    pub start: f64,
    /// The suite's draws and clock.
    pub suite: SuiteState,
    /// The tracker samples taken, not yet arrived.
    pub in_flight: Vec<SavedSample>,
}

/// The sensors of an initialised plant.
pub(super) struct PlantSensors {
    suite: Suite,
    /// The master's start time: the suite's t = 0.
    start: f64,
    /// The trackers' samples taken and not yet arrived, in epoch order.
    in_flight: Vec<TrackerSample>,
}

/// The FMU parameter a sensor specification's field comes from (of tracker `tracker`, from 0).
fn parameter_of(field: &'static str, tracker: Option<usize>) -> String {
    let name = match field {
        "gyro.rate_hz" => "gyro_rate",
        "gyro.arw" => "gyro_arw",
        "gyro.rrw" => "gyro_rrw",
        "gyro.bias" => "gyro_bias",
        "gyro.scale_factor" => "gyro_scale_factor",
        "star_tracker.boresight" => "boresight",
        "star_tracker.x_axis" => "x_axis",
        "star_tracker.noise_cross" => "noise_cross",
        "star_tracker.noise_about" => "noise_about",
        "star_tracker.rate_hz" => "rate",
        "star_tracker.latency" => "latency",
        "star_tracker.exclusions.direction" => "exclusion",
        "star_tracker.exclusions.half_angle" => "exclusion_half_angle",
        other => other,
    };
    match tracker {
        Some(k) => tracker_variable(k, name),
        None => name.to_string(),
    }
}

/// True when the `sensors` parameter is on.
pub(super) fn enabled(v: &[f64]) -> bool {
    v[slots().sensors] == 1.0
}

impl PlantSensors {
    /// The sensors the parameters in `v` describe, starting at `start` on the true state
    /// `truth`; writes the first gyro reading into the outputs.
    pub fn new(v: &mut [f64], start: f64, truth: &BodyState) -> Result<Self, ModelError> {
        let s = slots();
        let seed = v[s.seed];
        if !(seed >= 0.0 && seed.fract() == 0.0) {
            return Err(ModelError::out_of_domain(
                "seed",
                seed,
                "must be a whole number, zero or more",
            ));
        }
        let gyro = GyroSpec {
            rate_hz: v[s.gyro_rate],
            arw: v[s.gyro_arw],
            rrw: v[s.gyro_rrw],
            bias: v3(v, s.gyro_bias),
            scale_factor: v3(v, s.gyro_scale_factor),
        };
        let count = v[s.trackers];
        if !(0.0..=TRACKERS as f64).contains(&count) || count.fract() != 0.0 {
            return Err(ModelError::out_of_domain(
                "trackers",
                count,
                "must be a whole number from 0 to 3",
            ));
        }
        let mut trackers = Vec::with_capacity(count as usize);
        for (k, p) in s.tracker[..count as usize].iter().enumerate() {
            let x_axis = v3(v, p.x_axis);
            trackers.push(StarTrackerSpec {
                boresight: v3(v, p.boresight),
                x_axis: (x_axis != Vector3::zeros()).then_some(x_axis),
                noise_cross: v[p.noise_cross],
                noise_about: v[p.noise_about],
                rate_hz: v[p.rate],
                latency: v[p.latency],
                exclusions: exclusions(v, k, p)?,
            });
        }
        let mut suite = Suite::new(seed as u64, gyro, &trackers, &truth.attitude).map_err(|e| {
            ModelError::out_of_domain(parameter_of(e.field, e.tracker), e.value, e.why)
        })?;
        let reading = suite.first_reading(&truth.w);
        s.samples.set_gyro(v, start, &reading);
        s.samples.clear_trackers(v, start);
        for i in 0..suite.trackers() {
            if let Some(t) = suite.tracker(i) {
                s.samples.set_covariance(v, i, &t.covariance());
            }
        }
        Ok(Self {
            suite,
            start,
            in_flight: Vec::new(),
        })
    }

    /// Refuse a step of `h` seconds that could hold two samples of one sensor.
    pub fn check_step(&self, h: f64) -> Result<(), ModelError> {
        let fits = |period: f64| h <= period * (1.0 + 1e-9);
        if !fits(self.suite.gyro().period()) {
            return Err(ModelError::out_of_domain(
                "gyro_rate",
                1.0 / self.suite.gyro().period(),
                "gives two gyro samples in one communication step: a step must be at most one gyro period, so that no sample is lost",
            ));
        }
        for i in 0..self.suite.trackers() {
            let Some(t) = self.suite.tracker(i) else {
                continue;
            };
            if !fits(t.period()) {
                return Err(ModelError::out_of_domain(
                    tracker_variable(i, "rate"),
                    1.0 / t.period(),
                    "gives two tracker samples in one communication step: a step must be at most one tracker period, so that no sample is lost",
                ));
            }
        }
        Ok(())
    }

    /// One communication step from `t` (the master's time) of `h` seconds: the plant `plant`
    /// advanced from sensor event to sensor event by `advance`, its truth read by `truth`,
    /// and the outputs in `values` set to the last samples.
    pub fn step<P>(
        &mut self,
        plant: &mut P,
        t: f64,
        h: f64,
        advance: &mut dyn FnMut(&mut P, f64) -> Result<(), PlantError>,
        truth: &dyn Fn(&P) -> BodyState,
        values: &dyn Fn(&mut P) -> &mut [f64],
    ) -> Result<(), ModelError> {
        let mut gyro = None;
        let in_flight = &mut self.in_flight;
        self.suite.hold(
            plant,
            t - self.start,
            h,
            advance,
            truth,
            &mut |m, _| match m {
                Measurement::Tracker(sample) => in_flight.push(sample),
                Measurement::Gyro { t, reading } => gyro = Some((t, reading)),
            },
        )?;
        let end = t + h - self.start;
        let v = values(plant);
        let s = slots();
        if let Some((at, reading)) = gyro {
            s.samples.set_gyro(v, at + self.start, &reading);
        }
        // Each tracker's samples arrive in epoch order (one latency each), so the last of its
        // arrived ones is the one its outputs hold.
        let start = self.start;
        self.in_flight.retain(|sample| {
            let arrived = sample.arrival <= end || same_time(sample.arrival, end);
            if arrived {
                s.samples.set_tracker(
                    v,
                    sample.tracker,
                    sample.attitude.map(|a| a.scalar_first()),
                    sample.epoch + start,
                    sample.arrival + start,
                );
            }
            !arrived
        });
        Ok(())
    }

    /// What an FMU state keeps of the sensors.
    pub fn state(&self) -> SensorsState {
        SensorsState {
            start: self.start,
            suite: self.suite.state(),
            in_flight: self
                .in_flight
                .iter()
                .map(|s| SavedSample {
                    tracker: s.tracker,
                    epoch: s.epoch,
                    q: s.attitude.map(|a| a.scalar_first()),
                })
                .collect(),
        }
    }

    /// Carry on from `state`.
    pub fn restore(&mut self, state: &SensorsState) -> Result<(), ModelError> {
        self.suite.restore(&state.suite)?;
        self.start = state.start;
        let mut in_flight = Vec::with_capacity(state.in_flight.len());
        for s in &state.in_flight {
            let tracker = self
                .suite
                .tracker(s.tracker)
                .ok_or(ModelError::State("a saved tracker sample is of no tracker"))?;
            let attitude = match s.q {
                None => None,
                Some(q) => Some(Attitude::from_saved(q).ok_or(ModelError::State(
                    "a saved tracker sample's attitude is not a unit quaternion",
                ))?),
            };
            in_flight.push(TrackerSample {
                tracker: s.tracker,
                epoch: s.epoch,
                arrival: s.epoch + tracker.latency(),
                attitude,
                covariance: tracker.covariance(),
            });
        }
        self.in_flight = in_flight;
        Ok(())
    }
}

/// The saved state of a plant, with its sensors' when they are on.
pub(super) fn with_sensors(plant: ModelState, sensors: Option<SensorsState>) -> ModelState {
    match sensors {
        None => plant,
        Some(sensors) => ModelState::Sensed {
            plant: Box::new(plant),
            sensors: Box::new(sensors),
        },
    }
}
