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

use crate::error::CampaignError;
use crate::observe::tally::RunStats;
use crate::recording::Recording;
use crate::scenario::campaign::{lookup_mut, CampaignSpec, InertiaPolicy, Spread, MAX_RESAMPLES};
use crate::scenario::Scenario;
use crate::simulation::Simulation;
use lyra_controller::Attitude;
use lyra_plant::PlantError;
use nalgebra::Vector3;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use std::path::Path;

mod fmu_plan;
pub use fmu_plan::fmu_plan;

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
        CampaignError::Base(crate::error::ScenarioError {
            file: spec.base_path.display().to_string(),
            line: None,
            field: String::new(),
            value: None,
            message: e.message().to_string(),
        })
    })?;
    let dir = spec
        .base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let s = Scenario::from_toml(&spec.base_text, &spec.base_path.display().to_string(), &dir)
        .map_err(CampaignError::Base)?;
    Ok((table, s.attitude0))
}

/// Run every run on `threads` threads (0: all cores); `progress` gets the number done.
pub fn run(
    spec: &CampaignSpec,
    threads: usize,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<RunResult>, usize), CampaignError> {
    let all: Vec<usize> = (0..spec.runs).collect();
    run_some(spec, &all, threads, progress)
}

/// Run the runs `indices` (each below `spec.runs`, in any order) on `threads` threads (0: all
/// cores), returning them in the order given. A run's result depends on the seed and its
/// index only, so any split of the campaign into parts gives the same runs: this is what a
/// Dask worker calls for its chunk.
pub fn run_some(
    spec: &CampaignSpec,
    indices: &[usize],
    threads: usize,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<RunResult>, usize), CampaignError> {
    if let Some(&index) = indices.iter().find(|&&i| i >= spec.runs) {
        return Err(CampaignError::RunIndex {
            index,
            runs: spec.runs,
        });
    }
    let (table, nominal) = base(spec)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CampaignError::threads(threads, e))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let r = run_one(spec, &table, &nominal, i);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                r
            })
            .collect()
    });
    Ok((results, pool.current_num_threads()))
}

/// A run as `runs.csv` holds it: what the files are written from, whether the runs were
/// made here or came back from Dask workers.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Index (0-based).
    pub index: usize,
    /// Redraws needed for a physical inertia.
    pub redraws: usize,
    /// The drawn values, per dispersion.
    pub values: Vec<f64>,
    /// The metrics in [`METRICS`] order, or the reason the run was rejected.
    pub outcome: Result<[f64; 9], String>,
}

impl From<&RunResult> for Row {
    fn from(r: &RunResult) -> Self {
        Row {
            index: r.index,
            redraws: r.redraws,
            values: r.values.clone(),
            outcome: match &r.outcome {
                Ok(m) => Ok(m.values()),
                Err(why) => Err(why.to_string()),
            },
        }
    }
}

/// The rows of `results`.
pub fn rows(results: &[RunResult]) -> Vec<Row> {
    results.iter().map(Row::from).collect()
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

/// `runs.csv`'s header line: index, status, redraws, the dispersed fields, the metrics and
/// the reason.
pub fn runs_csv_header(spec: &CampaignSpec) -> String {
    let mut s = String::from("index,status,redraws");
    for d in &spec.dispersions {
        s.push(',');
        s.push_str(&d.field);
    }
    for m in METRICS {
        s.push(',');
        s.push_str(m);
    }
    s.push_str(",reason");
    s
}

/// One run's line of `runs.csv` (without the line end). Numbers are written in Rust's
/// shortest form that reads back to the same f64.
pub fn runs_csv_line(row: &Row) -> String {
    let mut s = format!(
        "{},{},{}",
        row.index,
        if row.outcome.is_ok() {
            "ok"
        } else {
            "rejected"
        },
        row.redraws
    );
    for v in &row.values {
        s.push_str(&format!(",{v:e}"));
    }
    match &row.outcome {
        Ok(metrics) => {
            for v in metrics {
                s.push_str(&format!(",{v:e}"));
            }
            s.push(',');
        }
        Err(why) => {
            s.push_str(&",".repeat(METRICS.len()));
            s.push_str(&format!(",\"{}\"", why.replace('"', "'")));
        }
    }
    s
}

/// `runs.csv` text: the header and one line per row, in the rows' order.
pub fn runs_csv(spec: &CampaignSpec, rows: &[Row]) -> String {
    let mut s = runs_csv_header(spec);
    s.push('\n');
    for r in rows {
        s.push_str(&runs_csv_line(r));
        s.push('\n');
    }
    s
}

/// The statistics report over the rows, run on `threads` threads in `wall_s` seconds.
pub fn report(spec: &CampaignSpec, rows: &[Row], threads: usize, wall_s: f64) -> serde_json::Value {
    let ok: Vec<&[f64; 9]> = rows
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let mut metrics = serde_json::Map::new();
    for (k, name) in METRICS.iter().enumerate() {
        let v: Vec<f64> = ok.iter().map(|m| m[k]).collect();
        metrics.insert(name.to_string(), summary(&v));
    }
    let zone_violations = METRICS
        .iter()
        .position(|m| *m == "zone_violation_samples")
        .unwrap_or(METRICS.len() - 1);
    serde_json::json!({
        "campaign": spec.name,
        "description": spec.description,
        "base": spec.base_path.display().to_string(),
        "runs": spec.runs,
        "seed": spec.seed,
        "ok": ok.len(),
        "rejected": rows.len() - ok.len(),
        "inertia_policy": spec.inertia_policy,
        "redraws": rows.iter().map(|r| r.redraws).sum::<usize>(),
        "runs_redrawn": rows.iter().filter(|r| r.redraws > 0).count(),
        "threads": threads,
        "wall_s": wall_s,
        "runs_per_s": rows.len() as f64 / wall_s.max(1e-12),
        "runs_with_zone_violations": ok.iter().filter(|m| m[zone_violations] > 0.0).count(),
        "metrics": metrics,
    })
}
