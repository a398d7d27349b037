//! lyra-writers: a finished run's files. `timeseries.csv`, `summary.json`, the route and
//! ground track as GeoJSON, the Rapier scene as glTF and the PNG plots, written all or nothing
//! ([`output`]); the line plots as data before they are drawn ([`plots::LineChart`]). The CLI
//! and the Python package both write through [`Outputs`], so a run's files are the same from
//! either.

pub mod output;
pub mod plots;
pub mod scene_export;
pub mod timeseries;

use lyra_sim::run::{ClosedLoopRun, Finished};
use output::{Partial, RunMeta, WriteError};
use std::path::Path;

/// The files of a finished run.
pub trait Outputs {
    /// The line plots the run draws (`lyra run` writes each as its file), with the columns
    /// each series shows.
    fn charts(&self) -> Vec<plots::LineChart>;
    /// `summary.json`'s content, with the plot list empty (only [`Outputs::write`] draws
    /// them).
    fn summary(&self) -> Result<serde_json::Value, WriteError>;
    /// Write every output into `dir`, all or nothing: the same files as `lyra run`.
    fn write(&self, dir: &Path) -> Result<(), WriteError> {
        self.write_into(Partial::create(dir)?)
    }
    /// [`Outputs::write`] into a partial folder that may already hold the streamed
    /// `timeseries.csv` (when the recording says it was streamed), then into its folder.
    fn write_into(&self, out: Partial) -> Result<(), WriteError>;
}

/// What `summary.json` says of a closed-loop run besides its figures.
fn meta(r: &ClosedLoopRun) -> RunMeta<'_> {
    RunMeta {
        name: &r.name,
        duration: r.duration,
        control_period: r.control_period,
        plots: r.plots,
        notes: &r.notes,
        status: &r.status,
        limits: &r.limits,
    }
}

impl Outputs for Finished {
    fn charts(&self) -> Vec<plots::LineChart> {
        match self {
            Finished::ClosedLoop(r) => plots::run_charts(&r.recording, &r.limits),
            Finished::Desaturation(r) => {
                plots::desaturation_charts(&r.recording, r.scenario.settings.theta_max)
            }
        }
    }

    fn summary(&self) -> Result<serde_json::Value, WriteError> {
        match self {
            Finished::ClosedLoop(r) => {
                output::run_summary(&meta(r), &r.recording, &r.stats, Vec::new())
            }
            Finished::Desaturation(r) => Ok(output::desaturation_summary(
                &r.scenario,
                &r.recording,
                &r.stats,
                &r.status,
                Vec::new(),
            )),
        }
    }

    fn write_into(&self, out: Partial) -> Result<(), WriteError> {
        match self {
            Finished::ClosedLoop(r) => output::write_all(
                out,
                &meta(r),
                &r.recording,
                &r.stats,
                r.sky.as_ref(),
                &r.scene,
            ),
            Finished::Desaturation(r) => {
                output::write_desaturation(out, &r.scenario, &r.recording, &r.stats, &r.status)
            }
        }
    }
}
