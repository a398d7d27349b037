use super::*;

fn pyramid(beta_deg: f64) -> WheelArray {
    pyramid_limited(beta_deg, 1.0)
}

/// Four 1 N·m, 10 N·m·s wheels at elevation β, with the array limit M0.
fn pyramid_limited(beta_deg: f64, m0: f64) -> WheelArray {
    let b = beta_deg.to_radians();
    let wheels = (0..4)
        .map(|k| {
            let az = core::f64::consts::FRAC_PI_2 * k as f64;
            Wheel {
                axis: Vector3::new(b.cos() * az.cos(), b.cos() * az.sin(), b.sin()),
                axial_inertia: 0.05,
                max_torque: 1.0,
                max_momentum: 10.0,
            }
        })
        .collect::<Vec<_>>();
    WheelArray::new(&wheels, m0, MinimumTorque::None).unwrap()
}

#[test]
fn realisation_cancels_gyroscopic_wheel_term() {
    let arr = WheelArray::orthogonal(0.1, 10.0, 100.0, MinimumTorque::None).unwrap();
    let (m, w, h) = (
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.1, 0.2, -0.1),
        Vector3::new(1.0, -2.0, 0.5),
    );
    let mut rates = [0.0; 3];
    let r = arr.realise(&m, &w, &h, &[1.0, -2.0, 0.5], 0.1, &mut rates);
    // The body sees M_ext − Ḣ − ω×H = M_ctrl.
    assert!((-r.hdot - w.cross(&h) - m).norm() < 1e-15);
    assert_eq!(r.saturation, Saturation::default());
}

#[test]
fn torque_limit_scales_and_keeps_direction() {
    let arr = WheelArray::orthogonal(0.1, 0.2, 100.0, MinimumTorque::None).unwrap();
    let m = Vector3::new(3.0, -1.0, 2.0);
    let mut rates = [0.0; 3];
    let r = arr.realise(
        &m,
        &Vector3::zeros(),
        &Vector3::zeros(),
        &[0.0; 3],
        0.1,
        &mut rates,
    );
    assert!((r.hdot.norm() - 0.2).abs() < 1e-14);
    assert!((r.hdot.normalize() + m.normalize()).norm() < 1e-14);
    assert!(r.saturation.torque);
}

#[test]
fn momentum_limit_lands_on_the_limit_and_no_further() {
    let arr = WheelArray::orthogonal(0.1, 1.0, 5.0, MinimumTorque::None).unwrap();
    let mut rates = [0.0; 3];
    let h = [4.95, 0.0, -5.0];
    let m = Vector3::new(-1.0, 0.0, 1.0); // asks ḣ = (+1, 0, −1)
    let r = arr.realise(
        &m,
        &Vector3::zeros(),
        &Vector3::new(4.95, 0.0, -5.0),
        &h,
        0.1,
        &mut rates,
    );
    assert!(r.saturation.momentum);
    assert!((h[0] + rates[0] * 0.1 - 5.0).abs() < 1e-12);
    assert_eq!(rates[2], 0.0);
}

#[test]
fn dead_band_and_quantum() {
    let dead = WheelArray::orthogonal(0.1, 1.0, 5.0, MinimumTorque::DeadBand(1e-7)).unwrap();
    let quantum = WheelArray::orthogonal(0.1, 1.0, 5.0, MinimumTorque::Quantum(1e-7)).unwrap();
    let m = Vector3::new(-5e-8, -2.5e-7, 3.0e-7);
    let realised = |wheels: &WheelArray| {
        let mut rates = [0.0; 3];
        let (w, h) = (Vector3::zeros(), Vector3::zeros());
        wheels.realise(&m, &w, &h, &[0.0; 3], 0.1, &mut rates);
        rates
    };
    let rates = realised(&dead);
    assert_eq!(rates[0], 0.0);
    assert!((rates[1] - 2.5e-7).abs() < 1e-20);
    let rates = realised(&quantum);
    assert_eq!(rates[0], 0.0);
    assert!((rates[1] - 2e-7).abs() < 1e-20 && (rates[2] + 3e-7).abs() < 1e-20);
}

#[test]
fn pyramid_delivers_the_same_body_torque_as_orthogonal_wheels() {
    let pyr = pyramid(35.26);
    let ortho = WheelArray::orthogonal(0.05, 1.0, 10.0, MinimumTorque::None).unwrap();
    let (m, w, h) = (
        Vector3::new(0.1, -0.05, 0.2),
        Vector3::new(0.01, 0.02, 0.0),
        Vector3::new(0.3, 0.1, -0.2),
    );
    let mut r4 = [0.0; 4];
    let mut r3 = [0.0; 3];
    let a = pyr.realise(&m, &w, &h, &[0.0; 4], 0.1, &mut r4);
    let b = ortho.realise(&m, &w, &h, &[0.0; 3], 0.1, &mut r3);
    assert!((a.hdot - b.hdot).norm() < 1e-14);
    // Minimum norm: no null-space component (Σ of the pyramid's null vector (1,−1,1,−1)).
    assert!((r4[0] - r4[1] + r4[2] - r4[3]).abs() < 1e-14);
}

/// The 35.26° pyramid has `AAᵀ = diag(4/3, 4/3, 4/3)`, so every row of Aᵀ(AAᵀ)⁻¹ is ¾ a_i,
/// of length ¾: with 1 N·m wheels and no array limit every direction is realised up to
/// 4/3 N·m, and with 10 N·m·s wheels every body momentum up to 40/3 N·m·s. Realising
/// commands checks the torque figure independently: just below it nothing saturates, in
/// any direction; just above it, along a wheel's axis, the command is scaled.
#[test]
fn guaranteed_torque_and_momentum_of_a_pyramid() {
    let arr = pyramid_limited(35.2643896828, f64::INFINITY);
    let axis0 = arr.wheels()[0].axis;
    let tau = arr.guaranteed_torque();
    assert!((tau - 4.0 / 3.0).abs() < 1e-9, "{tau}");
    assert!((arr.guaranteed_momentum(&[0.0; 4]) - 40.0 / 3.0).abs() < 1e-8);
    assert_eq!(arr.peak_torque(), 4.0);
    let mut rates = [0.0; 4];
    let zero = Vector3::zeros();
    for k in 0..200 {
        let (t, p) = (k as f64 * 0.7, k as f64 * 1.3);
        let d = Vector3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
        let r = arr.realise(
            &(d * tau * (1.0 - 1e-9)),
            &zero,
            &zero,
            &[0.0; 4],
            0.1,
            &mut rates,
        );
        assert!(!r.saturation.torque, "direction {d:?}");
    }
    let r = arr.realise(
        &(axis0 * tau * (1.0 + 1e-6)),
        &zero,
        &zero,
        &[0.0; 4],
        0.1,
        &mut rates,
    );
    assert!(r.saturation.torque);
    // An array limit below the wheels' figure is the figure.
    let ortho = WheelArray::orthogonal(0.05, 0.2, 1.0, MinimumTorque::None).unwrap();
    assert_eq!(ortho.guaranteed_torque(), 0.2);
    assert_eq!(ortho.guaranteed_momentum(&[0.5, 0.0, 0.0]), 1.0);
}

#[test]
fn rejects_bad_geometry() {
    let w = |axis: Vector3<f64>| Wheel {
        axis,
        axial_inertia: 0.1,
        max_torque: 1.0,
        max_momentum: 1.0,
    };
    assert!(matches!(
        WheelArray::new(
            &[w(Vector3::x()), w(Vector3::zeros()), w(Vector3::z())],
            1.0,
            MinimumTorque::None
        ),
        Err(WheelError::ZeroAxis { index: 1, .. })
    ));
    assert!(matches!(
        WheelArray::new(
            &[
                w(Vector3::x()),
                w(Vector3::y()),
                w(Vector3::new(1.0, 1.0, 0.0))
            ],
            1.0,
            MinimumTorque::None
        ),
        Err(WheelError::NotSpanning { .. })
    ));
    assert!(matches!(
        WheelArray::new(
            &[w(Vector3::x()), w(Vector3::y())],
            1.0,
            MinimumTorque::None
        ),
        Err(WheelError::NotSpanning { count: 2, .. })
    ));
}
