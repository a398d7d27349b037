//! The keep-out commands: `lyra design --keepout` (a slew's gains and certificate) and
//! `lyra keepout-mc` (the Monte Carlo).

use crate::CliError;
use indicatif::{ProgressBar, ProgressStyle};
use lyra::run;

/// `lyra design --keepout FILE`: the gains a keep-out slew flies with and its certificate.
pub(crate) fn design_keepout(file: &std::path::Path) -> Result<(), CliError> {
    let bad = |m: String| CliError::BadInput(m);
    let s = run::load_file(file).map_err(|e| bad(e.to_string()))?;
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

pub(crate) fn keepout_mc_cmd(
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
