//! A Rapier plant's saved state (`RapierPlant::save`, CBOR bytes): saved halfway through a run
//! and resumed on a plant built anew from the same scene, it flies on bit for bit with the
//! original, on a rigid mount with bearing friction (a Stribeck term whose switch is state) and
//! on a compliant mount with an imbalanced wheel; a state of another scene, and bytes that are
//! no saved state, are refused with the plant unchanged.

use super::*;
use lyra_plant::friction::{WheelFriction, WheelFrictions};

/// The peer scene with the Stribeck bearing on every wheel.
fn with_friction(spec: &RapierSpec, att: Attitude, w0: Vector3<f64>, h0: &[f64]) -> RapierPlant {
    let bearing = WheelFriction {
        coulomb: 5e-4,
        viscous: 2e-6,
        static_torque: 8e-4,
        stribeck_rate: 0.5,
        limit_cycle_rate: 0.05,
    };
    let frictions = WheelFrictions::new(vec![Some(bearing); spec.wheels.len()])
        .unwrap()
        .unwrap();
    RapierPlant::new(spec, att, w0, h0)
        .unwrap()
        .with_friction(frictions)
        .unwrap()
}

/// The peer scene on a six-spring platform, its first wheel statically imbalanced.
fn compliant() -> RapierSpec {
    let mut spec = peer(0.002, 4);
    spec.mount = Mount::Spring {
        platform: Box::new(MassModel::Explicit {
            mass: 5.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.1, 0.12, 0.15)),
        }),
        position: Vector3::new(0.1, 0.0, 0.0),
        linear_stiffness: Vector3::repeat(2.0e4),
        angular_stiffness: Vector3::repeat(50.0),
        linear_damping: Vector3::repeat(5.0),
        angular_damping: Vector3::repeat(0.05),
    };
    spec.wheels[0].static_imbalance = Some((1e-4, 0.05));
    spec
}

/// Holds of 0.1 s with a command that changes every hold (and reverses, so that the bearings'
/// Stribeck switches turn).
fn fly(plant: &mut RapierPlant, holds: std::ops::Range<usize>) -> Vec<(f64, [f64; 10], Vec<f64>)> {
    let env = TorqueSum::default();
    holds
        .map(|k| {
            let phase = k as f64 * 0.7;
            let rates = [
                0.02 * phase.sin(),
                -0.015 * (1.3 * phase).cos(),
                0.01 * (0.4 * phase).sin(),
            ];
            let cmd = WheelCommand {
                hdot: Vector3::from(rates),
                wheel_rates: &rates,
            };
            plant.advance(0.1, &cmd, &env).unwrap();
            let s = plant.body_state();
            let q = s.attitude.scalar_first();
            let x = [
                q[0], q[1], q[2], q[3], s.w.x, s.w.y, s.w.z, s.h.x, s.h.y, s.h.z,
            ];
            (plant.time(), x, plant.wheel_momenta().to_vec())
        })
        .collect()
}

#[test]
fn a_resumed_rapier_plant_flies_on_bit_for_bit() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, -0.5, 0.3), 0.8).unwrap();
    let (w0, h0) = (Vector3::new(0.01, -0.02, 0.015), [0.02, -0.01, 0.4]);
    type Build<'a> = Box<dyn Fn() -> RapierPlant + 'a>;
    let build: [(&str, Build); 2] = [
        (
            "rigid mount, Stribeck bearings",
            Box::new(|| with_friction(&peer(0.002, 4), att, w0, &h0)),
        ),
        (
            "compliant mount, imbalanced wheel",
            Box::new(|| RapierPlant::new(&compliant(), att, w0, &h0).unwrap()),
        ),
    ];
    for (name, build) in build {
        let mut original = build();
        fly(&mut original, 0..30);
        let bytes = original.save().unwrap();
        let expected = fly(&mut original, 30..60);
        // A plant built from the same scene, then flown elsewhere before the resume: nothing of
        // its own state may be left.
        let mut resumed = build();
        fly(&mut resumed, 0..7);
        resumed.resume(&bytes).unwrap();
        let got = fly(&mut resumed, 30..60);
        assert_eq!(got, expected, "{name}");
        assert_eq!(
            resumed.integration_steps(),
            original.integration_steps(),
            "{name}"
        );
        // The second half moved: the comparison is not of a plant at rest.
        let (first, last) = (&expected[0].1, &expected[29].1);
        assert!((first[4] - last[4]).abs() > 1e-6, "{name}");
    }
}

#[test]
fn a_snapshot_of_another_scene_is_refused() {
    let att = Attitude::identity();
    let three = RapierPlant::new(&peer(0.002, 4), att, Vector3::zeros(), &[0.0; 3]).unwrap();
    let bytes = three.save().unwrap();
    let mut two_wheels = peer(0.002, 4);
    two_wheels.wheels.truncate(2);
    let mut other = RapierPlant::new(&two_wheels, att, Vector3::zeros(), &[0.0; 2]).unwrap();
    let before = other.body_state();
    assert!(matches!(
        other.resume(&bytes),
        Err(SavedStateError::OtherScene)
    ));
    assert_eq!(other.body_state(), before);
    // Friction on one side only.
    let mut frictionless =
        RapierPlant::new(&peer(0.002, 4), att, Vector3::zeros(), &[0.0; 3]).unwrap();
    let rubbing = with_friction(&peer(0.002, 4), att, Vector3::zeros(), &[0.0; 3]);
    let bytes = rubbing.save().unwrap();
    assert!(frictionless.resume(&bytes).is_err());
}

#[test]
fn bytes_that_are_no_saved_state_are_refused() {
    let att = Attitude::identity();
    let mut plant = RapierPlant::new(&peer(0.002, 4), att, Vector3::zeros(), &[0.0; 3]).unwrap();
    let saved = plant.save().unwrap();
    let before = plant.body_state();
    // Cut short, and bytes of another format altogether.
    for bytes in [&saved[..saved.len() / 2], b"{\"t\": 0.0}".as_slice(), &[]] {
        assert!(matches!(plant.resume(bytes), Err(SavedStateError::Read(_))));
        assert_eq!(plant.body_state(), before);
    }
}
