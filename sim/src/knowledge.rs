//! Estimated knowledge in the loop: the gyro and star trackers sampled at their own instants
//! on the loop's clock, and the MEKF (`lyra_controller::mekf`) fed from them. The controller
//! then samples on `Λ̂` and `ω̂ = ω̃ − β̂` instead of the true state (the wheels' momenta are
//! measured exactly, by their tachometers).
//!
//! The clock: within each control hold the plant is advanced from event to event, the events
//! being the gyro's samples (which fall on every control sample: the scenario requires a
//! whole number of them per period) and each tracker's epochs, `j/rate − latency`. At an
//! epoch the tracker takes the true attitude, and the sample waits until it arrives
//! (`latency` later); at each gyro sample the filter propagates, then takes every sample that
//! has arrived, in epoch order, at its epoch.

use crate::clock::same_time;
use crate::scenario::KnowledgeSpec;
use crate::sensors::{
    intervals_needed, stream, Gyro, GyroSpec, SensorError, StarTracker, KEPT_INTERVALS,
};
use lyra_controller::estimator::{Estimator, EstimatorError, TrackerSample, MAX_IN_FLIGHT};
use lyra_controller::mekf::{Estimate, Mekf, MekfError};
use lyra_controller::{Attitude, BodyState};
use lyra_plant::PlantError;
use nalgebra::Vector3;
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::Serialize;

/// The streams of a run: which sensor draws from which (with the seed, `sensors::stream`).
const STREAM_GYRO: u64 = 1;
const STREAM_TRACKER: u64 = 2;
const STREAM_PRIOR: u64 = 3;

/// Why the loop's knowledge could not be built or went wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KnowledgeError {
    /// A sensor refused its specification.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// The filter refused its start or an input it cannot do without.
    #[error("the estimator: {0}")]
    Filter(#[from] MekfError),
    /// A tracker's latency is more than the filter keeps.
    #[error("star_tracker[{index}].latency_s = {latency}: its samples come later than the {kept} propagation intervals the estimator keeps")]
    Latency {
        /// The tracker.
        index: usize,
        /// Its latency, s.
        latency: f64,
        /// The intervals kept.
        kept: usize,
    },
    /// The trackers' samples in flight are more than the estimator's queue holds.
    #[error("star_tracker latencies: {needed} samples can be in flight at once, more than the {MAX_IN_FLIGHT} the estimator queues")]
    InFlight {
        /// The samples that can be in flight.
        needed: usize,
    },
}

/// The figures of a run's knowledge, for `summary.json`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct KnowledgeStats {
    /// The run's seed.
    pub seed: u64,
    /// Largest estimation error angle after the first tracker sample, rad.
    pub max_est_err_rad: f64,
    /// At the end, rad.
    pub final_est_err_rad: f64,
    /// RMS over the gyro samples after the first tracker sample, rad.
    pub rms_est_err_rad: f64,
    /// Tracker samples taken into the filter.
    pub tracker_samples: u64,
    /// Tracker epochs when it was blinded.
    pub blinded_samples: u64,
    /// Tracker samples the filter refused (too late for its kept intervals, out of order).
    pub refused_samples: u64,
    /// The pointing bound with this knowledge error, for a three-axis law under bounded
    /// unmodelled disturbances.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pointing: Option<crate::knowledge_bound::PointingBound>,
}

struct Tracker {
    sensor: StarTracker,
    /// The index of its next sample: it arrives at `next / rate` and describes `latency` before.
    next: u64,
    /// The last sample that arrived: its arrival, its epoch and what it saw (None: blinded).
    last: Option<(f64, f64, Option<Attitude>)>,
}

/// The loop's knowledge: sensors, the filter, and what is in flight between them.
pub struct Knowledge {
    gyro: Gyro,
    trackers: Vec<Tracker>,
    /// The flight computer's side: the filter and the tracker samples in flight.
    estimator: Estimator<KEPT_INTERVALS>,
    /// The next gyro sample's index (at `next_gyro · period`).
    next_gyro: u64,
    /// The true attitude at the last gyro sample.
    at_last_gyro: Attitude,
    /// Tracker samples the estimator's queue had no room for.
    queue_refused: u64,
    seed: u64,
    sum_err2: f64,
    counted: u64,
    max_err: f64,
    stats: KnowledgeStats,
}

impl Knowledge {
    /// The sensors and the filter of `spec`, for a run starting from `truth` at t = 0.
    pub fn new(spec: &KnowledgeSpec, truth: &BodyState) -> Result<Self, KnowledgeError> {
        let mut prior = stream(spec.seed, STREAM_PRIOR, 0);
        let mut draw3 = |sigma: f64| {
            Vector3::new(
                prior.sample::<f64, _>(StandardNormal),
                prior.sample::<f64, _>(StandardNormal),
                prior.sample::<f64, _>(StandardNormal),
            ) * sigma
        };
        let turn = draw3(spec.attitude_sigma);
        let drawn_bias = draw3(spec.bias_sigma);
        let gyro_spec = GyroSpec {
            bias: if spec.bias_drawn {
                drawn_bias
            } else {
                spec.gyro.bias
            },
            ..spec.gyro
        };
        let mut gyro = Gyro::new(gyro_spec, stream(spec.seed, STREAM_GYRO, 0))?;
        let tracker_rates: f64 = spec.trackers.iter().map(|t| t.rate_hz).sum();
        // A sample waits from its epoch until the gyro sample at or after its arrival.
        let in_flight: f64 = spec
            .trackers
            .iter()
            .map(|t| ((t.latency + 1.0 / spec.gyro.rate_hz) * t.rate_hz).ceil() + 1.0)
            .sum();
        if in_flight > MAX_IN_FLIGHT as f64 {
            return Err(KnowledgeError::InFlight {
                needed: in_flight as usize,
            });
        }
        let mut trackers = Vec::with_capacity(spec.trackers.len());
        for (i, t) in spec.trackers.iter().enumerate() {
            // A sample is re-flown from the interval holding its epoch, which must still be
            // among the kept ones.
            if intervals_needed(t.latency, spec.gyro.rate_hz, tracker_rates) > KEPT_INTERVALS as f64
            {
                return Err(KnowledgeError::Latency {
                    index: i,
                    latency: t.latency,
                    kept: KEPT_INTERVALS,
                });
            }
            let sensor = StarTracker::new(t.clone(), stream(spec.seed, STREAM_TRACKER, i as u64))?;
            // The first sample whose epoch is not before the start.
            let next = ((t.latency * t.rate_hz - 1e-9).ceil() as u64).max(1);
            trackers.push(Tracker {
                sensor,
                next,
                last: None,
            });
        }
        let start = Estimate {
            t: 0.0,
            attitude: truth
                .attitude
                .compose(&Attitude::from_rotation_vector(&turn)),
            bias: Vector3::zeros(),
            covariance: Mekf::<KEPT_INTERVALS>::diagonal_covariance(
                spec.attitude_sigma,
                spec.bias_sigma,
            ),
        };
        let filter = Mekf::new(
            lyra_controller::mekf::GyroNoise {
                arw: spec.gyro.arw,
                rrw: spec.gyro.rrw,
            },
            start,
        )?;
        let reading = gyro.instantaneous(&truth.w);
        Ok(Self {
            gyro,
            trackers,
            estimator: Estimator::new(filter, reading),
            next_gyro: 1,
            at_last_gyro: truth.attitude,
            queue_refused: 0,
            seed: spec.seed,
            sum_err2: 0.0,
            counted: 0,
            max_err: 0.0,
            stats: KnowledgeStats {
                pointing: spec.pointing.clone(),
                ..KnowledgeStats::default()
            },
        })
    }

    /// What the controller sees of the true state `truth`: the estimate's attitude and rate,
    /// and the wheels' momentum as it is.
    pub fn seen(&self, truth: &BodyState) -> BodyState {
        self.estimator.seen(truth.h)
    }

    /// The filter's estimate now.
    pub fn estimate(&self) -> &Estimate {
        self.estimator.estimate()
    }

    /// The last gyro reading, rad/s.
    pub fn gyro_reading(&self) -> Vector3<f64> {
        self.estimator.reading()
    }

    /// The gyro's true bias now, rad/s.
    pub fn true_bias(&self) -> Vector3<f64> {
        self.gyro.bias()
    }

    /// The number of star trackers.
    pub fn trackers(&self) -> usize {
        self.trackers.len()
    }

    /// Tracker `i` at time `t`: whether its last sample is fresh (arrived within one period)
    /// and saw the stars, the attitude it reported (held), and the time it describes.
    pub fn tracker_view(&self, i: usize, t: f64) -> (bool, Option<Attitude>, f64) {
        let tracker = &self.trackers[i];
        match tracker.last {
            Some((arrival, epoch, seen)) => {
                let fresh = t - arrival < tracker.sensor.period() * (1.0 + 1e-9);
                (fresh && seen.is_some(), seen, epoch)
            }
            None => (false, None, f64::NAN),
        }
    }

    /// Advance the plant over one hold `[t0, t0 + period]`, from sensor event to sensor event:
    /// `advance(dt)` moves the plant by dt with the command held, `truth()` reads its state.
    pub fn hold<P: ?Sized>(
        &mut self,
        plant: &mut P,
        t0: f64,
        period: f64,
        advance: &mut dyn FnMut(&mut P, f64) -> Result<(), PlantError>,
        truth: &dyn Fn(&P) -> BodyState,
    ) -> Result<(), PlantError> {
        let end = t0 + period;
        let gyro_period = self.gyro.period();
        let mut now = t0;
        // How far into the hold the plant is: the pieces are differences of these offsets, and
        // the last ends at `period` itself, so a hold with no event inside is one advance of
        // exactly `period`, and the plant's clock keeps the loop's.
        let mut done = 0.0;
        loop {
            let gyro_at = self.next_gyro as f64 * gyro_period;
            let mut next = gyro_at.min(end);
            for tr in &self.trackers {
                let epoch = tr.next as f64 * tr.sensor.period() - tr.sensor.latency();
                next = next.min(epoch.max(now));
            }
            if next > now && !same_time(next, now) {
                let to = if same_time(next, end) {
                    period
                } else {
                    next - t0
                };
                advance(plant, to - done)?;
                done = to;
                now = next;
            }
            let state = truth(plant);
            // Trackers whose epoch is now take the true attitude; the sample is in flight.
            for (i, tr) in self.trackers.iter_mut().enumerate() {
                let epoch = tr.next as f64 * tr.sensor.period() - tr.sensor.latency();
                if same_time(epoch, now) || epoch < now {
                    let seen = tr.sensor.measure(&state.attitude, epoch);
                    if seen.is_none() {
                        self.stats.blinded_samples += 1;
                    }
                    let sample = TrackerSample {
                        tracker: i,
                        epoch,
                        arrival: epoch + tr.sensor.latency(),
                        attitude: seen,
                        covariance: tr.sensor.covariance(),
                    };
                    // `new` sized the queue for every sample the latencies keep in flight.
                    if let Err(EstimatorError::Full) = self.estimator.receive(sample) {
                        self.queue_refused += 1;
                    }
                    tr.next += 1;
                }
            }
            if same_time(gyro_at, now) {
                self.gyro_sample(now, gyro_period, &state);
            }
            if same_time(now, end) {
                return Ok(());
            }
        }
    }

    /// The gyro sample at `t`, taken by the estimator with the tracker samples that arrived
    /// (`lyra_controller::estimator`); each tracker's view holds the last of its own.
    fn gyro_sample(&mut self, t: f64, dt: f64, state: &BodyState) {
        let reading = self.gyro.sample(&self.at_last_gyro, &state.attitude, dt);
        self.at_last_gyro = state.attitude;
        self.next_gyro += 1;
        let trackers = &mut self.trackers;
        self.estimator.gyro_sample(t, reading, |s| {
            trackers[s.tracker].last = Some((s.arrival, s.epoch, s.attitude));
        });
        let counts = self.estimator.counts();
        self.stats.tracker_samples = counts.taken;
        self.stats.refused_samples = counts.refused + self.queue_refused;
        if self.stats.tracker_samples > 0 {
            let err = state
                .attitude
                .relative_to(&self.estimate().attitude)
                .angle();
            self.sum_err2 += err * err;
            self.counted += 1;
            if err > self.max_err {
                self.max_err = err;
            }
        }
    }

    /// The run's knowledge figures; `truth` is the final state.
    pub fn finish(mut self, truth: &BodyState) -> KnowledgeStats {
        self.stats.seed = self.seed;
        self.stats.max_est_err_rad = self.max_err;
        self.stats.final_est_err_rad = truth
            .attitude
            .relative_to(&self.estimate().attitude)
            .angle();
        self.stats.rms_est_err_rad = (self.sum_err2 / self.counted.max(1) as f64).sqrt();
        self.stats
    }
}
