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
//!   noise and the bias uncertainty as the filter's propagation does; unless the plan keeps
//!   its exclusions clear (a keep-out slew plans them as zones of the slewed axis,
//!   `scenario::tracker_zones`), when it is counted as working all run.

use crate::sensors::{GyroSpec, SensorError, StarTracker, StarTrackerSpec, KEPT_INTERVALS};
use lyra_controller::mekf::{Estimate, GyroNoise, Mekf, MekfError};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::SeedableRng;

/// Why the covariance recursion could not be flown (the scenario's validation refuses these
/// first).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BoundError {
    /// A tracker refused its specification.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// The filter refused its start or a step.
    #[error("the estimator: {0}")]
    Filter(#[from] MekfError),
}

/// The sensors and the filter's prior the bound is derived for (a scenario's knowledge).
pub struct Sensors<'a> {
    /// The gyro.
    pub gyro: &'a GyroSpec,
    /// The star trackers.
    pub trackers: &'a [StarTrackerSpec],
    /// 1σ of the initial attitude error, rad, each axis.
    pub attitude_sigma: f64,
    /// 1σ of the initial bias error, rad/s, each axis.
    pub bias_sigma: f64,
    /// The trackers (by index) whose exclusions the plan keeps clear all run.
    pub kept_clear: &'a [usize],
}

/// δ and what it rests on (`knowledge_bound` in `summary.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DerivedBound {
    /// δ = 3 √(max tr P_θθ), rad.
    pub delta_rad: f64,
    /// When tr P_θθ was largest, s.
    pub worst_t_s: f64,
    /// The trackers counted (those without exclusions, or kept clear of them), by index
    /// from 0.
    pub trackers_counted: Vec<usize>,
    /// Of those, the trackers whose exclusions the plan keeps clear.
    pub trackers_kept_clear: Vec<usize>,
    /// The trackers counted as blinded all run (those with an exclusion not kept clear).
    pub trackers_blinded: Vec<usize>,
    /// The filter's steady state: its last whole tracker cycle, periodic once converged (None:
    /// no tracker counted).
    pub steady: Option<SteadyKnowledge>,
}

/// The largest 3σ of the filter's errors about each body axis over one tracker cycle in
/// steady state: the knowledge error the pointing bound takes
/// (`lyra_controller::bounds::AxisKnowledge`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SteadyKnowledge {
    /// 3σ of δθ about body x, y, z, rad.
    pub attitude_3sigma_rad: [f64; 3],
    /// 3σ of δβ about body x, y, z, rad/s.
    pub bias_3sigma_rad_s: [f64; 3],
}

/// The bound for `spec`'s sensors and filter over a run of `duration` s. The recursion stops
/// early once the trackers hold it periodic: a tracker cycle whose largest trace equals the
/// last one's to 1e-9 repeats (to that) for ever after.
pub fn derived_bound(spec: &Sensors, duration: f64) -> Result<DerivedBound, BoundError> {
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
        if t.exclusions.is_empty() || spec.kept_clear.contains(&i) {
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
    // Each diagonal entry's largest over the cycle under way, and the steady state once found.
    let (mut cycle_axes, mut last_axes) = ([0.0f64; 6], [0.0f64; 6]);
    let mut samples = (duration / gyro_period).ceil() as u64;
    if trackers.is_empty() && samples > 0 {
        // No tracker counted: the recursion is propagation alone, at rest, whose P_θθ grows
        // with t (`P_θθ(0) + t² P_ββ(0) + (σ_v² t + σ_u² t³/3) I`, the start uncorrelated), so
        // its largest is at the last gyro sample, reached in one interval: Φ and Q at rest are
        // exact over any interval (mekf/propagation.rs), and a run of any length costs one
        // step instead of one a gyro sample.
        let last = samples as f64 * gyro_period;
        filter.propagate(last, &Vector3::zeros())?;
        (worst, worst_t) = (trace(&filter), last);
        samples = 0;
    }
    for k in 1..=samples {
        let t = k as f64 * gyro_period;
        filter.propagate(t, &Vector3::zeros())?;
        let before_updates = trace(&filter);
        if before_updates > worst {
            (worst, worst_t) = (before_updates, t);
        }
        cycle_peak = cycle_peak.max(before_updates);
        let p = &filter.estimate().covariance;
        for (i, peak) in cycle_axes.iter_mut().enumerate() {
            *peak = peak.max(p[(i, i)]);
        }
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
            let converged = (cycle_peak - last_cycle_peak).abs() <= 1e-9 * cycle_peak;
            last_axes = cycle_axes;
            if converged {
                break;
            }
            (last_cycle_peak, cycle_peak, cycle_end) = (cycle_peak, 0.0, cycle_end + cycle);
            cycle_axes = [0.0; 6];
        }
    }
    // The steady state is the last whole tracker cycle's: periodic to 1e-9 where the
    // recursion converged, and otherwise the run's own last cycle.
    let steady = (!trackers.is_empty() && last_axes[0] > 0.0).then(|| {
        let three_sigma = |i: usize| 3.0 * last_axes[i].sqrt();
        SteadyKnowledge {
            attitude_3sigma_rad: [three_sigma(0), three_sigma(1), three_sigma(2)],
            bias_3sigma_rad_s: [three_sigma(3), three_sigma(4), three_sigma(5)],
        }
    });
    Ok(DerivedBound {
        delta_rad: 3.0 * worst.sqrt(),
        worst_t_s: worst_t,
        trackers_kept_clear: counted
            .iter()
            .copied()
            .filter(|i| spec.kept_clear.contains(i))
            .collect(),
        trackers_counted: counted,
        trackers_blinded: blinded,
        steady,
    })
}

/// The pointing bound of a three-axis run on estimated knowledge (`knowledge.pointing` in
/// `summary.json`): sec. 1.5–1.6's attitude bound under the unmodelled disturbances, plus the
/// knowledge errors propagated through the loop (`lyra_controller::bounds` knowledge module).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PointingBound {
    /// The bound on each body axis's true attitude error, rad.
    pub pointing_bound_rad: [f64; 3],
    /// Its control part alone (the truth's bound under the same disturbances), rad.
    pub control_bound_rad: [f64; 3],
    /// M_max about each axis: the unmodelled disturbances' bounds, N·m.
    pub m_max_n_m: [f64; 3],
    /// The knowledge errors taken: the filter's steady state.
    pub knowledge: SteadyKnowledge,
    /// The gyro's angle random walk, rad/√s.
    pub arw_rad_rt_s: f64,
    /// The interval between the gyro's readings, s: the law takes the last at each sample.
    pub gyro_period_s: f64,
    /// The command delay of the loop the bound is for, s.
    pub delay_s: f64,
    /// The control period (zero-order hold) of the loop the bound is for, s.
    pub period_s: f64,
    /// What the hold multiplies the delayed continuous loop's attitude bound by, per axis
    /// (`lyra_controller::bounds::HeldNorms::amplification`).
    pub hold_factor: [f64; 3],
}

/// The pointing bound for `law` on a diagonal `inertia` (kg·m²) under unmodelled disturbances
/// bounded by `m_max` (N·m per axis), with the filter's steady `knowledge` and the `gyro`'s
/// noise, for the loop sampled every `period` (s) with the command delay `delay` (s). None
/// for an inertia with products of inertia (the per-axis loops of sec. 1.5 are coupled there),
/// for a delay that destabilises an axis's loop, and for a period too long for the hold's
/// bound ([`longest_held_period`]).
pub fn pointing_bound(
    law: &lyra_controller::ThreeAxisLaw,
    inertia: &nalgebra::Matrix3<f64>,
    m_max: &Vector3<f64>,
    knowledge: &SteadyKnowledge,
    gyro: &GyroSpec,
    period: f64,
    delay: f64,
) -> Option<PointingBound> {
    let (arw, gyro_period) = (gyro.arw, 1.0 / gyro.rate_hz);
    use lyra_controller::bounds::{AxisKnowledge, AxisLoop, HeldNorms};
    let moments = principal_moments(inertia)?;
    let (k_a, k_w) = lyra_controller::bounds::dcm_gains(law);
    let axis = |i: usize| AxisLoop {
        inertia: moments[i],
        k_a,
        k_w,
    };
    let known = |i: usize| AxisKnowledge {
        attitude: knowledge.attitude_3sigma_rad[i],
        bias: knowledge.bias_3sigma_rad_s[i],
        arw,
        gyro_period,
    };
    let held: Vec<HeldNorms> = (0..3)
        .map(|i| axis(i).held_norms(period, delay))
        .collect::<Option<_>>()?;
    let bounds: Vec<(f64, f64)> = (0..3)
        .map(|i| axis(i).held_pointing_bound(&held[i], m_max[i], &known(i)))
        .collect::<Option<_>>()?;
    Some(PointingBound {
        pointing_bound_rad: core::array::from_fn(|i| bounds[i].0),
        control_bound_rad: core::array::from_fn(|i| bounds[i].1),
        m_max_n_m: [m_max.x, m_max.y, m_max.z],
        knowledge: *knowledge,
        arw_rad_rt_s: arw,
        gyro_period_s: gyro_period,
        delay_s: delay,
        period_s: period,
        hold_factor: core::array::from_fn(|i| held[i].amplification),
    })
}

/// The diagonal of `inertia` (kg·m²), or None when it has products of inertia: the per-axis
/// loops of sec. 1.5 the bounds and the designs take are coupled there.
pub fn principal_moments(inertia: &nalgebra::Matrix3<f64>) -> Option<[f64; 3]> {
    let diagonal = (0..3).all(|i| (0..3).all(|j| i == j || inertia[(i, j)] == 0.0));
    diagonal.then(|| [inertia[(0, 0)], inertia[(1, 1)], inertia[(2, 2)]])
}

/// The longest command delay (s) `law` stands on a diagonal `inertia`: the least of the
/// axes' delay margins ([`lyra_controller::bounds::AxisLoop::delay_margin`]). None for a
/// coupled inertia.
pub fn delay_margin(
    law: &lyra_controller::ThreeAxisLaw,
    inertia: &nalgebra::Matrix3<f64>,
) -> Option<f64> {
    let moments = principal_moments(inertia)?;
    let (k_a, k_w) = lyra_controller::bounds::dcm_gains(law);
    Some(
        moments
            .iter()
            .map(|&inertia| lyra_controller::bounds::AxisLoop { inertia, k_a, k_w }.delay_margin())
            .fold(f64::INFINITY, f64::min),
    )
}

/// The longest control period (s) the hold's bound allows `law` on a diagonal `inertia` at the
/// command delay `delay` (s): the least 1/V(φ) over the axes (`lyra_controller::bounds`
/// held module). None where [`pointing_bound`] has no bound at any period.
pub fn longest_held_period(
    law: &lyra_controller::ThreeAxisLaw,
    inertia: &nalgebra::Matrix3<f64>,
    delay: f64,
) -> Option<f64> {
    use lyra_controller::bounds::AxisLoop;
    let moments = principal_moments(inertia)?;
    let (k_a, k_w) = lyra_controller::bounds::dcm_gains(law);
    (0..3)
        .map(|i| {
            let axis = AxisLoop {
                inertia: moments[i],
                k_a,
                k_w,
            };
            axis.held_norms(0.0, delay)
                .map(|n| 1.0 / n.command_variation)
        })
        .try_fold(f64::INFINITY, |least, p| p.map(|p| least.min(p)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tracker_zones::tests::tracker;
    use crate::sensors::Bright;

    fn gyro() -> GyroSpec {
        GyroSpec {
            rate_hz: 10.0,
            arw: 0.005_f64.to_radians() / 60.0,
            rrw: 0.02_f64.to_radians() / 3600.0 / 60.0,
            bias: Vector3::zeros(),
            scale_factor: Vector3::zeros(),
        }
    }

    /// With every tracker counted blinded the bound is propagation alone: δ is
    /// 3 √(3 (σ_θ² + σ_β² T² + σ_v² T + σ_u² T³/3)) at the run's last gyro sample, derived here
    /// from the random walks, not the filter, for a minute and for a run of 1e12 s (which the
    /// recursion, a step a gyro sample, could not fly); and the one interval it takes equals the
    /// recursion flown sample by sample on the minute, through the filter's own steps.
    #[test]
    fn with_every_tracker_blinded_the_bound_is_the_propagations_closed_form() {
        let gyro = gyro();
        let blinded = tracker(Vector3::z(), Bright::Inertial(Vector3::x()), 0.3);
        let (sigma_theta, sigma_beta) = (0.5_f64.to_radians(), 2.0_f64.to_radians() / 3600.0);
        let spec = Sensors {
            gyro: &gyro,
            trackers: std::slice::from_ref(&blinded),
            attitude_sigma: sigma_theta,
            bias_sigma: sigma_beta,
            kept_clear: &[],
        };
        let closed = |t: f64| {
            let per_axis = sigma_theta.powi(2)
                + sigma_beta.powi(2) * t * t
                + gyro.arw.powi(2) * t
                + gyro.rrw.powi(2) * t.powi(3) / 3.0;
            3.0 * (3.0 * per_axis).sqrt()
        };
        for duration in [60.0, 1e12] {
            let b = derived_bound(&spec, duration).unwrap();
            assert_eq!(b.trackers_blinded, vec![0]);
            assert!(b.trackers_counted.is_empty() && b.steady.is_none());
            assert!(
                (b.worst_t_s / duration - 1.0).abs() < 1e-12,
                "{}",
                b.worst_t_s
            );
            assert!(
                (b.delta_rad / closed(b.worst_t_s) - 1.0).abs() < 1e-12,
                "{duration}"
            );
        }
        let mut filter = Mekf::<KEPT_INTERVALS>::new(
            GyroNoise {
                arw: gyro.arw,
                rrw: gyro.rrw,
            },
            Estimate {
                t: 0.0,
                attitude: Attitude::identity(),
                bias: Vector3::zeros(),
                covariance: Mekf::<KEPT_INTERVALS>::diagonal_covariance(sigma_theta, sigma_beta),
            },
        )
        .unwrap();
        for k in 1..=600 {
            filter.propagate(k as f64 * 0.1, &Vector3::zeros()).unwrap();
        }
        let p = &filter.estimate().covariance;
        let stepped = 3.0 * (p[(0, 0)] + p[(1, 1)] + p[(2, 2)]).sqrt();
        let one = derived_bound(&spec, 60.0).unwrap().delta_rad;
        assert!(
            (one / stepped - 1.0).abs() < 1e-12,
            "{one} against {stepped}"
        );
    }
}
