//! The `lyra` command line.

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use lyra::answers::{self, ArgError};
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` that stays quiet when stdout is closed (`lyra … | head`): whatever the command
/// wrote is written, and a closed pipe is no reason to panic.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod desat_cmd;
mod keepout_cmd;
mod run_cmd;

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
        /// Disturbance bound M_max, N·m: one for every axis, or M_x,M_y,M_z, one for each
        /// principal axis.
        #[arg(
            long,
            value_delimiter = ',',
            required = true,
            allow_hyphen_values = true
        )]
        m_max: Vec<f64>,
        /// What the law's knowledge is off by (`pointing_rad`, and `held_pointing_rad`).
        #[command(flatten)]
        knowledge: KnowledgeOpts,
        /// The loop sampled at a period (`held_attitude_rad`, `held_rate_rad_s`, `hold_factor`).
        #[command(flatten)]
        hold: HoldOpts,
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
    /// A scenario's controller as a lyra-flight configuration: writes flight_config.c and,
    /// where lyra's C plant can fly the scenario, plant_config.c (examples/flight/run.sh
    /// compiles them into a flight loop).
    FlightConfig {
        /// Scenario TOML file.
        file: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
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
        /// Disturbance bound M_max, N·m: one for every axis, or M_x,M_y,M_z, one for each
        /// principal axis (each axis is held to its own).
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required_unless_present = "keepout"
        )]
        m_max: Vec<f64>,
        /// Required attitude accuracy per axis, rad.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "keepout")]
        attitude_rad: Option<f64>,
        /// Required rate accuracy per axis, rad/s.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "keepout")]
        rate_rad_s: Option<f64>,
        /// Design for the loop as flown: the gains whose sampled-loop bounds meet the
        /// requirement.
        #[command(flatten)]
        hold: HoldOpts,
        /// With --period-s: design on an estimate; --attitude-rad is then required of the true
        /// error (`held_pointing_rad`).
        #[command(flatten)]
        knowledge: KnowledgeOpts,
        /// A keep-out slew scenario: print the gains its planner flies with (the fastest that
        /// certify where the file sets them to "auto") and the certificate, as JSON.
        #[arg(
            long,
            conflicts_with_all = ["inertia", "m_max", "attitude_rad", "rate_rad_s", "period_s"]
        )]
        keepout: Option<PathBuf>,
    },
}

/// What the law's knowledge is off by, for `lyra bounds` and `lyra design`.
#[derive(clap::Args)]
struct KnowledgeOpts {
    /// The attitude knowledge error bound (3σ), deg: the law acts on an estimate.
    #[arg(long, allow_hyphen_values = true)]
    knowledge_deg: Option<f64>,
    /// The gyro-bias estimate's error bound (3σ), deg/h.
    #[arg(long, allow_hyphen_values = true)]
    bias_deg_h: Option<f64>,
    /// The gyro's angle random walk, deg/√h.
    #[arg(long, allow_hyphen_values = true)]
    arw_deg_rt_h: Option<f64>,
    /// The gyro's reading rate, Hz: the law takes the last reading at each sample, so a gyro
    /// faster than the controller adds its noise unaveraged (default one reading a sample).
    #[arg(long, allow_hyphen_values = true, requires = "period_s")]
    gyro_hz: Option<f64>,
}

impl From<KnowledgeOpts> for answers::KnowledgeArgs {
    fn from(k: KnowledgeOpts) -> Self {
        Self {
            attitude_deg: k.knowledge_deg,
            bias_deg_h: k.bias_deg_h,
            arw_deg_rt_h: k.arw_deg_rt_h,
            gyro_hz: k.gyro_hz,
        }
    }
}

/// The loop as flown, for `lyra bounds` and `lyra design`.
#[derive(clap::Args)]
struct HoldOpts {
    /// The control period, s: the loop sampled at it, the command held until the next sample.
    #[arg(long, allow_hyphen_values = true)]
    period_s: Option<f64>,
    /// With --period-s: the command acts this long after its sample, s (default 0).
    #[arg(long, allow_hyphen_values = true, requires = "period_s")]
    delay_s: Option<f64>,
}

impl From<HoldOpts> for answers::HoldArgs {
    fn from(h: HoldOpts) -> Self {
        Self {
            period_s: h.period_s,
            delay_s: h.delay_s,
        }
    }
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

/// `lyra flight-config FILE --out DIR`.
fn flight_config_cmd(file: &std::path::Path, out: &std::path::Path) -> Result<(), CliError> {
    use lyra::flight_config::{config_source, flight_config, plant_source};
    let bad = |m: String| CliError::BadInput(m);
    let s = lyra::run::load_file(file).map_err(|e| bad(e.to_string()))?;
    let config = flight_config(&s).map_err(|e| bad(format!("{}: {e}", file.display())))?;
    let plant = plant_source(&s);
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::Failed(format!("{}: {e}", out.display())))?;
    let write = |name: &str, text: &str| {
        let path = out.join(name);
        std::fs::write(&path, text)
            .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))
    };
    write("flight_config.c", &config_source(&s.name, &config))?;
    match plant {
        Ok(text) => {
            write("plant_config.c", &text)?;
            say!(
                "{}: flight_config.c and plant_config.c in {}",
                s.name,
                out.display()
            );
        }
        Err(why) => say!(
            "{}: flight_config.c in {}; no plant_config.c, lyra's C plant cannot fly it ({why})",
            s.name,
            out.display()
        ),
    }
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
        } => keepout_cmd::keepout_mc_cmd(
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
        } => run_cmd::run_cmd(&file, out, force, max_output),
        Command::Bounds {
            inertia,
            law,
            k_a,
            k_q,
            k,
            k_w,
            p,
            m_max,
            knowledge,
            hold,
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
            &m_max,
            knowledge.into(),
            hold.into(),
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
        } => keepout_cmd::design_keepout(&file),
        Command::FlightConfig { file, out } => flight_config_cmd(&file, &out),
        Command::Design {
            inertia,
            m_max,
            attitude_rad,
            rate_rad_s,
            hold,
            knowledge,
            keepout: None,
        } => print_json(answers::design(
            &inertia,
            &m_max,
            attitude_rad.unwrap_or_default(),
            rate_rad_s.unwrap_or_default(),
            knowledge.into(),
            hold.into(),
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
