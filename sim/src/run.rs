//! A scenario run from its file to its finished results: what `lyra run` does, and what
//! Python's `lyra.run` does. A scenario (a file, or TOML text) is read and validated once,
//! simulated by the one closed loop ([`crate::simulation`]), and the finished run keeps what
//! its writers (`lyra-writers`) need: the recording, the figures, the limits its plots draw,
//! and for a slew its sky map.

mod sky_map;

pub use sky_map::SkyMap;

use crate::error::{size, ScenarioError};
use crate::observe::tally::RunStats;
use crate::recording::{Recording, Stream};
use crate::scenario::Scenario;
use crate::simulation::{BuildError, Ending, Simulation};
use lyra_plant::{Plant, PlantError};
use std::path::Path;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use thiserror::Error;

/// How a run ended, for `summary.json`: `status` is "complete", "failed", "interrupted" or
/// "violated"; `status_reason` says why when it is not complete (a complete run that ended
/// early, a route's end, says so too), and `status_t_s` when.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Status {
    pub status: &'static str,
    pub status_reason: Option<String>,
    pub status_t_s: Option<f64>,
}

impl Status {
    /// A run that reached its end.
    pub fn complete() -> Self {
        Self {
            status: "complete",
            status_reason: None,
            status_t_s: None,
        }
    }
}

/// The wheels' limits, for the plots' limit lines.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Limits {
    /// Each wheel's momentum limit, N·m·s.
    pub wheel_momentum: Vec<f64>,
    /// The largest body torque the wheels give about any axis, N·m.
    pub body_torque: f64,
    /// The Sun's limit from the panels' mean normal, θ_max, rad (desaturation runs).
    pub sun_angle: Option<f64>,
}

/// Read and validate a scenario file.
pub fn load_file(path: &Path) -> Result<Scenario, ScenarioError> {
    Scenario::load(path)
}

/// Validate a scenario given as TOML text: `file` names it in errors, `base` resolves the
/// relative paths inside it (torque tables, GeoJSON routes).
pub fn load_text(text: &str, file: &str, base: &Path) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml(text, file, base)
}

/// Why a validated scenario did not run to its end.
#[derive(Debug, Error)]
pub enum RunError {
    /// The loop could not be built from the scenario (bad input): its plant, sensors or
    /// estimator refused their part.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The records would pass the output limit: refused before the run (bad input).
    #[error("the run would record {rows} rows of {columns} columns, about {} on disk, more than the limit of {}: space the records with `{}`, or raise the limit (--max-output, or max_output in Python)", size(*bytes), size(*limit), as_written(field))]
    TooLarge {
        /// Rows it would record.
        rows: u64,
        /// Columns per row.
        columns: usize,
        /// The estimated size of timeseries.csv, bytes.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
        /// The scenario field that spaces the records (dotted, as errors name fields).
        field: &'static str,
    },
    /// The closed loop's plant could not advance (`reason` names the saturation before it).
    #[error("simulation failed: {reason}")]
    Failed {
        /// What the user is told.
        reason: String,
        /// The plant's error.
        #[source]
        error: PlantError,
    },
}

/// A finished run's results.
pub struct Finished {
    /// What `summary.json` says besides the figures.
    pub name: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Control period, s.
    pub control_period: f64,
    /// Whether the scenario asks for plots.
    pub plots: bool,
    /// How the scenario was read, where the user should know.
    pub notes: Vec<String>,
    /// The planner's warnings (keep-out slews).
    pub warnings: Vec<String>,
    /// The recorded samples.
    pub recording: Recording,
    /// The run's figures.
    pub stats: RunStats,
    /// A slew's sky map.
    pub sky: Option<SkyMap>,
    /// The Rapier plant's bodies, for `scene.glb` (empty for the analytic plant).
    pub scene: Vec<lyra_plant::SceneBody>,
    /// How the run ended: the recording holds every sample up to it.
    pub ending: Ending,
    /// How `summary.json` says it ended.
    pub status: Status,
    /// The wheels' limits, for the plots.
    pub limits: Limits,
}

/// The records a run may write at the most unless told otherwise: 1 GiB of `timeseries.csv`
/// (about a third of that in memory, as f64s).
pub const DEFAULT_MAX_OUTPUT: u64 = 1 << 30;

/// The most rows a streamed run keeps in memory for its plots (`lyra run`): about 40 MB for a
/// run with estimated knowledge's 80 columns, and more points than a plot's 1200 pixels show.
pub const KEPT_ROWS: usize = 1 << 16;

/// Bytes of `timeseries.csv` per value at the most: an f64 in its shortest exact form with its
/// sign, exponent and separator (`-2.2250738585072014e-308,` is 25).
pub(crate) const CSV_BYTES_PER_VALUE: u64 = 25;

/// A dotted field as the TOML file writes it: `output.every` is `[output] every`.
fn as_written(field: &str) -> String {
    match field.split_once('.') {
        Some((table, key)) => format!("[{table}] {key}"),
        None => field.to_string(),
    }
}

/// Refuse a run whose `rows` × `columns` records would pass `limit` bytes of CSV.
fn within(rows: u64, columns: usize, limit: u64, field: &'static str) -> Result<(), RunError> {
    let bytes = rows
        .saturating_mul(columns as u64)
        .saturating_mul(CSV_BYTES_PER_VALUE);
    if bytes > limit {
        return Err(RunError::TooLarge {
            rows,
            columns,
            bytes,
            limit,
            field,
        });
    }
    Ok(())
}

/// Simulate a validated scenario to its end; `progress` gets the fraction done. Records
/// larger than [`DEFAULT_MAX_OUTPUT`] are refused before the run.
pub fn simulate(loaded: Scenario, progress: impl FnMut(f64)) -> Result<Finished, RunError> {
    simulate_within(loaded, DEFAULT_MAX_OUTPUT, progress)
}

/// [`simulate`], refusing before the run one whose records would pass `max_output` bytes of
/// `timeseries.csv`: memory and disk stay bounded whatever the duration. A closed-loop run
/// whose plant fails is an error here ([`simulate_keeping`] keeps its records).
pub fn simulate_within(
    loaded: Scenario,
    max_output: u64,
    progress: impl FnMut(f64),
) -> Result<Finished, RunError> {
    let finished = simulate_keeping(loaded, max_output, None, progress)?;
    if let Ending::Failed { reason, error, .. } = &finished.ending {
        return Err(RunError::Failed {
            reason: reason.clone(),
            error: error.clone(),
        });
    }
    Ok(finished)
}

/// [`simulate_within`], where a closed-loop run that fails, or that `interrupt` stops (set it
/// to a nonzero value), keeps what it recorded up to then and says how it ended
/// ([`ClosedLoopRun::ending`], and `status` in `summary.json`).
pub fn simulate_keeping(
    loaded: Scenario,
    max_output: u64,
    interrupt: Option<Arc<AtomicUsize>>,
    progress: impl FnMut(f64),
) -> Result<Finished, RunError> {
    simulate_streaming(loaded, max_output, interrupt, None, progress)
}

/// [`simulate_keeping`], each row going to `stream`'s sink as it is recorded (`lyra run`
/// writes `timeseries.csv` so) and memory keeping at most `stream.keep_rows` rows, for the
/// plots: memory does not grow with the duration. A row the sink refuses ends the run, failed
/// (the sink holds the error).
pub fn simulate_streaming(
    loaded: Scenario,
    max_output: u64,
    interrupt: Option<Arc<AtomicUsize>>,
    stream: Option<Stream>,
    mut progress: impl FnMut(f64),
) -> Result<Finished, RunError> {
    let s = loaded;
    let (name, duration, control_period, plots) =
        (s.name.clone(), s.duration, s.control_period, s.plots);
    let notes = s.notes.clone();
    let gain_design = s.gain_design.clone();
    let warnings = s
        .control
        .slew()
        .map_or(Vec::new(), |slew| slew.report.warnings.clone());
    let mut sim = Simulation::from_scenario(s)?;
    let samples = (duration / control_period).round() as u64;
    let rows = (samples / sim.record_every.max(1)).saturating_add(2);
    within(rows, sim.columns().len(), max_output, "output.every")?;
    sim.interrupt = interrupt;
    let run = match stream {
        Some(stream) => sim.run_streaming(&mut progress, stream),
        None => sim.run_keeping(&mut progress),
    };
    let (recording, mut stats) = (run.recording, run.stats);
    stats.gain_design = gain_design;
    let status = match &run.ending {
        Ending::Complete => Status::complete(),
        Ending::Ended { t, reason } => Status {
            status: "complete",
            status_reason: Some(format!("{reason} at t = {t} s")),
            status_t_s: Some(*t),
        },
        Ending::Failed { t, reason, .. } => {
            // The tally's final figures are those of a last sample; a failed run's last
            // is the last one recorded.
            if let Some(err) = recording
                .column("err_angle")
                .and_then(|e| e.last().copied())
            {
                stats.final_err_angle_rad = err;
            }
            Status {
                status: "failed",
                status_reason: Some(reason.clone()),
                status_t_s: Some(*t),
            }
        }
        Ending::Interrupted { t, signal } => interrupted(*t, *signal),
        Ending::Unwritten { t } => unwritten(*t),
    };
    let limits = Limits {
        wheel_momentum: sim.wheels.wheels().iter().map(|w| w.max_momentum).collect(),
        body_torque: sim.wheels.body_torque_limit(),
        sun_angle: sim
            .control
            .desaturation()
            .map(|d| d.desat.settings.theta_max),
    };
    let mut run = Finished {
        limits,
        sky: sim.control.slew().map(|slew| SkyMap::of(slew, duration)),
        scene: sim.plant.scene(),
        name,
        duration,
        control_period,
        plots,
        notes,
        warnings,
        recording,
        stats,
        ending: run.ending,
        status,
    };
    if run.status.status == "complete" {
        if let Some((t, v)) = run.violated() {
            run.status = Status {
                status: "violated",
                status_t_s: Some(t),
                status_reason: Some(v),
            };
        }
    }
    Ok(run)
}

/// The status of a run whose rows could not be written after `t` (s).
fn unwritten(t: f64) -> Status {
    Status {
        status: "failed",
        status_reason: Some(format!(
            "timeseries.csv could not take the rows after t = {t} s"
        )),
        status_t_s: Some(t),
    }
}

/// The status of a run a signal stopped at `t` (s).
fn interrupted(t: f64, signal: usize) -> Status {
    Status {
        status: "interrupted",
        status_reason: Some(match signal {
            2 => "stopped by SIGINT".to_string(),
            15 => "stopped by SIGTERM".to_string(),
            n => format!("stopped by signal {n}"),
        }),
        status_t_s: Some(t),
    }
}

impl Finished {
    /// The guarantee the run broke, if any (a keep-out zone entered, the Sun past its limit):
    /// the outputs are still complete, and the caller must say so.
    pub fn violation(&self) -> Option<String> {
        self.violated().map(|(_, v)| v)
    }

    /// When the run broke its guarantee (s), and how.
    fn violated(&self) -> Option<(f64, String)> {
        if let Some(slew) = &self.stats.slew {
            let v = slew.first_violation.as_ref()?;
            let deepest = slew
                .min_margin_rad
                .iter()
                .find(|(name, _)| *name == v.zone)
                .map_or(v.depth_rad, |(_, m)| -m);
            return Some((v.t, format!(
                "the axis entered keep-out zone `{}` at t = {:.3} s ({:.3}° deep then, {:.3}° at the deepest)",
                v.zone,
                v.t,
                v.depth_rad.to_degrees(),
                deepest.to_degrees(),
            )));
        }
        let desat = self.stats.desaturation.as_ref()?;
        let sun = &desat.sun;
        let v = sun.violation.as_ref()?;
        Some((v.t_s, format!(
            "the Sun left its limit of {:.3}° (θ_max + {}) at t = {:.1} s ({:.3}° from the panels' mean normal then, {:.3}° past θ_max at the deepest)",
            sun.limit_rad.to_degrees(),
            match desat.knowledge_bound_rad {
                None => format!("{:.1}°", crate::desat::SUN_ANGLE_TOLERANCE.to_degrees()),
                Some(d) => format!(
                    "{:.1}° + the knowledge bound {:.3}°",
                    crate::desat::SUN_ANGLE_TOLERANCE.to_degrees(),
                    d.to_degrees()
                ),
            },
            v.t_s,
            v.angle_rad.to_degrees(),
            v.deepest_over_theta_max_rad.to_degrees(),
        )))
    }
}
