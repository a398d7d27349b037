//! How wheel commands reach the joints: the joint motors against the body-torque reference,
//! and the speed servo's error explained.

use super::*;

/// What the speed servo's error is. Each period T it sets every wheel's velocity motor to the
/// rate the command ends the period at, h_i(t₀) + ḣ_i T, and the motor (damping g, Rapier's
/// acceleration-based model) closes the gap with time constant τ = 1/g: h_i(t) = h_i(t₀) +
/// ḣ_i T (1 − e^{−(t−t₀)/τ}). The servo thus delivers each period's momentum within a few τ
/// of its start, where the exact drive spreads it evenly; the bus's reaction comes, on average,
/// T/2 − τ earlier, and the attitude drifts from the analytic plant's by about
/// Σ_periods ḣ_i T (T/2 − τ)/J_i. That is an actuator's dynamics, not a fault of the plant:
/// the analytic plant driven with the same exponential momentum profile follows the Rapier
/// servo run to within Rapier's own discretisation error. The test flies both, and checks that
/// the gap to the evenly spread command grows with T/2 − τ: it doubles when T does. What the
/// lag model leaves is Rapier's own residual, a little per period (the motor's impulses land at
/// the start of each step), so it is largest at short periods: at T = 1 and 2 s it is under a
/// twentieth of the gap it explains.
#[test]
fn speed_servo_error_is_its_first_order_lag() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let gain = 100.0;
    let tau = 1.0 / gain;
    // Rapier's soft motor constraint closes g·δ/(1 + g·δ) of the velocity gap in each of the
    // step's 4 substeps δ = dt/4 (cfm = 1/(δ·g), `MotorModel::AccelerationBased`): the discrete
    // form of e^{−t/τ}.
    let substep: f64 = 0.002 / 4.0;
    let closed_per_step = 1.0 - (1.0 + gain * substep).powi(-4);
    let hdot = Vector3::new(0.001, -0.002, 0.0005);
    let rates = [hdot.x, hdot.y, hdot.z];
    let env = TorqueSum::default();
    let mut spec = peer(0.002, 4);
    spec.drive = WheelDrive::SpeedServo { gain };
    // (period T, the servo's attitude gap to the evenly spread command, to the lag model).
    let mut gaps = Vec::new();
    for period in [2.0f64, 1.0] {
        let mut servo = RapierPlant::new(&spec, att, w0, &h0).unwrap();
        let mut even = analytic(att, w0, &h0);
        let mut lagged = analytic(att, w0, &h0);
        let (mut to_even, mut to_lagged): (f64, f64) = (0.0, 0.0);
        let sub: f64 = 0.002;
        let n_sub = (period / sub).round() as usize;
        for _ in 0..(100.0 / period).round() as usize {
            let cmd = WheelCommand {
                hdot,
                wheel_rates: &rates,
            };
            servo.advance(period, &cmd, &env).unwrap();
            even.advance(period, &cmd, &env).unwrap();
            // The lag model: the same period's momentum increment, delivered as
            // ḣT (1 − e^{−t/τ}), in steps of `sub` with the increment of each as its rate.
            for k in 0..n_sub {
                let share = |steps: usize| 1.0 - (1.0 - closed_per_step).powi(steps as i32);
                let factor = period * (share(k + 1) - share(k)) / sub;
                let profile = [rates[0] * factor, rates[1] * factor, rates[2] * factor];
                let step = WheelCommand {
                    hdot: Vector3::from(profile),
                    wheel_rates: &profile,
                };
                lagged.advance(sub, &step, &env).unwrap();
            }
            let s = servo.body_state();
            to_even = to_even.max(s.attitude.relative_to(&even.body_state().attitude).angle());
            to_lagged = to_lagged.max(
                s.attitude
                    .relative_to(&lagged.body_state().attitude)
                    .angle(),
            );
        }
        println!("speed servo, T = {period} s: {to_even:.3e} rad from the even command, {to_lagged:.3e} rad from the lag model");
        gaps.push((period, to_even, to_lagged));
    }
    for &(period, to_even, to_lagged) in &gaps {
        // The lag model explains the error: it leaves less than a twentieth of it.
        assert!(
            to_lagged * 20.0 < to_even,
            "T = {period}: {to_lagged} vs {to_even}"
        );
    }
    // The gap scales with T/2 − τ: (1 − τ)/(0.5 − τ) = 2.02 from T = 2 s to 1 s.
    let expected = (gaps[0].0 / 2.0 - tau) / (gaps[1].0 / 2.0 - tau);
    let ratio = gaps[0].1 / gaps[1].1;
    assert!(
        (ratio / expected - 1.0).abs() < 0.1,
        "{ratio} vs {expected}"
    );
}

/// The default drive, each wheel's revolute-joint motor pushing at its force limit |τ_i|,
/// realises the same τ_i = ḣ_i + I_a a_iᵀω̇ as the reference drive's equal and opposite body
/// torques. Rapier integrates the two through different matrices (body torques through its
/// semi-implicit Coriolis mass matrix, motor impulses through the plain one), so their motions
/// are two first-order discretisations of the same dynamics: the gap between them halves with dt
/// (a ratio of 2 for first order), and it stays below the reference drive's own error against
/// the analytic plant.
#[test]
fn joint_motor_drive_converges_to_the_body_torque_drive() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let env = TorqueSum::default();
    let gaps: Vec<(f64, f64)> = [0.008, 0.004, 0.002]
        .into_iter()
        .map(|dt| {
            let mut spec = peer(dt, 4);
            spec.drive = WheelDrive::Torque;
            let mut body_torque = RapierPlant::new(&spec, att, w0, &h0).unwrap();
            spec.drive = WheelDrive::JointMotor;
            let mut motor = RapierPlant::new(&spec, att, w0, &h0).unwrap();
            let mut exact = analytic(att, w0, &h0);
            for i in 0..30 {
                let cmd = wheel_command(i % 20 < 10);
                body_torque.advance(1.0, &cmd, &env).unwrap();
                motor.advance(1.0, &cmd, &env).unwrap();
                exact.advance(1.0, &cmd, &env).unwrap();
            }
            let (b, m, e) = (body_torque.body_state(), motor.body_state(), exact.body_state());
            let gap = m.attitude.relative_to(&b.attitude).angle();
            let reference_error = b.attitude.relative_to(&e.attitude).angle();
            println!("dt {dt}: motor vs body torque {gap:.3e} rad, body torque vs analytic {reference_error:.3e} rad");
            assert!(gap < reference_error, "dt {dt}: {gap:e} ≥ {reference_error:e}");
            assert!(gap > 0.0, "the two drives cannot be the same computation");
            (gap, reference_error)
        })
        .collect();
    for pair in gaps.windows(2) {
        let ratio = pair[0].0 / pair[1].0;
        assert!(
            (1.8..2.2).contains(&ratio),
            "gap ratio {ratio} for halving dt"
        );
    }
}
