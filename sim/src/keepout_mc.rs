//! The keep-out Monte Carlo: random slews, each planned and flown through the wheels
//! and the analytic plant, on every core (rayon).
//!
//! A case draws 1–3 cones (axes uniform on the sphere, half-angles uniform in [5°, 40°],
//! influence 10° beyond), a start and a target uniform on the sphere at least 2° outside every
//! cone, and a
//! roll about the axis. The spacecraft, gains and M_add are the sec. 2.4.3 worked example's;
//! three orthogonal wheels with [`WHEEL_TORQUE`] each. Planning merges intersecting zones. A
//! draw the planner refuses (no path, a merged zone over the start or target, or one larger than
//! a hemisphere) is counted and redrawn from the same stream, so case i is the i-th plannable
//! draw.
//!
//! Determinism: case i's generator is Xoshiro256++ seeded with `seed + i`, so results depend on
//! the seed and the case index only, never on the thread count.

use crate::control::{Control, Slew, StopRule};
use crate::error::CampaignError;
use crate::scenario::shortest_turn;
use crate::simulation::Simulation;
use lyra_controller::keepout::plan::{plan, PlanError, SlewSpec, ZoneSpec};
use lyra_controller::keepout::Region;
use lyra_controller::{Attitude, MinimumTorque, Wheel, WheelArray};
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use nalgebra::{Matrix3, Unit, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Per-wheel torque limit of the campaign's spacecraft, N·m.
pub const WHEEL_TORQUE: f64 = 0.05;
/// Longest slew flown, s.
pub const MAX_DURATION: f64 = 6000.0;
/// Least clearance of the start and the target from every cone, rad. Pointing within a hair of
/// a keep-out boundary asks for heights, and torques, that grow as the clearance shrinks.
pub const CLEARANCE_RAD: f64 = 2.0 * PI / 180.0;
/// Converged: within 0.1° of the target.
pub const CONVERGED_RAD: f64 = 0.1 * PI / 180.0;

/// One case's outcome.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseResult {
    /// Case index.
    pub index: usize,
    /// Number of cones drawn.
    pub cones: usize,
    /// Zones after merging.
    pub planned_zones: usize,
    /// Draws refused by the planner before this one.
    pub refused_draws: usize,
    /// Initial angle from the target, rad.
    pub initial_err_rad: f64,
    /// Final angle from the target, rad.
    pub final_err_rad: f64,
    /// Time after which the error stays under 0.1°, s.
    pub converged_s: Option<f64>,
    /// Least margin to any cone over the run, rad (negative: a violation).
    pub min_margin_rad: f64,
    /// Samples inside a cone.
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

/// A random unit vector.
fn direction(rng: &mut Xoshiro256PlusPlus) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..1.0);
    let phi: f64 = rng.random_range(0.0..2.0 * PI);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

fn inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
}

/// Draw a plannable case: the zones as given, and the planned slew.
fn draw(
    index: usize,
    seed: u64,
) -> (
    Vec<ZoneSpec>,
    SlewSpec,
    lyra_controller::keepout::plan::SlewPlan,
    usize,
) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(index as u64));
    let mut refused = 0;
    loop {
        let cones = rng.random_range(1..=3usize);
        let zones: Vec<ZoneSpec> = (0..cones)
            .map(|k| {
                let alpha = rng.random_range(5.0..40.0f64).to_radians();
                ZoneSpec {
                    name: format!("cone{}", k + 1),
                    region: Region::cone(direction(&mut rng), alpha, alpha + 10f64.to_radians())
                        .expect("drawn cones are valid"),
                    height: None,
                    motion: None,
                }
            })
            .collect();
        let outside = |x: &Vector3<f64>| zones.iter().all(|z| z.region.margin(x) > CLEARANCE_RAD);
        let mut point = || loop {
            let x = direction(&mut rng);
            if outside(&x) {
                return x;
            }
        };
        let (start, target) = (point(), point());
        let roll = rng.random_range(0.0..2.0 * PI);
        let attitude = shortest_turn(&Vector3::z(), &start)
            .compose(&Attitude::from_axis_angle(&Vector3::z(), roll).expect("z is a unit axis"));
        let spec = SlewSpec {
            k_r: 0.002,
            k_w: 0.2,
            body_axis: Vector3::z_axis(),
            target: Unit::new_normalize(target),
            zones: zones.clone(),
            start: attitude,
            w0: Vector3::zeros(),
            inertia: inertia(),
            merge: true,
            height_margin: 0.25,
            escape: Some((5e-3, 5f64.to_radians())),
            duration: MAX_DURATION,
            actuation: None,
        };
        match plan(&spec) {
            Ok(p) => return (zones, spec, p, refused),
            Err(
                PlanError::NoPath
                | PlanError::MergeTooLarge { .. }
                | PlanError::StartInside { .. }
                | PlanError::TargetInside { .. }
                | PlanError::Merged(_),
            ) => refused += 1,
            Err(e) => panic!("case {index}: unexpected planning error {e}"),
        }
    }
}

/// Fly case `index` of the campaign with `seed`.
pub fn run_case(index: usize, seed: u64) -> CaseResult {
    let (zones, spec, planned, refused_draws) = draw(index, seed);
    let wheels = WheelArray::new(
        (0..3)
            .map(|k| Wheel {
                axis: Vector3::ith(k, 1.0),
                axial_inertia: 0.0796,
                max_torque: WHEEL_TORQUE,
                max_momentum: 5.0,
            })
            .collect(),
        WHEEL_TORQUE,
        MinimumTorque::None,
    )
    .expect("three orthogonal wheels are valid");
    let plant = AnalyticPlant::new(
        inertia(),
        spec.start,
        Vector3::zeros(),
        wheels.wheels().iter().map(|w| w.axis).collect(),
        vec![0.0796; 3],
        vec![0.0; 3],
        Integrator::Rk4 { dt: 0.1 },
    )
    .expect("the worked example's plant is valid");
    let planned_zones = planned.law.zones.len();
    let mut sim = Simulation {
        plant: plant.into(),
        control: Control::Slew(Box::new(Slew {
            law: planned.law,
            report: planned.report,
            user_zones: zones,
            saddle_radius: 5f64.to_radians(),
        })),
        inertia: inertia(),
        wheels,
        environment: TorqueSum::default(),
        known: TorqueSum::default(),
        control_period: 0.1,
        duration: MAX_DURATION,
        record_every: u64::MAX,
        stop: Some(StopRule {
            err_angle: CONVERGED_RAD / 2.0,
            rate: 1e-5,
            hold: 10.0,
        }),
    };
    let n0 = spec.start.to_inertial(&Vector3::z());
    let (_, stats) = sim.run(|_| {}).expect("the analytic plant does not fail");
    let slew = stats.slew.expect("a slew reports slew figures");
    CaseResult {
        index,
        cones: spec.zones.len(),
        planned_zones,
        refused_draws,
        initial_err_rad: n0.dot(&spec.target).clamp(-1.0, 1.0).acos(),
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
    }
}

/// The campaign's figures.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Cases flown.
    pub cases: usize,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Draws the planner refused (and redrew).
    pub refused_draws: usize,
    /// Cases that entered a cone.
    pub violating_cases: usize,
    /// Least margin over all cases, rad.
    pub min_margin_rad: f64,
    /// Cases not within 0.1° at the end.
    pub unconverged_cases: usize,
    /// Convergence time percentiles (time to stay within 0.1°), s: p50, p90, p99, max.
    pub convergence_s: [f64; 4],
    /// Cases where the law asked for more than the torque limit at some sample.
    pub torque_over_limit_cases: usize,
    /// Cases where V rose between two samples by more than 1e-7 V(0) with M_add off. V̇ ≤ 0
    /// holds for the continuous law; the zero-order hold on a stiff potential (a large height
    /// over a narrow ring), and torque saturation, let it rise a little between samples.
    pub lyapunov_rise_cases: usize,
    /// The largest such rise over V(0).
    pub max_lyapunov_rise_over_v0: f64,
    /// The largest V over V(0) among cases that kept within the torque limit. Safety needs it
    /// below 1 + ε (the heights' margin, 1.25).
    pub max_lyapunov_peak_over_v0: f64,
    /// Cases where saturation let V pass (1 + ε) V(0), so that the Lyapunov guarantee no longer
    /// covered them (they are counted as violations if they entered a zone).
    pub guarantee_lost_to_saturation_cases: usize,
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

/// Run `cases` cases with `seed` on `threads` threads (0: all cores). `progress` is called after
/// each case with the number done.
pub fn run(
    cases: usize,
    seed: u64,
    threads: usize,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<CaseResult>, Report), CampaignError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CampaignError::threads(threads, e))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let results: Vec<CaseResult> = pool.install(|| {
        (0..cases)
            .into_par_iter()
            .map(|i| {
                let r = run_case(i, seed);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                r
            })
            .collect()
    });
    let wall_s = start.elapsed().as_secs_f64();
    let mut times: Vec<f64> = results.iter().filter_map(|r| r.converged_s).collect();
    times.sort_by(f64::total_cmp);
    let report = Report {
        cases,
        seed,
        threads: pool.current_num_threads(),
        refused_draws: results.iter().map(|r| r.refused_draws).sum(),
        violating_cases: results.iter().filter(|r| r.violation_samples > 0).count(),
        min_margin_rad: results
            .iter()
            .map(|r| r.min_margin_rad)
            .fold(f64::INFINITY, f64::min),
        unconverged_cases: results
            .iter()
            .filter(|r| r.final_err_rad.is_nan() || r.final_err_rad >= CONVERGED_RAD)
            .count(),
        convergence_s: [
            percentile(&times, 50.0),
            percentile(&times, 90.0),
            percentile(&times, 99.0),
            times.last().copied().unwrap_or(f64::NAN),
        ],
        torque_over_limit_cases: results
            .iter()
            .filter(|r| r.torque_over_limit_samples > 0)
            .count(),
        lyapunov_rise_cases: results.iter().filter(|r| r.v_rise_over_v0 > 1e-7).count(),
        max_lyapunov_rise_over_v0: results.iter().map(|r| r.v_rise_over_v0).fold(0.0, f64::max),
        max_lyapunov_peak_over_v0: results
            .iter()
            .filter(|r| r.torque_over_limit_samples == 0)
            .map(|r| r.v_peak_over_v0)
            .fold(0.0, f64::max),
        guarantee_lost_to_saturation_cases: results
            .iter()
            .filter(|r| r.torque_over_limit_samples > 0 && r.v_peak_over_v0 > 1.25)
            .count(),
        max_requested_torque: results
            .iter()
            .map(|r| r.max_requested_torque)
            .fold(0.0, f64::max),
        wall_s,
        cases_per_s: cases as f64 / wall_s,
    };
    Ok((results, report))
}
