//! What `lyra run` prints after a desaturation run (chapter 4).

use lyra::run::DesaturationRun;
use std::path::Path;

/// The run's one-line account: momenta before and after, the Sun angle kept, the turns.
pub(crate) fn print_desaturation(r: &DesaturationRun, dir: &Path) {
    let (s, stats) = (&r.scenario, &r.stats);
    say!(
        "{}: {:.1} days in {:.3} s ({} steps); {} {:.4} -> {:.4} N·m·s (what the planner drives down); |K| {:.4} -> {:.4} N·m·s, |H| {:.4} -> {:.4} N·m·s; Sun at most {:.3}° from the mean normal once inside the limit ({} turns); results in {}",
        s.name,
        s.duration / 86400.0,
        stats.sim_wall_s,
        stats.steps,
        stats.reduced.quantity,
        stats.reduced.initial,
        stats.reduced.r#final,
        stats.initial_k_norm,
        stats.final_k_norm,
        stats.initial_h_norm,
        stats.final_h_norm,
        stats.sun.max_angle_after_start_rad.to_degrees(),
        stats.turns,
        dir.display()
    );
}
