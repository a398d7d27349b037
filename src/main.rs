//! The `lyra` command line.

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use lyra::answers::{self, ArgError};
use lyra::run::{self, Finished, Loaded};
use lyra::simulation::Ending;
use lyra::Outputs;
use lyra_sim::desat::DesatEnding;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

/// `println!` that stays quiet when stdout is closed (`lyra … | head`): whatever the command
/// wrote is written, and a closed pipe is no reason to panic.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod desat_cmd;

#[derive(Parser)]
#[command(
    name = "lyra",
    version,
    about = "Lyapunov-based spacecraft attitude control"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum LawArg {
    Dcm,
    Quaternion,
    Mrp,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write timeseries.csv, summary.json and plots.
    Run {
        /// Scenario TOML file.
        file: PathBuf,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the results already in the output directory.
        #[arg(long)]
        force: bool,
        /// The most timeseries.csv may take, as bytes or with K, M or G (binary units):
        /// a run that would record more is refused before it starts.
        #[arg(long, value_parser = parse_size, default_value = "1G")]
        max_output: u64,
    },
    /// Accuracy bounds under a bounded disturbance (sec. 1.5–1.6), as JSON.
    Bounds {
        /// Principal inertias A,B,C in kg·m².
        #[arg(
            long,
            value_delimiter = ',',
            required = true,
            allow_hyphen_values = true
        )]
        inertia: Vec<f64>,
        /// Law: dcm (uses --k-a, --k-w), quaternion (--k-q, --k-w) or mrp (--k, --p).
        #[arg(long, value_enum, default_value = "dcm")]
        law: LawArg,
        /// DCM attitude gain k_a, N·m.
        #[arg(long, allow_hyphen_values = true)]
        k_a: Option<f64>,
        /// Quaternion attitude gain k_q, N·m.
        #[arg(long, allow_hyphen_values = true)]
        k_q: Option<f64>,
        /// MRP attitude gain K, N·m.
        #[arg(long, allow_hyphen_values = true)]
        k: Option<f64>,
        /// Rate gain k_ω, N·m·s.
        #[arg(long, allow_hyphen_values = true)]
        k_w: Option<f64>,
        /// MRP rate gain P, N·m·s.
        #[arg(long, allow_hyphen_values = true)]
        p: Option<f64>,
        /// Disturbance bound M_max, N·m.
        #[arg(long, allow_hyphen_values = true)]
        m_max: f64,
    },
    /// The keep-out Monte Carlo: random slews around 1–3 random cones, on all cores.
    /// Writes cases.csv and report.json; prints the report.
    KeepoutMc {
        /// Number of cases.
        #[arg(long, default_value_t = 10_000, allow_hyphen_values = true)]
        cases: usize,
        /// Seed (results depend on it and the case index only).
        #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
        seed: u64,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
        threads: usize,
        /// Output directory.
        #[arg(long, default_value = "out/keepout_mc")]
        out: PathBuf,
        /// Draw the hard feasible cases (grazing starts, 4–5 zones, moving zones, off-diagonal
        /// inertia, tight wheels), every gain chosen by the planner.
        #[arg(long)]
        hard: bool,
    },
    /// A campaign: a base scenario run many times with dispersed parameters, on all cores.
    /// Writes runs.csv, report.json and histograms.
    Campaign {
        /// Campaign TOML file.
        file: PathBuf,
        /// Output directory (default: out/<campaign name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
        threads: usize,
        /// Overwrite results already in the output directory.
        #[arg(long)]
        force: bool,
        /// Only draw the runs and write fmu_plan.json, their FMU form (for
        /// `python -m lyra_dask --fmu`).
        #[arg(long)]
        plan_only: bool,
    },
    /// Chapter 4's desaturation tools.
    Desat {
        #[command(subcommand)]
        command: DesatCommand,
    },
    /// The smallest gains meeting an accuracy requirement, as JSON.
    Design {
        /// Principal inertias A,B,C in kg·m².
        #[arg(
            long,
            value_delimiter = ',',
            required_unless_present = "keepout",
            allow_hyphen_values = true
        )]
        inertia: Vec<f64>,
        /// Disturbance bound M_max, N·m.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "keepout")]
        m_max: Option<f64>,
        /// Required attitude accuracy per axis, rad.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "keepout")]
        attitude_rad: Option<f64>,
        /// Required rate accuracy per axis, rad/s.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "keepout")]
        rate_rad_s: Option<f64>,
        /// A keep-out slew scenario: print the gains its planner flies with (the fastest that
        /// certify where the file sets them to "auto") and the certificate, as JSON.
        #[arg(long, conflicts_with_all = ["inertia", "m_max", "attitude_rad", "rate_rad_s"])]
        keepout: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum DesatCommand {
    /// Solve (4.9), minimise f sin(φ+ψ) + θ(g sin φ − h sin ψ) over |θ| ≤ θ_max, exactly
    /// (Appendix A) and approximately (4.11); prints JSON, angles in radians.
    Solve {
        /// f.
        #[arg(long, allow_hyphen_values = true)]
        f: f64,
        /// g.
        #[arg(long, allow_hyphen_values = true)]
        g: f64,
        /// h.
        #[arg(long, allow_hyphen_values = true)]
        h: f64,
        /// θ_max, degrees, in (0, 90).
        #[arg(long, allow_hyphen_values = true)]
        theta_max_deg: f64,
    },
}

/// Why a command failed; [`CliError::exit_code`] is the one mapping to exit codes.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// The input is invalid (a scenario, an argument): exit code 2, nothing written.
    #[error("{0}")]
    BadInput(String),
    /// The run or a write failed: exit code 1.
    #[error("{0}")]
    Failed(String),
    /// The run finished and its outputs are written, but a guarantee was violated (a keep-out
    /// zone entered): exit code 3.
    #[error("{0}")]
    Violated(String),
    /// A signal stopped the run, and what it recorded is written: exit code 128 + the signal.
    #[error("{message}")]
    Interrupted { signal: usize, message: String },
}

impl From<lyra::output::WriteError> for CliError {
    fn from(e: lyra::output::WriteError) -> Self {
        CliError::Failed(format!("writing the outputs: {e}"))
    }
}

impl CliError {
    fn exit_code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
            CliError::Violated(_) => 3,
            // The shell's convention: 128 + the signal's number (130 SIGINT, 143 SIGTERM).
            CliError::Interrupted { signal, .. } => (128 + *signal).min(255) as u8,
        }
    }
}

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

impl From<ArgError> for CliError {
    fn from(e: ArgError) -> Self {
        CliError::BadInput(e.cli_message())
    }
}

/// Print a command's JSON answer; its refusal is bad input.
fn print_json(answer: Result<serde_json::Value, ArgError>) -> Result<(), CliError> {
    let v = answer?;
    say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    Ok(())
}

/// `--max-output`: bytes, or a number with K, M or G (powers of 1024).
fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (number, scale) = match t.chars().last() {
        Some('K' | 'k') => (&t[..t.len() - 1], 1u64 << 10),
        Some('M' | 'm') => (&t[..t.len() - 1], 1 << 20),
        Some('G' | 'g') => (&t[..t.len() - 1], 1 << 30),
        _ => (t, 1),
    };
    let n: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("{text} is not a size (bytes, or a number with K, M or G)"))?;
    if !(n.is_finite() && n > 0.0) {
        return Err(format!("{text} must be a positive size"));
    }
    Ok((n * scale as f64).min(u64::MAX as f64) as u64)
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

fn run_cmd(
    file: &std::path::Path,
    out: Option<PathBuf>,
    force: bool,
    max_output: u64,
) -> Result<(), CliError> {
    let loaded = run::load_file(file).map_err(|e| CliError::BadInput(e.to_string()))?;
    let (name, long) = match &loaded {
        Loaded::Scenario(s) => {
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
            (
                s.name.clone(),
                (s.duration / s.control_period).round() >= 20_000.0,
            )
        }
        Loaded::Desaturation(s) => (s.name.clone(), true),
    };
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
    if let Finished::ClosedLoop(r) = &finished {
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
    if let Finished::ClosedLoop(r) = &finished {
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
    if let Finished::Desaturation(r) = &finished {
        let rows = r.recording.recorded_rows;
        match &r.ending {
            DesatEnding::Failed { t, error } => {
                return Err(CliError::Failed(format!(
                    "simulation failed at t = {t} s: {error}; the {rows} rows recorded until then are in {} (status \"failed\")",
                    dir.display()
                )))
            }
            DesatEnding::Interrupted { t, signal } => {
                return Err(CliError::Interrupted {
                    signal: *signal,
                    message: format!(
                        "interrupted at t = {t} s; the {rows} rows recorded until then are in {} (status \"interrupted\")",
                        dir.display()
                    ),
                })
            }
            DesatEnding::Complete | DesatEnding::Unwritten { .. } => {}
        }
    }
    if let Some(v) = finished.violation() {
        return Err(CliError::Violated(format!(
            "{v}; outputs are in {}",
            dir.display()
        )));
    }
    match &finished {
        Finished::ClosedLoop(r) => say!(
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
        Finished::Desaturation(r) => desat_cmd::print_desaturation(r, &dir),
    }
    Ok(())
}

/// `lyra design --keepout FILE`: the gains a keep-out slew flies with and its certificate.
fn design_keepout(file: &std::path::Path) -> Result<(), CliError> {
    let bad = |m: String| CliError::BadInput(m);
    let loaded = run::load_file(file).map_err(|e| bad(e.to_string()))?;
    let Loaded::Scenario(s) = loaded else {
        return Err(bad(format!(
            "{}: a desaturation scenario has no keep-out slew",
            file.display()
        )));
    };
    let lyra::control::Control::Slew(slew) = &s.control else {
        return Err(bad(format!(
            "{}: not a keep-out slew (law = \"keepout\" with a pointing reference)",
            file.display()
        )));
    };
    let plan = slew.plan_summary();
    let json = serde_json::json!({
        "scenario": s.name,
        "gains": plan.gains,
        "certificate": plan.certificate,
        "warnings": plan.warnings,
    });
    say!(
        "{}",
        serde_json::to_string_pretty(&json).map_err(|e| CliError::Failed(e.to_string()))?
    );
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

fn keepout_mc_cmd(
    cases: usize,
    seed: u64,
    threads: usize,
    out: &std::path::Path,
    kind: lyra::keepout_mc::Cases,
) -> Result<(), CliError> {
    if cases == 0 {
        return Err(CliError::BadInput("--cases: 0 must be at least 1".into()));
    }
    let bar = ProgressBar::new(cases as u64);
    bar.set_style(
        ProgressStyle::with_template("keep-out Monte Carlo [{bar:40}] {pos}/{len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (results, report) = lyra::keepout_mc::run(cases, seed, threads, kind, |n| {
        if n % 50 == 0 {
            bar.set_position(n as u64)
        }
    })
    .map_err(|e| CliError::BadInput(e.to_string()))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::Failed(format!("{}: {e}", out.display())))?;
    let json = lyra::output::write_keepout_mc(out, &results, &report)?;
    say!("{json}");
    Ok(())
}

fn campaign_cmd(
    file: &std::path::Path,
    out: Option<PathBuf>,
    threads: usize,
    force: bool,
    plan_only: bool,
) -> Result<(), CliError> {
    use lyra::campaign;
    let spec =
        lyra::scenario::campaign::load(file).map_err(|e| CliError::BadInput(e.to_string()))?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&spec.name));
    let held: Vec<&str> = ["runs.csv", "report.json", "fmu_plan.json"]
        .into_iter()
        .filter(|f| dir.join(f).exists())
        .collect();
    if !held.is_empty() && !force {
        return Err(CliError::BadInput(format!(
            "{} already holds campaign results ({}); pass --force to overwrite them",
            dir.display(),
            held.join(", ")
        )));
    }
    // What went wrong inside keeps its kind (bad input found while drawing, or a failed
    // write); a failure of the all-or-nothing move itself is a failed write.
    let outcome = lyra::output::all_or_nothing(&dir, |partial| -> Result<String, CliError> {
        {
            let write = |name: &str, text: String| {
                std::fs::write(partial.join(name), text)
                    .map_err(|e| CliError::Failed(format!("writing {name}: {e}")))
            };
            if plan_only {
                let plan =
                    campaign::fmu_plan(&spec).map_err(|e| CliError::BadInput(e.to_string()))?;
                write(
                    "fmu_plan.json",
                    serde_json::to_string_pretty(&plan).unwrap_or_default(),
                )?;
                return Ok(format!(
                    "{}: {} runs drawn; fmu_plan.json in {}",
                    spec.name,
                    spec.runs,
                    dir.display()
                ));
            }
            let bar = ProgressBar::new(spec.runs as u64);
            bar.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_message(spec.name.clone());
            let started = std::time::Instant::now();
            let (results, used) = campaign::run(&spec, threads, |n| bar.set_position(n as u64))
                .map_err(|e| CliError::BadInput(e.to_string()))?;
            let wall = started.elapsed().as_secs_f64();
            bar.finish_and_clear();
            let rows = campaign::rows(&results);
            let report = campaign::report(&spec, &rows, used, wall);
            write("runs.csv", campaign::runs_csv(&spec, &rows))?;
            write(
                "report.json",
                serde_json::to_string_pretty(&report).unwrap_or_default(),
            )?;
            for (k, name) in campaign::metric_names(&spec).iter().enumerate() {
                let v: Vec<f64> = rows
                    .iter()
                    .filter_map(|r| r.outcome.as_ref().ok().map(|m| m[k]))
                    .collect();
                let _ = lyra::plots::histogram(
                    &partial.join(format!("hist_{name}.png")),
                    &format!("{}: {name} over {} runs", spec.name, v.len()),
                    name,
                    &v,
                    30,
                );
            }
            Ok(format!(
            "{}: {} runs ({} ok, {} rejected, {} redraws) in {wall:.2} s on {used} threads; results in {}",
            spec.name,
            results.len(),
            report["ok"],
            report["rejected"],
            report["redraws"],
            dir.display()
        ))
        }
    });
    if outcome.is_err() && std::fs::read_dir(&dir).is_ok_and(|mut d| d.next().is_none()) {
        let _ = std::fs::remove_dir(&dir);
    }
    let message = outcome?;
    say!("{message}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::KeepoutMc {
            cases,
            seed,
            threads,
            out,
            hard,
        } => keepout_mc_cmd(
            cases,
            seed,
            threads,
            &out,
            if hard {
                lyra::keepout_mc::Cases::Hard
            } else {
                lyra::keepout_mc::Cases::Random
            },
        ),
        Command::Run {
            file,
            out,
            force,
            max_output,
        } => run_cmd(&file, out, force, max_output),
        Command::Bounds {
            inertia,
            law,
            k_a,
            k_q,
            k,
            k_w,
            p,
            m_max,
        } => print_json(answers::bounds(
            &inertia,
            match law {
                LawArg::Dcm => answers::Law::Dcm,
                LawArg::Quaternion => answers::Law::Quaternion,
                LawArg::Mrp => answers::Law::Mrp,
            },
            answers::Gains {
                k_a,
                k_q,
                k,
                k_w,
                p,
            },
            m_max,
        )),
        Command::Campaign {
            file,
            out,
            threads,
            force,
            plan_only,
        } => campaign_cmd(&file, out, threads, force, plan_only),
        Command::Desat {
            command:
                DesatCommand::Solve {
                    f,
                    g,
                    h,
                    theta_max_deg,
                },
        } => print_json(answers::desat_solve(f, g, h, theta_max_deg)),
        Command::Design {
            keepout: Some(file),
            ..
        } => design_keepout(&file),
        Command::Design {
            inertia,
            m_max,
            attitude_rad,
            rate_rad_s,
            keepout: None,
        } => print_json(answers::design(
            &inertia,
            m_max.unwrap_or_default(),
            attitude_rad.unwrap_or_default(),
            rate_rad_s.unwrap_or_default(),
        )),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
