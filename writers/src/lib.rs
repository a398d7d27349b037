//! lyra-writers: a finished run's files. `timeseries.csv`, `summary.json`, the route and
//! ground track as GeoJSON, the Rapier scene as glTF and the PNG plots, written all or nothing
//! ([`output`]); the line plots as data before they are drawn ([`plots::LineChart`]). The CLI
//! and the Python package both write through [`Outputs`], so a run's files are the same from
//! either.

pub mod lower_exp;
pub mod output;
pub mod plots;
pub mod scene_export;
pub mod timeseries;

use lyra_sim::run::Finished;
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
fn meta(r: &Finished) -> RunMeta<'_> {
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
        plots::run_charts(&self.recording, &self.limits)
    }

    fn summary(&self) -> Result<serde_json::Value, WriteError> {
        output::run_summary(&meta(self), &self.recording, &self.stats, Vec::new())
    }

    fn write_into(&self, out: Partial) -> Result<(), WriteError> {
        output::write_all(
            out,
            &meta(self),
            &self.recording,
            &self.stats,
            self.sky.as_ref(),
            &self.scene,
        )
    }
}
