//! The wheel realisation in the closed loop: limits hold at every sample, and a 4-wheel pyramid
//! gives the same motion as three orthogonal wheels.

use crate::common;

use common::{diag, Loop};
use lyra_controller::{Attitude, MinimumTorque, ThreeAxisLaw, Unwinding, Wheel, WheelArray};
use nalgebra::Vector3;

fn slew(wheels: WheelArray) -> lyra::recording::Recording {
    let law = ThreeAxisLaw::Quaternion {
        k_q: 2.0,
        k_w: 3.0,
        unwinding: Unwinding::PositiveScalar,
    };
    let mut l = Loop::regulate(
        diag(2.0, 3.0, 4.0),
        law,
        Attitude::from_axis_angle(&Vector3::new(1.0, -2.0, 0.5), 2.8).unwrap(),
        Vector3::new(0.05, 0.02, -0.03),
    );
    l.wheels = wheels;
    l.duration = 300.0;
    l.run().0
}

#[test]
fn torque_and_momentum_limits_hold_at_every_sample() {
    let (m0, h_max) = (0.05, 0.4);
    let wheels = WheelArray::orthogonal(0.05, m0, h_max, MinimumTorque::None).unwrap();
    let rec = slew(wheels);
    let hdot: Vec<Vector3<f64>> = (0..rec.rows())
        .map(|i| {
            Vector3::new(
                rec.column("hdot_x").unwrap()[i],
                rec.column("hdot_y").unwrap()[i],
                rec.column("hdot_z").unwrap()[i],
            )
        })
        .collect();
    assert!(hdot.iter().all(|h| h.norm() <= m0 * (1.0 + 1e-12)));
    for k in 1..=3 {
        let h = rec.column(&format!("h_wheel_{k}")).unwrap();
        assert!(
            h.iter().all(|x| x.abs() <= h_max * (1.0 + 1e-12)),
            "wheel {k} past H_max"
        );
    }
    // The run must have pressed on both limits, or the checks above prove nothing.
    let sat_t: f64 = rec.column("sat_torque").unwrap().iter().sum();
    let sat_h: f64 = rec.column("sat_momentum").unwrap().iter().sum();
    assert!(
        sat_t > 10.0 && sat_h > 10.0,
        "torque saturated {sat_t} samples, momentum {sat_h}"
    );
}

#[test]
fn pyramid_of_four_wheels_moves_the_body_like_three_orthogonal_wheels() {
    let b = 35.26f64.to_radians();
    let pyramid = WheelArray::new(
        &(0..4)
            .map(|k| {
                let az = std::f64::consts::FRAC_PI_2 * k as f64;
                Wheel {
                    axis: Vector3::new(b.cos() * az.cos(), b.cos() * az.sin(), b.sin()),
                    axial_inertia: 0.05,
                    max_torque: f64::INFINITY,
                    max_momentum: f64::INFINITY,
                }
            })
            .collect::<Vec<_>>(),
        f64::INFINITY,
        MinimumTorque::None,
    )
    .unwrap();
    let a = slew(pyramid);
    let o = slew(common::free_wheels());
    for name in [
        "q_w", "q_x", "q_y", "q_z", "w_x", "w_y", "w_z", "h_x", "h_y", "h_z",
    ] {
        let (x, y) = (a.column(name).unwrap(), o.column(name).unwrap());
        let diff = x
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-10, "{name} differs by {diff:e}");
    }
}
