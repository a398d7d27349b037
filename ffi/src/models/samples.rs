//! The sensor samples that pass from the plant FMU (its outputs) to the controller FMU (its
//! inputs): one declaration for both tables, so the names the SSP connects by are the same on
//! each side. What a flight computer's estimator takes: the last gyro sample and its time, and
//! the last star-tracker sample to arrive with its epoch, arrival and noise covariance.

use crate::variables::{index, Causality, TableBuilder, Variable};
use nalgebra::{Matrix3, Vector3};

/// Append the sample variables with `causality` (Output on the plant, Input on the controller).
pub fn variables(b: TableBuilder, causality: Causality) -> TableBuilder {
    b.vector(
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
    )
    .scalar(
        "st_valid",
        0.0,
        causality,
        None,
        "1 when the last tracker sample saw stars, 0 when blinded or before the first",
    )
    .vector(
        "st_q",
        &[1.0, 0.0, 0.0, 0.0],
        causality,
        None,
        "the attitude the last tracker sample reports, relative to inertial, scalar first",
    )
    .scalar(
        "st_epoch",
        0.0,
        causality,
        Some("s"),
        "the time the last tracker sample describes",
    )
    .scalar(
        "st_arrival",
        0.0,
        causality,
        Some("s"),
        "when the last tracker sample arrived (the start time before the first)",
    )
    .vector(
        "st_R",
        &[0.0; 9],
        causality,
        None,
        "the tracker's noise covariance in body axes, row-major, rad^2",
    )
}

/// Where the sample variables sit in a table.
pub struct SampleSlots {
    gyro: usize,
    gyro_t: usize,
    st_valid: usize,
    st_q: usize,
    st_epoch: usize,
    st_arrival: usize,
    st_r: usize,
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
            st_valid: index(table, "st_valid"),
            st_q: index(table, "st_q[1]"),
            st_epoch: index(table, "st_epoch"),
            st_arrival: index(table, "st_arrival"),
            st_r: index(table, "st_R[1]"),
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

    /// The tracker sample in `v`.
    pub fn tracker(&self, v: &[f64]) -> TrackerValues {
        let q = self.st_q;
        let mut covariance = [0.0; 9];
        covariance.copy_from_slice(&v[self.st_r..self.st_r + 9]);
        TrackerValues {
            q: (v[self.st_valid] != 0.0).then(|| [v[q], v[q + 1], v[q + 2], v[q + 3]]),
            epoch: v[self.st_epoch],
            arrival: v[self.st_arrival],
            covariance,
        }
    }

    /// When the tracker sample in `v` arrived, s.
    pub fn arrival(&self, v: &[f64]) -> f64 {
        v[self.st_arrival]
    }

    /// Write a tracker sample into `v`: what it saw (None: blinded, the attitude held), its
    /// epoch and arrival.
    pub fn set_tracker(&self, v: &mut [f64], q: Option<[f64; 4]>, epoch: f64, arrival: f64) {
        v[self.st_valid] = if q.is_some() { 1.0 } else { 0.0 };
        if let Some(q) = q {
            v[self.st_q..self.st_q + 4].copy_from_slice(&q);
        }
        v[self.st_epoch] = epoch;
        v[self.st_arrival] = arrival;
    }

    /// Write the tracker's noise covariance into `v`.
    pub fn set_covariance(&self, v: &mut [f64], r: &Matrix3<f64>) {
        for (k, to) in v[self.st_r..self.st_r + 9].iter_mut().enumerate() {
            *to = r[(k / 3, k % 3)];
        }
    }

    /// Reset the tracker sample in `v` to "none yet", arrived at `t`.
    pub fn clear_tracker(&self, v: &mut [f64], t: f64) {
        v[self.st_q..self.st_q + 4].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
        self.set_tracker(v, None, t, t);
    }
}
