//! What a run controls by: a chapter-1 law tracking a reference, a planned chapter-2
//! keep-out slew with the zones as the user gave them, or chapter 4's desaturation planner.

use crate::desat::DesatGuidance;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::keepout::plan::gains::ChosenGains;
use lyra_controller::keepout::plan::{PlanReport, ZoneSpec};
use lyra_controller::keepout::KeepOutLaw;
use lyra_controller::step::{ControllerStep, Guidance};
use lyra_controller::{ThreeAxisLaw, WheelArray};
use nalgebra::Matrix3;

/// The law and its reference.
pub enum Control {
    /// A chapter-1 tracking law following a three-axis reference.
    ThreeAxis {
        /// The law.
        law: ThreeAxisLaw,
        /// The reference.
        reference: Box<dyn ReferenceGenerator>,
    },
    /// A chapter-2 keep-out slew.
    Slew(Box<Slew>),
    /// Chapter 4's desaturation: a chapter-1 law tracking the planner's attitude.
    Desaturation {
        /// The law.
        law: ThreeAxisLaw,
        /// The planner, re-planning at its events.
        guidance: Box<DesatGuidance>,
    },
}

impl Control {
    /// The controller's sample step over this control, for J, the wheels and the hold (s).
    pub fn step<'a>(
        &'a self,
        inertia: &'a Matrix3<f64>,
        wheels: &'a WheelArray,
        hold: f64,
    ) -> ControllerStep<'a> {
        let guidance = match self {
            Control::ThreeAxis { law, reference } => Guidance::track(law, reference.as_ref()),
            Control::Slew(slew) => Guidance::KeepOut(&slew.law),
            Control::Desaturation { law, guidance } => Guidance::track(law, guidance.as_ref()),
        };
        ControllerStep {
            guidance,
            inertia,
            wheels,
            hold,
        }
    }

    /// The slew, if this is one.
    pub fn slew(&self) -> Option<&Slew> {
        match self {
            Control::Slew(s) => Some(s),
            Control::ThreeAxis { .. } | Control::Desaturation { .. } => None,
        }
    }

    /// The three-axis reference the law tracks, if it tracks one.
    pub fn reference(&self) -> Option<&dyn ReferenceGenerator> {
        match self {
            Control::ThreeAxis { reference, .. } => Some(reference.as_ref()),
            Control::Desaturation { guidance, .. } => Some(guidance.as_ref()),
            Control::Slew(_) => None,
        }
    }

    /// The desaturation planner, if this is a desaturation run.
    pub fn desaturation(&self) -> Option<&DesatGuidance> {
        match self {
            Control::Desaturation { guidance, .. } => Some(guidance),
            Control::ThreeAxis { .. } | Control::Slew(_) => None,
        }
    }
}

/// A planned keep-out slew.
pub struct Slew {
    /// The law, with the planned (possibly merged) zones.
    pub law: KeepOutLaw,
    /// What planning found.
    pub report: PlanReport,
    /// The zones as the user gave them: margins and violations are measured against these.
    pub user_zones: Vec<ZoneSpec>,
    /// Within this angle of a saddle the axis counts as near it (the escape radius d), rad.
    pub saddle_radius: f64,
    /// The knowledge bound δ the zones were planned inflated by (rad): the certificate keeps
    /// the axis the law steers by δ out of each user zone, so the true axis stays out while the
    /// attitude estimate is within δ of the truth. None: planned on the true state.
    pub knowledge_bound: Option<f64>,
    /// How δ was derived from the estimator, when the file did not give it.
    pub knowledge_derivation: Option<crate::knowledge_bound::DerivedBound>,
    /// The gains the law flies with, and which the planner chose.
    pub gains: ChosenGains,
}

/// The gains a slew flies with (`slew.plan.gains` in `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct GainsSummary {
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// |M_add|, N·m (null: no escape torque).
    pub escape_torque: Option<f64>,
    /// The gains the planner chose (`k_r`, `k_w`, `escape_torque`), the fastest that certify.
    pub auto: Vec<&'static str>,
    /// Plans it tried to choose them.
    pub plans_tried: usize,
}

/// The plan's findings, serialisable (part of `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct PlanSummary {
    /// The gains flown.
    pub gains: GainsSummary,
    /// V(0), J.
    pub v0: f64,
    /// Per planned zone: (name, H, least V inside, J).
    pub heights: Vec<(String, f64, f64)>,
    /// Merged zones: (name, member names, area over the union of the members).
    pub merged: Vec<(String, Vec<String>, f64)>,
    /// Spurious equilibria: (direction, inertial; zone name; stable).
    pub saddles: Vec<([f64; 3], String, bool)>,
    /// Guaranteed safe time with moving zones, s.
    pub safe_time_s: Option<f64>,
    /// The certificate for the sampled, saturating loop (None for the continuous law).
    pub certificate: Option<CertificateSummary>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// The knowledge bound δ the zones were inflated by, rad (estimated knowledge only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knowledge_bound_rad: Option<f64>,
    /// How δ was derived from the estimator (absent when the file gave it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub knowledge_bound_derivation: Option<crate::knowledge_bound::DerivedBound>,
}

/// The certificate's figures (keepout::plan::certify), serialisable.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CertificateSummary {
    /// Every condition holds.
    pub certified: bool,
    /// The bound on the wheel torque the law can ask for, N·m.
    pub torque_demand: f64,
    /// The torque the wheels realise in every direction, N·m.
    pub torque_available: f64,
    /// The bound on the wheels' momentum, N·m·s.
    pub momentum_demand: f64,
    /// The momentum they hold in every direction, N·m·s.
    pub momentum_available: f64,
    /// The longest control period the hold rule allows at the command delay, s.
    pub period_max_s: f64,
    /// The command delay the certificate takes (`[controller] delay_s`), s.
    pub delay_s: f64,
    /// The conditions that fail, as messages.
    pub failures: Vec<String>,
}

impl Slew {
    /// The plan's findings.
    pub fn plan_summary(&self) -> PlanSummary {
        let r = &self.report;
        let g = &self.gains;
        PlanSummary {
            gains: GainsSummary {
                k_r: g.k_r,
                k_w: g.k_w,
                escape_torque: g.escape_torque,
                auto: g.auto.clone(),
                plans_tried: g.plans_tried,
            },
            v0: r.v0,
            heights: r.heights.clone(),
            merged: r
                .merged
                .iter()
                .map(|m| (m.name.clone(), m.members.clone(), m.area_ratio))
                .collect(),
            saddles: r
                .saddles
                .iter()
                .map(|s| {
                    (
                        s.direction.into_inner().into(),
                        self.law.zones[s.zone].name.to_string(),
                        s.stable,
                    )
                })
                .collect(),
            safe_time_s: r.safe_time,
            certificate: r.certificate.as_ref().map(|c| CertificateSummary {
                certified: c.holds(),
                torque_demand: c.torque_demand,
                torque_available: c.torque_available,
                momentum_demand: c.momentum_demand,
                momentum_available: c.momentum_available,
                period_max_s: c.period_max,
                delay_s: c.delay,
                failures: c.failures.iter().map(|f| f.to_string()).collect(),
            }),
            warnings: r.warnings.clone(),
            knowledge_bound_rad: self.knowledge_bound,
            knowledge_bound_derivation: self.knowledge_derivation.clone(),
        }
    }
}

/// Stop a run early once the pointing error stays below `err_angle` (rad) with the rate below
/// `rate` (rad/s) for `hold` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRule {
    /// rad.
    pub err_angle: f64,
    /// rad/s.
    pub rate: f64,
    /// s.
    pub hold: f64,
}

/// The design a run flies with (`gain_design` in `summary.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GainDesign {
    /// The DCM loop's attitude gain, N·m (the quaternion law's k_q is 4 k_a, the MRP law's K
    /// is 8 k_a).
    pub k_a: f64,
    /// The rate gain k_ω (the MRP law's P), N·m·s.
    pub k_w: f64,
    /// The attitude requirement, rad: of the sampled loop's attitude bound, or on an estimate
    /// of its pointing bound (the true error).
    pub attitude_rad: f64,
    /// The rate requirement, rad/s, on the bounded inputs' share of the rate error.
    pub rate_rad_s: f64,
    /// Each axis's bound of the torques the law does not know, N·m: the design holds each
    /// axis to its own.
    pub m_max_n_m: [f64; 3],
    /// The control period designed for, s.
    pub period_s: f64,
    /// The command delay designed for, s.
    pub delay_s: f64,
    /// The sampled loop's attitude bound at the gains under the bounded inputs, per axis, rad.
    pub held_attitude_rad: [f64; 3],
    /// Its rate bound, per axis, rad/s.
    pub held_rate_rad_s: [f64; 3],
    /// The true error's bound per axis (with the gyro noise's 3σ on an estimate), rad.
    pub pointing_rad: [f64; 3],
    /// What the hold multiplies the delayed continuous loop's bounds by, per axis.
    pub hold_factor: [f64; 3],
    /// Each axis loop's damping at the gains ("over", "critical" or "under"): under-damped
    /// only where no gains from critical damping up certify.
    pub damping: [&'static str; 3],
}
