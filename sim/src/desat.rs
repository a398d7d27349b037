//! Chapter 4's desaturation, flown by the one closed loop ([`crate::simulation`]): the
//! chapter-1 law tracks the planner's attitude through the wheels while solar pressure (4.1)
//! on the panels and the gravity gradient drain the total momentum K.
//!
//! - The planner is guidance acting at its events ([`DesatGuidance::at_sample`], at every
//!   control sample before the controller's): a re-plan every `replan_period`, on each crossing
//!   of `regime_radius` (the solar regime (4.4)–(4.9) outside it, the gravity regime inside),
//!   and where the gravity regime's orbit–Sun frame becomes singular. It plans from the
//!   momentum of the state the controller sees, the estimate on estimated knowledge.
//! - Every plan change (and the start) is reached along a Sun-keeping turn (`reference.rs`,
//!   over [`lyra_controller::guidance::desaturation::transition`]), so the Sun stays within
//!   θ_max through re-plans and regime switches.
//! - The Sun angle is watched at every control sample and every integration step
//!   ([`crate::observe::desat::DesatWatch`]); an excursion past θ_max +
//!   [`SUN_ANGLE_TOLERANCE`] after the Sun was first inside is a violation.
//! - Solar pressure and the gravity gradient act on the plant as its environment, so either
//!   plant flies it.

mod events;
pub(crate) mod guidance;
mod reference;
pub(crate) mod sun_watch;

pub use guidance::{DesatGuidance, PlanCounts};
use lyra_controller::guidance::desaturation::{Settings, Spacecraft};
use lyra_controller::solar_pressure::Panel;
use lyra_plant::env::orbit::EarthOrbit;
use lyra_plant::env::sun::SunModel;
use lyra_plant::env::torque::{GravityGradient, SolarPressureTorque};
use nalgebra::{Matrix3, Vector3};
pub use sun_watch::{SunFigures, SunViolation, Transient};

/// The Sun angle counts as over θ_max beyond this margin, rad (0.1°): the tracking error of
/// the law along a turn, under the disturbance torques.
pub const SUN_ANGLE_TOLERANCE: f64 = 1.745_329_251_994_33e-3;

/// A scenario's chapter-4 sections, validated: `[desaturation]`, `[orbit]`, `[sun]` and the
/// `[[panel]]`s.
#[derive(Clone, Debug)]
pub struct Desaturation {
    /// The orbit's period, s.
    pub orbit_period: f64,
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
    /// The knowledge bound δ of a run on estimated knowledge, rad: the law keeps the
    /// estimate's Sun within θ_max, so the true Sun stays within θ_max + δ while the attitude
    /// estimate is within δ of the truth, and the Sun limit watched is θ_max +
    /// [`SUN_ANGLE_TOLERANCE`] + δ. None: the controller sees the truth.
    pub knowledge_bound: Option<f64>,
    /// How δ was derived from the estimator, when the file did not give it.
    pub knowledge_derivation: Option<crate::knowledge_bound::DerivedBound>,
}

impl Desaturation {
    /// The Sun limit watched for violations, rad: θ_max + [`SUN_ANGLE_TOLERANCE`] + δ.
    pub fn sun_limit(&self) -> f64 {
        self.settings.theta_max + SUN_ANGLE_TOLERANCE + self.knowledge_bound.unwrap_or(0.0)
    }
}

impl Desaturation {
    /// Solar pressure on the panels (4.1).
    pub fn solar_pressure(&self) -> SolarPressureTorque {
        SolarPressureTorque {
            panels: self.panels.clone(),
            sun: self.sun,
            orbit: Box::new(self.orbit),
            eclipse: self.eclipse,
        }
    }

    /// The gravity gradient on a body of inertia `inertia` (kg·m²).
    pub fn gravity_gradient(&self, inertia: &Matrix3<f64>) -> GravityGradient {
        GravityGradient {
            orbit: Box::new(self.orbit),
            inertia: *inertia,
            mu: self.settings.mu,
        }
    }

    /// The Sun's angle from the panels' mean normal, rad, for the Sun along `sun_body` (body
    /// axes).
    pub fn sun_angle(&self, sun_body: &Vector3<f64>) -> f64 {
        sun_body.angle(&self.spacecraft.mean_normal())
    }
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
    /// The name and value of the reduced quantity for momentum `k` and the Sun along `sun`
    /// (both inertial).
    pub(crate) fn of(
        settings: &Settings,
        k: &Vector3<f64>,
        sun: &Vector3<f64>,
    ) -> (&'static str, f64) {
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
    /// The orbit's period, s.
    pub orbit_period_s: f64,
    /// θ_max, rad.
    pub theta_max_rad: f64,
    /// The knowledge bound δ the Sun limit allows for, rad (estimated knowledge only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knowledge_bound_rad: Option<f64>,
    /// How δ was derived from the estimator (absent when the file gave it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knowledge_bound_derivation: Option<crate::knowledge_bound::DerivedBound>,
    /// |K(0)|, N·m·s.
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
    /// The Sun's angle from the panels' mean normal, watched at every control sample and every
    /// integration step: it does not depend on the recording period.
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
}

/// Chapter 4's output columns, after the closed loop's own (the reference's columns).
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
