//! The Sun limit in the desaturation loop: every plan change is reached along a
//! Sun-keeping turn, so the Sun stays within θ_max + 0.1° of the panels' mean normal at every
//! control sample and integration step; a start outside is steered in as the one transient; and a run that
//! cannot keep the limit says so (a violation, exit code 3).
//!
//! The shipped scenarios (`desat_heo`, `desat_heo_approx`, `desat_geo`) are checked in
//! `desat.rs`, beside their momentum claims.

use crate::cli_run::lyra_run;
use crate::desat::{assert_sun_kept, run_text, text, with_wheel_momenta, THETA_MAX};
use nalgebra::Vector3;

/// `desat_heo` over `orbits` orbits with `edits` applied (each `from` must be found once).
fn heo_with(orbits: &str, edits: &[(&str, &str)]) -> String {
    let mut t =
        text("desat_heo.toml").replacen("orbits = 10\n", &format!("orbits = {orbits}\n"), 1);
    for (from, to) in edits {
        assert_eq!(t.matches(from).count(), 1, "{from}");
        t = t.replacen(from, to, 1);
    }
    t
}

/// The case that took the Sun 28.5° off with the reference switched at each plan: H(0) =
/// (−0.5, 1, 0.8), K0 = (0.2, 0.4, −0.3) and 2 m² panels. Now the Sun keeps its limit, and
/// |K − K0| still falls over the run.
#[test]
fn a_biased_target_with_larger_panels_keeps_the_sun() {
    let t = heo_with(
        "10",
        &[(
            "method = \"exact\"\n",
            "method = \"exact\"\ntarget = [0.2, 0.4, -0.3]\n",
        )],
    );
    let t = with_wheel_momenta(&t, [-0.5, 1.0, 0.8]);
    assert_eq!(t.matches("area = 1.5\n").count(), 2);
    let t = t.replace("area = 1.5\n", "area = 2.0\n");
    let (_, stats) = run_text(&t);
    let k0 = Vector3::new(0.2, 0.4, -0.3);
    let start = (Vector3::new(-0.5, 1.0, 0.8) - k0).norm();
    println!(
        "biased target: |K − K0| {start:.3} -> {:.3}",
        stats.final_k_error
    );
    assert_sun_kept("biased target, 2 m² panels", &stats);
    assert!(stats.final_k_error < 0.7 * start, "{}", stats.final_k_error);
}

/// A start with the Sun already inside the limit (body z, near the mean normal, at the Sun)
/// has no transient at all: its first turn keeps the Sun inside like every other.
#[test]
fn a_start_inside_the_limit_has_no_transient() {
    let t = heo_with(
        "2",
        &[(
            "w_deg_s = [0.0, 0.0, 0.0]\n",
            "attitude = { points_to = [1.0, 0.0, 0.0], body_axis = [0.0, 0.0, 1.0] }\nw_deg_s = [0.0, 0.0, 0.0]\n",
        )],
    );
    let (rec, stats) = run_text(&t);
    let first = rec.column("sun_angle").unwrap()[0];
    println!(
        "start inside: Sun {:.3}° at t = 0, at most {:.3}°",
        first.to_degrees(),
        stats.sun.max_angle_rad.to_degrees()
    );
    assert!(first < 0.5 * THETA_MAX);
    assert!(stats.sun.log.is_empty(), "{:?}", stats.sun.log);
    assert!(stats.sun.violation.is_none());
    assert!(stats.sun.max_angle_rad <= THETA_MAX + 0.1f64.to_radians());
}

/// A start with the Sun straight behind the panels (180° off: the swing axis is free) and a
/// spin: steered in along the first turn, which is the one transient, then kept.
#[test]
fn a_start_with_the_sun_behind_is_steered_in_once() {
    let t = heo_with(
        "2",
        &[
            (
                "w_deg_s = [0.0, 0.0, 0.0]\n",
                "attitude = { points_to = [-1.0, 0.0, 0.0], body_axis = [0.0, 0.0, 1.0] }\nw_deg_s = [0.01, -0.02, 0.01]\n",
            ),
        ],
    );
    let (rec, stats) = run_text(&t);
    let first = rec.column("sun_angle").unwrap()[0];
    assert!(first > 179f64.to_radians(), "{}", first.to_degrees());
    assert_sun_kept("Sun behind the panels", &stats);
    assert_eq!(stats.sun.log.len(), 1);
}

/// Wheels far too weak to hold the attitude against solar pressure cannot keep the limit:
/// the run says so. `lyra run` writes its outputs, names the first instant and the depth,
/// exits with code 3, and summary.json records the violation.
#[test]
fn a_run_that_loses_the_sun_exits_3_and_says_when() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("weak.toml");
    let t = heo_with(
        "1",
        &[(
            "w_deg_s = [0.0, 0.0, 0.0]\n",
            "attitude = { points_to = [1.0, 0.0, 0.0], body_axis = [0.0, 0.0, 1.0] }\nw_deg_s = [0.0, 0.0, 0.0]\n",
        )],
    );
    assert_eq!(t.matches("max_torque = 0.01\n").count(), 3);
    let t = t.replace("max_torque = 0.01\n", "max_torque = 1e-8\n");
    std::fs::write(&file, t).unwrap();
    let out = dir.path().join("res");
    let (code, stderr) = lyra_run(&file, &out);
    println!("{stderr}");
    assert_eq!(code, Some(3), "{stderr}");
    assert!(
        stderr.contains("the Sun left its limit") && stderr.contains("at t = "),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let v = &summary["desaturation"]["sun"]["violation"];
    assert!(v["t_s"].as_f64().unwrap() > 0.0, "{summary}");
    assert!(v["angle_rad"].as_f64().unwrap() > THETA_MAX + 0.1f64.to_radians());
    assert!(v["deepest_over_theta_max_rad"].as_f64().unwrap() > 0.1f64.to_radians());
    assert!(out.join("timeseries.csv").exists());
}

/// The singularity guard widened to 60°, so that the gravity regime meets it within three
/// orbits: there a solar plan replaces the gravity plan (whose orbit–Sun frame turns faster
/// toward the singularity), reached along a turn that brakes the old spin about the Sun line.
/// The test asserts that such a switch happens and that the Sun keeps its limit through it.
#[test]
fn singularity_guard_switches_keep_the_sun() {
    let t = heo_with(
        "3",
        &[(
            "replan_period = 40000.0",
            "replan_period = 40000.0\nsingular_guard_deg = 60.0",
        )],
    );
    let (_, stats) = run_text(&t);
    println!(
        "guard 60°: {} plans, {} gravity, {} skipped at the guard",
        stats.plans, stats.gravity_plans, stats.gravity_skipped
    );
    assert!(stats.gravity_skipped >= 1, "{stats:?}");
    assert_sun_kept("guard 60°", &stats);
}
