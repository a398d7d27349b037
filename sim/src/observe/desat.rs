//! The desaturation watch (chapter 4): the Sun's angle from the panels' mean normal at every
//! control sample and every integration step, and the momenta at each orbit's end.

use super::{Flow, Observer, SampleView};
use crate::desat::guidance::momentum;
use crate::desat::sun_watch::SunWatch;
use crate::desat::{DesatGuidance, DesatStats, OrbitEnd, Reduced};
use lyra_controller::BodyState;
use lyra_plant::Plant;
use nalgebra::{Matrix3, Vector3};

/// The momenta of one control sample: t (s), K (inertial) and |H| (N·m·s).
#[derive(Clone, Copy)]
struct Momenta {
    t: f64,
    k: Vector3<f64>,
    h_norm: f64,
}

/// Watches a desaturation run.
pub struct DesatWatch<'a> {
    guidance: &'a DesatGuidance,
    /// J of the momentum it reports, kg·m².
    inertia: Matrix3<f64>,
    sun: Option<SunWatch>,
    /// The last instant the Sun was watched, s.
    last_seen: f64,
    next_orbit: f64,
    last: Option<Momenta>,
    stats: DesatStats,
}

impl<'a> DesatWatch<'a> {
    /// A watch of the run `guidance` plans, reporting the momentum K = D(Jω + H) for J =
    /// `inertia`.
    pub fn new(guidance: &'a DesatGuidance, inertia: &Matrix3<f64>) -> Self {
        let d = &guidance.desat;
        Self {
            guidance,
            inertia: *inertia,
            sun: None,
            last_seen: 0.0,
            next_orbit: d.orbit_period,
            last: None,
            stats: DesatStats {
                orbit_period_s: d.orbit_period,
                theta_max_rad: d.settings.theta_max,
                knowledge_bound_rad: d.knowledge_bound,
                knowledge_bound_derivation: d.knowledge_derivation.clone(),
                ..DesatStats::default()
            },
        }
    }

    fn sun_angle(&self, t: f64, state: &BodyState) -> f64 {
        let d = &self.guidance.desat;
        d.sun_angle(&state.attitude.to_body(&d.sun.direction(t)))
    }

    /// The Sun at (t, state), standing for the time since the last instant watched.
    fn see_sun(&mut self, t: f64, state: &BodyState) {
        let angle = self.sun_angle(t, state);
        let turning = self.guidance.turning(t).is_some();
        let weight = t - self.last_seen;
        if let Some(sun) = &mut self.sun {
            sun.see(t, angle, weight, turning);
        }
        self.last_seen = t;
    }

    /// The orbit ends in (last sample, now]: K and |H| at each, linear between the two samples
    /// (the torques change K by under 1e-4 N·m·s over a sample).
    fn orbit_ends(&mut self, now: Momenta) {
        let Some(last) = self.last else { return };
        while self.next_orbit <= now.t + 1e-9 {
            let t = self.next_orbit;
            let s = if now.t > last.t {
                ((t - last.t) / (now.t - last.t)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let k = last.k + (now.k - last.k) * s;
            let sun = self.guidance.desat.sun.direction(t);
            let k_sun = k.dot(&sun);
            self.stats.orbits.push(OrbitEnd {
                orbit: self.stats.orbits.len() + 1,
                t,
                k_norm: k.norm(),
                h_norm: last.h_norm + (now.h_norm - last.h_norm) * s,
                k_sun,
                k_perp: (k - sun.into_inner() * k_sun).norm(),
            });
            self.next_orbit += self.guidance.desat.orbit_period;
        }
    }

    /// The run's figures, for a run of `duration` s (the share of it with the Sun over its
    /// limit).
    pub fn finish(self, duration: f64) -> DesatStats {
        let mut stats = self.stats;
        if let Some(sun) = self.sun {
            stats.sun = sun.finish(self.last_seen, duration);
        }
        let counts = self.guidance.counts();
        stats.plans = counts.plans;
        stats.gravity_plans = counts.gravity_plans;
        stats.gravity_skipped = counts.gravity_skipped;
        stats.turns = counts.turns;
        stats.longest_turn_s = counts.longest_turn_s;
        stats
    }
}

impl Observer for DesatWatch<'_> {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, _plant: &P) -> Flow {
        let d = &self.guidance.desat;
        let k = momentum(&self.inertia, at.state);
        let now = Momenta {
            t: at.t,
            k,
            h_norm: at.state.h.norm(),
        };
        let sun = d.sun.direction(at.t).into_inner();
        let (quantity, reduced) = Reduced::of(&d.settings, &k, &sun);
        if self.sun.is_none() {
            // A start with the Sun outside the limit is steered in by the first turn: until
            // that turn ends, an excursion is the start's, not a violation.
            let limit = d.sun_limit();
            let steer_until = match self.guidance.turning(at.t) {
                Some((_, end)) if self.sun_angle(at.t, at.state) > limit => Some(end),
                _ => None,
            };
            let mut watch = SunWatch::new(d.settings.theta_max, limit, steer_until);
            watch.see(
                at.t,
                self.sun_angle(at.t, at.state),
                0.0,
                self.guidance.turning(at.t).is_some(),
            );
            self.sun = Some(watch);
            self.last_seen = at.t;
            self.stats.initial_k_norm = k.norm();
            self.stats.initial_h_norm = now.h_norm;
            self.stats.reduced = Reduced {
                quantity,
                initial: reduced,
                r#final: reduced,
            };
        } else if at.t > self.last_seen {
            // A sample the last integration step ended at was watched there.
            self.see_sun(at.t, at.state);
        }
        self.orbit_ends(now);
        self.last = Some(now);
        self.stats.final_k_norm = k.norm();
        self.stats.final_k_error = (k - d.settings.target).norm();
        self.stats.final_h_norm = now.h_norm;
        self.stats.reduced.r#final = reduced;
        Flow::Continue
    }

    fn step(&mut self, t: f64, state: &BodyState) {
        if t > self.last_seen {
            self.see_sun(t, state);
        }
    }

    fn watches_steps(&self) -> bool {
        true
    }
}
