//! Campaigns: a base scenario run many times with dispersed parameters, on every core.
//!
//! Determinism: run i draws from Xoshiro256++ seeded with `seed + i`, the dispersions in file
//! order, so a run's parameters and results depend on the seed and its index only, whatever the
//! thread count. Each draw edits the base scenario's TOML and goes through the same validation
//! as `lyra run`; a draw that makes the inertia non-physical is redrawn or rejected by the
//! campaign's `inertia_policy`, and counted. The base may be any scenario `lyra run` takes:
//! three-axis, keep-out and route runs ([`Metrics`]) or desaturation runs (chapter 4,
//! [`DesatMetrics`]).
//!
//! The same runs can be executed elsewhere: [`run_some`] runs any part of the campaign, and
//! [`runs_csv`] and [`report`] make the files from the parts' rows (`python/lyra_dask` runs
//! the parts on Dask workers). [`fmu_plan`] gives, per run, the parameters and inputs of the
//! two FMUs that make the same loop (the FMU cross-check).

use crate::error::{CampaignError, Cause, ScenarioError};
use crate::run::{CSV_BYTES_PER_VALUE, DEFAULT_MAX_OUTPUT};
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

mod files;
mod fmu_plan;
mod metrics;
pub use files::{report, rows, runs_csv, runs_csv_header, runs_csv_line, Row};
pub use fmu_plan::fmu_plan;
pub use metrics::{DesatMetrics, Metrics, RunMetrics, DESAT_METRICS, METRICS};

/// Why a campaign run has no metrics (its reason in `runs.csv` and `report.json`). A refused
/// draw keeps the scenario's refusal, and through it the typed cause it was classified by.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The drawn inertia is no body's (after the resampling the policy allows).
    #[error("non-physical inertia, rejected: {}: {}", .0.field, .0.message)]
    Inertia(#[source] ScenarioError),
    /// No "auto" gains certify the drawn scenario's `controller.requirement`.
    #[error("uncertified, rejected: {}: {}", .0.field, .0.message)]
    Uncertified(#[source] ScenarioError),
    /// The drawn scenario is refused for another reason.
    #[error("refused: {}: {}", .0.field, .0.message)]
    Refused(#[source] ScenarioError),
    /// The loop (its plant, sensors or estimator) could not be built from the drawn scenario.
    #[error("cannot build the loop: {0}")]
    Build(crate::simulation::BuildError),
    /// The run stopped with an error.
    #[error("simulation failed: {0}")]
    Failed(PlantError),
}

/// Whether the campaign's base is a desaturation scenario (chapter 4: it has a
/// `[desaturation]` section), whose runs report [`DESAT_METRICS`].
pub fn is_desaturation(spec: &CampaignSpec) -> bool {
    toml::de::DeTable::parse(&spec.base_text)
        .map(|t| t.get_ref().contains_key("desaturation"))
        .unwrap_or(false)
}

/// The metric names of the campaign's runs, in `runs.csv`'s order: the closed loop's
/// ([`METRICS`]) or a desaturation run's ([`DESAT_METRICS`]).
pub fn metric_names(spec: &CampaignSpec) -> &'static [&'static str] {
    if is_desaturation(spec) {
        &DESAT_METRICS
    } else {
        &METRICS
    }
}

/// Validate a drawn scenario's text.
fn validate(
    text: &str,
    file: &str,
    base_dir: &Path,
) -> Result<Box<Scenario>, crate::error::ScenarioError> {
    Scenario::from_toml(text, file, base_dir).map(Box::new)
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
    pub outcome: Result<RunMetrics, Rejection>,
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
    pub scenario: Result<Box<Scenario>, Rejection>,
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
        // Estimated knowledge: each run's sensors draw their own noise, from the base
        // scenario's seed, the campaign's and the run's index.
        if table.get("knowledge").and_then(|k| k.as_str()) == Some("estimated") {
            let base_seed = table.get("seed").and_then(|s| s.as_integer()).unwrap_or(0) as u64;
            let run_seed = base_seed.wrapping_add(spec.seed).wrapping_add(index as u64);
            // TOML integers are i64: the seed within their range.
            table.insert(
                "seed".into(),
                toml::Value::Integer((run_seed & i64::MAX as u64) as i64),
            );
        }
        let text = toml::to_string(&table).unwrap_or_default();
        let scenario = validate(
            &text,
            &format!("{} (run {index})", spec.base_path.display()),
            &base_dir,
        );
        match scenario {
            Err(e)
                if e.cause.as_deref().is_some_and(Cause::is_inertia)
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
                    scenario: other.map_err(|e| match e.cause.as_deref() {
                        Some(c) if c.is_inertia() => Rejection::Inertia(e),
                        Some(Cause::GainDesign(_)) => Rejection::Uncertified(e),
                        Some(Cause::Inertia(_) | Cause::Scene(_)) | None => Rejection::Refused(e),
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
        let mut sim = Simulation::from_scenario(*s).map_err(Rejection::Build)?;
        let (rec, stats) = sim.run(|_| {}).map_err(Rejection::Failed)?;
        Ok(match &stats.desaturation {
            Some(desat) => RunMetrics::Desaturation(DesatMetrics::from_run(desat)),
            None => RunMetrics::ClosedLoop(Metrics::from_run(&rec, &stats)),
        })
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
            cause: None,
        })
    })?;
    let dir = spec
        .base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let nominal = validate(&spec.base_text, &spec.base_path.display().to_string(), &dir)
        .map_err(CampaignError::Base)?
        .attitude0;
    Ok((table, nominal))
}

/// Refuse a campaign whose `runs.csv` would pass [`DEFAULT_MAX_OUTPUT`]: its rows are all
/// held until the results are written (all or nothing), on one machine or gathered from Dask.
/// Every front calls it before drawing a run.
pub fn check_size(spec: &CampaignSpec) -> Result<(), CampaignError> {
    let columns = runs_csv_header(spec).split(',').count();
    let bytes = (spec.runs as u64)
        .saturating_mul(columns as u64)
        .saturating_mul(CSV_BYTES_PER_VALUE);
    if bytes > DEFAULT_MAX_OUTPUT {
        return Err(CampaignError::TooLarge {
            at: spec.runs_at.clone(),
            runs: spec.runs,
            columns,
            bytes,
            limit: DEFAULT_MAX_OUTPUT,
        });
    }
    Ok(())
}

/// Run every run on `threads` threads (0: all cores); `progress` gets the number done.
pub fn run(
    spec: &CampaignSpec,
    threads: usize,
    progress: impl Fn(usize) + Sync,
) -> Result<(Vec<RunResult>, usize), CampaignError> {
    check_size(spec)?;
    let all: Vec<usize> = (0..spec.runs).collect();
    run_some(spec, &all, threads, progress)
}

/// Run the runs `indices` (each below `spec.runs`, in any order) on `threads` threads (0: all
/// cores; never more than there are runs), returning them in the order given. A run's result depends on the seed and its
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
        .num_threads(threads.min(indices.len()))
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
