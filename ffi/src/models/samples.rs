//! The sensor samples that pass from the plant FMU (its outputs) to the controller FMU (its
//! inputs): one declaration for both tables, so the names the SSP connects by are the same on
//! each side. What a flight computer's estimator takes: the last gyro sample and its time, and
//! each star tracker's last sample to arrive with its epoch, arrival and noise covariance
//! (named by [`tracker_variable`]).

use crate::variables::{index, Causality, TableBuilder, Variable};
use nalgebra::{Matrix3, Vector3};

/// The most star trackers the FMUs carry (a spacecraft flies two or three heads so that one
/// blinded still leaves a view of the stars).
pub const TRACKERS: usize = 3;

/// The FMU variable `what` of tracker `k` (from 0): the first tracker's are `st_…`, the names
/// the one-tracker FMUs had, so masters and SSPs written for them keep working; the second's
/// and third's `st2_…` and `st3_…`.
pub fn tracker_variable(k: usize, what: &str) -> String {
    match k {
        0 => format!("st_{what}"),
        _ => format!("st{}_{what}", k + 1),
    }
}

/// Append the sample variables with `causality` (Output on the plant, Input on the controller).
pub fn variables(b: TableBuilder, causality: Causality) -> TableBuilder {
    let mut b = b
        .vector(
            "gyro",
            &[0.0; 3],
            causality,
            Some("rad/s"),
            "the last gyro sample: the mean measured rate over its interval, body axes",
        )
        .scalar(
            "gyro_t",
            0.0,
            causality,
            Some("s"),
            "the last gyro sample's time",
        );
    for k in 0..TRACKERS {
        let (i, name) = (k + 1, |what: &str| tracker_variable(k, what));
        b = b
            .scalar(
                &name("valid"),
                0.0,
                causality,
                None,
                &format!("1 when tracker {i}'s last sample saw stars, 0 when blinded or before the first"),
            )
            .vector(
                &name("q"),
                &[1.0, 0.0, 0.0, 0.0],
                causality,
                None,
                &format!("the attitude tracker {i}'s last sample reports, relative to inertial, scalar first"),
            )
            .scalar(
                &name("epoch"),
                0.0,
                causality,
                Some("s"),
                &format!("the time tracker {i}'s last sample describes"),
            )
            .scalar(
                &name("arrival"),
                0.0,
                causality,
                Some("s"),
                &format!("when tracker {i}'s last sample arrived (the start time before the first)"),
            )
            .vector(
                &name("R"),
                &[0.0; 9],
                causality,
                None,
                &format!("tracker {i}'s noise covariance in body axes, row-major, rad^2"),
            );
    }
    b
}

/// Where one tracker's sample variables sit in a table.
struct TrackerSlots {
    valid: usize,
    q: usize,
    epoch: usize,
    arrival: usize,
    r: usize,
}

/// Where the sample variables sit in a table.
pub struct SampleSlots {
    gyro: usize,
    gyro_t: usize,
    trackers: [TrackerSlots; TRACKERS],
}

/// The last tracker sample, as the variables hold it.
pub struct TrackerValues {
    /// Its attitude, scalar first (None: blinded).
    pub q: Option<[f64; 4]>,
    /// The time it describes, s.
    pub epoch: f64,
    /// When it arrived, s.
    pub arrival: f64,
    /// Its noise covariance, body axes, row-major, rad².
    pub covariance: [f64; 9],
}

impl SampleSlots {
    /// The slots of `table` (which holds the sample variables).
    pub fn of(table: &[Variable]) -> Self {
        Self {
            gyro: index(table, "gyro[1]"),
            gyro_t: index(table, "gyro_t"),
            trackers: std::array::from_fn(|k| {
                let at = |what: &str| index(table, &tracker_variable(k, what));
                TrackerSlots {
                    valid: at("valid"),
                    q: at("q[1]"),
                    epoch: at("epoch"),
                    arrival: at("arrival"),
                    r: at("R[1]"),
                }
            }),
        }
    }

    /// The gyro sample in `v`: its time, s, and reading, rad/s.
    pub fn gyro(&self, v: &[f64]) -> (f64, Vector3<f64>) {
        let g = self.gyro;
        (v[self.gyro_t], Vector3::new(v[g], v[g + 1], v[g + 2]))
    }

    /// Write a gyro sample into `v`.
    pub fn set_gyro(&self, v: &mut [f64], t: f64, reading: &Vector3<f64>) {
        v[self.gyro..self.gyro + 3].copy_from_slice(reading.as_slice());
        v[self.gyro_t] = t;
    }

    /// Tracker `i`'s (from 0, below [`TRACKERS`]) sample in `v`.
    pub fn tracker(&self, v: &[f64], i: usize) -> TrackerValues {
        let s = &self.trackers[i];
        let mut covariance = [0.0; 9];
        covariance.copy_from_slice(&v[s.r..s.r + 9]);
        TrackerValues {
            q: (v[s.valid] != 0.0).then(|| [v[s.q], v[s.q + 1], v[s.q + 2], v[s.q + 3]]),
            epoch: v[s.epoch],
            arrival: v[s.arrival],
            covariance,
        }
    }

    /// When tracker `i`'s sample in `v` arrived, s.
    pub fn arrival(&self, v: &[f64], i: usize) -> f64 {
        v[self.trackers[i].arrival]
    }

    /// Write tracker `i`'s sample into `v`: what it saw (None: blinded, the attitude held),
    /// its epoch and arrival.
    pub fn set_tracker(
        &self,
        v: &mut [f64],
        i: usize,
        q: Option<[f64; 4]>,
        epoch: f64,
        arrival: f64,
    ) {
        let s = &self.trackers[i];
        v[s.valid] = if q.is_some() { 1.0 } else { 0.0 };
        if let Some(q) = q {
            v[s.q..s.q + 4].copy_from_slice(&q);
        }
        v[s.epoch] = epoch;
        v[s.arrival] = arrival;
    }

    /// Write tracker `i`'s noise covariance into `v`.
    pub fn set_covariance(&self, v: &mut [f64], i: usize, r: &Matrix3<f64>) {
        let at = self.trackers[i].r;
        for (k, to) in v[at..at + 9].iter_mut().enumerate() {
            *to = r[(k / 3, k % 3)];
        }
    }

    /// Reset every tracker's sample in `v` to "none yet", arrived at `t`.
    pub fn clear_trackers(&self, v: &mut [f64], t: f64) {
        for i in 0..TRACKERS {
            let q = self.trackers[i].q;
            v[q..q + 4].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            self.set_tracker(v, i, None, t, t);
        }
    }
}
