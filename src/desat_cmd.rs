//! What `lyra run` prints after a desaturation run (chapter 4).

use lyra::desat::DesatStats;
use lyra::run::Finished;
use std::path::Path;

/// The run's one-line account: momenta before and after, the Sun angle kept, the turns.
pub(crate) fn print_desaturation(r: &Finished, stats: &DesatStats, dir: &Path) {
    say!(
        "{}: {:.1} days in {:.3} s ({} samples); {} {:.4} -> {:.4} N·m·s (what the planner drives down); |K| {:.4} -> {:.4} N·m·s, |H| {:.4} -> {:.4} N·m·s; Sun at most {:.3}° from the mean normal once inside the limit ({} turns); results in {}",
        r.name,
        r.duration / 86400.0,
        r.stats.sim_wall_s,
        r.stats.control_samples,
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
