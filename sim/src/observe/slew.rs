//! The keep-out monitor: each user zone's least margin, violations, time near saddles, M_add
//! and the course of V (sec. 2.4), for `summary.json`.
//!
//! Margins are measured against the zones as the user gave them (not the planned, possibly
//! merged ones) at every control sample and at every integration step between samples.

use super::{Flow, Observer, SampleView};
use crate::control::{PlanSummary, Slew};
use lyra_controller::keepout::{KeepOutOutput, Region};
use lyra_controller::step::LawSample;
use lyra_controller::BodyState;
use lyra_plant::Plant;
use nalgebra::Vector3;

/// Time near a saddle above which a run is reported as having lingered there, s.
pub const LINGER_S: f64 = 50.0;

/// Figures of a slew (part of `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SlewStats {
    /// Per user zone: (name, least margin over the run in rad; negative means it was entered).
    pub min_margin_rad: Vec<(String, f64)>,
    /// Samples with the axis inside any user zone.
    pub violation_samples: u64,
    /// The first instant, at any integration step or sample, with the axis inside a user zone.
    pub first_violation: Option<Violation>,
    /// Time within the escape radius of a saddle, s.
    pub near_saddle_s: f64,
    /// True when that time exceeded [`LINGER_S`].
    pub lingered_near_saddle: bool,
    /// Time with M_add acting, s.
    pub m_add_active_s: f64,
    /// Largest rise of V between samples, J (≤ 0 means V never rose).
    pub lyapunov_max_rise: f64,
    /// Largest rise of V between samples while M_add was off, J.
    pub lyapunov_max_rise_without_m_add: f64,
    /// Largest V over the run divided by V(0).
    pub lyapunov_peak_over_initial: f64,
    /// Time after which the pointing error stays under 0.1°, s (None if it never does).
    pub converged_0p1deg_s: Option<f64>,
    /// The plan: heights, merges, saddles, warnings.
    pub plan: PlanSummary,
}

/// Whether the axis `n` (inertial) is within the escape radius of a saddle at `t`.
pub fn near_saddle(slew: &Slew, out: &KeepOutOutput, t: f64) -> bool {
    out.near_saddle.is_some()
        || slew.report.saddles.iter().any(|sd| {
            out.axis_inertial
                .dot(&sd.direction_at(t))
                .clamp(-1.0, 1.0)
                .acos()
                < slew.saddle_radius
        })
}

/// A user zone's region at time `t` (moving zones turn).
pub fn region_at(zone: &lyra_controller::keepout::plan::ZoneSpec, t: f64) -> Region {
    match &zone.motion {
        None => zone.region,
        Some(m) => zone.region.rotated(&m.at(t)),
    }
}

/// Where a keep-out guarantee first failed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Violation {
    /// Time, s.
    pub t: f64,
    /// The zone entered.
    pub zone: String,
    /// How deep the axis was then, rad (the least margin over the run is the deepest).
    pub depth_rad: f64,
}

/// Watches one slew.
pub struct SlewMonitor<'a> {
    slew: &'a Slew,
    /// The control period, s: each sample stands for this much time.
    period: f64,
    stats: SlewStats,
    v_prev: f64,
    v_peak: f64,
    last_above_0p1deg: Option<f64>,
}

impl<'a> SlewMonitor<'a> {
    /// A monitor of `slew`, sampled every `period` seconds.
    pub fn new(slew: &'a Slew, period: f64) -> Self {
        Self {
            slew,
            period,
            stats: SlewStats {
                min_margin_rad: slew
                    .user_zones
                    .iter()
                    .map(|z| (z.name.clone(), f64::INFINITY))
                    .collect(),
                lyapunov_max_rise: f64::NEG_INFINITY,
                lyapunov_max_rise_without_m_add: f64::NEG_INFINITY,
                plan: slew.plan_summary(),
                ..Default::default()
            },
            v_prev: f64::NAN,
            v_peak: 0.0,
            last_above_0p1deg: None,
        }
    }

    /// Lower each zone's least margin by the axis `n` (inertial) at `t`; true when `n` is
    /// inside any zone.
    fn margins(&mut self, t: f64, n: &Vector3<f64>) -> bool {
        let mut inside = false;
        for (z, (_, m)) in self
            .slew
            .user_zones
            .iter()
            .zip(self.stats.min_margin_rad.iter_mut())
        {
            let region = region_at(z, t);
            // A cone's margin falls as (n, h) rises: compare cosines, and take the arc cosine
            // only when the record is beaten.
            if let Region::Cone { axis, alpha, .. } = region {
                let cos_bound = (m.min(std::f64::consts::PI) + alpha).cos();
                if n.dot(&axis) <= cos_bound && m.is_finite() {
                    inside |= *m < 0.0 && n.dot(&axis) > alpha.cos();
                    continue;
                }
            }
            let margin = region.margin(n);
            *m = m.min(margin);
            inside |= margin < 0.0;
            if margin < 0.0 && self.stats.first_violation.is_none() {
                self.stats.first_violation = Some(Violation {
                    t,
                    zone: z.name.clone(),
                    depth_rad: -margin,
                });
            }
        }
        inside
    }

    /// The figures, complete: `v0` is V(0) (J).
    pub fn finish(mut self, v0: f64) -> SlewStats {
        self.stats.lingered_near_saddle = self.stats.near_saddle_s > LINGER_S;
        self.stats.lyapunov_peak_over_initial = self.v_peak / v0.max(f64::MIN_POSITIVE);
        self.stats
    }
}

impl Observer for SlewMonitor<'_> {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, _plant: &P) -> Flow {
        let LawSample::KeepOut(out) = at.law else {
            return Flow::Continue;
        };
        // The true axis: the law's is its estimate's when it flies on estimated knowledge.
        let inside = match at.knowledge {
            None => self.margins(at.t, &out.axis_inertial),
            Some(_) => {
                let n = at.state.attitude.to_inertial(&self.slew.law.body_axis);
                self.margins(at.t, &n)
            }
        };
        let st = &mut self.stats;
        st.violation_samples += inside as u64;
        if near_saddle(self.slew, out, at.t) {
            st.near_saddle_s += self.period;
        }
        let add_on = out.m_add.norm() > 0.0;
        if add_on {
            st.m_add_active_s += self.period;
        }
        if self.v_prev.is_finite() {
            let rise = out.lyapunov - self.v_prev;
            st.lyapunov_max_rise = st.lyapunov_max_rise.max(rise);
            if !add_on {
                st.lyapunov_max_rise_without_m_add = st.lyapunov_max_rise_without_m_add.max(rise);
            }
        }
        self.v_prev = out.lyapunov;
        self.v_peak = self.v_peak.max(out.lyapunov);
        if out.err_angle >= 0.1f64.to_radians() {
            self.last_above_0p1deg = Some(at.t);
        }
        if at.last {
            st.converged_0p1deg_s = (out.err_angle < 0.1f64.to_radians())
                .then(|| self.last_above_0p1deg.map_or(0.0, |t| t + self.period));
        }
        Flow::Continue
    }

    fn step(&mut self, t: f64, state: &BodyState) {
        let n = state.attitude.to_inertial(&self.slew.law.body_axis);
        self.margins(t, &n);
    }

    fn watches_steps(&self) -> bool {
        true
    }
}
