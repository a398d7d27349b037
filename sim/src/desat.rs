//! The desaturation run (chapter 4): the chapter-1 quaternion law tracks the planner's
//! attitude through three body-axis wheels while solar pressure (4.1) on the panels and the
//! gravity gradient drain the total momentum.
//!
//! The control is continuous: the controller's sample step ([`ControllerStep`]) is evaluated
//! inside the right-hand side, with no hold. The loop is integrated by the adaptive
//! Dormand–Prince 5(4) pair, which lands exactly on every event: re-planning (every
//! `replan_period`), regime switches (the orbit radius crossing `regime_radius`, found by
//! bisection on the orbit), each orbit's end and, in the gravity regime, the orbit–Sun
//! singularity guard (checked every [`GRAVITY_CHECK_S`]). A 26-day HEO run takes a few tens of
//! thousands of steps instead of the 2.3 million of a 1 s fixed step.
//!
//! Recording instants are not events: rows come from the integrator's dense output, so the
//! steps do not depend on the recording period. The Sun angle is watched at every accepted
//! step and at every recorded instant.

use crate::recording::{push_state_columns, Recording, BASE_COLUMNS};
use crate::sun_watch::SunWatch;
pub use crate::sun_watch::{SunFigures, Transient};
use lyra_controller::guidance::desaturation::{Geometry, Plan, Regime, Settings, Spacecraft};
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::solar_pressure::Panel;
use lyra_controller::step::{ControllerStep, Guidance};
use lyra_controller::{Attitude, BodyState, Reference, ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::{pack, unpack, RigidBody, StateVector};
use lyra_plant::env::orbit::{EarthOrbit, Orbit};
use lyra_plant::env::sun::SunModel;
use lyra_plant::env::torque::{GravityGradient, SolarPressureTorque, TorqueModel};
use lyra_plant::integrate::{rk4_step, DormandPrince, IntegrateError, Step};
use nalgebra::{Matrix3, Vector3};
use std::time::Instant;

/// The Sun angle counts as over θ_max beyond this margin, rad (0.01°): the steady tracking
/// error under the disturbance torques is about 0.001°.
pub const SUN_ANGLE_TOLERANCE: f64 = 1.745_329_251_994_33e-4;

/// How often the singularity guard is checked in the gravity regime, s.
pub const GRAVITY_CHECK_S: f64 = 60.0;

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
    /// Each orbit's end.
    pub orbits: Vec<OrbitEnd>,
    /// Fraction of recorded time with the Sun over θ_max from the mean normal.
    pub sun_over_limit_fraction: f64,
    /// Intervals with the Sun over θ_max (each starts at a plan change: a slew).
    pub transients: usize,
    /// The longest of them, s.
    pub longest_transient_s: f64,
    /// Of them, how many did not start within a record period after a plan change.
    pub transients_not_after_a_plan: usize,
    /// Each of them.
    pub transient_log: Vec<Transient>,
    /// The same figures watched at every accepted integration step instead of at the
    /// recorded instants: they do not depend on the recording period.
    pub sun_every_step: SunFigures,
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

/// The planner's reference between two events: the plan's attitude at t for the geometry
/// then, or the last reference where the plan has none (the gravity regime's singularity).
#[derive(Clone, Copy)]
struct PlanReference {
    plan: Plan,
    held: Reference,
    sun: SunModel,
    orbit: EarthOrbit,
}

fn geometry(sun: &SunModel, orbit: &EarthOrbit, t: f64) -> Geometry {
    Geometry {
        sun: sun.direction(t),
        sun_rate: sun.rate(t),
        position: orbit.position(t),
        velocity: orbit.velocity(t),
    }
}

impl ReferenceGenerator for PlanReference {
    fn at(&self, t: f64) -> Reference {
        self.plan
            .reference(t, &|t| geometry(&self.sun, &self.orbit, t))
            .unwrap_or(self.held)
    }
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
    ) {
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
    }
}

/// Times in (t0, t1] where the orbit radius crosses `radius`, by scanning at `step` and
/// bisecting each sign change to 1e-6 s.
fn radius_crossings(orbit: &EarthOrbit, radius: f64, t1: f64, step: f64) -> Vec<f64> {
    let f = |t: f64| orbit.position(t).norm() - radius;
    let mut out = Vec::new();
    let (mut a, mut fa) = (0.0, f(0.0));
    while a < t1 {
        let b = (a + step).min(t1);
        let fb = f(b);
        if (fa < 0.0) != (fb < 0.0) {
            let (mut lo, mut hi) = (a, b);
            while hi - lo > 1e-6 {
                let mid = 0.5 * (lo + hi);
                if (f(mid) < 0.0) == (fa < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(hi);
        }
        (a, fa) = (b, fb);
    }
    out
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum DesatError {
    /// The integrator gave up.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrateError),
    /// The plant could not be built (a singular inertia, which validation refuses first).
    #[error("{0}")]
    Plant(#[from] lyra_plant::PlantError),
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

/// Run the scenario; `progress` gets the fraction done.
pub fn run(
    s: &DesatScenario,
    mut progress: impl FnMut(f64),
) -> Result<(Recording, DesatStats), DesatError> {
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
    let crossings = radius_crossings(&s.orbit, s.settings.regime_radius, s.duration, 60.0);
    let mut next_crossing = crossings.iter().copied().peekable();
    let mut t = 0.0;
    let plan = Plan::make(
        &s.spacecraft,
        &s.settings,
        0.0,
        &lp.total_momentum(&x),
        &lp.geometry(0.0),
    );
    count_plan(&plan, &mut stats);
    let mut reference = PlanReference {
        plan,
        held: Reference::inertial(s.initial_attitude),
        sun: s.sun,
        orbit: s.orbit,
    };
    reference.held = reference.at(0.0);
    let mut last_plan_t = 0.0;
    let mut next_replan = s.settings.replan_period;
    let mut rec = Recording::new(columns());
    let mut next_record = 0.0;
    let mut next_orbit = s.orbit_period;
    let limit = s.settings.theta_max + SUN_ANGLE_TOLERANCE;
    let mut sun_recorded = SunWatch::new(limit, s.record_period);
    let mut sun_steps = SunWatch::new(limit, s.record_period);
    stats.initial_k_norm = lp.total_momentum(&x).norm();
    stats.initial_h_norm = s.initial_wheel_momentum.norm();
    {
        let step = controller(s, &reference);
        lp.record(&step, &reference, 0.0, &x, &mut rec);
        let angle = lp.sun_angle(0.0, &x);
        sun_recorded.see(0.0, angle, s.record_period, last_plan_t);
        sun_steps.see(0.0, angle, 0.0, last_plan_t);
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
            let recorded_at = rec.data.get(rec.data.len().wrapping_sub(rec.columns.len()));
            if recorded_at != Some(&t) {
                lp.record(&controller(s, &reference), &reference, t, &x, &mut rec);
            }
        }
        if t >= s.duration - 1e-9 {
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
            reference.plan = Plan::make(
                &s.spacecraft,
                &s.settings,
                t,
                &lp.total_momentum(&x),
                &lp.geometry(t),
            );
            count_plan(&reference.plan, &mut stats);
            last_plan_t = t;
        }
        let mut t_next = next_replan.min(next_orbit).min(s.duration);
        if let Some(c) = next_crossing.peek() {
            t_next = t_next.min(*c);
        }
        if reference.plan.regime == Regime::Gravity {
            t_next = t_next.min(t + GRAVITY_CHECK_S);
        }
        reference.held = reference.at(t);
        let step = controller(s, &reference);
        let mut rhs = |tt: f64, xx: &StateVector| lp.rates(&step, tt, xx);
        // Every accepted step: the Sun at its end, then the rows that fall within it.
        let mut on_step = |st: &Step<10>| {
            let mut x1 = st.x1;
            lyra_plant::analytic::normalise_and_flush(&mut x1);
            while next_record <= st.t1 + 1e-9 && next_record <= s.duration + 1e-9 {
                let mut xr = st.interpolate(next_record);
                lyra_plant::analytic::normalise_and_flush(&mut xr);
                lp.record(&step, &reference, next_record, &xr, &mut rec);
                let angle = lp.sun_angle(next_record, &xr);
                sun_recorded.see(next_record, angle, s.record_period, last_plan_t);
                next_record += s.record_period;
                progress(next_record.min(s.duration) / s.duration);
            }
            let angle = lp.sun_angle(st.t1, &x1);
            sun_steps.see(st.t1, angle, st.t1 - st.t0, last_plan_t);
        };
        x = match s.integrator {
            DesatIntegrator::Adaptive { .. } => {
                dp.integrate_observed(&mut rhs, t, &x, t_next, &mut on_step)?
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
    }
    // The run's end is always a row.
    let recorded_at = rec.data.get(rec.data.len().wrapping_sub(rec.columns.len()));
    if recorded_at != Some(&t) {
        lp.record(&controller(s, &reference), &reference, t, &x, &mut rec);
    }
    let recorded = sun_recorded.finish(t, s.duration);
    stats.sun_over_limit_fraction = recorded.over_limit_fraction;
    stats.transients = recorded.transients;
    stats.transients_not_after_a_plan = recorded.transients_not_after_a_plan;
    stats.longest_transient_s = recorded.longest_transient_s;
    stats.transient_log = recorded.log;
    stats.sun_every_step = sun_steps.finish(t, s.duration);
    let k = lp.total_momentum(&x);
    stats.final_k_norm = k.norm();
    stats.final_k_error = (k - s.settings.target).norm();
    stats.final_h_norm = unpack(&x).h.norm();
    stats.steps = dp.stats.accepted + rk4_steps;
    stats.rejected = dp.stats.rejected;
    stats.evaluations = dp.stats.evaluations + 5 * rk4_steps;
    stats.sim_wall_s = started.elapsed().as_secs_f64();
    progress(1.0);
    Ok((rec, stats))
}
