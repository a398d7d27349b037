//! Run outputs: `timeseries.csv`, `summary.json` and PNG plots, written all-or-nothing.
//!
//! Files are first written under `DIR/.partial/` and moved into `DIR` only when every one is
//! complete, so an interrupted or failed run never leaves a half-written result.

use crate::plots;
pub use crate::timeseries::{csv, CsvStream};
use lyra_sim::observe::tally::RunStats;
use lyra_sim::recording::Recording;
pub use lyra_sim::recording::{settling_time, RouteDeviation};
pub use lyra_sim::run::Status;
use std::fs;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why outputs could not be written (nothing is left half-written either way).
#[derive(Debug, Error)]
pub enum WriteError {
    /// A file or folder operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// summary.json could not be formed.
    #[error("summary.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// `fs::write`, its error naming the file.
fn write_file(path: PathBuf, contents: impl AsRef<[u8]>) -> Result<(), WriteError> {
    fs::write(&path, contents).map_err(|source| WriteError::Io { path, source })
}

/// An I/O error on `path`.
fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `summary.json`'s content.
#[derive(serde::Serialize)]
pub struct Summary<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// lyra's version.
    pub lyra_version: &'static str,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Control period, s.
    pub control_period_s: f64,
    /// The run's figures.
    #[serde(flatten)]
    pub stats: &'a RunStats,
    /// Time after which the attitude error stays below 1°, s (null if it never does).
    pub settle_1deg_s: Option<f64>,
    /// The rows of `timeseries.csv`, and the plots' share of them.
    pub records: Records,
    /// The plot files written, or why none were.
    pub plots: Vec<String>,
    /// How the scenario was read, where the user should know (a section ignored, say).
    pub notes: &'a [String],
    /// How the run ended.
    #[serde(flatten)]
    pub status: &'a Status,
    /// A route run's deviation of the imaged ground point from the route point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub route: Option<RouteDeviation>,
}

/// How many rows `timeseries.csv` has, and which of them the plots draw: every one, or for a
/// run too long to hold in memory every `plotted_every`-th one and the last (its rows were
/// streamed to the file; see `lyra_sim::recording`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Records {
    /// Rows in `timeseries.csv`.
    pub rows: u64,
    /// The plots draw rows 0, k, 2k, … and the last, k being this (1: every row).
    pub plotted_every: u64,
}

impl Records {
    /// Of a recording.
    pub fn of(rec: &Recording) -> Self {
        Self {
            rows: rec.recorded_rows,
            plotted_every: rec.kept_every,
        }
    }
}

/// What `summary.json` says about the run besides its figures.
pub struct RunMeta<'a> {
    /// Scenario name.
    pub name: &'a str,
    /// Simulated time, s.
    pub duration: f64,
    /// Control period, s.
    pub control_period: f64,
    /// Write PNG plots.
    pub plots: bool,
    /// The scenario's notes, for `summary.json`.
    pub notes: &'a [String],
    /// How the run ended.
    pub status: &'a Status,
    /// The wheels' limits, for the plots' limit lines.
    pub limits: &'a plots::Limits,
}

/// A route run's ground tracks as GeoJSON (RFC 7946: `[longitude, latitude]` in degrees,
/// geodetic): the route the reference aims at and the track the boresight actually imaged.
pub fn geojson(rec: &Recording) -> Option<Vec<(&'static str, String)>> {
    let line = |lat: &str, lon: &str, name: &str| -> Option<String> {
        let (la, lo) = (rec.column(lat)?, rec.column(lon)?);
        let positions: Vec<[f64; 2]> = lo.iter().zip(&la).map(|(x, y)| [*x, *y]).collect();
        Some(lyra_sim::ground_track::line_collection(name, &positions))
    };
    Some(vec![
        (
            "route.geojson",
            line("route_lat_gd_deg", "route_lon_deg", "route")?,
        ),
        (
            "imaged_track.geojson",
            line("lat_gd_deg", "lon_deg", "imaged track")?,
        ),
    ])
}

/// An output folder being written: its files go into `DIR/.partial/` and move into `DIR` only
/// when [`Partial::commit`] is called; dropped without it, the partial folder is removed, so
/// nothing is ever left half-written in `DIR`.
pub struct Partial {
    dir: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl Partial {
    /// Start writing into `dir` (created if need be), with a fresh partial folder.
    pub fn create(dir: &Path) -> Result<Self, WriteError> {
        let partial = dir.join(".partial");
        let _ = fs::remove_dir_all(&partial);
        fs::create_dir_all(&partial).map_err(io_error(&partial))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// The partial folder, where the files are written.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// `timeseries.csv` in the partial folder, to stream a run's rows into.
    pub fn timeseries(&self) -> Result<CsvStream, WriteError> {
        let path = self.partial.join("timeseries.csv");
        CsvStream::create(&path).map_err(|source| WriteError::Io { path, source })
    }

    /// Move every file written into the output folder.
    pub fn commit(mut self) -> Result<(), WriteError> {
        for entry in fs::read_dir(&self.partial).map_err(io_error(&self.partial))? {
            let entry = entry.map_err(io_error(&self.partial))?;
            let to = self.dir.join(entry.file_name());
            fs::rename(entry.path(), &to).map_err(io_error(&to))?;
        }
        self.committed = true;
        let _ = fs::remove_dir_all(&self.partial);
        Ok(())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.partial);
        }
    }
}

/// Write a set of files all or nothing: `write` fills a [`Partial`] folder of `dir`, and only
/// when it succeeds are its files moved into `dir`; the partial folder is removed either way.
pub fn all_or_nothing<T, E: From<WriteError>>(
    dir: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, E> {
    let out = Partial::create(dir)?;
    let value = write(out.path())?;
    out.commit()?;
    Ok(value)
}

/// The rows of `rec` as `timeseries.csv` in `partial`, unless the run streamed them there.
fn write_timeseries(partial: &Path, rec: &Recording) -> Result<(), WriteError> {
    if rec.streamed {
        return Ok(());
    }
    write_file(partial.join("timeseries.csv"), csv(rec))
}

/// `summary.json`'s content for a closed-loop run that wrote the plots `plots`.
pub fn run_summary(
    meta: &RunMeta,
    rec: &Recording,
    stats: &RunStats,
    plots: Vec<String>,
) -> Result<serde_json::Value, WriteError> {
    let summary = Summary {
        scenario: meta.name,
        lyra_version: env!("CARGO_PKG_VERSION"),
        duration_s: meta.duration,
        control_period_s: meta.control_period,
        stats,
        settle_1deg_s: rec.figures.settle_1deg_s(),
        records: Records::of(rec),
        plots,
        notes: meta.notes,
        status: meta.status,
        route: rec.figures.route(),
    };
    Ok(serde_json::to_value(&summary)?)
}

/// Write every output of a run into `out`, then move them into its folder; a slew's sky map
/// when `sky` is given.
pub fn write_all(
    out: Partial,
    meta: &RunMeta,
    rec: &Recording,
    stats: &RunStats,
    sky: Option<&plots::SkyMap>,
    scene: &[lyra_plant::SceneBody],
) -> Result<(), WriteError> {
    let (name, with_plots) = (meta.name, meta.plots);
    let partial = out.path();
    {
        write_timeseries(partial, rec)?;
        if let Some(files) = geojson(rec) {
            for (name, text) in files {
                write_file(partial.join(name), text)?;
            }
        }
        if !scene.is_empty() {
            write_file(
                partial.join("scene.glb"),
                crate::scene_export::glb(scene, &rec.frames),
            )?;
        }
        let mut written = Vec::new();
        if with_plots {
            match plots::time_series(partial, rec, meta.limits) {
                Ok(files) => written = files,
                Err(e) => written.push(format!("skipped: {e}")),
            }
            if let (Some(map), Some(x), Some(y), Some(z)) =
                (sky, rec.column("n_x"), rec.column("n_y"), rec.column("n_z"))
            {
                let n: Vec<nalgebra::Vector3<f64>> = (0..x.len())
                    .map(|i| nalgebra::Vector3::new(x[i], y[i], z[i]))
                    .collect();
                let title = format!("{name}: axis path (Hammer equal-area, inertial axes)");
                match plots::sky_map(&partial.join("sky_map.png"), &title, &n, map) {
                    Ok(()) => written.push("sky_map.png".into()),
                    Err(e) => written.push(format!("sky map skipped: {e}")),
                }
            }
        }
        let json = serde_json::to_string_pretty(&run_summary(meta, rec, stats, written)?)?;
        write_file(partial.join("summary.json"), json)?;
    }
    out.commit()
}

/// The keep-out Monte Carlo's outputs, all-or-nothing: `cases.csv` (one row per case) and
/// `report.json`. Returns the report's JSON.
pub fn write_keepout_mc(
    dir: &Path,
    results: &[lyra_sim::keepout_mc::CaseResult],
    report: &lyra_sim::keepout_mc::Report,
) -> Result<String, WriteError> {
    let mut csv = String::from(
        "index,cones,ellipse,start,start_clearance_rad,rate0_rad_s,control_period,wheel_torque,refused,planned_zones,initial_err_rad,final_err_rad,converged_s,min_margin_rad,violation_samples,max_requested_torque,torque_over_limit_samples,near_saddle_s,v_rise_over_v0,v_peak_over_v0,steps,failed,k_r\n",
    );
    for r in results {
        let start = serde_json::to_value(r.start)?
            .as_str()
            .unwrap_or_default()
            .to_string();
        csv.push_str(&format!(
            "{},{},{},{start},{:e},{:e},{},{:e},{},{},{:e},{:e},{},{:e},{},{:e},{},{},{:e},{:e},{},{},{:e}\n",
            r.index,
            r.cones,
            u8::from(r.ellipse),
            r.start_clearance_rad,
            r.rate0_rad_s,
            r.control_period,
            r.wheel_torque,
            r.refused.unwrap_or(""),
            r.planned_zones,
            r.initial_err_rad,
            r.final_err_rad,
            r.converged_s.map_or("".into(), |t| t.to_string()),
            r.min_margin_rad,
            r.violation_samples,
            r.max_requested_torque,
            r.torque_over_limit_samples,
            r.near_saddle_s,
            r.v_rise_over_v0,
            r.v_peak_over_v0,
            r.steps,
            // Quoted, as a message may hold commas.
            r.failed.as_ref().map_or(String::new(), |f| format!(
                "\"{}\"",
                f.to_string().replace('"', "\"\"")
            )),
            r.k_r,
        ));
    }
    let json = serde_json::to_string_pretty(report)?;
    all_or_nothing(dir, |partial| -> Result<String, WriteError> {
        write_file(partial.join("cases.csv"), &csv)?;
        write_file(partial.join("report.json"), &json)?;
        Ok(json.clone())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_time_is_the_last_crossing() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let e = [5.0, 0.5, 2.0, 0.5, 0.1];
        assert_eq!(settling_time(&t, &e, 1.0), Some(3.0));
        assert_eq!(settling_time(&t, &[2.0; 5], 1.0), None);
        assert_eq!(settling_time(&t, &[0.0; 5], 1.0), Some(0.0));
    }
}
