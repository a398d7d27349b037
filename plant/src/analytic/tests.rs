use super::hold::inverse_norm;
use super::rigid_body::{FullInertia, InertiaForm};
use super::*;
use crate::env::torque::{ConstantTorque, NoTorque};
use proptest::prelude::*;

fn diagonal_j() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.5))
}

/// Three wheels along the body axes (I_a = 0.05 kg·m²) on the diagonal J, RK4 at `dt`.
fn three_wheel_plant(
    attitude: Attitude,
    w: Vector3<f64>,
    momenta: [f64; 3],
    dt: f64,
) -> AnalyticPlant {
    AnalyticPlant::new(
        diagonal_j(),
        attitude,
        w,
        vec![Vector3::x(), Vector3::y(), Vector3::z()],
        vec![0.05; 3],
        momenta.to_vec(),
        Integrator::Rk4 { dt },
    )
    .unwrap()
}

/// The same diagonal J forced through the full-matrix form.
fn full_form(j: Matrix3<f64>) -> RigidBody {
    RigidBody {
        inertia: j,
        form: InertiaForm::Full(FullInertia {
            inertia: j,
            inverse: j.try_inverse().unwrap(),
        }),
    }
}

#[test]
fn diagonal_inertia_takes_the_principal_form_and_any_other_the_full_one() {
    assert!(matches!(
        RigidBody::new(diagonal_j()).unwrap().form,
        InertiaForm::Principal(_)
    ));
    let mut j = diagonal_j();
    j[(0, 2)] = 0.1;
    j[(2, 0)] = 0.1;
    assert!(matches!(
        RigidBody::new(j).unwrap().form,
        InertiaForm::Full(_)
    ));
    assert!(RigidBody::new(Matrix3::zeros()).is_err());
}

proptest! {
    #[test]
    fn principal_form_agrees_with_full_matrix_form(
        w in prop::array::uniform3(-2.0f64..2.0),
        h in prop::array::uniform3(-5.0f64..5.0),
        hdot in prop::array::uniform3(-0.5f64..0.5),
        m in prop::array::uniform3(-0.1f64..0.1),
        d in prop::array::uniform3(0.5f64..20.0),
    ) {
        let j = Matrix3::from_diagonal(&Vector3::from(d));
        let (w, h, hdot, m) =
            (Vector3::from(w), Vector3::from(h), Vector3::from(hdot), Vector3::from(m));
        let fast = RigidBody::new(j).unwrap().angular_acceleration(&w, &h, &hdot, &m);
        let full = full_form(j).angular_acceleration(&w, &h, &hdot, &m);
        // Both round a handful of products of terms up to |J||ω|² + |ω||H| + |Ḣ| + |M|.
        let scale = (d[0].max(d[1]).max(d[2]) * w.norm_squared() + w.norm() * h.norm()
            + hdot.norm() + m.norm()) / d[0].min(d[1]).min(d[2]);
        prop_assert!((fast - full).norm() <= 1e-15 * scale.max(1e-300), "{fast} vs {full}");
    }
}

/// A tumbling body with spinning, accelerating wheels under a torque: the plant's fast form
/// and the full-matrix form stay together over a long fixed-step run.
#[test]
fn diagonal_inertia_fast_path_matches_full_matrix_path_over_a_run() {
    let make = || {
        three_wheel_plant(
            Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
            Vector3::new(0.05, -0.3, 0.12),
            [0.6, -0.4, 0.9],
            0.05,
        )
    };
    let mut fast = make();
    let mut full = make();
    full.body = full_form(diagonal_j());
    let rates = [1e-3, -2e-3, 5e-4];
    let cmd = WheelCommand {
        hdot: Vector3::from(rates),
        wheel_rates: &rates,
    };
    let env = ConstantTorque(Vector3::new(1e-4, 0.0, -2e-4));
    for k in 0..10_000 {
        let torque: &dyn TorqueModel = if k % 2 == 0 { &env } else { &NoTorque };
        fast.advance(0.1, &cmd, torque).unwrap();
        full.advance(0.1, &cmd, torque).unwrap();
    }
    let start = make();
    let moved = (fast.state_vector() - start.state_vector()).norm();
    let gap = (fast.state_vector() - full.state_vector()).norm();
    eprintln!("over 1000 s the state moved {moved:.3}; the two forms are {gap:e} apart");
    assert!(
        moved > 1.0,
        "the run must exercise the dynamics (moved {moved})"
    );
    assert!(
        gap < 1e-11,
        "the two forms drifted {gap:e} apart over 1000 s"
    );
}

/// The hot hold against the generic RK4 on the full 10-component right-hand side: the same
/// method, so the same numbers to rounding, for both forms of J, with and without torque,
/// and with several steps per hold.
#[test]
fn rk4_hold_is_the_generic_rk4_on_the_full_state() {
    let mut general = diagonal_j();
    general[(0, 1)] = 0.2;
    general[(1, 0)] = 0.2;
    let torque = ConstantTorque(Vector3::new(3e-3, -1e-3, 2e-3));
    let envs: [&dyn TorqueModel; 2] = [&NoTorque, &torque];
    for j in [diagonal_j(), general] {
        for env in envs {
            let body = RigidBody::new(j).unwrap();
            let hdot = Vector3::new(2e-3, -1e-3, 4e-4);
            let x0 = pack(
                &Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
                &Vector3::new(0.05, -0.3, 0.12),
                &Vector3::new(0.6, -0.4, 0.9),
            );
            let split = StepSplit::new(0.4, 0.1).unwrap();
            let (q, w) = super::hold::fixed_hold(&body, env, 5.0, &x0, hdot, split);
            let fast = StateVector::from([q[0], q[1], q[2], q[3], w.x, w.y, w.z, 0.0, 0.0, 0.0]);
            let mut f = |t: f64, x: &StateVector| {
                let s = unpack(x);
                body.derivatives(x, &hdot, &env.torque(t, &s.attitude, &s.w))
            };
            let mut slow = x0;
            for k in 0..4 {
                slow = crate::integrate::rk4_step(&mut f, 5.0 + k as f64 * 0.1, &slow, 0.1);
                normalise_and_flush(&mut slow);
            }
            let gap = (fast.fixed_rows::<7>(0) - slow.fixed_rows::<7>(0)).norm();
            assert!(gap < 1e-15, "hold and generic RK4 differ by {gap:e}");
            let moved = (slow - x0).fixed_rows::<7>(0).norm();
            assert!(moved > 1e-3, "the hold must move the state ({moved:e})");
        }
    }
}

#[test]
fn non_finite_command_is_refused_before_anything_is_stored() {
    let mut p = three_wheel_plant(
        Attitude::from_axis_angle(&Vector3::z(), 0.3).unwrap(),
        Vector3::new(0.01, -0.02, 0.03),
        [0.1, 0.0, -0.1],
        0.1,
    );
    let (x, momenta) = (*p.state_vector(), p.wheel_momenta().to_vec());
    let rates = [0.0; 3];
    let cmd = WheelCommand {
        hdot: Vector3::new(f64::NAN, 0.0, 0.0),
        wheel_rates: &rates,
    };
    assert!(matches!(
        p.advance(0.1, &cmd, &NoTorque),
        Err(PlantError::NonFinite { .. })
    ));
    assert_eq!(*p.state_vector(), x);
    assert_eq!(p.wheel_momenta(), &momenta[..]);
    assert_eq!(p.time(), 0.0);
}

#[test]
fn newton_normalisation_is_as_good_as_the_square_root() {
    for k in -1000..=1000 {
        let n2 = 1.0 + k as f64 * 1e-11;
        let exact = 1.0 / n2.sqrt();
        let newton = inverse_norm(n2);
        assert!(
            (newton - exact).abs() <= f64::EPSILON * exact,
            "{n2}: {newton} vs {exact}"
        );
    }
    // Far from unit the square root is taken.
    assert_eq!(inverse_norm(4.0), 0.5);
    let mut x =
        StateVector::from_column_slice(&[0.5, 0.5, 0.5, 0.5 + 1e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    normalise_and_flush(&mut x);
    let norm = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
    assert!((norm - 1.0).abs() <= 2.0 * f64::EPSILON, "|q| = {norm}");
}

#[test]
fn step_split_is_reused_only_for_the_same_period() {
    let mut p = three_wheel_plant(
        Attitude::identity(),
        Vector3::new(0.01, 0.02, -0.01),
        [0.0; 3],
        0.1,
    );
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    p.advance(0.1, &cmd, &NoTorque).unwrap();
    p.advance(0.5, &cmd, &NoTorque).unwrap();
    assert_eq!(p.integration_steps(), 6);
    // Not a whole number of steps: three equal steps of 0.25/3 s, none longer than 0.1 s.
    p.advance(0.25, &cmd, &NoTorque).unwrap();
    assert_eq!(p.integration_steps(), 9);
    p.advance(0.1, &cmd, &NoTorque).unwrap();
    assert_eq!(p.integration_steps(), 10);
    assert!((p.time() - 0.95).abs() < 1e-12);
    assert!(matches!(
        p.advance(f64::NAN, &cmd, &NoTorque),
        Err(PlantError::StepMismatch { .. })
    ));
}

#[test]
fn a_command_for_the_wrong_number_of_wheels_is_refused() {
    let mut p = three_wheel_plant(Attitude::identity(), Vector3::zeros(), [0.0; 3], 0.1);
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 2],
    };
    assert!(matches!(
        p.advance(0.1, &cmd, &NoTorque),
        Err(PlantError::Mismatch { .. })
    ));
    assert_eq!(p.time(), 0.0);
}
