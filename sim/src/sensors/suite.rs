//! The sensors on the loop's clock: one gyro and the star trackers, sampled at their own
//! instants within each hold of the plant. What they measure leaves as [`Measurement`]s, in
//! time order, for whoever flies on them: the simulation's estimator (`crate::knowledge`) or,
//! through the plant FMU, a controller elsewhere.
//!
//! The clock: within a hold the plant is advanced from event to event, the events being the
//! gyro's samples (at `k / rate`) and each tracker's epochs (`j / rate − latency`). At an
//! epoch the tracker takes the true attitude; its sample arrives `latency` later. At a gyro
//! sample the gyro integrates the attitude's change since its previous sample.

use super::{stream, Gyro, GyroSpec, SensorError, StarTracker, StarTrackerSpec};
use crate::clock::same_time;
use lyra_controller::estimator::TrackerSample;
use lyra_controller::{Attitude, BodyState};
use lyra_plant::PlantError;
use nalgebra::Vector3;
use rand::rngs::Xoshiro256PlusPlus;

/// The gyro's stream (with the seed, [`stream`]).
pub const STREAM_GYRO: u64 = 1;
/// The trackers' streams, tracker i drawing from index i.
pub const STREAM_TRACKER: u64 = 2;

/// What a sensor produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measurement {
    /// A tracker took the attitude at `epoch`; it reaches the flight computer at `arrival`.
    Tracker(TrackerSample),
    /// The gyro's sample at `t`: the mean measured rate since its previous one, rad/s.
    Gyro {
        /// Its time, s.
        t: f64,
        /// The reading, body axes, rad/s.
        reading: Vector3<f64>,
    },
}

struct Scheduled {
    sensor: StarTracker,
    /// The index of its next sample: it arrives at `next / rate` and describes `latency` before.
    next: u64,
}

/// The gyro and the trackers of a run, with their clock.
pub struct Suite {
    gyro: Gyro,
    trackers: Vec<Scheduled>,
    /// The next gyro sample's index (at `next_gyro · period`).
    next_gyro: u64,
    /// The true attitude at the last gyro sample.
    at_last_gyro: Attitude,
}

/// What a suite has drawn and where its clock stands: everything [`Suite::restore`] needs to
/// carry on as if it had never stopped (the specifications aside).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SuiteState {
    /// The gyro's true bias, rad/s.
    pub gyro_bias: [f64; 3],
    /// The gyro's noise stream.
    pub gyro_stream: Xoshiro256PlusPlus,
    /// The next gyro sample's index.
    pub next_gyro: u64,
    /// The true attitude at the last gyro sample, scalar first.
    pub at_last_gyro: [f64; 4],
    /// Each tracker's noise stream and next sample's index.
    pub trackers: Vec<(Xoshiro256PlusPlus, u64)>,
}

impl Suite {
    /// The sensors of a run seeded with `seed`, starting at t = 0 with the true attitude
    /// `attitude`.
    pub fn new(
        seed: u64,
        gyro: GyroSpec,
        trackers: &[StarTrackerSpec],
        attitude: &Attitude,
    ) -> Result<Self, SensorError> {
        let gyro = Gyro::new(gyro, stream(seed, STREAM_GYRO, 0))?;
        let mut scheduled = Vec::with_capacity(trackers.len());
        for (i, t) in trackers.iter().enumerate() {
            let sensor = StarTracker::new(t.clone(), stream(seed, STREAM_TRACKER, i as u64))
                .map_err(|e| SensorError {
                    tracker: Some(i),
                    ..e
                })?;
            // The first sample whose epoch is not before the start.
            let next = ((t.latency * t.rate_hz - 1e-9).ceil() as u64).max(1);
            scheduled.push(Scheduled { sensor, next });
        }
        Ok(Self {
            gyro,
            trackers: scheduled,
            next_gyro: 1,
            at_last_gyro: *attitude,
        })
    }

    /// The gyro's reading at the start, of the true rate `w`, before it has an interval to
    /// integrate over (the first reading the estimator holds).
    pub fn first_reading(&mut self, w: &Vector3<f64>) -> Vector3<f64> {
        self.gyro.instantaneous(w)
    }

    /// The gyro.
    pub fn gyro(&self) -> &Gyro {
        &self.gyro
    }

    /// The number of star trackers.
    pub fn trackers(&self) -> usize {
        self.trackers.len()
    }

    /// Star tracker `i`.
    pub fn tracker(&self, i: usize) -> Option<&StarTracker> {
        self.trackers.get(i).map(|t| &t.sensor)
    }

    /// Where the suite stands, for saving.
    pub fn state(&self) -> SuiteState {
        let b = self.gyro.bias();
        SuiteState {
            gyro_bias: [b.x, b.y, b.z],
            gyro_stream: self.gyro.stream().clone(),
            next_gyro: self.next_gyro,
            at_last_gyro: self.at_last_gyro.scalar_first(),
            trackers: self
                .trackers
                .iter()
                .map(|t| (t.sensor.stream().clone(), t.next))
                .collect(),
        }
    }

    /// Carry on from `state` (one of this suite's, or of a suite of the same specifications).
    pub fn restore(&mut self, state: &SuiteState) -> Result<(), SensorError> {
        let at_last = Attitude::from_saved(state.at_last_gyro).ok_or(SensorError {
            tracker: None,
            field: "at_last_gyro",
            value: format!("{:?}", state.at_last_gyro),
            why: "must be a unit quaternion",
        })?;
        if state.trackers.len() != self.trackers.len() {
            return Err(SensorError {
                tracker: None,
                field: "trackers",
                value: state.trackers.len().to_string(),
                why: "must be as many as the suite's trackers",
            });
        }
        self.gyro
            .restore(Vector3::from(state.gyro_bias), state.gyro_stream.clone());
        self.next_gyro = state.next_gyro;
        self.at_last_gyro = at_last;
        for (t, (stream, next)) in self.trackers.iter_mut().zip(&state.trackers) {
            t.sensor.restore(stream.clone());
            t.next = *next;
        }
        Ok(())
    }

    /// Advance the plant over one hold `[t0, t0 + period]`, from sensor event to sensor event:
    /// `advance(dt)` moves the plant by dt with the command held, `truth()` reads its state.
    /// `measured` sees each measurement as it is made, with the true state at that instant.
    pub fn hold<P: ?Sized>(
        &mut self,
        plant: &mut P,
        t0: f64,
        period: f64,
        advance: &mut dyn FnMut(&mut P, f64) -> Result<(), PlantError>,
        truth: &dyn Fn(&P) -> BodyState,
        measured: &mut dyn FnMut(Measurement, &BodyState),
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
                    let sample = TrackerSample {
                        tracker: i,
                        epoch,
                        arrival: epoch + tr.sensor.latency(),
                        attitude: seen,
                        covariance: tr.sensor.covariance(),
                    };
                    measured(Measurement::Tracker(sample), &state);
                    tr.next += 1;
                }
            }
            if same_time(gyro_at, now) {
                let reading = self
                    .gyro
                    .sample(&self.at_last_gyro, &state.attitude, gyro_period);
                self.at_last_gyro = state.attitude;
                self.next_gyro += 1;
                measured(Measurement::Gyro { t: now, reading }, &state);
            }
            if same_time(now, end) {
                return Ok(());
            }
        }
    }
}
