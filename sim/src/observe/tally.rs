//! The run's figures that every sample adds to (part of `summary.json`).

use super::{Flow, Observer, SampleView};
use crate::observe::slew::SlewStats;
use lyra_controller::step::LawSample;
use lyra_plant::Plant;

/// Counters and figures of one run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RunStats {
    /// Plant integration steps.
    pub steps: u64,
    /// Control samples taken.
    pub control_samples: u64,
    /// Wall time of the simulation loop alone, s.
    pub sim_wall_s: f64,
    /// `sim_wall_s / steps`, µs.
    pub us_per_step: f64,
    /// Samples where the torque limit acted.
    pub torque_saturation_samples: u64,
    /// Samples where a wheel was held at its momentum limit.
    pub momentum_saturation_samples: u64,
    /// Final attitude error, rad.
    pub final_err_angle_rad: f64,
    /// Largest attitude error, rad.
    pub max_err_angle_rad: f64,
    /// Final |ω_rel|, rad/s.
    pub final_w_rel_rad_s: f64,
    /// Initial and final Lyapunov function values, J.
    pub lyapunov_initial: f64,
    /// Final Lyapunov value, J.
    pub lyapunov_final: f64,
    /// Largest per-wheel |h_i| seen, N·m·s.
    pub max_wheel_momentum: f64,
    /// Largest |M_ctrl| the law asked for, N·m.
    pub max_requested_torque: f64,
    /// Samples where the law asked for more than the actuators' torque limit M0.
    pub torque_demand_over_limit_samples: u64,
    /// True when the run stopped early on its convergence rule.
    pub stopped_converged: bool,
    /// Keep-out slew figures (slews only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slew: Option<SlewStats>,
    /// The estimator's figures (estimated knowledge only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knowledge: Option<crate::knowledge::KnowledgeStats>,
    /// How the law's "auto" gains were chosen, and what they certify (those runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gain_design: Option<crate::control::GainDesign>,
    /// Chapter 4's figures (desaturation runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub desaturation: Option<crate::desat::DesatStats>,
}

/// The running figures. `if`, not f64::max, in these: the same for non-NaN values, and no
/// select chaining each sample's figure to the last one's on the loop's critical path.
#[derive(Clone, Copy, Debug)]
pub struct Tally {
    /// (M0)², N²·m²: demands above it count as over the limit.
    torque_limit2: f64,
    /// The smallest |q0| of a three-axis error: the largest error angle, taken once at the end.
    min_abs_q0: f64,
    /// The largest error angle of a slew, rad.
    max_axis_err: f64,
    /// Squared, so the square root is taken once, at the end.
    max_requested_torque2: f64,
    demand_over_limit: u64,
    torque_saturation: u64,
    momentum_saturation: u64,
    max_wheel_momentum: f64,
    lyapunov_initial: f64,
    /// At the last sample: error angle, |ω_rel|, V.
    last: Option<(f64, f64, f64)>,
    /// The start of the unbroken stretch of samples at a wheel limit that reaches the last
    /// sample, and whether the momentum limit acted in it.
    saturated_since: Option<(f64, bool)>,
}

impl Tally {
    /// A tally for wheels whose body torque limit is `torque_limit` (N·m).
    pub fn new(torque_limit: f64) -> Self {
        Self {
            torque_limit2: torque_limit * torque_limit,
            min_abs_q0: 1.0,
            max_axis_err: 0.0,
            max_requested_torque2: 0.0,
            demand_over_limit: 0,
            torque_saturation: 0,
            momentum_saturation: 0,
            max_wheel_momentum: 0.0,
            lyapunov_initial: 0.0,
            last: None,
            saturated_since: None,
        }
    }

    /// When the wheels went to a limit and stayed there up to the last sample taken (and
    /// whether it was their momentum limit); None when the last sample was within the limits.
    pub fn saturated_since(&self) -> Option<(f64, bool)> {
        self.saturated_since
    }

    /// Write the figures into `stats`.
    pub fn report(&self, stats: &mut RunStats) {
        stats.max_requested_torque = self.max_requested_torque2.sqrt();
        stats.torque_demand_over_limit_samples = self.demand_over_limit;
        stats.torque_saturation_samples = self.torque_saturation;
        stats.momentum_saturation_samples = self.momentum_saturation;
        stats.max_wheel_momentum = self.max_wheel_momentum;
        stats.lyapunov_initial = self.lyapunov_initial;
        // Each law fills only its own figure; the other stays at zero error.
        stats.max_err_angle_rad = self.max_axis_err.max(2.0 * self.min_abs_q0.min(1.0).acos());
        if let Some((err, w_rel, v)) = self.last {
            stats.final_err_angle_rad = err;
            stats.final_w_rel_rad_s = w_rel;
            stats.lyapunov_final = v;
        }
    }
}

impl Observer for Tally {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, _plant: &P) -> Flow {
        match at.law {
            LawSample::Track(out) => {
                // The pointing error is the truth's: on an estimate, the law's error composed
                // with the estimate's (the hot path of truth runs keeps the law's own q0).
                let abs_q0 = match at.knowledge {
                    None => out.error.q0().abs(),
                    Some(k) => out
                        .error
                        .compose(&at.state.attitude.relative_to(&k.estimate().attitude))
                        .q0()
                        .abs(),
                };
                if abs_q0 < self.min_abs_q0 {
                    self.min_abs_q0 = abs_q0;
                }
            }
            LawSample::KeepOut(out) => {
                let err = match at.knowledge {
                    None => out.err_angle,
                    Some(_) => at.figures().err_angle,
                };
                if err > self.max_axis_err {
                    self.max_axis_err = err;
                }
            }
        }
        let m_norm2 = at.law.m_ctrl().norm_squared();
        if m_norm2 > self.max_requested_torque2 {
            self.max_requested_torque2 = m_norm2;
        }
        self.demand_over_limit += (m_norm2 > self.torque_limit2) as u64;
        let saturation = at.real.saturation;
        self.torque_saturation += saturation.torque as u64;
        self.momentum_saturation += saturation.momentum as u64;
        self.saturated_since = match self.saturated_since {
            _ if !(saturation.torque || saturation.momentum) => None,
            None => Some((at.t, saturation.momentum)),
            Some((since, momentum)) => Some((since, momentum || saturation.momentum)),
        };
        for h in at.wheel_momenta {
            if h.abs() > self.max_wheel_momentum {
                self.max_wheel_momentum = h.abs();
            }
        }
        if at.k == 0 || at.last {
            let f = at.figures();
            if at.k == 0 {
                self.lyapunov_initial = f.lyapunov;
            }
            if at.last {
                self.last = Some((f.err_angle, f.w_rel.norm(), f.lyapunov));
            }
        }
        Flow::Continue
    }
}
