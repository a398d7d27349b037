//! The keep-out Monte Carlo: random slews, hard cases among them, each certified and flown
//! through the wheels and the analytic plant, on every core (rayon).
//!
//! A case draws:
//! - 1–3 cones (axes uniform on the sphere, half-angles uniform in [5°, 40°], influence 10°
//!   beyond), and with probability [`ELLIPSE_P`] a spherical ellipse 1–10° from the target;
//! - a target uniform on the sphere at least 2° outside every cone;
//! - a start ([`StartKind`]): uniform at least 2° outside every cone, just outside one cone
//!   (0.01°–2°, log-uniform), or the target's antipode; and a roll about the axis;
//! - an initial rate: zero in half the cases, else up to 1°/s in a uniform direction;
//! - a control period from [`PERIODS`] and a per-wheel torque log-uniform in
//!   [[`WHEEL_TORQUE_MIN`], [`WHEEL_TORQUE`]] N·m.
//!
//! The spacecraft, gains and M_add are the sec. 2.4.3 worked example's, with three orthogonal
//! wheels. Each case is planned with its actuation (merging on). A case the planner refuses, or
//! whose certificate fails, is refused up front, and its reason (the planning error or the
//! first failing condition) is counted; every other case is flown, and must not enter a zone.
//!
//! [`Cases::Hard`] draws harder feasible slews instead, with every gain chosen by the planner
//! (`hard.rs`).
//!
//! Determinism: case i's generator is Xoshiro256++ seeded with `seed + i`, so results depend on
//! the seed and the case index only, never on the thread count.

mod draw;
mod hard;

pub use hard::{MAX_ZONE_RATE, MOVING_P};

use crate::control::{Control, Slew, StopRule};
use crate::error::CampaignError;
use crate::run::DEFAULT_MAX_OUTPUT;
use crate::simulation::Simulation;
use lyra_controller::keepout::plan::gains::{plan_with_gains, GainError};
use lyra_controller::keepout::plan::{Actuation, Failure, PlanError};
use lyra_controller::{MinimumTorque, Wheel, WheelArray};
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// The strongest per-wheel torque drawn, N·m (the worked example's wheels).
pub const WHEEL_TORQUE: f64 = 0.05;
/// The weakest per-wheel torque drawn, N·m.
pub const WHEEL_TORQUE_MIN: f64 = 0.005;
/// The control periods drawn, s.
pub const PERIODS: [f64; 4] = [0.1, 0.2, 0.5, 1.0];
/// The probability of an ellipse near the target.
pub const ELLIPSE_P: f64 = 0.15;
/// The fastest initial rate drawn, rad/s (1°/s).
pub const MAX_RATE: f64 = PI / 180.0;
/// Longest slew flown, s.
pub const MAX_DURATION: f64 = 6000.0;
/// Least clearance of a clear start and of the target from every cone, rad.
pub const CLEARANCE_RAD: f64 = 2.0 * PI / 180.0;
/// Converged: within 0.1° of the target.
pub const CONVERGED_RAD: f64 = 0.1 * PI / 180.0;
/// The integrator's step, s, at most the control period (every period is a multiple of it).
const RK4_DT: f64 = 0.1;

/// Where a case starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartKind {
    /// Uniform, at least [`CLEARANCE_RAD`] outside every cone (half the cases).
    Clear,
    /// 0.01°–2° outside one cone, log-uniform (35 %).
    NearCone,
    /// The target's antipode (15 %).
    Antipode,
    /// At rest 0.01°–0.5° outside one cone's ring (the hard cases).
    GrazingRing,
}

/// Which cases a campaign draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cases {
    /// The random cases of the module docs, at the worked example's gains.
    Random,
    /// The hard feasible cases of `hard.rs`, every gain "auto".
    Hard,
}

/// One case's outcome.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseResult {
    /// Case index.
    pub index: usize,
    /// Number of cones drawn.
    pub cones: usize,
    /// An ellipse was drawn near the target.
    pub ellipse: bool,
    /// Where it starts.
    pub start: StartKind,
    /// The start's least margin to any zone, rad.
    pub start_clearance_rad: f64,
    /// |ω0|, rad/s.
    pub rate0_rad_s: f64,
    /// The control period, s.
    pub control_period: f64,
    /// The per-wheel torque limit, N·m.
    pub wheel_torque: f64,
    /// The k_r flown (NaN when refused).
    pub k_r: f64,
    /// Why the case was refused up front (None: it was flown).
    pub refused: Option<&'static str>,
    /// Why a flown case could not finish (None: it did); its figures are NaN then.
    #[serde(serialize_with = "failure_message")]
    pub failed: Option<CaseFailure>,
    /// Zones after merging (0 when refused).
    pub planned_zones: usize,
    /// Initial angle from the target, rad.
    pub initial_err_rad: f64,
    /// Final angle from the target, rad (NaN when refused).
    pub final_err_rad: f64,
    /// Time after which the error stays under 0.1°, s.
    pub converged_s: Option<f64>,
    /// Least margin to any zone over the run, rad (negative: a violation; NaN when refused).
    pub min_margin_rad: f64,
    /// Samples inside a zone.
    pub violation_samples: u64,
    /// Largest |M_ctrl| asked for, N·m.
    pub max_requested_torque: f64,
    /// Samples where the law asked for more than M0.
    pub torque_over_limit_samples: u64,
    /// Time near a saddle, s.
    pub near_saddle_s: f64,
    /// Largest rise of V between samples with M_add off, over V(0).
    pub v_rise_over_v0: f64,
    /// Largest V over V(0).
    pub v_peak_over_v0: f64,
    /// Plant steps.
    pub steps: u64,
}

fn wheels(torque: f64) -> WheelArray {
    WheelArray::new(
        &[0, 1, 2].map(|k| Wheel {
            axis: Vector3::ith(k, 1.0),
            axial_inertia: 0.0796,
            max_torque: torque,
            max_momentum: 5.0,
        }),
        torque,
        MinimumTorque::None,
    )
    .expect("three orthogonal wheels with a positive limit are valid")
}

/// What `array` and the control `period` give the certificate, the wheels at rest (the cases are
/// drawn with no command delay).
fn actuation(array: &WheelArray, period: f64) -> Actuation {
    Actuation {
        torque: array.guaranteed_torque(),
        peak_torque: array.peak_torque(),
        momentum: array.guaranteed_momentum(&[0.0; 3]),
        h0: Vector3::zeros(),
        period,
        delay: 0.0,
    }
}

/// The reason a plan refuses a case, as the report counts it.
fn planning_reason(e: &PlanError) -> &'static str {
    match e {
        PlanError::Zone { .. } => "invalid_zone",
        PlanError::StartInside { .. } => "start_inside",
        PlanError::TargetInside { .. } => "target_inside",
        PlanError::MergeTooLarge { .. } | PlanError::Merged(_) => "merge",
        PlanError::NoPath => "no_path",
        PlanError::TooManyZones { .. } | PlanError::TooManySaddles { .. } => "capacity",
    }
}

fn failure_reason(f: &Failure) -> &'static str {
    match f {
        Failure::Torque { .. } => "torque",
        Failure::Momentum { .. } => "momentum",
        Failure::Hold { .. } => "hold",
        Failure::Stopping { .. } => "stopping",
    }
}

/// A failure as its message, in the cases' JSON.
fn failure_message<S: serde::Serializer>(
    failure: &Option<CaseFailure>,
    s: S,
) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&failure.as_ref().map(|f| f.to_string()), s)
}

/// Why a case that was planned could not be flown to its end.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CaseFailure {
    /// The plant refused its part or its advance.
    #[error("the plant: {0}")]
    Plant(#[from] lyra_plant::PlantError),
    /// The run ended without the slew's figures.
    #[error("the run reported no slew figures")]
    NoSlewFigures,
}

/// Fly case `index` of the campaign with `seed`, or refuse it up front.
pub fn run_case(index: usize, seed: u64, cases: Cases) -> CaseResult {
    let d = match cases {
        Cases::Random => draw::draw(index, seed),
        Cases::Hard => hard::draw(index, seed),
    };
    let n0 = d.spec.start.to_inertial(&Vector3::z());
    let mut result = CaseResult {
        index,
        cones: d.zones.len() - usize::from(d.ellipse),
        ellipse: d.ellipse,
        start: d.start,
        start_clearance_rad: d
            .zones
            .iter()
            .map(|z| z.region.margin(&n0))
            .fold(f64::INFINITY, f64::min),
        rate0_rad_s: d.spec.w0.norm(),
        control_period: d.control_period,
        wheel_torque: d.wheel_torque,
        k_r: f64::NAN,
        refused: None,
        failed: None,
        planned_zones: 0,
        initial_err_rad: n0.dot(&d.spec.target).clamp(-1.0, 1.0).acos(),
        final_err_rad: f64::NAN,
        converged_s: None,
        min_margin_rad: f64::NAN,
        violation_samples: 0,
        max_requested_torque: f64::NAN,
        torque_over_limit_samples: 0,
        near_saddle_s: 0.0,
        v_rise_over_v0: f64::NAN,
        v_peak_over_v0: f64::NAN,
        steps: 0,
    };
    let (planned, gains) = match plan_with_gains(&d.spec, &d.gains) {
        Ok(p) => p,
        Err(GainError::Plan(e)) => {
            result.refused = Some(planning_reason(&e));
            return result;
        }
        Err(GainError::Binding { limit, .. }) => {
            result.refused = Some(limit.name());
            return result;
        }
    };
    if let Some(f) = planned
        .report
        .certificate
        .as_ref()
        .and_then(|c| c.failures.first())
    {
        result.refused = Some(failure_reason(f));
        return result;
    }
    let array = wheels(d.wheel_torque);
    let plant = AnalyticPlant::new(
        d.spec.inertia,
        d.spec.start,
        d.spec.w0,
        array.wheels().iter().map(|w| w.axis).collect(),
        vec![0.0796; 3],
        vec![0.0; 3],
        Integrator::Rk4 {
            dt: RK4_DT.min(d.control_period),
        },
    );
    let plant = match plant {
        Ok(p) => p,
        Err(e) => {
            result.failed = Some(e.into());
            return result;
        }
    };
    result.planned_zones = planned.law.zones.len();
    result.k_r = gains.k_r;
    let mut sim = Simulation {
        plant: plant.into(),
        control: Control::Slew(Box::new(Slew {
            law: planned.law,
            report: planned.report,
            user_zones: d.zones,
            saddle_radius: 5f64.to_radians(),
            knowledge_bound: None,
            knowledge_derivation: None,
            gains,
        })),
        inertia: d.spec.inertia,
        wheels: array,
        environment: TorqueSum::default(),
        known: TorqueSum::default(),
        control_period: d.control_period,
        duration: MAX_DURATION,
        record_every: u64::MAX,
        stop: Some(StopRule {
            err_angle: CONVERGED_RAD / 2.0,
            rate: 1e-5,
            hold: 10.0,
        }),
        knowledge: None,
        actuation: None,
        interrupt: None,
    };
    let stats = match sim.run(|_| {}) {
        Ok((_, stats)) => stats,
        Err(e) => {
            result.failed = Some(e.into());
            return result;
        }
    };
    let Some(slew) = stats.slew else {
        result.failed = Some(CaseFailure::NoSlewFigures);
        return result;
    };
    CaseResult {
        final_err_rad: stats.final_err_angle_rad,
        converged_s: slew.converged_0p1deg_s,
        min_margin_rad: slew
            .min_margin_rad
            .iter()
            .map(|m| m.1)
            .fold(f64::INFINITY, f64::min),
        violation_samples: slew.violation_samples,
        max_requested_torque: stats.max_requested_torque,
        torque_over_limit_samples: stats.torque_demand_over_limit_samples,
        near_saddle_s: slew.near_saddle_s,
        v_rise_over_v0: slew.lyapunov_max_rise_without_m_add / stats.lyapunov_initial,
        v_peak_over_v0: slew.lyapunov_peak_over_initial,
        steps: stats.steps,
        ..result
    }
}

/// The campaign's figures. Flight figures are over the flown cases.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Cases drawn.
    pub cases: usize,
    /// Which cases.
    pub kind: Cases,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Cases refused up front.
    pub refused_cases: usize,
    /// Cases planned but not flown to their end (a plant error), each with its typed reason in
    /// its [`CaseResult::failed`].
    pub failed_cases: usize,
    /// Refused cases by reason: a planning error (`start_inside`, `target_inside`, `no_path`,
    /// `merge`), the certificate's first failing condition at given gains (`torque`,
    /// `momentum`, `hold`, `stopping`), or with "auto" gains the limit that binds (`torque`,
    /// `momentum`, `period`, `clearance`).
    pub refusals: BTreeMap<&'static str, usize>,
    /// Cases flown.
    pub flown_cases: usize,
    /// Flown cases by start: clear, near a cone, at the antipode.
    pub flown_by_start: BTreeMap<&'static str, usize>,
    /// Flown cases with an ellipse near the target, with an initial rate, with a period of at
    /// least 0.5 s, and with wheels of at most 0.01 N·m.
    pub flown_with_ellipse: usize,
    /// See `flown_with_ellipse`.
    pub flown_with_rate: usize,
    /// See `flown_with_ellipse`.
    pub flown_with_long_period: usize,
    /// See `flown_with_ellipse`.
    pub flown_with_weak_wheels: usize,
    /// Flown cases that entered a zone.
    pub violating_cases: usize,
    /// Least margin over the flown cases, rad.
    pub min_margin_rad: f64,
    /// Flown cases not within 0.1° at the end.
    pub unconverged_cases: usize,
    /// Convergence time percentiles (time to stay within 0.1°), s: p50, p90, p99, max.
    pub convergence_s: [f64; 4],
    /// Cases where the law asked for more than the torque limit at some sample.
    pub torque_over_limit_cases: usize,
    /// Cases where V rose between two samples by more than 1e-7 V(0) with M_add off. V̇ ≤ 0
    /// holds for the continuous law; the zero-order hold lets it rise a little between samples.
    pub lyapunov_rise_cases: usize,
    /// The largest such rise over V(0).
    pub max_lyapunov_rise_over_v0: f64,
    /// The largest V over V(0). Safety needs it below 1 + ε (the heights' margin, 1.25).
    pub max_lyapunov_peak_over_v0: f64,
    /// Largest torque asked for, N·m.
    pub max_requested_torque: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Cases per second.
    pub cases_per_s: f64,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

/// Run `cases` cases with `seed` on `threads` threads (0: all cores; never more than there
/// are cases). `progress` is called after each case with the number done. Cases whose
/// results would pass [`DEFAULT_MAX_OUTPUT`] are refused before the first is drawn.
pub fn run(
    cases: usize,
    seed: u64,
    threads: usize,
    kind: Cases,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<CaseResult>, Report), CampaignError> {
    let bytes = (cases as u64).saturating_mul(std::mem::size_of::<CaseResult>() as u64);
    if bytes > DEFAULT_MAX_OUTPUT {
        return Err(CampaignError::TooManyCases {
            cases,
            bytes,
            limit: DEFAULT_MAX_OUTPUT,
        });
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.min(cases))
        .build()
        .map_err(|e| CampaignError::threads(threads, e))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let results: Vec<CaseResult> = pool.install(|| {
        (0..cases)
            .into_par_iter()
            .map(|i| {
                let r = run_case(i, seed, kind);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                r
            })
            .collect()
    });
    let wall_s = start.elapsed().as_secs_f64();
    let flown: Vec<&CaseResult> = results
        .iter()
        .filter(|r| r.refused.is_none() && r.failed.is_none())
        .collect();
    let failed_cases = results.iter().filter(|r| r.failed.is_some()).count();
    let mut times: Vec<f64> = flown.iter().filter_map(|r| r.converged_s).collect();
    times.sort_by(f64::total_cmp);
    let mut refusals = BTreeMap::new();
    for r in &results {
        if let Some(reason) = r.refused {
            *refusals.entry(reason).or_insert(0) += 1;
        }
    }
    let mut flown_by_start = BTreeMap::new();
    for r in &flown {
        let key = match r.start {
            StartKind::Clear => "clear",
            StartKind::NearCone => "near_cone",
            StartKind::Antipode => "antipode",
            StartKind::GrazingRing => "grazing_ring",
        };
        *flown_by_start.entry(key).or_insert(0) += 1;
    }
    let count = |f: &dyn Fn(&CaseResult) -> bool| flown.iter().filter(|r| f(r)).count();
    let largest = |f: &dyn Fn(&CaseResult) -> f64| flown.iter().map(|r| f(r)).fold(0.0, f64::max);
    let report = Report {
        cases,
        kind,
        seed,
        threads: pool.current_num_threads(),
        refused_cases: results.len() - flown.len() - failed_cases,
        failed_cases,
        refusals,
        flown_cases: flown.len(),
        flown_by_start,
        flown_with_ellipse: count(&|r| r.ellipse),
        flown_with_rate: count(&|r| r.rate0_rad_s > 0.0),
        flown_with_long_period: count(&|r| r.control_period >= 0.5),
        flown_with_weak_wheels: count(&|r| r.wheel_torque <= 0.01),
        violating_cases: count(&|r| r.violation_samples > 0),
        min_margin_rad: flown
            .iter()
            .map(|r| r.min_margin_rad)
            .fold(f64::INFINITY, f64::min),
        unconverged_cases: count(&|r| r.final_err_rad.is_nan() || r.final_err_rad >= CONVERGED_RAD),
        convergence_s: [
            percentile(&times, 50.0),
            percentile(&times, 90.0),
            percentile(&times, 99.0),
            times.last().copied().unwrap_or(f64::NAN),
        ],
        torque_over_limit_cases: count(&|r| r.torque_over_limit_samples > 0),
        lyapunov_rise_cases: count(&|r| r.v_rise_over_v0 > 1e-7),
        max_lyapunov_rise_over_v0: largest(&|r| r.v_rise_over_v0),
        max_lyapunov_peak_over_v0: largest(&|r| r.v_peak_over_v0),
        max_requested_torque: largest(&|r| r.max_requested_torque),
        wall_s,
        cases_per_s: cases as f64 / wall_s,
    };
    Ok((results, report))
}
