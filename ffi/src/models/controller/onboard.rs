//! The controller FMU's estimated knowledge: the flight computer's estimator
//! (`lyra_controller::estimator`, the MEKF with the tracker samples in flight) fed from the
//! plant FMU's sensor outputs, the estimator `lyra run` flies.
//!
//! A sample is taken once, when its time is new: a tracker sample when `st_arrival` passes the
//! last one taken, then a gyro sample when `gyro_t` does (the estimator takes every tracker
//! sample that has arrived at the gyro sample at or after its arrival). A time that goes back
//! is refused.
//!
//! FMU states: the estimator's own numbers (its estimate, the gyro intervals it keeps for late
//! samples, the samples in flight), so a state's size is bounded however long the run, and a
//! restored estimator flies on bit for bit.

use crate::error::ModelError;
use crate::models::samples::{self, tracker_variable, SampleSlots, TRACKERS};
use crate::variables::{index, Causality as C, Enumeration, TableBuilder};
use lyra_controller::clock::same_time;
use lyra_controller::estimator::{Counts, Estimator, TrackerSample, KEPT_INTERVALS};
use lyra_controller::mekf::{Estimate, GyroNoise, Interval, Mekf};
use lyra_controller::{Attitude, BodyState};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::sync::OnceLock;

/// The `knowledge` parameter's choices.
const KNOWLEDGE_KIND: Enumeration = Enumeration {
    type_name: "Knowledge",
    items: &[
        ("truth", "the law samples the inputs q and w"),
        (
            "estimated",
            "the law samples the MEKF's estimate, fed by the gyro and star-tracker inputs",
        ),
    ],
};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The estimator's variables, appended to the controller's table. The gyro's noise defaults
/// are the plant FMU's gyro's.
pub(super) fn variables(b: TableBuilder) -> TableBuilder {
    use crate::models::plant::sensor_defaults::{GYRO_ARW, GYRO_RRW};
    let b = b
        .enumeration(
            "knowledge",
            0,
            KNOWLEDGE_KIND,
            "0 = truth (q, w), 1 = estimated (the MEKF on the gyro and star-tracker inputs)",
        )
        .scalar(
            "gyro_arw",
            GYRO_ARW,
            C::Parameter,
            None,
            "the filter's gyro angle random walk, rad/s^0.5",
        )
        .scalar(
            "gyro_rrw",
            GYRO_RRW,
            C::Parameter,
            None,
            "the filter's gyro rate random walk, rad/s^1.5",
        )
        .scalar(
            "attitude_sigma0",
            0.5 * DEG,
            C::Parameter,
            Some("rad"),
            "1 sigma of the initial attitude estimate, each axis",
        )
        .scalar(
            "bias_sigma0",
            2.0 * DEG / 3600.0,
            C::Parameter,
            Some("rad/s"),
            "1 sigma of the initial bias estimate (zero), each axis",
        )
        .vector(
            "q_est0",
            &[1.0, 0.0, 0.0, 0.0],
            C::Parameter,
            None,
            "the initial attitude estimate relative to inertial, scalar first",
        );
    samples::variables(b, C::Input)
        .vector(
            "q_est",
            &[1.0, 0.0, 0.0, 0.0],
            C::Output,
            None,
            "the attitude the law sampled on, relative to inertial, scalar first",
        )
        .vector(
            "bias_est",
            &[0.0; 3],
            C::Output,
            Some("rad/s"),
            "the estimated gyro bias, body axes",
        )
        .vector(
            "est_sigma",
            &[0.0; 3],
            C::Output,
            Some("rad"),
            "1 sigma of the attitude estimate, body axes",
        )
        .scalar(
            "est_taken",
            0.0,
            C::Output,
            None,
            "tracker samples the filter has taken",
        )
        .scalar(
            "est_refused",
            0.0,
            C::Output,
            None,
            "samples the filter refused: tracker samples older than its 64 kept gyro intervals or out of order, gyro samples that would carry it past finite numbers",
        )
}

struct Slots {
    knowledge: usize,
    gyro_arw: usize,
    gyro_rrw: usize,
    attitude_sigma0: usize,
    bias_sigma0: usize,
    q_est0: usize,
    q_est: usize,
    bias_est: usize,
    est_sigma: usize,
    est_taken: usize,
    est_refused: usize,
    samples: SampleSlots,
}

fn slots() -> &'static Slots {
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    SLOTS.get_or_init(|| {
        let t = super::table();
        Slots {
            knowledge: index(t, "knowledge"),
            gyro_arw: index(t, "gyro_arw"),
            gyro_rrw: index(t, "gyro_rrw"),
            attitude_sigma0: index(t, "attitude_sigma0"),
            bias_sigma0: index(t, "bias_sigma0"),
            q_est0: index(t, "q_est0[1]"),
            q_est: index(t, "q_est[1]"),
            bias_est: index(t, "bias_est[1]"),
            est_sigma: index(t, "est_sigma[1]"),
            est_taken: index(t, "est_taken"),
            est_refused: index(t, "est_refused"),
            samples: SampleSlots::of(t),
        }
    })
}

/// True when `knowledge` is estimated.
pub(super) fn estimated(v: &[f64]) -> bool {
    v[slots().knowledge] == 1.0
}

/// Where the estimator started: its time, attitude and first gyro reading.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Start {
    /// Its time, s.
    pub t: f64,
    /// The initial estimate, scalar first.
    pub q: [f64; 4],
    /// The gyro reading it held, rad/s.
    pub reading: [f64; 3],
    /// The gyro time it stood at, s.
    pub gyro_t: f64,
    /// Each tracker's arrival it stood at, s.
    pub arrivals: [f64; TRACKERS],
}

/// A tracker sample as an FMU state keeps it (taken from the inputs, not yet in the filter).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedSample {
    /// Which tracker, from 0.
    pub tracker: usize,
    /// Its epoch, s.
    pub epoch: f64,
    /// Its arrival, s.
    pub arrival: f64,
    /// What it saw, scalar first (None: blinded).
    pub q: Option<[f64; 4]>,
    /// Its covariance, body axes, row-major, rad².
    pub r: [f64; 9],
}

/// An estimate as an FMU state keeps it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedEstimate {
    /// Its time, s.
    pub t: f64,
    /// Λ̂, scalar first.
    pub q: [f64; 4],
    /// β̂, rad/s.
    pub bias: [f64; 3],
    /// The covariance of (δθ, δβ), row by row.
    pub covariance: [[f64; 6]; 6],
}

/// One of the filter's kept gyro intervals, as an FMU state keeps it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedInterval {
    /// The estimate at its start.
    pub before: SavedEstimate,
    /// Its length, s.
    pub duration: f64,
    /// The gyro reading over it, rad/s.
    pub gyro: [f64; 3],
}

/// The estimator after the samples it took: its filter (the estimate, the kept gyro intervals
/// and the last applied epoch), the gyro reading it holds, the tracker samples in flight, its
/// counts, and the input times it took last. At most [`KEPT_INTERVALS`] intervals and
/// [`lyra_controller::estimator::MAX_IN_FLIGHT`] samples: the state's size does not grow with
/// the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedEstimator {
    /// The filter's estimate now.
    pub estimate: SavedEstimate,
    /// Its kept gyro intervals, oldest first.
    pub kept: Vec<SavedInterval>,
    /// The epoch of the last tracker sample it applied, s (−∞ before the first).
    pub applied: f64,
    /// The gyro reading held, rad/s.
    pub reading: [f64; 3],
    /// The tracker samples in flight, in epoch order.
    pub waiting: Vec<SavedSample>,
    /// Tracker samples taken, refused, and gyro samples refused.
    pub counts: [u64; 3],
    /// The last gyro time taken, s.
    pub last_gyro: f64,
    /// Each tracker's last arrival taken, s.
    pub last_arrival: [f64; TRACKERS],
}

/// What an FMU state keeps of the estimator.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OnboardState {
    /// Where it started.
    pub start: Start,
    /// The estimator since its first sample; None before it (a restore starts again from
    /// `start`, whose gyro reading follows the input until then).
    pub running: Option<Box<SavedEstimator>>,
}

/// A tracker sample taken from the inputs.
struct Taken {
    tracker: usize,
    epoch: f64,
    arrival: f64,
    q: Option<[f64; 4]>,
    r: [f64; 9],
}

/// The controller's estimator and where it started.
pub(super) struct Onboard {
    estimator: Estimator<KEPT_INTERVALS>,
    last_gyro: f64,
    last_arrival: [f64; TRACKERS],
    start: Start,
    /// The estimator has taken a sample.
    running: bool,
}

fn attitude(
    name: impl Into<std::borrow::Cow<'static, str>>,
    q: [f64; 4],
) -> Result<Attitude, ModelError> {
    Attitude::from_scalar_first(q)
        .ok_or_else(|| ModelError::out_of_domain(name, format!("{q:?}"), "has zero norm"))
}

/// A saved unit quaternion, kept bit for bit.
fn saved_attitude(q: [f64; 4]) -> Result<Attitude, ModelError> {
    Attitude::from_saved(q).ok_or(ModelError::State(
        "a saved estimator attitude is not a unit quaternion",
    ))
}

fn save_estimate(e: &Estimate) -> SavedEstimate {
    let p = &e.covariance;
    SavedEstimate {
        t: e.t,
        q: e.attitude.scalar_first(),
        bias: [e.bias.x, e.bias.y, e.bias.z],
        covariance: std::array::from_fn(|r| std::array::from_fn(|c| p[(r, c)])),
    }
}

fn load_estimate(e: &SavedEstimate) -> Result<Estimate, ModelError> {
    Ok(Estimate {
        t: e.t,
        attitude: saved_attitude(e.q)?,
        bias: Vector3::from(e.bias),
        covariance: Matrix6::from_fn(|r, c| e.covariance[r][c]),
    })
}

impl Onboard {
    /// The estimator of the parameters in `v`, starting at `t` from `q_est0` with the gyro
    /// and tracker inputs as they stand.
    pub fn new(v: &[f64], t: f64) -> Result<Self, ModelError> {
        let s = slots();
        let q = [
            v[s.q_est0],
            v[s.q_est0 + 1],
            v[s.q_est0 + 2],
            v[s.q_est0 + 3],
        ];
        let (gyro_t, reading) = s.samples.gyro(v);
        Self::from_start(
            v,
            Start {
                t,
                q,
                reading: [reading.x, reading.y, reading.z],
                gyro_t,
                arrivals: std::array::from_fn(|i| s.samples.arrival(v, i)),
            },
        )
    }

    fn from_start(v: &[f64], start: Start) -> Result<Self, ModelError> {
        let s = slots();
        let positive = |name: &'static str, x: f64, zero_ok: bool| {
            if x.is_finite() && (x > 0.0 || zero_ok && x == 0.0) {
                Ok(x)
            } else {
                Err(ModelError::out_of_domain(name, x, "must be positive"))
            }
        };
        let noise = GyroNoise {
            arw: positive("gyro_arw", v[s.gyro_arw], true)?,
            rrw: positive("gyro_rrw", v[s.gyro_rrw], true)?,
        };
        let covariance = Mekf::<KEPT_INTERVALS>::diagonal_covariance(
            positive("attitude_sigma0", v[s.attitude_sigma0], false)?,
            positive("bias_sigma0", v[s.bias_sigma0], false)?,
        );
        let estimate = Estimate {
            t: start.t,
            attitude: attitude("q_est0", start.q)?,
            bias: Vector3::zeros(),
            covariance,
        };
        let filter = Mekf::new(noise, estimate).map_err(|_| {
            ModelError::out_of_domain(
                "attitude_sigma0",
                v[s.attitude_sigma0],
                "gives the filter no valid start",
            )
        })?;
        Ok(Self {
            estimator: Estimator::new(filter, Vector3::from(start.reading)),
            last_gyro: start.gyro_t,
            last_arrival: start.arrivals,
            start,
            running: false,
        })
    }

    /// Take the samples in `v` that are new. Until the estimator has taken one, the gyro
    /// reading it holds is the input as it stands: the reading at the start, which a master
    /// may set after initialisation.
    pub fn take(&mut self, v: &[f64]) -> Result<(), ModelError> {
        let s = &slots().samples;
        let (t, input) = s.gyro(v);
        if !self.running && Vector3::from(self.start.reading) != input {
            let start = Start {
                reading: [input.x, input.y, input.z],
                ..self.start
            };
            *self = Self::from_start(v, start)?;
        }
        // Tracker by tracker (an input no plant drives keeps its arrival, and is never new).
        for i in 0..TRACKERS {
            let tracker = s.tracker(v, i);
            let (arrival, last) = (tracker.arrival, self.last_arrival[i]);
            if arrival < last && !same_time(arrival, last) {
                return Err(ModelError::out_of_domain(
                    tracker_variable(i, "arrival"),
                    arrival,
                    "is before the last sample taken of this tracker",
                ));
            }
            if arrival > last && !same_time(arrival, last) {
                self.receive(Taken {
                    tracker: i,
                    epoch: tracker.epoch,
                    arrival,
                    q: tracker.q,
                    r: tracker.covariance,
                })?;
            }
        }
        if t < self.last_gyro && !same_time(t, self.last_gyro) {
            return Err(ModelError::out_of_domain(
                "gyro_t",
                t,
                "is before the last gyro sample taken",
            ));
        }
        if t > self.last_gyro && !same_time(t, self.last_gyro) {
            self.estimator.gyro_sample(t, input, |_| {});
            self.last_gyro = t;
            self.running = true;
        }
        Ok(())
    }

    fn receive(&mut self, sample: Taken) -> Result<(), ModelError> {
        let name = |what: &str| tracker_variable(sample.tracker, what);
        let attitude = match sample.q {
            Some(q) => Some(attitude(name("q"), q)?),
            None => None,
        };
        self.estimator
            .receive(TrackerSample {
                tracker: sample.tracker,
                epoch: sample.epoch,
                arrival: sample.arrival,
                attitude,
                covariance: Matrix3::from_row_slice(&sample.r),
            })
            .map_err(|e| ModelError::out_of_domain(name("epoch"), sample.epoch, refusal(&e)))?;
        self.last_arrival[sample.tracker] = sample.arrival;
        self.running = true;
        Ok(())
    }

    /// What the law samples on, the wheels' momentum being `h`.
    pub fn seen(&self, h: Vector3<f64>) -> BodyState {
        self.estimator.seen(h)
    }

    /// Write the estimate's outputs into `v`.
    pub fn write_outputs(&self, v: &mut [f64]) {
        let s = slots();
        let e = self.estimator.estimate();
        v[s.q_est..s.q_est + 4].copy_from_slice(&e.attitude.scalar_first());
        v[s.bias_est..s.bias_est + 3].copy_from_slice(e.bias.as_slice());
        v[s.est_sigma..s.est_sigma + 3].copy_from_slice(e.attitude_sigma().as_slice());
        // Counted, not failed: a flight computer flies on without a refused sample, and the
        // master sees how many there were.
        let counts = self.estimator.counts();
        v[s.est_taken] = counts.taken as f64;
        v[s.est_refused] = (counts.refused + counts.gyro_refused) as f64;
    }

    /// What an FMU state keeps.
    pub fn state(&self) -> OnboardState {
        let e = &self.estimator;
        let counts = e.counts();
        let running = self.running.then(|| {
            Box::new(SavedEstimator {
                estimate: save_estimate(e.estimate()),
                kept: e
                    .filter()
                    .kept()
                    .map(|i| SavedInterval {
                        before: save_estimate(&i.before),
                        duration: i.duration,
                        gyro: [i.gyro.x, i.gyro.y, i.gyro.z],
                    })
                    .collect(),
                applied: e.filter().applied(),
                reading: [e.reading().x, e.reading().y, e.reading().z],
                waiting: e
                    .waiting()
                    .iter()
                    .map(|s| SavedSample {
                        tracker: s.tracker,
                        epoch: s.epoch,
                        arrival: s.arrival,
                        q: s.attitude.map(|a| a.scalar_first()),
                        r: std::array::from_fn(|k| s.covariance[(k / 3, k % 3)]),
                    })
                    .collect(),
                counts: [counts.taken, counts.refused, counts.gyro_refused],
                last_gyro: self.last_gyro,
                last_arrival: self.last_arrival,
            })
        });
        OnboardState {
            start: self.start,
            running,
        }
    }

    /// The estimator of the parameters in `v` brought back to `state`.
    pub fn restore(v: &[f64], state: &OnboardState) -> Result<Self, ModelError> {
        let mut onboard = Self::from_start(v, state.start)?;
        let Some(saved) = &state.running else {
            return Ok(onboard);
        };
        let refused = |_| ModelError::State("the saved estimator does not resume");
        let mut kept = Vec::with_capacity(saved.kept.len());
        for i in &saved.kept {
            kept.push(Interval {
                before: load_estimate(&i.before)?,
                duration: i.duration,
                gyro: Vector3::from(i.gyro),
            });
        }
        let filter = Mekf::resume(
            onboard.estimator.filter().noise(),
            load_estimate(&saved.estimate)?,
            kept,
            saved.applied,
        )
        .map_err(refused)?;
        let mut waiting = Vec::with_capacity(saved.waiting.len());
        for s in &saved.waiting {
            waiting.push(TrackerSample {
                tracker: s.tracker,
                epoch: s.epoch,
                arrival: s.arrival,
                attitude: s.q.map(saved_attitude).transpose()?,
                covariance: Matrix3::from_row_slice(&s.r),
            });
        }
        let [taken, refused_samples, gyro_refused] = saved.counts;
        let counts = Counts {
            taken,
            refused: refused_samples,
            gyro_refused,
        };
        onboard.estimator =
            Estimator::resume(filter, Vector3::from(saved.reading), &waiting, counts)
                .map_err(|_| ModelError::State("the saved estimator does not resume"))?;
        onboard.last_gyro = saved.last_gyro;
        onboard.last_arrival = saved.last_arrival;
        onboard.running = true;
        Ok(onboard)
    }
}

fn refusal(e: &lyra_controller::estimator::EstimatorError) -> &'static str {
    use lyra_controller::estimator::EstimatorError;
    match e {
        EstimatorError::Full => "is one sample too many in flight (the estimator's queue is full)",
        EstimatorError::Arrival { .. } => "is after the sample's arrival",
        EstimatorError::Filter(_) => "was refused by the filter",
    }
}
