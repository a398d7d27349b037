//! The desaturation planner as guidance (chapter 4): the reference the law tracks, and the
//! events at which it is re-planned from the momentum the controller sees.

use super::events::sign_changes;
use super::reference::{geometry, PlanReference};
use super::{Desaturation, DESAT_COLUMNS};
use lyra_controller::guidance::desaturation::transition::TurnBudget;
use lyra_controller::guidance::desaturation::{orbit_sun_frame, Plan, Regime};
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::{BodyState, Reference, WheelArray};
use lyra_plant::env::orbit::Orbit;
use lyra_plant::env::torque::{GravityGradient, SolarPressureTorque, TorqueModel};
use nalgebra::{Matrix3, Vector3};
use std::sync::{Mutex, MutexGuard};

/// What the planner did over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanCounts {
    /// Plans made.
    pub plans: usize,
    /// Plans in the gravity regime.
    pub gravity_plans: usize,
    /// Times the gravity regime was due but skipped at the orbit–Sun singularity.
    pub gravity_skipped: usize,
    /// Sun-keeping turns begun.
    pub turns: usize,
    /// The longest of them, s.
    pub longest_turn_s: f64,
}

impl PlanCounts {
    fn count(&mut self, reference: &PlanReference, t: f64) {
        self.plans += 1;
        if reference.plan.regime == Regime::Gravity {
            self.gravity_plans += 1;
        }
        if reference.plan.skipped_singular {
            self.gravity_skipped += 1;
        }
        if let Some((start, end)) = reference.turning(t).filter(|(start, _)| *start == t) {
            self.turns += 1;
            self.longest_turn_s = self.longest_turn_s.max(end - start);
        }
    }
}

/// The planner's state between events.
struct Planning {
    reference: PlanReference,
    next_replan: f64,
    /// The next crossing of the regime radius, s.
    next_crossing: Option<f64>,
    counts: PlanCounts,
}

/// The desaturation planner: a [`ReferenceGenerator`] for the tracking law, re-planned at its
/// events by [`Self::at_sample`].
///
/// The reference changes only there, at a control sample before the controller's own, so a
/// `Mutex` holds the plan: the loop's controller step keeps a shared borrow of the reference
/// for the whole run.
pub struct DesatGuidance {
    /// The chapter's sections.
    pub desat: Desaturation,
    /// The controller's model of J, kg·m² (the momentum it plans from).
    inertia: Matrix3<f64>,
    /// The torque the wheels give in every direction, N·m (what a turn is timed for).
    torque: f64,
    /// The regime radius's crossings in the first orbit, s: the two-body orbit repeats them
    /// every period.
    crossings: Vec<f64>,
    /// The plant's torques, for the recorded columns.
    srp: SolarPressureTorque,
    gg: GravityGradient,
    planning: Mutex<Planning>,
}

impl DesatGuidance {
    /// The planner and its first plan, made at t = 0 from the start's momentum (attitude,
    /// body rate and wheel momentum H, body axes), with the first turn from that attitude;
    /// the regime radius's crossings are found over the first orbit.
    pub fn new(
        desat: Desaturation,
        inertia: &Matrix3<f64>,
        wheels: &WheelArray,
        start: &BodyState,
    ) -> Self {
        let torque = wheels.guaranteed_torque();
        let srp = desat.solar_pressure();
        let gg = desat.gravity_gradient(inertia);
        let k = momentum(inertia, start);
        let plan = Plan::make(
            &desat.spacecraft,
            &desat.settings,
            0.0,
            &k,
            &geometry(&desat.sun, &desat.orbit, 0.0),
        );
        let reference = PlanReference::start(
            plan,
            start.attitude,
            start.w,
            desat.sun,
            desat.orbit,
            &budget(&desat, torque, &k),
        );
        let mut counts = PlanCounts::default();
        counts.count(&reference, 0.0);
        let radius = |t: f64| desat.orbit.position(t).norm() - desat.settings.regime_radius;
        let crossings = sign_changes(radius, 0.0, desat.orbit_period, EVENT_SCAN_S);
        let planning = Planning {
            next_replan: desat.settings.replan_period,
            next_crossing: next_crossing(&crossings, desat.orbit_period, 0.0),
            reference,
            counts,
        };
        Self {
            crossings,
            inertia: *inertia,
            torque,
            srp,
            gg,
            planning: Mutex::new(planning),
            desat,
        }
    }

    fn planning(&self) -> MutexGuard<'_, Planning> {
        // Nothing panics while the lock is held, so a poisoned lock still holds a whole plan.
        self.planning.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// At each control sample t (s), before the controller's: re-plans from the momentum of
    /// `seen` (the state the controller knows) when an event is due — the re-plan period, a
    /// crossing of the regime radius, or the gravity regime's orbit–Sun singularity.
    pub fn at_sample(&self, t: f64, seen: &BodyState) {
        let desat = &self.desat;
        let mut p = self.planning();
        let mut replan = false;
        if t >= p.next_replan - 1e-9 {
            replan = true;
            p.next_replan = t + desat.settings.replan_period;
        }
        // A crossing is due at the first sample at or after it.
        if p.next_crossing.is_some_and(|c| t >= c - 1e-9) {
            p.next_crossing = next_crossing(&self.crossings, desat.orbit_period, t + 1e-9);
            replan = true;
            p.next_replan = t + desat.settings.replan_period;
        }
        if p.reference.plan.regime == Regime::Gravity
            && orbit_sun_frame(
                &geometry(&desat.sun, &desat.orbit, t),
                desat.settings.singular_guard,
            )
            .is_none()
        {
            replan = true;
        }
        if replan {
            let k = momentum(&self.inertia, seen);
            let geometry = geometry(&desat.sun, &desat.orbit, t);
            let plan = Plan::make(&desat.spacecraft, &desat.settings, t, &k, &geometry);
            let mut next = p.reference.replan(plan, t, &budget(desat, self.torque, &k));
            next.hold_plan_at(t);
            p.counts.count(&next, t);
            p.reference = next;
        }
    }

    /// The Sun-keeping turn under way at t, if any: (start, end), s.
    pub fn turning(&self, t: f64) -> Option<(f64, f64)> {
        self.planning().reference.turning(t)
    }

    /// What the planner did so far.
    pub fn counts(&self) -> PlanCounts {
        self.planning().counts
    }
}

/// K = D(Jω + H), inertial, N·m·s.
pub(crate) fn momentum(inertia: &Matrix3<f64>, state: &BodyState) -> Vector3<f64> {
    state.attitude.to_inertial(&(inertia * state.w + state.h))
}

/// The scan step of the regime radius's crossings, s: at a 9000 km perigee the orbit turns
/// by under 2° in it.
const EVENT_SCAN_S: f64 = 30.0;

/// The first of `crossings` (in the first orbit, s), repeated every `period` (s), after
/// `after` (s).
fn next_crossing(crossings: &[f64], period: f64, after: f64) -> Option<f64> {
    let orbit = (after / period).floor();
    [orbit, orbit + 1.0]
        .iter()
        .flat_map(|k| crossings.iter().map(move |c| c + k * period))
        .find(|c| *c > after)
}

/// A turn timed for these wheels and momentum k.
fn budget(desat: &Desaturation, torque: f64, k: &Vector3<f64>) -> TurnBudget {
    TurnBudget {
        inertia: desat.spacecraft.principal_inertia.max(),
        momentum: k.norm(),
        torque,
    }
}

impl ReferenceGenerator for DesatGuidance {
    fn at(&self, t: f64) -> Reference {
        self.planning().reference.at(t)
    }

    fn columns(&self) -> Vec<String> {
        DESAT_COLUMNS.iter().map(|c| c.to_string()).collect()
    }

    fn record(&self, t: f64, state: &BodyState, out: &mut Vec<f64>) {
        let desat = &self.desat;
        let k = momentum(&self.inertia, state);
        let sun = desat.sun.direction(t);
        let k_sun = k.dot(&sun);
        let m_srp = self.srp.torque(t, &state.attitude, &state.w);
        let m_gg = if desat.gravity_gradient {
            self.gg.torque(t, &state.attitude, &state.w)
        } else {
            Vector3::zeros()
        };
        let gravity = self.planning().reference.plan.regime == Regime::Gravity;
        out.extend_from_slice(&[
            k.x,
            k.y,
            k.z,
            k.norm(),
            state.h.norm(),
            k_sun,
            (k - sun.into_inner() * k_sun).norm(),
            desat.sun_angle(&state.attitude.to_body(&sun)),
            if gravity { 1.0 } else { 0.0 },
            m_srp.norm(),
            m_gg.norm(),
        ]);
    }
}
