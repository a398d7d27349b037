//! The plant FMU's sensors: one gyro and one star tracker on the plant's clock, the suite the
//! simulation flies (`lyra_sim::sensors::Suite`), so a seed gives the same measurements as
//! `lyra run` on the same scenario.
//!
//! Within a communication step the plant is advanced from sensor event to sensor event. The
//! outputs hold the last gyro sample (`gyro`, its time `gyro_t`) and the last tracker sample to
//! arrive (`st_valid`, `st_q`, the time it describes `st_epoch`, its arrival `st_arrival`, its
//! noise covariance `st_R` in body axes, row-major): the inputs a flight computer's estimator
//! takes, as the controller FMU's are. A sample is new when its time is; so that none is lost,
//! a step may hold at most one sample of each sensor (a step no longer than either period).
//! Sensor times are the master's: the suite's clock starts at the start time.

use super::super::ModelState;
use crate::error::ModelError;
use crate::models::samples::{self, SampleSlots};
use crate::variables::{index, Causality as C, Enumeration, TableBuilder};
use lyra_controller::estimator::TrackerSample;
use lyra_controller::{Attitude, BodyState};
use lyra_plant::PlantError;
use lyra_sim::clock::same_time;
use lyra_sim::sensors::{
    Bright, Exclusion, GyroSpec, Measurement, StarTrackerSpec, Suite, SuiteState,
};
use nalgebra::{Matrix3, Vector3};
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

/// The sensors' variables, appended to the plant's table.
pub(super) fn variables(b: TableBuilder) -> TableBuilder {
    use defaults::*;
    let b = b.enumeration("sensors", 0, SENSORS_KIND, "0 = off, 1 = the gyro and star tracker sample the plant (co-simulation)")
        .integer("seed", 7, "every noise stream of the sensors derives from it (lyra run's `seed`)")
        .scalar("gyro_rate", GYRO_RATE, C::Parameter, Some("1/s"), "gyro samples per second")
        .scalar("gyro_arw", GYRO_ARW, C::Parameter, None, "gyro angle random walk, rad/s^0.5")
        .scalar("gyro_rrw", GYRO_RRW, C::Parameter, None, "gyro rate random walk, rad/s^1.5")
        .vector("gyro_bias", &GYRO_BIAS, C::Parameter, Some("rad/s"), "gyro bias at the start, body axes")
        .vector("gyro_scale_factor", &GYRO_SCALE, C::Parameter, None, "gyro scale-factor error per body axis")
        .vector("st_boresight", &[0.0, 0.0, 1.0], C::Parameter, None, "star tracker boresight (its frame's z), body axes")
        .vector("st_x_axis", &[0.0; 3], C::Parameter, None, "star tracker frame's x, body axes (made orthogonal; zero: the body axis least aligned with the boresight)")
        .scalar("st_noise_cross", ST_CROSS, C::Parameter, Some("rad"), "star tracker 1 sigma of each angle across the boresight")
        .scalar("st_noise_about", ST_ABOUT, C::Parameter, Some("rad"), "star tracker 1 sigma of the angle about the boresight")
        .scalar("st_rate", ST_RATE, C::Parameter, Some("1/s"), "star tracker samples per second")
        .scalar("st_latency", ST_LATENCY, C::Parameter, Some("s"), "how long before its arrival a tracker sample's attitude was taken")
        .vector("st_exclusion", &[1.0, 0.0, 0.0], C::Parameter, None, "a bright body's inertial direction that blinds the tracker")
        .scalar("st_exclusion_half_angle", 0.0, C::Parameter, Some("rad"), "the exclusion cone's half-angle (0: none)");
    samples::variables(b, C::Output)
}

struct Slots {
    sensors: usize,
    seed: usize,
    gyro_rate: usize,
    gyro_arw: usize,
    gyro_rrw: usize,
    gyro_bias: usize,
    gyro_scale_factor: usize,
    st_boresight: usize,
    st_x_axis: usize,
    st_noise_cross: usize,
    st_noise_about: usize,
    st_rate: usize,
    st_latency: usize,
    st_exclusion: usize,
    st_exclusion_half_angle: usize,
    samples: SampleSlots,
}

fn slots() -> &'static Slots {
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    SLOTS.get_or_init(|| {
        let t = super::table();
        Slots {
            sensors: index(t, "sensors"),
            seed: index(t, "seed"),
            gyro_rate: index(t, "gyro_rate"),
            gyro_arw: index(t, "gyro_arw"),
            gyro_rrw: index(t, "gyro_rrw"),
            gyro_bias: index(t, "gyro_bias[1]"),
            gyro_scale_factor: index(t, "gyro_scale_factor[1]"),
            st_boresight: index(t, "st_boresight[1]"),
            st_x_axis: index(t, "st_x_axis[1]"),
            st_noise_cross: index(t, "st_noise_cross"),
            st_noise_about: index(t, "st_noise_about"),
            st_rate: index(t, "st_rate"),
            st_latency: index(t, "st_latency"),
            st_exclusion: index(t, "st_exclusion[1]"),
            st_exclusion_half_angle: index(t, "st_exclusion_half_angle"),
            samples: SampleSlots::of(t),
        }
    })
}

fn v3(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

/// A tracker sample in flight, as an FMU state keeps it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedSample {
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
    /// The tracker's samples taken and not yet arrived, in epoch order.
    in_flight: Vec<TrackerSample>,
}

/// The FMU parameter a sensor specification's field comes from.
fn parameter_of(field: &'static str) -> &'static str {
    match field {
        "gyro.rate_hz" => "gyro_rate",
        "gyro.arw" => "gyro_arw",
        "gyro.rrw" => "gyro_rrw",
        "gyro.bias" => "gyro_bias",
        "gyro.scale_factor" => "gyro_scale_factor",
        "star_tracker.boresight" => "st_boresight",
        "star_tracker.x_axis" => "st_x_axis",
        "star_tracker.noise_cross" => "st_noise_cross",
        "star_tracker.noise_about" => "st_noise_about",
        "star_tracker.rate_hz" => "st_rate",
        "star_tracker.latency" => "st_latency",
        "star_tracker.exclusions.direction" => "st_exclusion",
        "star_tracker.exclusions.half_angle" => "st_exclusion_half_angle",
        other => other,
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
        let x_axis = v3(v, s.st_x_axis);
        let half_angle = v[s.st_exclusion_half_angle];
        let tracker = StarTrackerSpec {
            boresight: v3(v, s.st_boresight),
            x_axis: (x_axis != Vector3::zeros()).then_some(x_axis),
            noise_cross: v[s.st_noise_cross],
            noise_about: v[s.st_noise_about],
            rate_hz: v[s.st_rate],
            latency: v[s.st_latency],
            exclusions: if half_angle == 0.0 {
                Vec::new()
            } else {
                vec![Exclusion {
                    direction: Bright::Inertial(v3(v, s.st_exclusion)),
                    half_angle,
                }]
            },
        };
        let mut suite = Suite::new(seed as u64, gyro, &[tracker], &truth.attitude)
            .map_err(|e| ModelError::out_of_domain(parameter_of(e.field), e.value, e.why))?;
        let reading = suite.first_reading(&truth.w);
        s.samples.set_gyro(v, start, &reading);
        s.samples.clear_tracker(v, start);
        if let Some(t) = suite.tracker(0) {
            s.samples.set_covariance(v, &t.covariance());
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
        if let Some(t) = self.suite.tracker(0) {
            if !fits(t.period()) {
                return Err(ModelError::out_of_domain(
                    "st_rate",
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
        let arrived = self
            .in_flight
            .iter()
            .rposition(|s| s.arrival <= end || same_time(s.arrival, end));
        let v = values(plant);
        let s = slots();
        if let Some((at, reading)) = gyro {
            s.samples.set_gyro(v, at + self.start, &reading);
        }
        if let Some(k) = arrived {
            let last = self.in_flight[k];
            self.in_flight.drain(..=k);
            s.samples.set_tracker(
                v,
                last.attitude.map(|a| a.scalar_first()),
                last.epoch + self.start,
                last.arrival + self.start,
            );
        }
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
        let Some(tracker) = self.suite.tracker(0) else {
            return Err(ModelError::State("the sensors have no tracker"));
        };
        let (latency, covariance): (f64, Matrix3<f64>) = (tracker.latency(), tracker.covariance());
        let mut in_flight = Vec::with_capacity(state.in_flight.len());
        for s in &state.in_flight {
            let attitude = match s.q {
                None => None,
                Some(q) => Some(Attitude::from_scalar_first(q).ok_or(ModelError::State(
                    "a saved tracker sample's attitude has zero norm",
                ))?),
            };
            in_flight.push(TrackerSample {
                tracker: 0,
                epoch: s.epoch,
                arrival: s.epoch + latency,
                attitude,
                covariance,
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
