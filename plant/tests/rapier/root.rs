//! The pivot the bus turns on when its centre of mass is fixed in it (`RapierPlant::new`),
//! against the plain form, the bus on a free joint (`RapierPlant::with_free_root`).

use super::*;

/// Offset wheels of 3 kg (the centre of mass 0.1 m from the bus origin), a tumbling start and
/// wheel commands for 60 s: the pivot and the free root fly the same attitude, rates and wheel
/// momenta. With only torques on the spacecraft, the free root's translational DoF decouple
/// from the rotation: eliminating them from its mass matrix leaves the inertia about the centre
/// of mass, which is the pivot's, and the same holds for the Coriolis terms Rapier adds. So the
/// two are one discretisation of the same equations, and differ by rounding alone: after
/// 15 000 steps, under 1e-9 rad, against Rapier's step error of about 2e-4 rad (the free root
/// against the analytic plant, RK4 at 1 ms, which converges to that plant at first order).
#[test]
fn the_pivot_flies_what_the_free_root_flies() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, -2.0, 0.5), 0.7).unwrap();
    let w0 = Vector3::new(0.02, -0.01, 0.03);
    let h0 = [0.4, -0.2, 0.3];
    let env = TorqueSum::default();
    let run = |dt: f64| {
        let mut spec = peer(dt, 4);
        for (k, w) in spec.wheels.iter_mut().enumerate() {
            w.position = Vector3::ith(k, 0.5) + Vector3::repeat(0.2);
            w.mass = 3.0;
        }
        let mut pivot = RapierPlant::new(&spec, att, w0, &h0).unwrap();
        let mut free = RapierPlant::with_free_root(&spec, att, w0, &h0).unwrap();
        assert!(pivot.turns_on_a_pivot() && !free.turns_on_a_pivot());
        assert!(pivot.centre_of_mass().norm() > 0.09);
        // The analytic plant with the scene's locked inertia about its centre of mass.
        let mut exact = analytic_with(free.inertia(), att, w0, &h0);
        for i in 0..60 {
            let cmd = wheel_command(i % 20 < 10);
            pivot.advance(1.0, &cmd, &env).unwrap();
            free.advance(1.0, &cmd, &env).unwrap();
            exact.advance(1.0, &cmd, &env).unwrap();
        }
        let (p, f, a) = (pivot.body_state(), free.body_state(), exact.body_state());
        let gap = |x: &lyra_controller::BodyState, y: &lyra_controller::BodyState| {
            (
                x.attitude.relative_to(&y.attitude).angle(),
                (x.w - y.w).norm(),
                (x.h - y.h).norm(),
            )
        };
        (gap(&p, &f), gap(&f, &a))
    };
    let (between, to_exact) = run(0.004);
    println!("pivot against free root {between:?}, free root against analytic {to_exact:?}");
    assert!(between.0 <= 1e-9, "attitude {}", between.0);
    assert!(between.1 <= 1e-11, "rate {}", between.1);
    assert!(between.2 <= 1e-11, "wheel momenta {}", between.2);
    // Rounding, not a second discretisation: orders of magnitude under the step error.
    assert!(between.0 <= 1e-5 * to_exact.0 && between.1 <= 1e-5 * to_exact.1);
    // With its wheels off centre the spacecraft still converges to the analytic plant's
    // motion at Rapier's first order: halving dt halves the gap.
    let (_, finer) = run(0.002);
    let order = (to_exact.0 / finer.0).log2();
    println!("offset wheels, attitude gap to the analytic plant: order {order:.3} in dt");
    assert!((0.9..1.1).contains(&order), "order {order}");
}
