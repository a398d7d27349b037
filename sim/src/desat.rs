//! The desaturation run (chapter 4): the chapter-1 quaternion law tracks the planner's
//! attitude through three body-axis wheels while solar pressure (4.1) on the panels and the
//! gravity gradient drain the total momentum.
//!
//! The control is continuous: the controller's sample step ([`ControllerStep`]) is evaluated
//! inside the right-hand side, with no hold. The loop is integrated by the adaptive
//! Dormand–Prince 5(4) pair, which lands exactly on every event: re-planning (every
//! `replan_period`), regime switches (the orbit radius crossing `regime_radius`, found by
//! bisection on the orbit), each orbit's end and, in the gravity regime, the orbit–Sun
//! singularity guard (its entries found by bisection too). A 26-day HEO run takes a few tens of
//! thousands of steps instead of the 2.3 million of a 1 s fixed step.
//!
//! Every plan change (and the start) is reached along a Sun-keeping turn (`reference.rs`, over
//! [`lyra_controller::guidance::desaturation::transition`]), so the Sun stays within θ_max
//! through re-plans and regime switches. The Sun angle is watched at the middle and the end of
//! every accepted step (`sun_watch.rs`); an excursion past θ_max + [`SUN_ANGLE_TOLERANCE`]
//! after the Sun was first inside is a violation.
//!
//! Recording instants are not events: rows come from the integrator's dense output, so the
//! steps do not depend on the recording period.

mod events;
mod reference;
mod sun_watch;

use crate::recording::{push_state_columns, Recording, Stream, BASE_COLUMNS};
use events::sign_changes;
use lyra_controller::guidance::desaturation::transition::TurnBudget;
use lyra_controller::guidance::desaturation::{Geometry, Plan, Regime, Settings, Spacecraft};
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::solar_pressure::Panel;
use lyra_controller::step::{ControllerStep, Guidance};
use lyra_controller::{Attitude, BodyState, ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::{pack, unpack, RigidBody, StateVector};
use lyra_plant::env::orbit::{EarthOrbit, Orbit};
use lyra_plant::env::sun::SunModel;
use lyra_plant::env::torque::{GravityGradient, SolarPressureTorque, TorqueModel};
use lyra_plant::integrate::{rk4_step, DormandPrince, IntegrateError, Step};
use nalgebra::{Matrix3, Vector3};
use reference::{geometry, PlanReference};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use sun_watch::SunWatch;
pub use sun_watch::{SunFigures, SunViolation, Transient};

/// The Sun angle counts as over θ_max beyond this margin, rad (0.1°): the tracking error of
/// the law along a turn, under the disturbance torques.
pub const SUN_ANGLE_TOLERANCE: f64 = 1.745_329_251_994_33e-3;

/// The scan step of the event searches (regime radius, singularity guard), s: at a 9000 km
/// perigee the orbit turns by under 2° in it, a tenth of the guard's 20° width.
const EVENT_SCAN_S: f64 = 30.0;

/// A validated desaturation scenario.
pub struct DesatScenario {
    /// Name (the output folder).
    pub name: String,
    /// One line.
    pub description: String,
    /// Length, s.
    pub duration: f64,
    /// The orbit's period, s.
    pub orbit_period: f64,
    /// Recording interval, s.
    pub record_period: f64,
    /// Write PNG plots.
    pub plots: bool,
    /// J, body axes (principal), kg·m².
    pub inertia: Matrix3<f64>,
    /// D at t = 0.
    pub initial_attitude: Attitude,
    /// ω at t = 0, rad/s.
    pub initial_rate: Vector3<f64>,
    /// H at t = 0, body axes, N·m·s.
    pub initial_wheel_momentum: Vector3<f64>,
    /// Three wheels along the body axes (no momentum limit: the run measures how much
    /// momentum is left, so nothing may clip it).
    pub wheels: WheelArray,
    /// The tracking law.
    pub law: ThreeAxisLaw,
    /// Panels for the exact SRP model.
    pub panels: Vec<Panel>,
    /// The Sun.
    pub sun: SunModel,
    /// The orbit.
    pub orbit: EarthOrbit,
    /// Earth's shadow on.
    pub eclipse: bool,
    /// Gravity-gradient torque on in the plant.
    pub gravity_gradient: bool,
    /// What the planner knows.
    pub spacecraft: Spacecraft,
    /// Planner settings.
    pub settings: Settings,
    /// How the loop is integrated.
    pub integrator: DesatIntegrator,
}

/// The integrator of a desaturation run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesatIntegrator {
    /// Dormand–Prince 5(4), landing on every event.
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step, s.
        max_step: f64,
    },
    /// Classical RK4 with steps of at most `dt` (each segment between events is cut into
    /// equal steps, so events are still landed on exactly).
    Rk4 {
        /// Largest step, s.
        dt: f64,
    },
}

/// The momenta at the end of one orbit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OrbitEnd {
    /// Orbit number (1-based).
    pub orbit: usize,
    /// Time, s.
    pub t: f64,
    /// |K|, N·m·s.
    pub k_norm: f64,
    /// |H|, N·m·s.
    pub h_norm: f64,
    /// (K, r_s), N·m·s.
    pub k_sun: f64,
    /// |K − (K, r_s) r_s|, N·m·s.
    pub k_perp: f64,
}

/// The quantity a desaturation run's planner drives down: |K − K0| in general; with the
/// high-orbit bias (sec. 4.8), the along-Sun part |(K − K0, r̂_s)|, which the bias drains by
/// leaving momentum perpendicular to the Sun (so |K| itself may grow).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Reduced {
    /// Its name, as printed.
    pub quantity: &'static str,
    /// At t = 0, N·m·s.
    pub initial: f64,
    /// At the run's end, N·m·s.
    pub r#final: f64,
}

impl Reduced {
    fn of(settings: &Settings, k: &Vector3<f64>, sun: &Vector3<f64>) -> (&'static str, f64) {
        let dk = k - settings.target;
        if settings.high_orbit_bias > 0.0 {
            ("|(K − K0, r_s)|", dk.dot(sun).abs())
        } else {
            ("|K − K0|", dk.norm())
        }
    }
}

/// Figures of one run (the `desaturation` part of `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct DesatStats {
    /// |K(0)| and |H(0)|, N·m·s.
    pub initial_k_norm: f64,
    /// |H(0)|.
    pub initial_h_norm: f64,
    /// Final |K|.
    pub final_k_norm: f64,
    /// Final |H|.
    pub final_h_norm: f64,
    /// Final |K − K0|.
    pub final_k_error: f64,
    /// What the planner drives down, at the start and at the end.
    pub reduced: Reduced,
    /// Each orbit's end.
    pub orbits: Vec<OrbitEnd>,
    /// The Sun's angle from the panels' mean normal, watched at the middle and the end of every
    /// accepted integration step: it does not depend on the recording period.
    pub sun: SunFigures,
    /// Sun-keeping turns begun (one per plan change that moves the attitude, and one from the
    /// start).
    pub turns: usize,
    /// The longest of them, s.
    pub longest_turn_s: f64,
    /// Plans made.
    pub plans: usize,
    /// Plans in the gravity regime.
    pub gravity_plans: usize,
    /// Times the gravity regime was due but skipped at the orbit–Sun singularity.
    pub gravity_skipped: usize,
    /// Accepted and rejected integrator steps, right-hand-side evaluations.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// RHS evaluations.
    pub evaluations: u64,
    /// Wall time of the loop, s.
    pub sim_wall_s: f64,
}

/// Chapter 4's output columns, after the runner's base columns up to `err_angle` (the loop has
/// no sampled Lyapunov function to record).
pub const DESAT_COLUMNS: [&str; 11] = [
    "k_x",
    "k_y",
    "k_z",
    "k_norm",
    "h_norm",
    "k_sun",
    "k_perp",
    "sun_angle",
    "regime",
    "m_srp_norm",
    "m_gg_norm",
];

/// Every output column of a desaturation run.
pub fn columns() -> Vec<String> {
    BASE_COLUMNS[..15]
        .iter()
        .chain(DESAT_COLUMNS.iter())
        .map(|c| c.to_string())
        .collect()
}

struct Loop<'a> {
    s: &'a DesatScenario,
    body: RigidBody,
    srp: SolarPressureTorque,
    gg: GravityGradient,
}

/// What the loop computes at one instant.
struct Torques {
    m_ctrl: Vector3<f64>,
    hdot: Vector3<f64>,
    m_srp: Vector3<f64>,
    m_gg: Vector3<f64>,
}

impl Loop<'_> {
    fn geometry(&self, t: f64) -> Geometry {
        geometry(&self.s.sun, &self.s.orbit, t)
    }

    /// The controller's sample (no hold: the wheels' momentum is unlimited here) and the
    /// external torques at (t, x).
    fn torques(&self, step: &ControllerStep, t: f64, x: &StateVector) -> Torques {
        let state = unpack(x);
        let mut rates = [0.0; 3];
        let momenta = [state.h.x, state.h.y, state.h.z];
        let (law, real) = step.sample(t, &state, &momenta, &Vector3::zeros(), &mut rates);
        let m_srp = self.srp.torque(t, &state.attitude, &state.w);
        let m_gg = if self.s.gravity_gradient {
            self.gg.torque(t, &state.attitude, &state.w)
        } else {
            Vector3::zeros()
        };
        Torques {
            m_ctrl: *law.m_ctrl(),
            hdot: real.hdot,
            m_srp,
            m_gg,
        }
    }

    fn rates(&self, step: &ControllerStep, t: f64, x: &StateVector) -> StateVector {
        let tq = self.torques(step, t, x);
        self.body.derivatives(x, &tq.hdot, &(tq.m_srp + tq.m_gg))
    }

    fn total_momentum(&self, x: &StateVector) -> Vector3<f64> {
        let BodyState { attitude, w, h } = unpack(x);
        attitude.to_inertial(&(self.s.inertia * w + h))
    }

    /// The Sun's angle from the panels' mean normal at (t, x), rad.
    fn sun_angle(&self, t: f64, x: &StateVector) -> f64 {
        let normal = self.s.spacecraft.mean_normal();
        unpack(x)
            .attitude
            .to_body(&self.s.sun.direction(t))
            .angle(&normal)
    }

    /// One row of [`columns`] at (t, x).
    fn record(
        &self,
        step: &ControllerStep,
        reference: &PlanReference,
        t: f64,
        x: &StateVector,
        rec: &mut Recording,
        stream: &mut Option<Stream>,
    ) -> bool {
        let tq = self.torques(step, t, x);
        let state = unpack(x);
        let k = self.total_momentum(x);
        let sun = self.s.sun.direction(t);
        let k_sun = k.dot(&sun);
        let err = state
            .attitude
            .relative_to(&reference.at(t).attitude)
            .angle();
        push_state_columns(&mut rec.data, t, &state, &tq.m_ctrl, err);
        rec.data.extend_from_slice(&[
            k.x,
            k.y,
            k.z,
            k.norm(),
            state.h.norm(),
            k_sun,
            (k - sun.into_inner() * k_sun).norm(),
            self.sun_angle(t, x),
            if reference.plan.regime == Regime::Gravity {
                1.0
            } else {
                0.0
            },
            tq.m_srp.norm(),
            tq.m_gg.norm(),
        ]);
        rec.commit_row(t >= self.s.duration - 1e-9, stream.as_mut())
    }
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DesatError {
    /// The integrator gave up.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrateError),
    /// The plant could not be built (a singular inertia, which validation refuses first).
    #[error("{0}")]
    Plant(#[from] lyra_plant::PlantError),
}

/// The turns a run began.
#[derive(Default)]
struct TurnLog {
    count: usize,
    longest_s: f64,
}

impl TurnLog {
    /// Counts the turn `reference` begins at t, if it begins one.
    fn see(&mut self, reference: &PlanReference, t: f64) {
        if let Some((start, end)) = reference.turning(t).filter(|(start, _)| *start == t) {
            self.count += 1;
            self.longest_s = self.longest_s.max(end - start);
        }
    }
}

/// Counts a plan in the run's figures.
fn count_plan(plan: &Plan, stats: &mut DesatStats) {
    stats.plans += 1;
    if plan.regime == Regime::Gravity {
        stats.gravity_plans += 1;
    }
    if plan.skipped_singular {
        stats.gravity_skipped += 1;
    }
}

/// The controller over the planner's reference. No hold: the wheels have no momentum limit
/// here, so the hold the limit plans for does not matter.
fn controller<'a>(s: &'a DesatScenario, reference: &'a PlanReference) -> ControllerStep<'a> {
    ControllerStep {
        guidance: Guidance::Track {
            law: &s.law,
            reference,
            fixed: None,
        },
        inertia: &s.inertia,
        wheels: &s.wheels,
        hold: 1.0,
    }
}

/// How a desaturation run ended; the recording holds every row up to it.
#[derive(Debug)]
pub enum DesatEnding {
    Complete,
    /// The integrator gave up from the state at `t` (s), the run's last row.
    Failed {
        t: f64,
        error: DesatError,
    },
    /// The interrupt flag was set (to `signal`) at `t` (s), the run's last row.
    Interrupted {
        t: f64,
        signal: usize,
    },
    /// The stream's sink refused a row (its owner holds the error); `t` (s) is the last row
    /// recorded.
    Unwritten {
        t: f64,
    },
}

/// Run the scenario; `progress` gets the fraction done. A failure is an error, and the records
/// go with it ([`run_keeping`] keeps them).
pub fn run(
    s: &DesatScenario,
    progress: impl FnMut(f64),
) -> Result<(Recording, DesatStats), DesatError> {
    let (rec, stats, ending) = run_keeping(s, None, None, progress)?;
    match ending {
        DesatEnding::Failed { error, .. } => Err(error),
        DesatEnding::Complete | DesatEnding::Interrupted { .. } | DesatEnding::Unwritten { .. } => {
            Ok((rec, stats))
        }
    }
}

/// [`run`], keeping what was recorded whatever the ending: an integrator that gives up, or
/// `interrupt` set to a nonzero value (checked between events, each a fraction of a second of
/// work), ends the run at the last state reached, which is its last row. Only a plant that
/// cannot be built is an error here. With a `stream`, every row goes to its sink as it is
/// recorded and memory keeps only some ([`crate::recording`]); a row the sink refuses ends the
/// run ([`DesatEnding::Unwritten`]).
pub fn run_keeping(
    s: &DesatScenario,
    interrupt: Option<&AtomicUsize>,
    mut stream: Option<Stream>,
    mut progress: impl FnMut(f64),
) -> Result<(Recording, DesatStats, DesatEnding), DesatError> {
    let mut ending = DesatEnding::Complete;
    let mut unwritten = false;
    let lp = Loop {
        s,
        body: RigidBody::new(s.inertia)?,
        srp: SolarPressureTorque {
            panels: s.panels.clone(),
            sun: s.sun,
            orbit: Box::new(s.orbit),
            eclipse: s.eclipse,
        },
        gg: GravityGradient {
            orbit: Box::new(s.orbit),
            inertia: s.inertia,
            mu: s.settings.mu,
        },
    };
    let started = Instant::now();
    let mut x = pack(
        &s.initial_attitude,
        &s.initial_rate,
        &s.initial_wheel_momentum,
    );
    let mut dp = match s.integrator {
        DesatIntegrator::Adaptive {
            rtol,
            atol,
            max_step,
        } => DormandPrince::new(rtol, atol, max_step),
        DesatIntegrator::Rk4 { .. } => DormandPrince::new(1e-8, 1e-10, 1.0),
    };
    dp.max_steps = 10_000_000;
    let mut rk4_steps = 0u64;
    let mut stats = DesatStats::default();
    let radius = |t: f64| s.orbit.position(t).norm() - s.settings.regime_radius;
    let radius_changes = sign_changes(radius, 0.0, s.duration, EVENT_SCAN_S);
    let crossings: Vec<f64> = radius_changes.iter().map(|(t, _)| *t).collect();
    let mut next_crossing = crossings.iter().copied().peekable();
    // Entries into the singularity guard (r_sat within `singular_guard` of ±r_s), where a
    // gravity plan gives way to a solar one: found exactly, so the orbit–Sun frame's rate is
    // bounded at the switch. Only the stretches inside the regime radius are searched.
    let guard = |t: f64| {
        let r = s.orbit.position(t);
        s.sun.direction(t).cross(&r).norm() / r.norm() - s.settings.singular_guard.sin()
    };
    let mut inside_from = (radius(0.0) < 0.0).then_some(0.0);
    let mut guard_entries = Vec::new();
    for &(t, inside) in radius_changes.iter().chain([(s.duration, false)].iter()) {
        match (inside_from, inside) {
            (None, true) => inside_from = Some(t),
            (Some(a), false) => {
                let found = sign_changes(guard, a, t, EVENT_SCAN_S);
                guard_entries.extend(found.iter().filter(|(_, inside)| *inside).map(|(t, _)| *t));
                inside_from = None;
            }
            _ => {}
        }
    }
    let mut next_guard = guard_entries.iter().copied().peekable();
    let mut t = 0.0;
    let plan = Plan::make(
        &s.spacecraft,
        &s.settings,
        0.0,
        &lp.total_momentum(&x),
        &lp.geometry(0.0),
    );
    count_plan(&plan, &mut stats);
    // Every plan change is reached along a Sun-keeping turn timed for these wheels.
    let budget = |k: &Vector3<f64>| TurnBudget {
        inertia: s.spacecraft.principal_inertia.max(),
        momentum: k.norm(),
        torque: s.wheels.guaranteed_torque(),
    };
    let mut reference = PlanReference::start(
        plan,
        s.initial_attitude,
        s.initial_rate,
        s.sun,
        s.orbit,
        &budget(&lp.total_momentum(&x)),
    );
    let mut next_replan = s.settings.replan_period;
    let mut rec = Recording::new(columns());
    let mut next_record = 0.0;
    let mut next_orbit = s.orbit_period;
    // A start with the Sun outside the limit is steered in by the first turn: until that turn
    // ends, an excursion is the start's, not a violation.
    let limit = s.settings.theta_max + SUN_ANGLE_TOLERANCE;
    let steer_until = match reference.turning(0.0) {
        Some((_, end)) if lp.sun_angle(0.0, &x) > limit => Some(end),
        _ => None,
    };
    let mut sun = SunWatch::new(s.settings.theta_max, SUN_ANGLE_TOLERANCE, steer_until);
    let mut turns = TurnLog::default();
    turns.see(&reference, 0.0);
    stats.initial_k_norm = lp.total_momentum(&x).norm();
    let (quantity, initial) =
        Reduced::of(&s.settings, &lp.total_momentum(&x), &s.sun.direction(0.0));
    stats.reduced = Reduced {
        quantity,
        initial,
        r#final: initial,
    };
    stats.initial_h_norm = s.initial_wheel_momentum.norm();
    {
        let step = controller(s, &reference);
        unwritten |= !lp.record(&step, &reference, 0.0, &x, &mut rec, &mut stream);
        let angle = lp.sun_angle(0.0, &x);
        sun.see(0.0, angle, 0.0, reference.turning(0.0).is_some());
        next_record += s.record_period;
    }
    loop {
        if t >= next_orbit - 1e-9 {
            let k = lp.total_momentum(&x);
            let sun_dir = s.sun.direction(t);
            stats.orbits.push(OrbitEnd {
                orbit: stats.orbits.len() + 1,
                t,
                k_norm: k.norm(),
                h_norm: unpack(&x).h.norm(),
                k_sun: k.dot(&sun_dir),
                k_perp: (k - sun_dir.into_inner() * k.dot(&sun_dir)).norm(),
            });
            next_orbit += s.orbit_period;
            // Each orbit's end is a row of its own, unless a recording instant fell on it.
            if rec.last_t != Some(t) {
                let step = controller(s, &reference);
                unwritten |= !lp.record(&step, &reference, t, &x, &mut rec, &mut stream);
            }
        }
        if t >= s.duration - 1e-9 {
            break;
        }
        if let Some(signal) = interrupt
            .map(|i| i.load(Ordering::Relaxed))
            .filter(|v| *v != 0)
        {
            ending = DesatEnding::Interrupted { t, signal };
            break;
        }
        let mut replan = false;
        if t >= next_replan - 1e-9 {
            replan = true;
            next_replan = t + s.settings.replan_period;
        }
        if next_crossing.peek().is_some_and(|c| t >= c - 1e-9) {
            next_crossing.next();
            replan = true;
            next_replan = t + s.settings.replan_period;
        }
        if reference.plan.regime == Regime::Gravity
            && lyra_controller::guidance::desaturation::orbit_sun_frame(
                &lp.geometry(t),
                s.settings.singular_guard,
            )
            .is_none()
        {
            replan = true;
        }
        if replan {
            let k = lp.total_momentum(&x);
            let plan = Plan::make(&s.spacecraft, &s.settings, t, &k, &lp.geometry(t));
            reference = reference.replan(plan, t, &budget(&k));
            count_plan(&reference.plan, &mut stats);
            turns.see(&reference, t);
        }
        let mut t_next = next_replan.min(next_orbit).min(s.duration);
        if let Some(c) = next_crossing.peek() {
            t_next = t_next.min(*c);
        }
        while next_guard.peek().is_some_and(|g| *g <= t + 1e-9) {
            next_guard.next();
        }
        if let Some(g) = next_guard
            .peek()
            .filter(|_| reference.plan.regime == Regime::Gravity)
        {
            t_next = t_next.min(*g);
        }
        // A turn's end is an event: the reference's third derivative jumps there.
        if let Some((_, end)) = reference.turning(t) {
            t_next = t_next.min(end);
        }
        reference.hold_plan_at(t);
        let step = controller(s, &reference);
        let mut rhs = |tt: f64, xx: &StateVector| lp.rates(&step, tt, xx);
        // Every accepted step: the Sun at its end, then the rows that fall within it.
        let mut on_step = |st: &Step<10>| {
            let mut x1 = st.x1;
            lyra_plant::analytic::normalise_and_flush(&mut x1);
            while next_record <= st.t1 + 1e-9 && next_record <= s.duration + 1e-9 {
                let mut xr = st.interpolate(next_record);
                lyra_plant::analytic::normalise_and_flush(&mut xr);
                unwritten |= !lp.record(&step, &reference, next_record, &xr, &mut rec, &mut stream);
                next_record += s.record_period;
                progress(next_record.min(s.duration) / s.duration);
            }
            let half = 0.5 * (st.t1 - st.t0);
            let mut mid = st.interpolate(st.t0 + half);
            lyra_plant::analytic::normalise_and_flush(&mut mid);
            for (tt, xx) in [(st.t0 + half, &mid), (st.t1, &x1)] {
                let turning = reference.turning(tt).is_some();
                sun.see(tt, lp.sun_angle(tt, xx), half, turning);
            }
        };
        x = match s.integrator {
            DesatIntegrator::Adaptive { .. } => {
                match dp.integrate_observed(&mut rhs, t, &x, t_next, &mut on_step) {
                    Ok(x) => x,
                    Err(e) => {
                        ending = DesatEnding::Failed { t, error: e.into() };
                        break;
                    }
                }
            }
            DesatIntegrator::Rk4 { dt } => {
                let n = ((t_next - t) / dt).ceil().max(1.0) as u64;
                let h = (t_next - t) / n as f64;
                let mut y = x;
                let mut f0 = rhs(t, &y);
                for k in 0..n {
                    let t0 = t + k as f64 * h;
                    let y1 = rk4_step(&mut rhs, t0, &y, h);
                    let t1 = if k + 1 == n { t_next } else { t0 + h };
                    let f1 = rhs(t1, &y1);
                    on_step(&Step {
                        t0,
                        x0: y,
                        f0,
                        t1,
                        x1: y1,
                        f1,
                    });
                    (y, f0) = (y1, f1);
                }
                rk4_steps += n;
                y
            }
        };
        lyra_plant::analytic::normalise_and_flush(&mut x);
        t = t_next;
        if unwritten {
            break;
        }
    }
    // The run's end is always a row.
    if rec.last_t != Some(t) && !unwritten {
        let step = controller(s, &reference);
        unwritten |= !lp.record(&step, &reference, t, &x, &mut rec, &mut stream);
    }
    if unwritten {
        ending = DesatEnding::Unwritten {
            t: rec.last_t.unwrap_or(t),
        };
    }
    stats.sun = sun.finish(t, s.duration);
    (stats.turns, stats.longest_turn_s) = (turns.count, turns.longest_s);
    let k = lp.total_momentum(&x);
    stats.final_k_norm = k.norm();
    stats.final_k_error = (k - s.settings.target).norm();
    stats.reduced.r#final = Reduced::of(&s.settings, &k, &s.sun.direction(t)).1;
    stats.final_h_norm = unpack(&x).h.norm();
    stats.steps = dp.stats.accepted + rk4_steps;
    stats.rejected = dp.stats.rejected;
    stats.evaluations = dp.stats.evaluations + 5 * rk4_steps;
    stats.sim_wall_s = started.elapsed().as_secs_f64();
    if matches!(ending, DesatEnding::Complete) {
        progress(1.0);
    }
    Ok((rec, stats, ending))
}
