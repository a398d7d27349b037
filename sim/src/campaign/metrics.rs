//! What a campaign measures of each run: the closed loop's figures (the same reductions
//! `python/lyra_dask` applies to the FMUs' outputs) or a desaturation run's, in the order of
//! `runs.csv`'s columns.

use crate::desat::DesatStats;
use crate::observe::tally::RunStats;
use crate::recording::Recording;
use nalgebra::Vector3;

/// Per-run figures, computed from the recorded samples (every control sample), the same
/// reductions `python/lyra_dask` applies to the FMUs' outputs; the keep-out and knowledge
/// figures are the run's monitors' (every integration step, every gyro sample).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Attitude error at the end, rad.
    pub final_err_angle_rad: f64,
    /// Largest attitude error, rad.
    pub max_err_angle_rad: f64,
    /// |ω| at the end, rad/s.
    pub final_rate_rad_s: f64,
    /// Largest |H_i| over the body axes, N·m·s.
    pub max_wheel_momentum: f64,
    /// Largest |M_ctrl| the law asked for, N·m.
    pub max_requested_torque: f64,
    /// Last time the error rose above 1°, s (NaN if it never settles).
    pub settle_1deg_s: f64,
    /// Keep-out slews: the least margin to any zone over the run, rad (negative: inside);
    /// NaN for other runs.
    pub min_zone_margin_rad: f64,
    /// Route imaging: the largest distance of the boresight's ground point from the route
    /// point, m; NaN for other runs.
    pub max_route_deviation_m: f64,
    /// Keep-out slews: the samples at which the axis was inside a zone (the monitor checks
    /// every integration step); NaN for other runs.
    pub zone_violation_samples: f64,
    /// Estimated knowledge: the largest estimation error after the first tracker sample, rad
    /// (the run's `knowledge` in `summary.json`, over every gyro sample); NaN on the truth.
    pub max_est_err_rad: f64,
    /// Estimated knowledge: the RMS estimation error after the first tracker sample, rad; NaN
    /// on the truth.
    pub rms_est_err_rad: f64,
    /// Estimated knowledge: the fraction of the trackers' sample epochs at which an exclusion
    /// blinded them; NaN on the truth.
    pub tracker_blinded_fraction: f64,
    /// Estimated knowledge: the least margin of any tracker's boresight to its nearest
    /// exclusion cone over the recorded samples, rad (negative: it was inside one); NaN on the
    /// truth and where no tracker has exclusions.
    pub min_tracker_margin_rad: f64,
}

/// The metric names, in [`Metrics`] order (the columns of `runs.csv`). The first six are
/// what every run has, and what `python/lyra_dask` computes from the FMUs; then the keep-out
/// and route runs' own three, and estimated knowledge's four.
pub const METRICS: [&str; 13] = [
    "final_err_angle_rad",
    "max_err_angle_rad",
    "final_rate_rad_s",
    "max_wheel_momentum",
    "max_requested_torque",
    "settle_1deg_s",
    "min_zone_margin_rad",
    "max_route_deviation_m",
    "zone_violation_samples",
    "max_est_err_rad",
    "rms_est_err_rad",
    "tracker_blinded_fraction",
    "min_tracker_margin_rad",
];

impl Metrics {
    /// The figures of one run: from its recording (every sample is recorded), except the
    /// least zone margin, which is the keep-out monitor's (every integration step).
    pub(super) fn from_run(rec: &Recording, stats: &RunStats) -> Self {
        let col = |n: &str| rec.column(n).unwrap_or_default();
        let (t, err) = (col("t"), col("err_angle"));
        let (wx, wy, wz) = (col("w_x"), col("w_y"), col("w_z"));
        let (hx, hy, hz) = (col("h_x"), col("h_y"), col("h_z"));
        let (mx, my, mz) = (col("m_ctrl_x"), col("m_ctrl_y"), col("m_ctrl_z"));
        let last = t.len().saturating_sub(1);
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        Self {
            final_err_angle_rad: err.get(last).copied().unwrap_or(f64::NAN),
            max_err_angle_rad: max(&err),
            final_rate_rad_s: Vector3::new(wx[last], wy[last], wz[last]).norm(),
            max_wheel_momentum: (0..t.len())
                .map(|i| hx[i].abs().max(hy[i].abs()).max(hz[i].abs()))
                .fold(0.0, f64::max),
            max_requested_torque: (0..t.len())
                .map(|i| Vector3::new(mx[i], my[i], mz[i]).norm())
                .fold(0.0, f64::max),
            settle_1deg_s: crate::recording::settling_time(&t, &err, 1f64.to_radians())
                .unwrap_or(f64::NAN),
            min_zone_margin_rad: stats.slew.as_ref().map_or(f64::NAN, |slew| {
                slew.min_margin_rad
                    .iter()
                    .map(|(_, m)| *m)
                    .fold(f64::NAN, f64::min)
            }),
            max_route_deviation_m: match (rec.column("dev_along_m"), rec.column("dev_cross_m")) {
                (Some(a), Some(c)) => a
                    .iter()
                    .zip(&c)
                    .map(|(a, c)| a.hypot(*c))
                    .filter(|d| d.is_finite())
                    .fold(f64::NAN, f64::max),
                _ => f64::NAN,
            },
            zone_violation_samples: stats
                .slew
                .as_ref()
                .map_or(f64::NAN, |slew| slew.violation_samples as f64),
            max_est_err_rad: stats
                .knowledge
                .as_ref()
                .map_or(f64::NAN, |k| k.max_est_err_rad),
            rms_est_err_rad: stats
                .knowledge
                .as_ref()
                .map_or(f64::NAN, |k| k.rms_est_err_rad),
            tracker_blinded_fraction: stats.knowledge.as_ref().map_or(f64::NAN, |k| {
                let epochs = k.blinded_samples + k.tracker_samples + k.refused_samples;
                match epochs {
                    0 => f64::NAN,
                    n => k.blinded_samples as f64 / n as f64,
                }
            }),
            min_tracker_margin_rad: rec
                .columns
                .iter()
                .filter(|c| c.starts_with("st") && c.ends_with("_margin_rad"))
                .flat_map(|c| col(c))
                .filter(|m| !m.is_nan())
                .fold(f64::NAN, f64::min),
        }
    }

    /// The values in [`METRICS`] order.
    pub fn values(&self) -> [f64; 13] {
        [
            self.final_err_angle_rad,
            self.max_err_angle_rad,
            self.final_rate_rad_s,
            self.max_wheel_momentum,
            self.max_requested_torque,
            self.settle_1deg_s,
            self.min_zone_margin_rad,
            self.max_route_deviation_m,
            self.zone_violation_samples,
            self.max_est_err_rad,
            self.rms_est_err_rad,
            self.tracker_blinded_fraction,
            self.min_tracker_margin_rad,
        ]
    }
}

/// A desaturation run's figures (chapter 4): how far the momentum came down, and how well the
/// Sun was kept inside its cone.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct DesatMetrics {
    /// |K|, the total angular momentum, at the end, N·m·s.
    pub final_k_norm: f64,
    /// |H|, the wheels' momentum, at the end, N·m·s.
    pub final_h_norm: f64,
    /// |K − K_target| at the end, N·m·s.
    pub final_k_error: f64,
    /// The largest Sun angle from the panels' mean normal after the start, rad.
    pub max_sun_angle_rad: f64,
    /// The fraction of the run's time with the Sun past its limit.
    pub sun_over_limit_fraction: f64,
    /// 1 if the Sun left its limit once inside it (a violation: `lyra run` exits with 3), else 0.
    pub sun_violation: f64,
}

/// The desaturation metric names, in [`DesatMetrics`] order.
pub const DESAT_METRICS: [&str; 6] = [
    "final_k_norm",
    "final_h_norm",
    "final_k_error",
    "max_sun_angle_rad",
    "sun_over_limit_fraction",
    "sun_violation",
];

impl DesatMetrics {
    pub(super) fn from_run(stats: &DesatStats) -> Self {
        Self {
            final_k_norm: stats.final_k_norm,
            final_h_norm: stats.final_h_norm,
            final_k_error: stats.final_k_error,
            max_sun_angle_rad: stats.sun.max_angle_after_start_rad,
            sun_over_limit_fraction: stats.sun.over_limit_fraction,
            sun_violation: f64::from(u8::from(stats.sun.violation.is_some())),
        }
    }

    /// The values in [`DESAT_METRICS`] order.
    pub fn values(&self) -> [f64; 6] {
        [
            self.final_k_norm,
            self.final_h_norm,
            self.final_k_error,
            self.max_sun_angle_rad,
            self.sun_over_limit_fraction,
            self.sun_violation,
        ]
    }
}

/// One run's figures, by the loop it ran in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunMetrics {
    /// Chapters 1–3.
    ClosedLoop(Metrics),
    /// Chapter 4.
    Desaturation(DesatMetrics),
}

impl RunMetrics {
    /// The values in the order of the loop's metric names ([`METRICS`] or [`DESAT_METRICS`]).
    pub fn values(&self) -> Vec<f64> {
        match self {
            RunMetrics::ClosedLoop(m) => m.values().to_vec(),
            RunMetrics::Desaturation(m) => m.values().to_vec(),
        }
    }
}
