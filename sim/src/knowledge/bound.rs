//! The attitude knowledge bound δ a guarantee on estimated knowledge allows for, derived from
//! the estimator itself.
//!
//! The MEKF's covariance does not depend on the measurements' values, only on when they come
//! (mekf.rs: Φ and Q depend on ω̂, which moves P by a rotation of order ω̂Δt per interval and
//! leaves its trace alone to first order; H = [I 0] and R are fixed by the trackers'
//! mounting). So the covariance the filter will carry through the run is its recursion flown
//! ahead of the run, with every gyro sample at rest and every tracker sample agreeing with the
//! estimate: the same `Mekf` steps, at the scenario's own rates and latencies.
//!
//! The bound is δ = 3 √(max_t tr P_θθ(t)), the largest over the run of three times the RMS
//! attitude error the filter believes. It covers any body axis: the pointing error of an axis b
//! is |δθ × b| ≤ |δθ|, and E|δθ|² = tr P_θθ. Assumptions, stated with it:
//! - the filter is consistent (its covariance is the error's; tested by NEES in
//!   `tests/integration/estimated.rs`) and the error Gaussian, so that |δθ| passes δ at a
//!   sample with probability between P(χ²₃ > 27) = 6e-6 (equal variances) and P(|z| > 3) =
//!   0.27 % (all of it about one axis);
//! - a tracker that has any exclusion can be blinded at any time, so it is counted as blinded
//!   for the whole run: the outage is the run's length, and δ then grows with the gyro's
//!   noise and the bias uncertainty as the filter's propagation does.

use super::KnowledgeError;
use crate::scenario::KnowledgeSpec;
use crate::sensors::{StarTracker, KEPT_INTERVALS};
use lyra_controller::mekf::{Estimate, GyroNoise, Mekf};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::SeedableRng;

/// δ and what it rests on (`knowledge_bound` in `summary.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DerivedBound {
    /// δ = 3 √(max tr P_θθ), rad.
    pub delta_rad: f64,
    /// When tr P_θθ was largest, s.
    pub worst_t_s: f64,
    /// The trackers counted (those without exclusions), by index from 0.
    pub trackers_counted: Vec<usize>,
    /// The trackers counted as blinded all run (those with an exclusion).
    pub trackers_blinded: Vec<usize>,
}

/// The bound for `spec`'s sensors and filter over a run of `duration` s. The recursion stops
/// early once the trackers hold it periodic: a tracker cycle whose largest trace equals the
/// last one's to 1e-12 repeats for ever after.
pub fn derived_bound(spec: &KnowledgeSpec, duration: f64) -> Result<DerivedBound, KnowledgeError> {
    let noise = GyroNoise {
        arw: spec.gyro.arw,
        rrw: spec.gyro.rrw,
    };
    let start = Estimate {
        t: 0.0,
        attitude: Attitude::identity(),
        bias: Vector3::zeros(),
        covariance: Mekf::<KEPT_INTERVALS>::diagonal_covariance(
            spec.attitude_sigma,
            spec.bias_sigma,
        ),
    };
    let mut filter = Mekf::<KEPT_INTERVALS>::new(noise, start)?;
    let (mut counted, mut blinded) = (Vec::new(), Vec::new());
    // (rate, latency, R in body axes) of each tracker counted.
    let mut trackers: Vec<(f64, f64, Matrix3<f64>)> = Vec::new();
    for (i, t) in spec.trackers.iter().enumerate() {
        if t.exclusions.is_empty() {
            let tracker = StarTracker::new(t.clone(), Xoshiro256PlusPlus::seed_from_u64(0))?;
            trackers.push((t.rate_hz, t.latency, tracker.covariance()));
            counted.push(i);
        } else {
            blinded.push(i);
        }
    }
    let trace = |f: &Mekf<KEPT_INTERVALS>| {
        let p = &f.estimate().covariance;
        p[(0, 0)] + p[(1, 1)] + p[(2, 2)]
    };
    let (mut worst, mut worst_t) = (trace(&filter), 0.0);
    let mut next = vec![1u64; trackers.len()];
    let gyro_period = 1.0 / spec.gyro.rate_hz;
    let cycle = trackers
        .iter()
        .map(|(rate, _, _)| 1.0 / rate)
        .fold(0.0, f64::max);
    let (mut cycle_peak, mut last_cycle_peak, mut cycle_end) = (0.0f64, f64::NAN, cycle);
    let samples = (duration / gyro_period).ceil() as u64;
    for k in 1..=samples {
        let t = k as f64 * gyro_period;
        filter.propagate(t, &Vector3::zeros())?;
        let before_updates = trace(&filter);
        if before_updates > worst {
            (worst, worst_t) = (before_updates, t);
        }
        cycle_peak = cycle_peak.max(before_updates);
        // The samples that have arrived by t, applied at their epochs in epoch order.
        let mut arrived: Vec<(f64, usize)> = Vec::new();
        for (i, (rate, latency, _)) in trackers.iter().enumerate() {
            while (next[i] as f64) / rate <= t + 1e-9 {
                arrived.push((next[i] as f64 / rate - latency, i));
                next[i] += 1;
            }
        }
        arrived.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (epoch, i) in arrived {
            if epoch > 0.0 {
                let estimate = filter.estimate().attitude;
                filter.update(&estimate, epoch, &trackers[i].2)?;
            }
        }
        if !trackers.is_empty() && t >= cycle_end {
            if (cycle_peak - last_cycle_peak).abs() <= 1e-12 * cycle_peak {
                break;
            }
            (last_cycle_peak, cycle_peak, cycle_end) = (cycle_peak, 0.0, cycle_end + cycle);
        }
    }
    Ok(DerivedBound {
        delta_rad: 3.0 * worst.sqrt(),
        worst_t_s: worst_t,
        trackers_counted: counted,
        trackers_blinded: blinded,
    })
}
