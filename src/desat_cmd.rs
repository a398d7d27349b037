//! `lyra desat solve` and `lyra run` on a desaturation scenario (chapter 4).

use super::{ArgError, CliError};
use indicatif::{ProgressBar, ProgressStyle};
use lyra::output;
use std::path::PathBuf;

/// Both solutions of (4.9) for the given coefficients, as JSON.
pub(crate) fn desat_solve_cmd(
    f: f64,
    g: f64,
    h: f64,
    theta_max_deg: f64,
) -> Result<serde_json::Value, ArgError> {
    use lyra_controller::guidance::desaturation::solver::{Problem, Solution};
    let p = Problem::new(f, g, h, theta_max_deg.to_radians()).map_err(|e| match e {
        lyra_controller::guidance::desaturation::solver::ProblemError::ThetaMax(_) => {
            ArgError::Domain(format!(
                "--theta-max-deg = {theta_max_deg} must be in (0, 90)"
            ))
        }
        other => ArgError::Domain(format!("--{other}")),
    })?;
    let json = |s: Solution| serde_json::json!({"phi": s.phi, "psi": s.psi, "theta": s.theta, "value": s.value});
    Ok(serde_json::json!({"exact": json(p.solve_exact()), "approx": json(p.solve_approx())}))
}

/// `lyra run` on a desaturation scenario (chapter 4).
pub(crate) fn desat_run_cmd(file: &std::path::Path, out: Option<PathBuf>) -> Result<(), CliError> {
    let scenario =
        lyra::scenario::desat::load(file).map_err(|e| CliError::BadInput(e.to_string()))?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(scenario.name.clone());
    let (rec, stats) = lyra::desat::run(&scenario, |f| bar.set_position((f * 1000.0) as u64))
        .map_err(|e| CliError::Failed(format!("simulation failed: {e}")))?;
    bar.finish_and_clear();
    output::write_desaturation(&dir, &scenario, &rec, &stats)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", dir.display())))?;
    // Never silent: the Sun past its limit once inside it is a violation (exit code 3).
    if let Some(v) = &stats.sun.violation {
        return Err(CliError::Violated(format!(
            "the Sun left its limit of {:.3}° (θ_max + {:.1}°) at t = {:.1} s ({:.3}° from the panels' mean normal then, {:.3}° past θ_max at the deepest); outputs are in {}",
            stats.sun.limit_rad.to_degrees(),
            lyra::desat::SUN_ANGLE_TOLERANCE.to_degrees(),
            v.t_s,
            v.angle_rad.to_degrees(),
            v.deepest_over_theta_max_rad.to_degrees(),
            dir.display()
        )));
    }
    println!(
        "{}: {:.1} days in {:.3} s ({} steps); |K| {:.4} -> {:.4} N·m·s, |H| {:.4} -> {:.4} N·m·s; Sun at most {:.3}° from the mean normal once inside the limit ({} turns); results in {}",
        scenario.name,
        scenario.duration / 86400.0,
        stats.sim_wall_s,
        stats.steps,
        stats.initial_k_norm,
        stats.final_k_norm,
        stats.initial_h_norm,
        stats.final_h_norm,
        stats.sun.max_angle_after_start_rad.to_degrees(),
        stats.turns,
        dir.display()
    );
    Ok(())
}
