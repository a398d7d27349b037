//! The flown loop's sensors: what the controller is told of the truth. Each draws its noise
//! from its own Xoshiro256++ stream, seeded from the run's seed and the sensor's place, so a
//! run's measurements depend on the seed alone, whatever the thread count or the machine.
//!
//! - [`gyro`]: a rate-integrating gyro with angle and rate random walk, bias and scale factor;
//! - [`star_tracker`]: attitude with cross- and about-boresight noise in the tracker's frame,
//!   latency, and exclusion cones that blind it;
//! - [`suite`]: the gyro and the trackers sampled on the loop's clock within each hold.

pub mod gyro;
pub mod star_tracker;
pub mod suite;

pub use gyro::{Gyro, GyroSpec};
pub use star_tracker::{Bright, Exclusion, StarTracker, StarTrackerSpec};
pub use suite::{Measurement, Suite, SuiteState};

use rand::rngs::Xoshiro256PlusPlus;
use rand::SeedableRng;

/// How many propagation intervals the loop's estimator keeps for late tracker samples.
pub use lyra_controller::estimator::KEPT_INTERVALS;

/// The kept intervals a tracker sample `latency` seconds late needs: the filter propagates at
/// every gyro sample and, within a gyro interval, to every tracker epoch in it, so the span of
/// the latency and the wait for the next gyro sample holds at most
/// `(latency + 1/gyro_rate)·(gyro_rate + Σ tracker rates)` of them, plus one.
pub fn intervals_needed(latency: f64, gyro_rate: f64, tracker_rates: f64) -> f64 {
    (latency + 1.0 / gyro_rate) * (gyro_rate + tracker_rates) + 1.0
}

/// Why a sensor's specification is refused: the field, its value, and what it must be.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{field} = {value}: {why}", tracker_prefix(*.tracker))]
pub struct SensorError {
    /// Which star tracker of a suite, from 0 (None: the gyro, or a sensor on its own).
    pub tracker: Option<usize>,
    /// The specification's field.
    pub field: &'static str,
    /// Its value, as given.
    pub value: String,
    /// What it must be.
    pub why: &'static str,
}

fn tracker_prefix(tracker: Option<usize>) -> String {
    tracker.map_or_else(String::new, |i| format!("star tracker {}: ", i + 1))
}

/// Refuse `value` for `field` unless it is finite and at least `min`.
fn at_least(field: &'static str, value: f64, min: f64) -> Result<f64, SensorError> {
    if value.is_finite() && value >= min {
        Ok(value)
    } else {
        Err(SensorError {
            tracker: None,
            field,
            value: lyra_controller::figure::Figure(value).to_string(),
            why: if min > 0.0 {
                "must be a finite number, positive"
            } else {
                "must be a finite number, zero or more"
            },
        })
    }
}

/// The noise stream of sensor `index` of kind `kind` in a run seeded with `seed`: streams of
/// different sensors, and of the same sensor in runs of different seeds, do not overlap in
/// practice (Xoshiro256++ seeded through SplitMix64 from distinct words).
pub fn stream(seed: u64, kind: u64, index: u64) -> Xoshiro256PlusPlus {
    let word = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(kind.wrapping_mul(0xbf58_476d_1ce4_e5b9))
        .wrapping_add(index.wrapping_mul(0x94d0_49bb_1331_11eb));
    Xoshiro256PlusPlus::seed_from_u64(word)
}

#[cfg(test)]
mod tests;
