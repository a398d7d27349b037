//! Wheel friction (`[[wheels]] friction = { .. }`) in the closed loop, on both plants: the
//! recorded bearing torques are the model's at the recorded wheel rates, friction moves
//! momentum between wheels and bus and leaves the total unchanged, the law rejects it, and bad
//! keys are refused by field and line.

use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::Attitude;
use lyra_plant::friction::{FrictionState, WheelFriction};
use nalgebra::{Vector3, Vector4};
use std::path::Path;

const PEER: &str = include_str!("../../scenarios/peer_basilisk.toml");
const FRICTION: &str = "friction = { coulomb = 5e-4, viscous = 2e-6, limit_cycle_rate = 0.05 }";
const I_A: f64 = 0.0796;

fn with_friction(extra: &str) -> String {
    PEER.replace("duration = 3600.0", "duration = 1200.0")
        .replace(
            "max_momentum = 50.0",
            &format!("max_momentum = 50.0\n{FRICTION}"),
        )
        .replace("every = 10", "every = 1")
        + extra
}

fn fly(text: &str) -> Recording {
    let s = Scenario::from_toml(text, "peer.toml", Path::new("scenarios")).unwrap();
    Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().0
}

fn model() -> WheelFriction {
    WheelFriction {
        coulomb: 5e-4,
        viscous: 2e-6,
        limit_cycle_rate: 0.05,
        ..Default::default()
    }
}

/// K = Dᵀ(Jω + H) from a recorded row, J = diag(2, 3, 4).
fn inertial_momentum(rec: &Recording, k: usize) -> Vector3<f64> {
    let get = |c: &str| rec.column(c).unwrap()[k];
    let q = Vector4::new(get("q_w"), get("q_x"), get("q_y"), get("q_z"));
    let w = Vector3::new(get("w_x"), get("w_y"), get("w_z"));
    let h = Vector3::new(get("h_x"), get("h_y"), get("h_z"));
    let body = Vector3::new(2.0 * w.x, 3.0 * w.y, 4.0 * w.z) + h;
    Attitude::from_unit_vector4(&q).to_inertial(&body)
}

#[test]
fn the_loop_records_the_models_torque_and_keeps_the_total_momentum() {
    let rec = fly(&with_friction(""));
    let f = model();
    let mut largest = 0.0f64;
    for i in 1..=3 {
        let h = rec.column(&format!("h_wheel_{i}")).unwrap();
        let tau = rec.column(&format!("friction_wheel_{i}")).unwrap();
        for (h, tau) in h.iter().zip(&tau) {
            let expected = f.torque(h / I_A, &mut FrictionState::default());
            assert!((tau - expected).abs() < 1e-18, "{tau} vs {expected}");
            largest = largest.max(tau.abs());
        }
    }
    // The wheels spin up past the limit-cycle rate: the Coulomb level is reached.
    assert!(largest > 5e-4, "{largest}");
    // Friction is internal: K stays what it was, to rounding over 12 000 holds.
    let k0 = inertial_momentum(&rec, 0);
    for k in 0..rec.rows() {
        let dk = (inertial_momentum(&rec, k) - k0).norm();
        assert!(dk < 1e-12, "row {k}: |ΔK| = {dk}");
    }
    // The law rejects it: the error falls three decades from 600 s to 1200 s as without
    // friction (the MRP law's slowest mode), not to a friction-set floor.
    let err = rec.column("err_angle").unwrap();
    assert!(
        err[rec.rows() - 1] < 1e-3 * err[6000],
        "{}",
        err[rec.rows() - 1]
    );
}

#[test]
fn friction_flies_on_the_rapier_plant_too() {
    let text = with_friction("\n[rapier]\ndt = 0.01\nsubsteps = 2\n")
        .replace("duration = 1200.0", "duration = 120.0\nplant = \"rapier\"");
    let s = Scenario::from_toml(&text, "peer.toml", Path::new("scenarios")).unwrap();
    let rec = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().0;
    let f = model();
    for i in 1..=3 {
        let h = rec.column(&format!("h_wheel_{i}")).unwrap();
        let tau = rec.column(&format!("friction_wheel_{i}")).unwrap();
        let last = rec.rows() - 1;
        let expected = f.torque(h[last] / I_A, &mut FrictionState::default());
        assert!(
            (tau[last] - expected).abs() < 1e-15,
            "{} vs {expected}",
            tau[last]
        );
    }
    let k0 = inertial_momentum(&rec, 0);
    let dk = (inertial_momentum(&rec, rec.rows() - 1) - k0).norm();
    assert!(dk < 1e-6, "|ΔK| = {dk}");
}

#[test]
fn bad_friction_is_refused_by_field_and_line() {
    let bad = with_friction("").replacen("coulomb = 5e-4", "coulomb = -5e-4", 1);
    let e = Scenario::from_toml(&bad, "peer.toml", Path::new("scenarios"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("wheels[0].friction.coulomb"), "{e}");
    assert!(e.contains("peer.toml:"), "{e}");
    let adaptive = with_friction("").replace("kind = \"rk4\"\ndt = 0.1", "kind = \"dopri5\"");
    let e = Scenario::from_toml(&adaptive, "peer.toml", Path::new("scenarios"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("integrator.kind") && e.contains("rk4"), "{e}");
    let unknown = with_friction("").replacen("viscous = 2e-6", "viscuous = 2e-6", 1);
    let e = Scenario::from_toml(&unknown, "peer.toml", Path::new("scenarios"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("viscuous"), "{e}");
}
