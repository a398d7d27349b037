//! The estimator as the flight computer runs it: the MEKF ([`crate::mekf`]) driven by the gyro,
//! with the star-tracker samples that are in flight between the tracker and the filter.
//!
//! A tracker sample describes the attitude at its epoch and arrives `latency` later. It waits
//! here until the first gyro sample at or after its arrival; that sample propagates the filter,
//! then takes every arrived sample in epoch order:
//! - one whose epoch lies inside the current gyro interval by propagating to its epoch and
//!   updating there (the same numbers as a late update's re-flight, for one propagation less);
//! - one from an earlier interval through the filter's re-flight ([`Mekf::update`]).
//!
//! The filter then stands at the gyro sample's time, so every control sample finds it there.
//! The controller samples on `Λ̂` and `ω̂ = ω̃ − β̂` ([`Estimator::seen`]).
//!
//! Allocation-free: the samples in flight wait in a fixed-capacity queue, kept in epoch order
//! as they are received (ties keep their order of arrival).

use crate::attitude::Attitude;
use crate::clock::same_time;
use crate::figure::Figure;
use crate::mekf::{Estimate, Mekf, MekfError};
use crate::three_axis::BodyState;
use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// The most tracker samples in flight at once (received, not yet taken).
pub const MAX_IN_FLIGHT: usize = 32;

/// How many propagation intervals the estimator's filter keeps for late tracker samples (the
/// simulation's and the flight build's alike).
pub const KEPT_INTERVALS: usize = 64;

/// One star-tracker sample as it reaches the flight computer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerSample {
    /// Which tracker (an index of the caller's).
    pub tracker: usize,
    /// The time it describes, s.
    pub epoch: f64,
    /// When it reaches the filter, s (epoch + latency).
    pub arrival: f64,
    /// The attitude it reports, body relative to inertial; None when the tracker saw no stars.
    pub attitude: Option<Attitude>,
    /// Its noise covariance in body axes, rad².
    pub covariance: Matrix3<f64>,
}

/// Why the estimator refused an input.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum EstimatorError {
    /// More samples in flight than the queue holds.
    #[error("{MAX_IN_FLIGHT} tracker samples are already in flight")]
    Full,
    /// A sample arriving before the epoch it describes.
    #[error(
        "a tracker sample arrives at t = {arrival} s, before its epoch t = {epoch} s",
        epoch = Figure::of(.epoch),
        arrival = Figure::of(.arrival),
    )]
    Arrival {
        /// Its epoch, s.
        epoch: f64,
        /// Its arrival, s.
        arrival: f64,
    },
    /// The filter refused its input.
    #[error(transparent)]
    Filter(#[from] MekfError),
}

/// What the estimator has done with the tracker samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Samples taken into the filter.
    pub taken: u64,
    /// Samples the filter refused (older than its kept intervals, out of order).
    pub refused: u64,
    /// Gyro samples the filter refused (a reading that would carry it past finite numbers,
    /// or a time not after its own); the last reading it took stands.
    pub gyro_refused: u64,
}

/// The MEKF with the gyro's last reading and the tracker samples in flight.
#[derive(Clone, Debug)]
pub struct Estimator<const N: usize> {
    filter: Mekf<N>,
    reading: Vector3<f64>,
    in_flight: ArrayVec<TrackerSample, MAX_IN_FLIGHT>,
    counts: Counts,
}

impl<const N: usize> Estimator<N> {
    /// The estimator on `filter`, with the gyro reading `reading` (rad/s) until the first sample.
    pub fn new(filter: Mekf<N>, reading: Vector3<f64>) -> Self {
        Self {
            filter,
            reading,
            in_flight: ArrayVec::new(),
            counts: Counts::default(),
        }
    }

    /// A tracker sample leaves the tracker: it waits until the gyro sample at its arrival.
    pub fn receive(&mut self, sample: TrackerSample) -> Result<(), EstimatorError> {
        if sample.arrival < sample.epoch {
            return Err(EstimatorError::Arrival {
                epoch: sample.epoch,
                arrival: sample.arrival,
            });
        }
        let at = self
            .in_flight
            .iter()
            .position(|s| s.epoch > sample.epoch)
            .unwrap_or(self.in_flight.len());
        self.in_flight
            .try_insert(at, sample)
            .map_err(|_| EstimatorError::Full)
    }

    /// The gyro sample `reading` (rad/s) at time `t`: the filter takes every sample that has
    /// arrived by t, in epoch order, and stands at t. `arrived` sees each of them, taken or
    /// blinded, as it leaves the queue.
    pub fn gyro_sample(
        &mut self,
        t: f64,
        reading: Vector3<f64>,
        mut arrived: impl FnMut(&TrackerSample),
    ) {
        let previous = self.reading;
        self.reading = reading;
        let mut k = 0;
        while let Some(&s) = self.in_flight.get(k) {
            if s.arrival > t && !same_time(s.arrival, t) {
                k += 1;
                continue;
            }
            self.in_flight.pop_at(k);
            arrived(&s);
            let Some(seen) = s.attitude else { continue };
            let now = self.filter.estimate().t;
            let epoch = if same_time(s.epoch, t) {
                t
            } else {
                s.epoch.min(t)
            };
            let applied = if epoch > now && !same_time(epoch, now) {
                self.filter
                    .propagate(epoch, &self.reading)
                    .and_then(|_| self.filter.update(&seen, epoch, &s.covariance))
            } else {
                self.filter.update(&seen, epoch, &s.covariance)
            };
            match applied {
                Ok(_) => self.counts.taken += 1,
                Err(_) => self.counts.refused += 1,
            }
        }
        let now = self.filter.estimate().t;
        if now < t && !same_time(now, t) && self.filter.propagate(t, &self.reading).is_err() {
            // The filter stays where it was, and so does the rate the controller sees.
            self.reading = previous;
            self.counts.gyro_refused += 1;
        }
    }

    /// An estimator carried on from another's [`Estimator::filter`], [`Estimator::reading`],
    /// [`Estimator::waiting`] and [`Estimator::counts`] (an FMU state).
    pub fn resume(
        filter: Mekf<N>,
        reading: Vector3<f64>,
        waiting: &[TrackerSample],
        counts: Counts,
    ) -> Result<Self, EstimatorError> {
        let mut estimator = Self::new(filter, reading);
        for sample in waiting {
            estimator.receive(*sample)?;
        }
        estimator.counts = counts;
        Ok(estimator)
    }

    /// The filter.
    pub fn filter(&self) -> &Mekf<N> {
        &self.filter
    }

    /// The tracker samples in flight, in epoch order.
    pub fn waiting(&self) -> &[TrackerSample] {
        &self.in_flight
    }

    /// The filter's estimate now.
    pub fn estimate(&self) -> &Estimate {
        self.filter.estimate()
    }

    /// The last gyro reading, rad/s.
    pub fn reading(&self) -> Vector3<f64> {
        self.reading
    }

    /// What the controller samples on: the estimate's attitude, the gyro's rate less the
    /// estimated bias, and the wheels' momentum `h` as their tachometers measure it.
    pub fn seen(&self, h: Vector3<f64>) -> BodyState {
        let e = self.filter.estimate();
        BodyState {
            attitude: e.attitude,
            w: self.reading - e.bias,
            h,
        }
    }

    /// The tracker samples taken and refused so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The samples in flight now.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }
}
