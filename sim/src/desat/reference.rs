//! The desaturation loop's reference: the planner's attitude (chapter 4), reached after each
//! plan change along a Sun-keeping turn
//! ([`lyra_controller::guidance::desaturation::transition`]) from whatever the body followed
//! before, so the Sun stays inside θ_max through every re-plan and regime switch.

use lyra_controller::guidance::desaturation::transition::{SunKeepingTurn, TurnBudget};
use lyra_controller::guidance::desaturation::{Geometry, Plan};
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::{Attitude, Reference};
use lyra_plant::env::orbit::{EarthOrbit, Orbit};
use lyra_plant::env::sun::SunModel;
use nalgebra::Vector3;

/// The Sun and the orbit at t, as the planner sees them.
pub(crate) fn geometry(sun: &SunModel, orbit: &EarthOrbit, t: f64) -> Geometry {
    let (position, velocity) = orbit.state(t);
    Geometry {
        sun: sun.direction(t),
        sun_rate: sun.rate(t),
        position,
        velocity,
    }
}

/// The planner's reference between two events: the plan's attitude at t for the geometry then
/// (or the last reference, where the plan has none: the gravity regime's singularity), reached
/// along a Sun-keeping turn after a plan change.
#[derive(Clone, Debug)]
pub(crate) struct PlanReference {
    pub plan: Plan,
    /// The reference held where the plan has none.
    pub held: Reference,
    sun: SunModel,
    orbit: EarthOrbit,
    turn: Option<SunKeepingTurn>,
}

impl PlanReference {
    /// The first reference: from the attitude and rate (body axes, rad/s) at t = 0 to `plan`.
    pub fn start(
        plan: Plan,
        attitude: Attitude,
        rate: Vector3<f64>,
        sun: SunModel,
        orbit: EarthOrbit,
        budget: &TurnBudget,
    ) -> Self {
        let mut reference = Self {
            plan,
            held: Reference::inertial(attitude),
            sun,
            orbit,
            turn: None,
        };
        reference.held = reference.planned(0.0);
        let from = Reference {
            attitude,
            w: rate,
            dw: Vector3::zeros(),
        };
        reference.turn = reference.turn_from(&from, 0.0, budget);
        reference
    }

    /// The reference after a plan change at t: the new plan, reached from this reference
    /// (which may itself be turning).
    pub fn replan(&self, plan: Plan, t: f64, budget: &TurnBudget) -> Self {
        let now = self.at(t);
        let mut next = Self {
            plan,
            held: now,
            sun: self.sun,
            orbit: self.orbit,
            turn: None,
        };
        next.held = next.planned(t);
        next.turn = next.turn_from(&now, t, budget);
        next
    }

    fn turn_from(&self, from: &Reference, t: f64, budget: &TurnBudget) -> Option<SunKeepingTurn> {
        SunKeepingTurn::new(
            t,
            from,
            &|t| self.planned_attitude(t),
            &|t| self.sun.direction(t).into_inner(),
            budget,
        )
    }

    /// `planned(t).attitude`, without the rates a turn does not use (in the gravity regime
    /// they cost two more geometries).
    fn planned_attitude(&self, t: f64) -> Attitude {
        self.plan
            .attitude(t, &geometry(&self.sun, &self.orbit, t))
            .map_or(self.held.attitude, |(d, _)| Attitude::from_dcm(&d))
    }

    /// The plan's own reference at t, with no turn.
    fn planned(&self, t: f64) -> Reference {
        self.plan
            .reference(t, &|t| geometry(&self.sun, &self.orbit, t))
            .unwrap_or(self.held)
    }

    /// Holds the plan's reference at t for the stretch where the plan has none (the gravity
    /// regime near the orbit–Sun singularity).
    pub fn hold_plan_at(&mut self, t: f64) {
        self.held = self.planned(t);
    }

    /// The turn under way at t, if any: (start, end), s.
    pub fn turning(&self, t: f64) -> Option<(f64, f64)> {
        self.turn
            .as_ref()
            .filter(|turn| t < turn.end())
            .map(|turn| (turn.start, turn.end()))
    }
}

impl ReferenceGenerator for PlanReference {
    fn at(&self, t: f64) -> Reference {
        match &self.turn {
            Some(turn) if t < turn.end() => {
                turn.reference(t, &|t| self.planned_attitude(t), &|t| {
                    self.sun.direction(t).into_inner()
                })
            }
            _ => self.planned(t),
        }
    }
}
