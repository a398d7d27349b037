//! Estimated knowledge in the loop: the sensors (`crate::sensors::Suite`) sampled at their own
//! instants on the loop's clock, and the MEKF (`lyra_controller::mekf`) fed from them through
//! the flight computer's estimator (`lyra_controller::estimator`). The controller then samples
//! on `Λ̂` and `ω̂ = ω̃ − β̂` instead of the true state (the wheels' momenta are measured
//! exactly, by their tachometers).
//!
//! The gyro's samples fall on every control sample (the scenario requires a whole number of
//! them per period). A tracker sample enters the estimator's queue at its epoch and is taken
//! at the first gyro sample at or after its arrival.

use crate::scenario::KnowledgeSpec;
use crate::sensors::{
    intervals_needed, stream, GyroSpec, Measurement, SensorError, Suite, KEPT_INTERVALS,
};
use lyra_controller::estimator::{Estimator, EstimatorError, MAX_IN_FLIGHT};
use lyra_controller::figure::Figure;
use lyra_controller::mekf::{Estimate, Mekf, MekfError};
use lyra_controller::{Attitude, BodyState};
use lyra_plant::PlantError;
use nalgebra::Vector3;
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::Serialize;

/// The prior's stream (the sensors' are `sensors::suite`'s), with the seed `sensors::stream`.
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
    #[error(
        "star_tracker[{index}].latency_s = {latency}: its samples come later than the {kept} propagation intervals the estimator keeps",
        latency = Figure::of(.latency),
    )]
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

/// What a run's seed draws from the estimator's prior: the initial attitude error and the
/// initial gyro bias (used when the file gives none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorDraw {
    /// The rotation vector that turns the truth into the initial estimate, rad, body axes.
    pub turn: Vector3<f64>,
    /// The drawn initial bias, rad/s.
    pub bias: Vector3<f64>,
}

impl PriorDraw {
    /// The draws of a run seeded `seed`, with 1σ `attitude_sigma` (rad) and `bias_sigma`
    /// (rad/s) per axis.
    pub fn new(seed: u64, attitude_sigma: f64, bias_sigma: f64) -> Self {
        let mut prior = stream(seed, STREAM_PRIOR, 0);
        let mut draw3 = |sigma: f64| {
            Vector3::new(
                prior.sample::<f64, _>(StandardNormal),
                prior.sample::<f64, _>(StandardNormal),
                prior.sample::<f64, _>(StandardNormal),
            ) * sigma
        };
        let turn = draw3(attitude_sigma);
        let bias = draw3(bias_sigma);
        Self { turn, bias }
    }

    /// The estimator's initial attitude when the truth starts at `truth`.
    pub fn initial_estimate(&self, truth: &Attitude) -> Attitude {
        truth.compose(&Attitude::from_rotation_vector(&self.turn))
    }
}

/// The estimation error angles seen at the gyro samples after the first tracker sample.
#[derive(Default)]
struct ErrorTally {
    sum_squares: f64,
    count: u64,
    max: f64,
}

impl ErrorTally {
    fn add(&mut self, err: f64) {
        self.sum_squares += err * err;
        self.count += 1;
        if err > self.max {
            self.max = err;
        }
    }
}

/// The last sample of a tracker that arrived: its arrival, its epoch and what it saw (None:
/// blinded).
type LastSample = Option<(f64, f64, Option<Attitude>)>;

/// The loop's knowledge: sensors, the filter, and what is in flight between them.
pub struct Knowledge {
    sensors: Suite,
    /// Each tracker's last sample to arrive.
    last: Vec<LastSample>,
    /// The flight computer's side: the filter and the tracker samples in flight.
    estimator: Estimator<KEPT_INTERVALS>,
    /// Tracker samples the estimator's queue had no room for.
    queue_refused: u64,
    seed: u64,
    errors: ErrorTally,
    stats: KnowledgeStats,
}

impl Knowledge {
    /// The sensors and the filter of `spec`, for a run starting from `truth` at t = 0.
    pub fn new(spec: &KnowledgeSpec, truth: &BodyState) -> Result<Self, KnowledgeError> {
        let drawn = PriorDraw::new(spec.seed, spec.attitude_sigma, spec.bias_sigma);
        let drawn_bias = drawn.bias;
        let gyro_spec = GyroSpec {
            bias: if spec.bias_drawn {
                drawn_bias
            } else {
                spec.gyro.bias
            },
            ..spec.gyro
        };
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
        }
        let mut sensors = Suite::new(spec.seed, gyro_spec, &spec.trackers, &truth.attitude)?;
        let start = Estimate {
            t: 0.0,
            attitude: drawn.initial_estimate(&truth.attitude),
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
        let reading = sensors.first_reading(&truth.w);
        Ok(Self {
            last: vec![None; sensors.trackers()],
            sensors,
            estimator: Estimator::new(filter, reading),
            queue_refused: 0,
            seed: spec.seed,
            errors: ErrorTally::default(),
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
        self.sensors.gyro().bias()
    }

    /// The number of star trackers.
    pub fn trackers(&self) -> usize {
        self.last.len()
    }

    /// Tracker `i` at time `t`: whether its last sample is fresh (arrived within one period)
    /// and saw the stars, the attitude it reported (held), and the time it describes.
    pub fn tracker_view(&self, i: usize, t: f64) -> (bool, Option<Attitude>, f64) {
        let period = self.sensors.tracker(i).map_or(f64::NAN, |s| s.period());
        match self.last.get(i).copied().flatten() {
            Some((arrival, epoch, seen)) => {
                let fresh = t - arrival < period * (1.0 + 1e-9);
                (fresh && seen.is_some(), seen, epoch)
            }
            None => (false, None, f64::NAN),
        }
    }

    /// Tracker `i`'s margin to its nearest exclusion cone at the true attitude `truth` and time
    /// `t`, rad (negative inside one; NaN without exclusions).
    pub fn tracker_margin(&self, i: usize, truth: &Attitude, t: f64) -> f64 {
        self.sensors
            .tracker(i)
            .and_then(|s| s.margin(truth, t))
            .unwrap_or(f64::NAN)
    }

    /// Advance the plant over one hold `[t0, t0 + period]`, from sensor event to sensor event
    /// (`Suite::hold`), the estimator taking each measurement as it is made.
    pub fn hold<P: ?Sized>(
        &mut self,
        plant: &mut P,
        t0: f64,
        period: f64,
        advance: &mut dyn FnMut(&mut P, f64) -> Result<(), PlantError>,
        truth: &dyn Fn(&P) -> BodyState,
    ) -> Result<(), PlantError> {
        let (estimator, last, stats) = (&mut self.estimator, &mut self.last, &mut self.stats);
        let (queue_refused, errors) = (&mut self.queue_refused, &mut self.errors);
        self.sensors
            .hold(plant, t0, period, advance, truth, &mut |m, state| match m {
                Measurement::Tracker(sample) => {
                    if sample.attitude.is_none() {
                        stats.blinded_samples += 1;
                    }
                    // `new` sized the queue for every sample the latencies keep in flight.
                    if let Err(EstimatorError::Full) = estimator.receive(sample) {
                        *queue_refused += 1;
                    }
                }
                Measurement::Gyro { t, reading } => {
                    // Each tracker's view holds the last of its own samples taken.
                    estimator.gyro_sample(t, reading, |s| {
                        last[s.tracker] = Some((s.arrival, s.epoch, s.attitude));
                    });
                    let counts = estimator.counts();
                    stats.tracker_samples = counts.taken;
                    stats.refused_samples = counts.refused + *queue_refused;
                    if stats.tracker_samples > 0 {
                        let err = state
                            .attitude
                            .relative_to(&estimator.estimate().attitude)
                            .small_turn_angle();
                        errors.add(err);
                    }
                }
            })
    }

    /// The run's knowledge figures; `truth` is the final state.
    pub fn finish(mut self, truth: &BodyState) -> KnowledgeStats {
        self.stats.seed = self.seed;
        self.stats.max_est_err_rad = self.errors.max;
        self.stats.final_est_err_rad = truth
            .attitude
            .relative_to(&self.estimate().attitude)
            .small_turn_angle();
        self.stats.rms_est_err_rad =
            (self.errors.sum_squares / self.errors.count.max(1) as f64).sqrt();
        self.stats
    }
}
