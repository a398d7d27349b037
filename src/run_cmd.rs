//! `lyra run`: the output folder checked before the run, the run streamed into it, and what
//! the command prints and exits with for each ending.

use crate::CliError;
use indicatif::{ProgressBar, ProgressStyle};
use lyra::run;
use lyra::simulation::Ending;
use lyra::Outputs;
use std::path::PathBuf;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

/// Stop a run at its next sample on SIGINT or SIGTERM, recording which: the flag holds the
/// signal's number. Where signals cannot be caught, nothing sets it.
fn interrupt_flag() -> Arc<AtomicUsize> {
    let flag = Arc::new(AtomicUsize::new(0));
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Refused only for signals that cannot be caught; these two can.
        let _ = signal_hook::flag::register_usize(signal, Arc::clone(&flag), signal as usize);
    }
    flag
}

/// Before a run: the output folder must take files (made if missing, and written to once), and
/// hold none already unless `--force` lets the run replace them, as `lyra campaign` does.
fn check_output_folder(dir: &std::path::Path, force: bool) -> Result<(), CliError> {
    let unwritable = |e: std::io::Error| {
        CliError::BadInput(format!("--out {}: cannot write there: {e}", dir.display()))
    };
    // A folder made only to try it is taken away again: a run refused later leaves nothing.
    let made = !dir.exists();
    std::fs::create_dir_all(dir).map_err(unwritable)?;
    let held = std::fs::read_dir(dir)
        .map_err(unwritable)?
        .filter_map(Result::ok)
        .filter(|e| e.file_name() != ".partial")
        .count();
    if held > 0 && !force {
        return Err(CliError::BadInput(format!(
            "--out {}: the folder holds {held} entries already; give --force to replace the results, or another --out",
            dir.display()
        )));
    }
    let probe = dir.join(".lyra-write-check");
    std::fs::write(&probe, b"").map_err(unwritable)?;
    std::fs::remove_file(&probe).map_err(unwritable)?;
    if made {
        std::fs::remove_dir(dir).map_err(unwritable)?;
    }
    Ok(())
}

pub(crate) fn run_cmd(
    file: &std::path::Path,
    out: Option<PathBuf>,
    force: bool,
    max_output: u64,
) -> Result<(), CliError> {
    let loaded = run::load_file(file).map_err(|e| CliError::BadInput(e.to_string()))?;
    let s = &loaded;
    for n in &s.notes {
        eprintln!("note: {n}");
    }
    if let lyra::control::Control::Slew(slew) = &s.control {
        for w in &slew.report.warnings {
            eprintln!("warning: {w}");
        }
        if !slew.gains.auto.is_empty() {
            let gains = slew.plan_summary().gains;
            eprintln!(
                "note: the fastest gains that certify: {}",
                gains_line(&gains)
            );
        }
    }
    let name = s.name.clone();
    let long = (s.duration / s.control_period).round() >= 20_000.0;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&name));
    let existed = dir.exists();
    check_output_folder(&dir, force)?;
    // timeseries.csv is written as the run goes, into the output's partial folder: memory
    // keeps only the rows the plots draw, whatever the duration.
    let partial = lyra::output::Partial::create(&dir)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", dir.display())))?;
    let mut csv = partial
        .timeseries()
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", dir.display())))?;
    let bar = if long {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent}% eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b.set_message(name.clone());
        b
    } else {
        ProgressBar::hidden()
    };
    let interrupt = Some(interrupt_flag());
    let stream = lyra::recording::Stream {
        sink: &mut csv,
        keep_rows: run::KEPT_ROWS,
    };
    let simulated = run::simulate_streaming(loaded, max_output, interrupt, Some(stream), |f| {
        bar.set_position((f * 1000.0) as u64)
    });
    let finished = match simulated {
        Ok(finished) => finished,
        Err(e) => {
            // Refused before it ran: nothing of it stays, not even the folder it made.
            drop(partial);
            if !existed {
                let _ = std::fs::remove_dir(&dir);
            }
            return Err(match e {
                run::RunError::Build(m) => CliError::BadInput(format!("{}: {m}", file.display())),
                too_large @ run::RunError::TooLarge { .. } => {
                    CliError::BadInput(format!("{}: {too_large}", file.display()))
                }
                failed => CliError::Failed(failed.to_string()),
            });
        }
    };
    bar.finish_and_clear();
    let csv_path = csv.path().to_path_buf();
    if let Err(e) = csv.finish() {
        return Err(CliError::Failed(format!(
            "writing {}: {e}; nothing is left in {}",
            csv_path.display(),
            dir.display()
        )));
    }
    {
        let r = &finished;
        if let Some(slew) = &r.stats.slew {
            if slew.lingered_near_saddle {
                let hint = if slew.m_add_active_s > 0.0 {
                    "despite M_add: a stable spurious equilibrium, or too weak an escape torque"
                } else {
                    "set keepout.escape = true for the escape torque M_add"
                };
                eprintln!(
                    "warning: the axis lingered {:.0} s near a saddle ({hint})",
                    slew.near_saddle_s
                );
            }
        }
    }
    finished
        .write_into(partial)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", dir.display())))?;
    // Never silent: the outputs are there to look at, and the exit code says what happened.
    {
        let r = &finished;
        match &r.ending {
            Ending::Failed { reason, .. } => {
                return Err(CliError::Failed(format!(
                    "simulation failed: {reason}; the {} samples recorded until then are in {} (status \"failed\")",
                    r.recording.recorded_rows,
                    dir.display()
                )))
            }
            Ending::Interrupted { t, signal } => {
                return Err(CliError::Interrupted {
                    signal: *signal,
                    message: format!(
                        "interrupted at t = {t} s; the {} samples recorded until then are in {} (status \"interrupted\")",
                        r.recording.recorded_rows,
                        dir.display()
                    ),
                })
            }
            Ending::Ended { t, reason } => eprintln!("note: {reason} at t = {t} s: the run ends there"),
            Ending::Complete => {}
            // The sink's error was returned above.
            Ending::Unwritten { .. } => {}
        }
    }
    if let Some(v) = finished.violation() {
        return Err(CliError::Violated(format!(
            "{v}; outputs are in {}",
            dir.display()
        )));
    }
    let r = &finished;
    match &r.stats.desaturation {
        Some(desat) => crate::desat_cmd::print_desaturation(r, desat, &dir),
        None => say!(
            "{name}: {} steps in {:.3} s ({:.3} µs/step); final error {:.3e} rad{}; results in {}",
            r.stats.steps,
            r.stats.sim_wall_s,
            r.stats.us_per_step,
            r.stats.final_err_angle_rad,
            r.stats.slew.as_ref().map_or(String::new(), |s| format!(
                "; {}",
                gains_line(&s.plan.gains)
            )),
            dir.display()
        ),
    }
    Ok(())
}

/// A slew's gains as the printed line gives them, marking those the planner chose.
fn gains_line(g: &lyra::control::GainsSummary) -> String {
    let mark = |name: &str| {
        if g.auto.contains(&name) {
            " (auto)"
        } else {
            ""
        }
    };
    let escape = g.escape_torque.map_or(String::new(), |m| {
        format!(", escape_torque {m:.4e} N·m{}", mark("escape_torque"))
    });
    format!(
        "gains k_r {:.4e} N·m{}, k_w {:.4e} N·m·s{}{escape}",
        g.k_r,
        mark("k_r"),
        g.k_w,
        mark("k_w")
    )
}
