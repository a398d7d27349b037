//! The desaturation run (chapter 4): the chapter-1 quaternion law tracks the planner's
//! attitude through three body-axis wheels while solar pressure (4.1) on the panels and the
//! gravity gradient drain the total momentum.
//!
//! The control is continuous (evaluated inside the right-hand side) and the loop is
//! integrated by the adaptive Dormand–Prince 5(4) pair, which lands exactly on every event:
//! recording instants, re-planning (every `replan_period`), regime switches (the orbit radius
//! crossing `regime_radius`, found by bisection on the orbit) and, in the gravity regime, the
//! orbit–Sun singularity guard (checked every [`GRAVITY_CHECK_S`]). A 26-day HEO run takes a few
//! tens of thousands of steps instead of the 2.3 million of a 1 s fixed step.

use crate::runner::Recording;
use lyra_controller::guidance::desaturation::{Geometry, Plan, Regime, Settings, Spacecraft};
use lyra_controller::solar_pressure::Panel;
use lyra_controller::{Attitude, BodyState, Reference, ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::{pack, unpack, RigidBody, StateVector};
use lyra_plant::env::orbit::{EarthOrbit, Orbit};
use lyra_plant::env::sun::SunModel;
use lyra_plant::env::torque::{GravityGradient, SolarPressureTorque, TorqueModel};
use lyra_plant::integrate::{rk4_step, DormandPrince, IntegrateError};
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

/// One interval with the Sun over θ_max.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Transient {
    /// Start, s (the first recorded sample over the limit).
    pub start_s: f64,
    /// Length, s (recorded samples over the limit × record period).
    pub duration_s: f64,
    /// Largest Sun angle seen, rad.
    pub peak_rad: f64,
    /// What preceded it: "plan" (a re-plan or regime switch within the previous record
    /// period, so a slew), or "tracking".
    pub after: &'static str,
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
    crate::runner::BASE_COLUMNS[..15]
        .iter()
        .chain(DESAT_COLUMNS.iter())
        .map(|c| c.to_string())
        .collect()
}

struct Loop<'a> {
    s: &'a DesatScenario,
    wheels: WheelArray,
    body: RigidBody,
    srp: SolarPressureTorque,
    gg: GravityGradient,
}

impl Loop<'_> {
    fn geometry(&self, t: f64) -> Geometry {
        Geometry {
            sun: self.s.sun.direction(t),
            sun_rate: self.s.sun.rate(t),
            position: self.s.orbit.position(t),
            velocity: self.s.orbit.velocity(t),
        }
    }

    fn reference(&self, plan: &Plan, t: f64, last: &Reference) -> Reference {
        plan.reference(t, &|t| self.geometry(t)).unwrap_or(*last)
    }

    /// M_ctrl, Ḣ and the external torque at (t, x).
    fn torques(&self, t: f64, x: &StateVector, reference: &Reference) -> [Vector3<f64>; 4] {
        let state = unpack(x);
        let m_ctrl = self
            .s
            .law
            .torque(&state, reference, &self.s.inertia, &Vector3::zeros())
            .m_ctrl;
        let mut rates = [0.0; 3];
        let momenta = [state.h.x, state.h.y, state.h.z];
        let hdot = self
            .wheels
            .realise(&m_ctrl, &state.w, &state.h, &momenta, 1.0, &mut rates)
            .hdot;
        let m_srp = self.srp.torque(t, &state.attitude, &state.w);
        let m_gg = if self.s.gravity_gradient {
            self.gg.torque(t, &state.attitude, &state.w)
        } else {
            Vector3::zeros()
        };
        [m_ctrl, hdot, m_srp, m_gg]
    }

    fn total_momentum(&self, x: &StateVector) -> Vector3<f64> {
        let BodyState { attitude, w, h } = unpack(x);
        attitude.to_inertial(&(self.s.inertia * w + h))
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

/// Run the scenario; `progress` gets the fraction done.
pub fn run(
    s: &DesatScenario,
    mut progress: impl FnMut(f64),
) -> Result<(Recording, DesatStats), DesatError> {
    let lp = Loop {
        s,
        wheels: s.wheels.clone(),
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
    let mut plan = Plan::make(
        &s.spacecraft,
        &s.settings,
        0.0,
        &lp.total_momentum(&x),
        &lp.geometry(0.0),
    );
    let count_plan = |plan: &Plan, stats: &mut DesatStats| {
        stats.plans += 1;
        if plan.regime == Regime::Gravity {
            stats.gravity_plans += 1;
        }
        if plan.skipped_singular {
            stats.gravity_skipped += 1;
        }
    };
    count_plan(&plan, &mut stats);
    let mut last_plan_t = 0.0;
    let mut next_replan = s.settings.replan_period;
    let mut reference = lp.reference(&plan, 0.0, &Reference::inertial(s.initial_attitude));
    let mut rec = Recording {
        columns: columns(),
        ..Default::default()
    };
    let mut next_record = 0.0;
    let mut next_orbit = s.orbit_period;
    let theta_max = s.settings.theta_max;
    let normal = s.spacecraft.mean_normal();
    let (mut over_s, mut in_transient, mut transient_start) = (0.0, false, 0.0);
    let record =
        |t: f64, x: &StateVector, plan: &Plan, reference: &Reference, rec: &mut Recording| {
            let [m_ctrl, _, m_srp, m_gg] = lp.torques(t, x, reference);
            let state = unpack(x);
            let k = lp.total_momentum(x);
            let sun = s.sun.direction(t);
            let k_sun = k.dot(&sun);
            let sun_angle = state.attitude.to_body(&sun).angle(&normal);
            let err = state.attitude.relative_to(&reference.attitude).angle();
            crate::runner::push_state_columns(&mut rec.data, t, &state, &m_ctrl, err);
            rec.data.extend_from_slice(&[
                k.x,
                k.y,
                k.z,
                k.norm(),
                state.h.norm(),
                k_sun,
                (k - sun.into_inner() * k_sun).norm(),
                sun_angle,
                if plan.regime == Regime::Gravity {
                    1.0
                } else {
                    0.0
                },
                m_srp.norm(),
                m_gg.norm(),
            ]);
            sun_angle
        };
    stats.initial_k_norm = lp.total_momentum(&x).norm();
    stats.initial_h_norm = s.initial_wheel_momentum.norm();
    loop {
        if t >= next_record - 1e-9 {
            let angle = record(t, &x, &plan, &reference, &mut rec);
            if angle > theta_max + SUN_ANGLE_TOLERANCE {
                over_s += s.record_period;
                if !in_transient {
                    in_transient = true;
                    transient_start = t;
                    stats.transients += 1;
                    let after_plan = t - last_plan_t <= s.record_period + 1e-9;
                    if !after_plan {
                        stats.transients_not_after_a_plan += 1;
                    }
                    stats.transient_log.push(Transient {
                        start_s: t,
                        duration_s: 0.0,
                        peak_rad: angle,
                        after: if after_plan { "plan" } else { "tracking" },
                    });
                }
                if let Some(last) = stats.transient_log.last_mut() {
                    last.duration_s += s.record_period;
                    last.peak_rad = last.peak_rad.max(angle);
                }
            } else if in_transient {
                in_transient = false;
                stats.longest_transient_s = stats.longest_transient_s.max(t - transient_start);
            }
            next_record += s.record_period;
            progress(t / s.duration);
        }
        if t >= next_orbit - 1e-9 {
            let k = lp.total_momentum(&x);
            let sun = s.sun.direction(t);
            stats.orbits.push(OrbitEnd {
                orbit: stats.orbits.len() + 1,
                t,
                k_norm: k.norm(),
                h_norm: unpack(&x).h.norm(),
                k_sun: k.dot(&sun),
                k_perp: (k - sun.into_inner() * k.dot(&sun)).norm(),
            });
            next_orbit += s.orbit_period;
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
        if plan.regime == Regime::Gravity
            && lyra_controller::guidance::desaturation::orbit_sun_frame(
                &lp.geometry(t),
                s.settings.singular_guard,
            )
            .is_none()
        {
            replan = true;
        }
        if replan {
            plan = Plan::make(
                &s.spacecraft,
                &s.settings,
                t,
                &lp.total_momentum(&x),
                &lp.geometry(t),
            );
            count_plan(&plan, &mut stats);
            last_plan_t = t;
        }
        let mut t_next = next_record.min(next_replan).min(next_orbit).min(s.duration);
        if let Some(c) = next_crossing.peek() {
            t_next = t_next.min(*c);
        }
        if plan.regime == Regime::Gravity {
            t_next = t_next.min(t + GRAVITY_CHECK_S);
        }
        reference = lp.reference(&plan, t, &reference);
        let held = reference;
        let mut rhs = |tt: f64, xx: &StateVector| {
            let r = lp.reference(&plan, tt, &held);
            let [_, hdot, m_srp, m_gg] = lp.torques(tt, xx, &r);
            lp.body.derivatives(xx, &hdot, &(m_srp + m_gg))
        };
        x = match s.integrator {
            DesatIntegrator::Adaptive { .. } => dp.integrate(&mut rhs, t, &x, t_next)?,
            DesatIntegrator::Rk4 { dt } => {
                let n = ((t_next - t) / dt).ceil().max(1.0) as u64;
                let h = (t_next - t) / n as f64;
                let mut y = x;
                for k in 0..n {
                    y = rk4_step(&mut rhs, t + k as f64 * h, &y, h);
                }
                rk4_steps += n;
                y
            }
        };
        lyra_plant::analytic::normalise_and_flush(&mut x);
        t = t_next;
    }
    if in_transient {
        stats.longest_transient_s = stats.longest_transient_s.max(t - transient_start);
    }
    let k = lp.total_momentum(&x);
    stats.final_k_norm = k.norm();
    stats.final_k_error = (k - s.settings.target).norm();
    stats.final_h_norm = unpack(&x).h.norm();
    stats.sun_over_limit_fraction = over_s / s.duration;
    stats.steps = dp.stats.accepted + rk4_steps;
    stats.rejected = dp.stats.rejected;
    stats.evaluations = dp.stats.evaluations + 4 * rk4_steps;
    stats.sim_wall_s = started.elapsed().as_secs_f64();
    Ok((rec, stats))
}

/// Write `timeseries.csv`, `summary.json` and the plots into `dir`, all or nothing.
pub fn write_outputs(
    dir: &std::path::Path,
    s: &DesatScenario,
    rec: &Recording,
    stats: &DesatStats,
) -> Result<(), String> {
    use std::fs;
    crate::output::all_or_nothing(dir, |partial| {
        fs::write(partial.join("timeseries.csv"), crate::output::csv(rec))
            .map_err(|e| e.to_string())?;
        let plots = if s.plots {
            crate::plots::desaturation(partial, rec, s.settings.theta_max)
                .unwrap_or_else(|e| vec![format!("skipped: {e}")])
        } else {
            Vec::new()
        };
        let summary = serde_json::json!({
            "scenario": s.name,
            "description": s.description,
            "lyra_version": env!("CARGO_PKG_VERSION"),
            "duration_s": s.duration,
            "orbit_period_s": s.orbit_period,
            "theta_max_rad": s.settings.theta_max,
            "desaturation": stats,
            "plots": plots,
        });
        let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
        fs::write(partial.join("summary.json"), json).map_err(|e| e.to_string())
    })
}
