//! Chapter 4 on estimated knowledge: the law keeps the *estimate's* Sun within θ_max, so the
//! true Sun keeps θ_max + 0.1° + δ while the attitude estimate stays within δ of the truth
//! (the angle between two directions changes by at most the rotation between the frames that
//! see them). Both sides: a good tracker flies within the limit with a small δ, and a poor one
//! takes the true Sun past θ_max + 0.1° (the knowledge error is real) but not past the limit
//! widened by its δ.

use crate::desat::{text, THETA_MAX};
use crate::refused;

/// `desat_heo` over one orbit on a star tracker of `noise_arcsec` (1σ, both axes; boresight
/// opposite the panels, so the Sun never blinds it) and a 0.005°/√h gyro, with δ = `delta_deg`.
fn on_tracker(noise_arcsec: f64, delta_deg: f64) -> String {
    let t = text("desat_heo.toml")
        .replacen(
            "orbits = 10",
            "orbits = 1\nknowledge = \"estimated\"\nseed = 3",
            1,
        )
        .replacen(
            "replan_period = 40000.0",
            &format!("replan_period = 40000.0\nknowledge_bound_deg = {delta_deg:?}"),
            1,
        );
    format!(
        "{t}
[[star_tracker]]
boresight = [0.0, 0.0, -1.0]
noise_cross_arcsec = {noise_arcsec:?}
noise_about_arcsec = {noise_arcsec:?}
rate_hz = 0.2
latency_s = 0.05
"
    ) + &crate::common::gyro_and_filter(1.0, 0.5, 2.0)
}

#[test]
fn the_true_sun_keeps_the_limit_widened_by_the_knowledge_bound() {
    let tolerance = 0.1f64.to_radians();
    for (noise, delta_deg, past_truth_limit) in [(5.0, 0.05, false), (3600.0, 1.0, true)] {
        let s = lyra::scenario::Scenario::from_toml(
            &on_tracker(noise, delta_deg),
            "estimated.toml",
            std::path::Path::new("."),
        )
        .unwrap();
        let (_, stats) = lyra::simulation::Simulation::from_scenario(s)
            .unwrap()
            .run(|_| {})
            .unwrap();
        let (knowledge, desat) = (stats.knowledge.unwrap(), stats.desaturation.unwrap());
        let delta = delta_deg.to_radians();
        let sun = &desat.sun;
        println!(
            "tracker {noise}″, δ = {delta_deg}°: knowledge error at most {:.4}° (RMS {:.4}°); true Sun at most {:.3}° once inside, limit {:.3}°",
            knowledge.max_est_err_rad.to_degrees(),
            knowledge.rms_est_err_rad.to_degrees(),
            sun.max_angle_after_start_rad.to_degrees(),
            sun.limit_rad.to_degrees()
        );
        // The assumption the bound rests on holds in the run...
        assert!(knowledge.max_est_err_rad <= delta, "{knowledge:?}");
        // ...and so does the guarantee.
        assert_eq!(desat.knowledge_bound_rad, Some(delta));
        assert!((sun.limit_rad - (THETA_MAX + tolerance + delta)).abs() < 1e-15);
        assert!(sun.violation.is_none(), "{:?}", sun.violation);
        assert!(sun.max_angle_after_start_rad <= THETA_MAX + tolerance + delta);
        // The poor tracker's knowledge error carries the true Sun past the truth's limit.
        assert_eq!(
            sun.max_angle_after_start_rad > THETA_MAX + tolerance,
            past_truth_limit,
            "{}",
            sun.max_angle_after_start_rad.to_degrees()
        );
    }
}

/// On estimated knowledge without a given δ, δ is derived from the estimator (3√(tr P) at its
/// largest: here just before the first tracker sample arrives, 5 s in at 0.2 Hz, the start's
/// (0.5°)² per axis grown by the gyro at rest); on the truth a δ is refused.
#[test]
fn the_knowledge_bound_is_derived_when_not_given_and_refused_on_the_truth() {
    let derived = on_tracker(5.0, 0.05).replace("knowledge_bound_deg = 0.05\n", "");
    let s =
        lyra::scenario::Scenario::from_toml(&derived, "estimated.toml", std::path::Path::new("."))
            .unwrap();
    let (_, stats) = lyra::simulation::Simulation::from_scenario(s)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let desat = stats.desaturation.unwrap();
    let derivation = desat.knowledge_bound_derivation.clone().unwrap();
    let t = 5.0f64;
    let expected = 3.0 * (3.0 * crate::common::propagated_variance(0.5f64.to_radians(), t)).sqrt();
    println!(
        "derived δ = {:.4}° at t = {} s; Sun at most {:.3}° under {:.3}°",
        derivation.delta_rad.to_degrees(),
        derivation.worst_t_s,
        desat.sun.max_angle_after_start_rad.to_degrees(),
        desat.sun.limit_rad.to_degrees()
    );
    assert!((derivation.delta_rad - expected).abs() < 1e-9 * expected);
    assert!((derivation.worst_t_s - t).abs() < 1e-9);
    assert_eq!(desat.knowledge_bound_rad, Some(derivation.delta_rad));
    assert!(desat.sun.violation.is_none());
    let dir = tempfile::tempdir().unwrap();
    let truth = text("desat_heo.toml");
    refused::assert_refused(
        dir.path(),
        &truth,
        "replan_period = 40000.0\n",
        "replan_period = 40000.0\nknowledge_bound_deg = 0.1\n",
        &["desaturation.knowledge_bound_deg", "only with knowledge"],
    );
}
