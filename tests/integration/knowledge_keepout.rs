//! A keep-out slew on estimated knowledge (`keepout.knowledge_bound_deg = δ`): the zones are
//! planned inflated by δ, so the axis the law steers (its estimate's) keeps δ out of each, and
//! the true axis stays out while the estimate is within δ of the truth. Shown both ways on
//! 200 seeds of the sec. 2.4.3 slew (`keepout_fig2_5`, with 0.1 N·m wheels), its tracker
//! blinded all run long so that the estimate keeps the error it was drawn with (σ = 5° per
//! axis) plus the gyro's drift:
//! - with δ = 22° (4.4σ: a draw of norm above it has probability 2e-4 per seed) the slew is
//!   certified and the true axis stays out of the zone in every seed;
//! - with δ = 0 the zones are planned as given, the true path passes at the nominal 9.2° minus
//!   the error's component toward the zone, and some seeds enter it (the chance is
//!   P(z > 9.2°/5°) ≈ 3 % a seed).

use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use rayon::prelude::*;
use std::path::Path;

const FIG_2_5: &str = include_str!("../../scenarios/keepout_fig2_5.toml");
const SENSORS: &str = r#"
[[star_tracker]]
boresight = [0.0, 1.0, 0.0]
noise_cross_arcsec = 5.0
noise_about_arcsec = 40.0
rate_hz = 5.0
latency_s = 0.05
exclusions = [{ direction = [1.0, 0.0, 0.0], half_angle_deg = 179.9 }]

[gyro]
rate_hz = 10.0
arw_deg_rt_h = 0.005
rrw_deg_h_rt_h = 0.02
bias_deg_h = [1.0, -0.5, 0.3]

[estimator]
kind = "mekf"
initial_attitude_sigma_deg = 5.0
initial_bias_sigma_deg_h = 2.0
"#;

fn scenario(seed: u64, delta_deg: f64) -> String {
    FIG_2_5
        .replace(
            "duration = 4000.0",
            &format!("duration = 1200.0\nknowledge = \"estimated\"\nseed = {seed}"),
        )
        .replace("max_torque = 0.05", "max_torque = 0.1")
        .replace(
            "[keepout]",
            &format!("[keepout]\nknowledge_bound_deg = {delta_deg}"),
        )
        + SENSORS
}

/// Each seed's (entered a zone, smallest true margin in rad).
fn fly(delta_deg: f64) -> Vec<(bool, f64)> {
    (0..200u64)
        .into_par_iter()
        .map(|seed| {
            let s = Scenario::from_toml(&scenario(seed, delta_deg), "ko.toml", Path::new("."))
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let (_, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
            let slew = stats.slew.unwrap();
            let margin = slew
                .min_margin_rad
                .iter()
                .map(|(_, m)| *m)
                .fold(f64::MAX, f64::min);
            (slew.first_violation.is_some(), margin)
        })
        .collect()
}

#[test]
fn the_inflated_certificate_keeps_the_true_axis_out_and_the_bare_one_does_not() {
    let guarded = fly(22.0);
    let worst = guarded.iter().map(|(_, m)| *m).fold(f64::MAX, f64::min);
    assert!(
        guarded.iter().all(|(entered, _)| !entered),
        "a seed entered the zone with δ = 22°"
    );
    assert!(worst > 0.0, "{worst}");
    let bare = fly(0.0);
    let entered = bare.iter().filter(|(e, _)| *e).count();
    println!(
        "δ = 22°: 0 of 200 seeds entered, the smallest true margin {:.2}°; δ = 0: {entered} of 200 entered",
        worst.to_degrees()
    );
    assert!(entered > 0, "no seed entered the zone with δ = 0");
    // The summary carries the bound the zones were planned with.
    let s = Scenario::from_toml(&scenario(0, 22.0), "ko.toml", Path::new(".")).unwrap();
    let lyra::control::Control::Slew(slew) = &s.control else {
        panic!("a slew")
    };
    assert_eq!(
        slew.plan_summary().knowledge_bound_rad,
        Some(22f64.to_radians())
    );
}

#[test]
fn an_estimated_slew_needs_its_bound_and_a_true_one_refuses_it() {
    let text = scenario(0, 1.0).replace("knowledge_bound_deg = 1\n", "");
    let e = Scenario::from_toml(&text, "ko.toml", Path::new("."))
        .err()
        .unwrap();
    assert_eq!(e.field, "keepout.knowledge_bound_deg", "{e}");
    let truth = FIG_2_5.replace("[keepout]", "[keepout]\nknowledge_bound_deg = 1.0");
    let e = Scenario::from_toml(&truth, "ko.toml", Path::new("."))
        .err()
        .unwrap();
    assert_eq!(e.field, "keepout.knowledge_bound_deg", "{e}");
    let bad = scenario(0, -1.0);
    let e = Scenario::from_toml(&bad, "ko.toml", Path::new("."))
        .err()
        .unwrap();
    assert_eq!(e.field, "keepout.knowledge_bound_deg", "{e}");
}
