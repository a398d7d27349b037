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
const TRACKER: &str = r#"
[[star_tracker]]
boresight = [0.0, 1.0, 0.0]
noise_cross_arcsec = 5.0
noise_about_arcsec = 40.0
rate_hz = 5.0
latency_s = 0.05
exclusions = [{ direction = [1.0, 0.0, 0.0], half_angle_deg = 179.9 }]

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
        + TRACKER
        + &crate::common::gyro_and_filter(10.0, 5.0, 2.0)
}

/// Each of 200 seeds' (entered a zone, smallest true margin in rad, largest knowledge error
/// after the first tracker sample in rad), for the scenario `text` gives each seed.
fn fly_seeds(text: impl Fn(u64) -> String + Sync) -> Vec<(bool, f64, f64)> {
    (0..200u64)
        .into_par_iter()
        .map(|seed| {
            let s = Scenario::from_toml(&text(seed), "ko.toml", Path::new("."))
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let (_, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
            let slew = stats.slew.unwrap();
            let margin = slew
                .min_margin_rad
                .iter()
                .map(|(_, m)| *m)
                .fold(f64::MAX, f64::min);
            let error = stats.knowledge.unwrap().max_est_err_rad;
            (slew.first_violation.is_some(), margin, error)
        })
        .collect()
}

/// [`fly_seeds`] on the blinded-tracker slew with δ = `delta_deg`: (entered, margin).
fn fly(delta_deg: f64) -> Vec<(bool, f64)> {
    fly_seeds(|seed| scenario(seed, delta_deg))
        .into_iter()
        .map(|(entered, margin, _)| (entered, margin))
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

/// The sec. 2.4.3 slew on a working tracker (no exclusion) and a 0.5° start, with δ derived
/// from the estimator: each seed's true axis stays out of the zone, and δ is what the
/// filter's own covariance gives (3√(tr P) at its largest, here the start's 3√3 · 0.5°).
fn tracking(seed: u64) -> String {
    scenario(seed, 0.0)
        .replace("knowledge_bound_deg = 0\n", "")
        .replace(
            "exclusions = [{ direction = [1.0, 0.0, 0.0], half_angle_deg = 179.9 }]\n",
            "",
        )
        .replace(
            "initial_attitude_sigma_deg = 5.0",
            "initial_attitude_sigma_deg = 0.5",
        )
}

#[test]
fn a_derived_bound_keeps_the_true_axis_out_in_every_seed() {
    let s = Scenario::from_toml(&tracking(0), "ko.toml", Path::new(".")).unwrap();
    let plan = s.control.slew().expect("a slew").plan_summary();
    let derivation = plan.knowledge_bound_derivation.expect("derived");
    let delta = plan.knowledge_bound_rad.unwrap();
    // The covariance is largest just before the first tracker sample arrives (0.2 s, at
    // 5 Hz): the start's (0.5°)² per axis grown by the gyro at rest, as in the blinded case.
    let (t, deg) = (0.2f64, std::f64::consts::PI / 180.0);
    let expected = 3.0 * (3.0 * crate::common::propagated_variance(0.5 * deg, t)).sqrt();
    assert!(
        (delta - expected).abs() < 1e-9 * expected,
        "{delta} against {expected}"
    );
    assert!((derivation.worst_t_s - t).abs() < 1e-12);
    assert_eq!(derivation.trackers_counted, [0]);
    assert!(plan.certificate.as_ref().unwrap().certified);
    let runs = fly_seeds(tracking);
    let worst_margin = runs.iter().map(|r| r.1).fold(f64::MAX, f64::min);
    let worst_error = runs.iter().map(|r| r.2).fold(0.0, f64::max);
    println!(
        "derived δ = {:.3}°: 0 of 200 seeds may enter; {} entered, the smallest true margin {:.2}°, the largest knowledge error after the first fix {:.4}°",
        delta.to_degrees(),
        runs.iter().filter(|r| r.0).count(),
        worst_margin.to_degrees(),
        worst_error.to_degrees()
    );
    assert!(runs.iter().all(|r| !r.0));
    assert!(worst_error < delta);
}

/// With its tracker blinded all run (an exclusion covering the sky), the derivation counts the
/// tracker out and δ grows as the filter's propagation does; for the gyro at rest the
/// attitude variance per axis is exactly σ0² + σ_b² T² + σ_v² T + σ_u² T³/3 (mekf.rs: the
/// discrete Q is the continuous model's), so δ = 3 √(3 (…)) at the run's end.
#[test]
fn a_blinded_tracker_gives_the_propagated_bound() {
    // So large a δ cannot be certified (the rings shrink below what the period allows), so
    // the slew is flown uncertified here: only its derivation is read.
    let text = scenario(0, 1.0).replace("knowledge_bound_deg = 1\n", "allow_uncertified = true\n");
    let s = Scenario::from_toml(&text, "ko.toml", Path::new(".")).unwrap();
    let plan = s.control.slew().unwrap().plan_summary();
    let derivation = plan.knowledge_bound_derivation.unwrap();
    let t = 1200.0f64;
    let expected = 3.0 * (3.0 * crate::common::propagated_variance(5f64.to_radians(), t)).sqrt();
    println!(
        "blinded all run: δ = {:.3}° (expected {:.3}°) at t = {} s",
        derivation.delta_rad.to_degrees(),
        expected.to_degrees(),
        derivation.worst_t_s
    );
    assert!((derivation.delta_rad - expected).abs() < 1e-9 * expected);
    assert_eq!(derivation.worst_t_s, t);
    assert_eq!(derivation.trackers_blinded, [0]);
}

#[test]
fn a_true_slew_refuses_a_bound_and_a_negative_one_is_refused() {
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
