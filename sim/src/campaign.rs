//! Campaigns: a base scenario run many times with dispersed parameters, on every core.
//!
//! Determinism: run i draws from Xoshiro256++ seeded with `seed + i`, the dispersions in file
//! order, so a run's parameters and results depend on the seed and its index only, whatever the
//! thread count. Each draw edits the base scenario's TOML and goes through the same validation
//! as `lyra run`; a draw that makes the inertia non-physical is redrawn or rejected by the
//! campaign's `inertia_policy`, and counted.
//!
//! The same runs can be executed elsewhere: [`fmu_plan`] gives, per run, the parameters and
//! inputs of the two FMUs that make the same loop (`python/lyra_dask` runs them on a Dask
//! cluster and computes the same [`Metrics`] from the FMUs' outputs).

use crate::control::Control;
use crate::error::CampaignError;
use crate::observe::tally::RunStats;
use crate::recording::Recording;
use crate::scenario::campaign::{
    lookup, lookup_mut, CampaignSpec, InertiaPolicy, Spread, MAX_RESAMPLES,
};
use crate::scenario::Scenario;
use crate::simulation::Simulation;
use lyra_controller::{Attitude, ThreeAxisLaw};
use lyra_plant::PlantError;
use nalgebra::Vector3;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::path::Path;

/// Per-run figures, all computed from the recorded samples (every control sample):
/// the same reductions `python/lyra_dask` applies to the FMUs' outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Attitude error at the end, rad.
    pub final_err_angle_rad: f64,
    /// Largest attitude error, rad.
    pub max_err_angle_rad: f64,
    /// |ω| at the end, rad/s.
    pub final_rate_rad_s: f64,
    /// Largest |H_i| over the body axes, N·m·s.
    pub max_wheel_momentum: f64,
    /// Largest |M_ctrl| the law asked for, N·m.
    pub max_requested_torque: f64,
    /// Last time the error rose above 1°, s (NaN if it never settles).
    pub settle_1deg_s: f64,
    /// Keep-out slews: the least margin to any zone over the run, rad (negative: inside);
    /// NaN for other runs.
    pub min_zone_margin_rad: f64,
    /// Route imaging: the largest distance of the boresight's ground point from the route
    /// point, m; NaN for other runs.
    pub max_route_deviation_m: f64,
    /// Keep-out slews: the samples at which the axis was inside a zone (the monitor checks
    /// every integration step); NaN for other runs.
    pub zone_violation_samples: f64,
}

/// The metric names, in [`Metrics`] order (the columns of `runs.csv`). The first six are
/// what every run has, and what `python/lyra_dask` computes from the FMUs; the last three are
/// the keep-out and route runs' own.
pub const METRICS: [&str; 9] = [
    "final_err_angle_rad",
    "max_err_angle_rad",
    "final_rate_rad_s",
    "max_wheel_momentum",
    "max_requested_torque",
    "settle_1deg_s",
    "min_zone_margin_rad",
    "max_route_deviation_m",
    "zone_violation_samples",
];

impl Metrics {
    /// The figures of one run: from its recording (every sample is recorded), except the
    /// least zone margin, which is the keep-out monitor's (every integration step).
    fn from_run(rec: &Recording, stats: &RunStats) -> Self {
        let col = |n: &str| rec.column(n).unwrap_or_default();
        let (t, err) = (col("t"), col("err_angle"));
        let (wx, wy, wz) = (col("w_x"), col("w_y"), col("w_z"));
        let (hx, hy, hz) = (col("h_x"), col("h_y"), col("h_z"));
        let (mx, my, mz) = (col("m_ctrl_x"), col("m_ctrl_y"), col("m_ctrl_z"));
        let last = t.len().saturating_sub(1);
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        Self {
            final_err_angle_rad: err.get(last).copied().unwrap_or(f64::NAN),
            max_err_angle_rad: max(&err),
            final_rate_rad_s: Vector3::new(wx[last], wy[last], wz[last]).norm(),
            max_wheel_momentum: (0..t.len())
                .map(|i| hx[i].abs().max(hy[i].abs()).max(hz[i].abs()))
                .fold(0.0, f64::max),
            max_requested_torque: (0..t.len())
                .map(|i| Vector3::new(mx[i], my[i], mz[i]).norm())
                .fold(0.0, f64::max),
            settle_1deg_s: crate::recording::settling_time(&t, &err, 1f64.to_radians())
                .unwrap_or(f64::NAN),
            min_zone_margin_rad: stats.slew.as_ref().map_or(f64::NAN, |slew| {
                slew.min_margin_rad
                    .iter()
                    .map(|(_, m)| *m)
                    .fold(f64::NAN, f64::min)
            }),
            max_route_deviation_m: match (rec.column("dev_along_m"), rec.column("dev_cross_m")) {
                (Some(a), Some(c)) => a
                    .iter()
                    .zip(&c)
                    .map(|(a, c)| a.hypot(*c))
                    .filter(|d| d.is_finite())
                    .fold(f64::NAN, f64::max),
                _ => f64::NAN,
            },
            zone_violation_samples: stats
                .slew
                .as_ref()
                .map_or(f64::NAN, |slew| slew.violation_samples as f64),
        }
    }

    /// The values in [`METRICS`] order.
    pub fn values(&self) -> [f64; 9] {
        [
            self.final_err_angle_rad,
            self.max_err_angle_rad,
            self.final_rate_rad_s,
            self.max_wheel_momentum,
            self.max_requested_torque,
            self.settle_1deg_s,
            self.min_zone_margin_rad,
            self.max_route_deviation_m,
            self.zone_violation_samples,
        ]
    }
}

/// Why a campaign run has no metrics (its reason in `runs.csv` and `report.json`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The drawn inertia is no body's (after the resampling the policy allows).
    #[error("non-physical inertia, rejected: {field}: {message}")]
    Inertia {
        /// The scenario field.
        field: String,
        /// Why.
        message: String,
    },
    /// The drawn scenario is refused for another reason.
    #[error("refused: {field}: {message}")]
    Refused {
        /// The scenario field.
        field: String,
        /// Why.
        message: String,
    },
    /// The plant could not be built from the drawn scenario.
    #[error("plant: {0}")]
    Plant(PlantError),
    /// The run stopped with an error.
    #[error("simulation failed: {0}")]
    Failed(PlantError),
}

/// One run's outcome.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Index (0-based).
    pub index: usize,
    /// Redraws needed for a physical inertia.
    pub redraws: usize,
    /// The drawn values, per dispersion (for `initial.attitude`: the turn angle, deg).
    pub values: Vec<f64>,
    /// Metrics, or why the run was rejected.
    pub outcome: Result<Metrics, Rejection>,
}

/// A run's drawn scenario.
pub struct Draw {
    /// The edited base scenario as TOML.
    pub table: toml::Table,
    /// The drawn values.
    pub values: Vec<f64>,
    /// Redraws.
    pub redraws: usize,
    /// The validated scenario, or why it is refused.
    pub scenario: Result<Scenario, Rejection>,
}

fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    // Box–Muller; 1 − u keeps the logarithm finite.
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn spread(rng: &mut Xoshiro256PlusPlus, s: Spread, scale: f64) -> f64 {
    match s {
        Spread::Normal(sigma) => sigma * scale * normal(rng),
        Spread::Uniform(w) => w * scale * (2.0 * rng.random::<f64>() - 1.0),
    }
}

fn number(v: &toml::Value) -> f64 {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap_or(f64::NAN)
}

/// Draw run `index` of the campaign.
pub fn draw(spec: &CampaignSpec, base: &toml::Table, nominal: &Attitude, index: usize) -> Draw {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed.wrapping_add(index as u64));
    let base_dir = spec
        .base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let mut redraws = 0;
    loop {
        let mut table = base.clone();
        let mut values = Vec::new();
        for d in &spec.dispersions {
            if d.field == "initial.attitude" {
                let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
                let phi: f64 = std::f64::consts::TAU * rng.random::<f64>();
                let r = (1.0 - z * z).sqrt();
                let axis = Vector3::new(r * phi.cos(), r * phi.sin(), z);
                let angle_deg = spread(&mut rng, d.spread, 1.0);
                let turned = nominal.compose(
                    &Attitude::from_axis_angle(&axis, angle_deg.to_radians())
                        .unwrap_or(Attitude::identity()),
                );
                let q = turned.scalar_first();
                let initial = table
                    .entry("initial")
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let Some(t) = initial.as_table_mut() {
                    let mut att = toml::Table::new();
                    att.insert(
                        "quaternion".into(),
                        toml::Value::Array(q.iter().map(|v| toml::Value::Float(*v)).collect()),
                    );
                    t.insert("attitude".into(), toml::Value::Table(att));
                }
                values.push(angle_deg);
            } else if let Some(v) = lookup_mut(&mut table, &d.field) {
                let nominal_value = number(v);
                let scale = if d.relative { nominal_value.abs() } else { 1.0 };
                let value = nominal_value + spread(&mut rng, d.spread, scale);
                *v = toml::Value::Float(value);
                values.push(value);
            }
        }
        let text = toml::to_string(&table).unwrap_or_default();
        let scenario = Scenario::from_toml(
            &text,
            &format!("{} (run {index})", spec.base_path.display()),
            &base_dir,
        );
        match scenario {
            Err(e)
                if e.field.starts_with("spacecraft.inertia")
                    && spec.inertia_policy == InertiaPolicy::Resample
                    && redraws < MAX_RESAMPLES =>
            {
                redraws += 1;
            }
            other => {
                return Draw {
                    table,
                    values,
                    redraws,
                    scenario: other.map_err(|e| {
                        let (field, message) = (e.field, e.message);
                        if field.starts_with("spacecraft.inertia") {
                            Rejection::Inertia { field, message }
                        } else {
                            Rejection::Refused { field, message }
                        }
                    }),
                }
            }
        }
    }
}

fn run_one(spec: &CampaignSpec, base: &toml::Table, nominal: &Attitude, index: usize) -> RunResult {
    let d = draw(spec, base, nominal, index);
    let outcome = d.scenario.and_then(|mut s| {
        s.record_every = 1;
        let mut sim = Simulation::from_scenario(s).map_err(Rejection::Plant)?;
        let (rec, stats) = sim.run(|_| {}).map_err(Rejection::Failed)?;
        Ok(Metrics::from_run(&rec, &stats))
    });
    RunResult {
        index,
        redraws: d.redraws,
        values: d.values,
        outcome,
    }
}

/// The base scenario's table and nominal attitude.
pub fn base(spec: &CampaignSpec) -> Result<(toml::Table, Attitude), CampaignError> {
    let table: toml::Table = toml::from_str(&spec.base_text).map_err(|e| {
        CampaignError::Base(format!("{}: {}", spec.base_path.display(), e.message()))
    })?;
    let dir = spec
        .base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let s = Scenario::from_toml(&spec.base_text, &spec.base_path.display().to_string(), &dir)
        .map_err(|e| CampaignError::Base(e.to_string()))?;
    Ok((table, s.attitude0))
}

/// Run every run on `threads` threads (0: all cores); `progress` gets the number done.
pub fn run(
    spec: &CampaignSpec,
    threads: usize,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<RunResult>, usize), CampaignError> {
    let (table, nominal) = base(spec)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CampaignError::threads(threads, e))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = pool.install(|| {
        (0..spec.runs)
            .into_par_iter()
            .map(|i| {
                let r = run_one(spec, &table, &nominal, i);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                r
            })
            .collect()
    });
    Ok((results, pool.current_num_threads()))
}

/// Percentiles of the finite values (nearest rank), and the mean.
fn summary(values: &[f64]) -> serde_json::Value {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return serde_json::json!({"finite": 0});
    }
    let p = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    serde_json::json!({
        "finite": v.len(),
        "min": v[0], "p5": p(0.05), "p50": p(0.5), "p95": p(0.95), "p99": p(0.99),
        "max": v[v.len() - 1],
        "mean": v.iter().sum::<f64>() / v.len() as f64,
    })
}

/// `runs.csv` text: index, status, redraws, the drawn values, the metrics, and the reason.
pub fn runs_csv(spec: &CampaignSpec, results: &[RunResult]) -> String {
    let mut s = String::from("index,status,redraws");
    for d in &spec.dispersions {
        s.push(',');
        s.push_str(&d.field);
    }
    for m in METRICS {
        s.push(',');
        s.push_str(m);
    }
    s.push_str(",reason\n");
    for r in results {
        s.push_str(&format!(
            "{},{},{}",
            r.index,
            if r.outcome.is_ok() { "ok" } else { "rejected" },
            r.redraws
        ));
        for v in &r.values {
            s.push_str(&format!(",{v:e}"));
        }
        match &r.outcome {
            Ok(m) => {
                for v in m.values() {
                    s.push_str(&format!(",{v:e}"));
                }
                s.push_str(",\n");
            }
            Err(why) => {
                s.push_str(&",".repeat(METRICS.len()));
                s.push_str(&format!(",\"{}\"\n", why.to_string().replace('"', "'")));
            }
        }
    }
    s
}

/// The statistics report.
pub fn report(
    spec: &CampaignSpec,
    results: &[RunResult],
    threads: usize,
    wall_s: f64,
) -> serde_json::Value {
    let ok: Vec<&Metrics> = results
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let mut metrics = serde_json::Map::new();
    for (k, name) in METRICS.iter().enumerate() {
        let v: Vec<f64> = ok.iter().map(|m| m.values()[k]).collect();
        metrics.insert(name.to_string(), summary(&v));
    }
    serde_json::json!({
        "campaign": spec.name,
        "description": spec.description,
        "base": spec.base_path.display().to_string(),
        "runs": spec.runs,
        "seed": spec.seed,
        "ok": ok.len(),
        "rejected": results.len() - ok.len(),
        "inertia_policy": spec.inertia_policy,
        "redraws": results.iter().map(|r| r.redraws).sum::<usize>(),
        "runs_redrawn": results.iter().filter(|r| r.redraws > 0).count(),
        "threads": threads,
        "wall_s": wall_s,
        "runs_per_s": results.len() as f64 / wall_s.max(1e-12),
        "runs_with_zone_violations": ok.iter().filter(|m| m.zone_violation_samples > 0.0).count(),
        "metrics": metrics,
    })
}

/// The FMU form of every run: parameters and inputs of LyraController and LyraPlant that make
/// the same loop under a master coupling them at the control period. Err when the base
/// scenario has something the FMUs do not (a keep-out slew, a moving reference, non-orthogonal
/// wheels, a dead band, non-constant or known disturbances, the Rapier plant).
pub fn fmu_plan(spec: &CampaignSpec) -> Result<serde_json::Value, CampaignError> {
    let (base_table, nominal) = base(spec)?;
    let mut runs = Vec::new();
    for i in 0..spec.runs {
        let d = draw(spec, &base_table, &nominal, i);
        let entry = match d.scenario {
            Err(why) => {
                serde_json::json!({"run": i, "status": "rejected", "reason": why.to_string()})
            }
            Ok(s) => {
                let mut e = fmu_run(&s, &d.table)?;
                e["run"] = i.into();
                e["status"] = "ok".into();
                e
            }
        };
        runs.push(entry);
    }
    Ok(serde_json::json!({"campaign": spec.name, "metrics": &METRICS[..6], "runs": runs}))
}

fn fmu_run(s: &Scenario, table: &toml::Table) -> Result<serde_json::Value, CampaignError> {
    let no = |why: &'static str| Err(CampaignError::NotFmu(why));
    if s.rapier.is_some() {
        return no("the Rapier plant (the plant FMU's parameter is not dispersed here)");
    }
    let Control::ThreeAxis { law, reference } = &s.control else {
        return no("a keep-out slew (the controller FMU has the three-axis laws only)");
    };
    let kind = lookup(table, "reference.kind")
        .and_then(|v| v.as_str())
        .unwrap_or("inertial");
    if kind != "inertial" {
        return no("a moving reference");
    }
    if lookup(table, "actuator.min_torque").is_some() {
        return no("a minimum torque");
    }
    let wheels = s.wheels.wheels();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    if wheels.len() != 3
        || wheels
            .iter()
            .zip(&axes)
            .any(|(w, a)| (w.axis - a).norm() > 1e-12)
        || wheels.iter().any(|w| {
            w.axial_inertia != wheels[0].axial_inertia
                || w.max_momentum != wheels[0].max_momentum
                || w.max_torque != s.wheels.body_torque_limit()
        })
    {
        return no("the wheels must be three alike along the body axes with the actuator's limit");
    }
    let mut m_dist = Vector3::zeros();
    if let Some(list) = table.get("disturbance").and_then(|v| v.as_array()) {
        for d in list {
            let kind = d.get("kind").and_then(|k| k.as_str()).unwrap_or("");
            let known = d.get("known").and_then(|k| k.as_bool()).unwrap_or(false);
            if kind != "constant" || known {
                return no("only unknown constant disturbances map to the plant's m_dist");
            }
        }
        for dist in &s.disturbances {
            m_dist += dist
                .model
                .torque(0.0, &Attitude::identity(), &Vector3::zeros());
        }
    }
    let (law_id, gains) = match *law {
        ThreeAxisLaw::Quaternion { k_q, k_w, .. } => {
            (0, serde_json::json!({"k_q": k_q, "k_w": k_w}))
        }
        ThreeAxisLaw::Dcm { k_a, k_w } => (1, serde_json::json!({"k_a": k_a, "k_w": k_w})),
        ThreeAxisLaw::Mrp { k, p } => (2, serde_json::json!({"K": k, "P": p})),
    };
    let (integrator, step) = match s.integrator {
        lyra_plant::analytic::Integrator::Rk4 { dt } => (0, serde_json::json!({"dt": dt})),
        lyra_plant::analytic::Integrator::Adaptive(ref dp) => {
            (1, serde_json::json!({"rtol": dp.rtol}))
        }
    };
    let j = s.inertia;
    let mut controller = serde_json::json!({
        "law": law_id,
        "M0": s.wheels.body_torque_limit(),
        "H_max": wheels[0].max_momentum,
        "hold": s.control_period,
    });
    let mut plant = serde_json::json!({
        "integrator": integrator,
        "wheel_inertia": wheels[0].axial_inertia,
    });
    for r in 0..3 {
        for c in 0..3 {
            let name = format!("J[{},{}]", r + 1, c + 1);
            controller[&name] = j[(r, c)].into();
            plant[&name] = j[(r, c)].into();
        }
    }
    for (k, v) in gains.as_object().into_iter().flatten() {
        controller[k] = v.clone();
    }
    for (k, v) in step.as_object().into_iter().flatten() {
        plant[k] = v.clone();
    }
    let q0 = s.attitude0.scalar_first();
    let h0 = s.wheels.body_momentum(&s.wheel_momenta0);
    for i in 0..4 {
        plant[&format!("q0[{}]", i + 1)] = q0[i].into();
    }
    for i in 0..3 {
        plant[&format!("w0[{}]", i + 1)] = s.w0[i].into();
        plant[&format!("h0[{}]", i + 1)] = h0[i].into();
    }
    let q_ref = reference.at(0.0).attitude.scalar_first();
    Ok(serde_json::json!({
        "duration": s.duration,
        "period": s.control_period,
        "controller": controller,
        "plant": plant,
        "inputs": {"q_ref": q_ref, "m_dist": [m_dist.x, m_dist.y, m_dist.z]},
    }))
}
