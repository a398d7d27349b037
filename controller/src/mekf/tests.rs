//! The MEKF's deterministic properties: exact propagation without noise, the transition and
//! process-noise matrices against independent forms, late samples equal to on-time ones, and
//! every refusal. Its statistical consistency (NEES over seeds with real sensor noise) is
//! tested with the sensor models, in lyra-sim.

use super::*;
use crate::attitude::skew;

const NOISE: GyroNoise = GyroNoise {
    arw: 1.5e-6,
    rrw: 1.6e-9,
};

fn start(t: f64) -> Estimate {
    Estimate {
        t,
        attitude: Attitude::from_axis_angle(&Vector3::new(1.0, 2.0, -0.5), 0.7).unwrap(),
        bias: Vector3::new(2e-6, -1e-6, 5e-7),
        covariance: Mekf::<16>::diagonal_covariance(1e-2, 1e-5),
    }
}

/// exp(FΔt) of the linearised error dynamics (module documentation) by its power series.
fn series_transition(w: &Vector3<f64>, dt: f64) -> Matrix6<f64> {
    let mut f = Matrix6::zeros();
    f.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(w)));
    f.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-Matrix3::identity()));
    let a = f * dt;
    let (mut term, mut sum) = (Matrix6::identity(), Matrix6::identity());
    for k in 1..40 {
        term = term * a / k as f64;
        sum += term;
    }
    sum
}

#[test]
fn the_transition_matrix_is_the_exponential_of_the_error_dynamics() {
    for (w, dt) in [
        (Vector3::new(0.3, -0.2, 0.5), 0.1),
        (Vector3::new(1e-6, 2e-6, 0.0), 0.1),
        (Vector3::new(0.0, 0.0, 0.0), 0.5),
        (Vector3::new(2.0, 1.0, -1.5), 1.0),
        // Either side of the series' range, x = 0.9e-4 and 1.2e-4.
        (Vector3::new(0.0, 9e-4, 0.0), 0.1),
        (Vector3::new(0.0, 0.0, -1.2e-3), 0.1),
    ] {
        let gap = (transition(&w, dt) - series_transition(&w, dt)).abs().max();
        assert!(gap < 1e-13, "ω = {w:?}, Δt = {dt}: {gap:e}");
    }
}

/// The turn a propagation applies, formed from the half-angle it shares with Φ, is
/// `Attitude::from_rotation_vector(ω̂Δt)` (nalgebra's exponential map) to rounding, in the
/// series' range, either side of its edge and at large angles.
#[test]
fn the_propagation_turn_is_the_exponential_map() {
    let axis = Vector3::new(0.3, -0.8, 0.52).normalize();
    for (speed, dt) in [
        (0.0, 0.1),
        (1e-9, 0.1),
        (9.9e-4, 0.1),
        (1.01e-3, 0.1),
        (0.02, 0.1),
        (0.7, 0.5),
        (3.0, 1.0),
    ] {
        let w = axis * speed;
        let turn = Turn::new(&w, dt).attitude(&w);
        let reference = Attitude::from_rotation_vector(&(w * dt));
        let (a, b) = (turn.scalar_first(), reference.scalar_first());
        for k in 0..4 {
            assert!(
                (a[k] - b[k]).abs() <= 4e-16,
                "|ω| = {speed}: {a:?} against {b:?}"
            );
        }
    }
}

/// At zero rate Φ = [[I, −IΔt], [0, I]] and the process noise is ∫Φ(s) G Q Gᵀ Φ(s)ᵀ ds with
/// G = diag(−I, I): the filter's Q, exactly (midpoint quadrature of a cubic is not exact, so
/// Simpson's rule on the polynomial integrand is used).
#[test]
fn the_process_noise_is_the_integral_of_the_noise_through_the_dynamics() {
    let dt = 0.4;
    let from = Estimate {
        covariance: Matrix6::zeros(),
        bias: Vector3::zeros(),
        ..start(0.0)
    };
    let flown = fly(&NOISE, &from, &Vector3::zeros(), dt);
    let (v2, u2) = (NOISE.arw.powi(2), NOISE.rrw.powi(2));
    let integrand = |s: f64| {
        let phi = series_transition(&Vector3::zeros(), s);
        let mut gqg = Matrix6::zeros();
        for k in 0..3 {
            gqg[(k, k)] = v2;
            gqg[(k + 3, k + 3)] = u2;
        }
        phi * gqg * phi.transpose()
    };
    let n = 8;
    let h = dt / n as f64;
    let mut q = integrand(0.0) + integrand(dt);
    for k in 1..n {
        q += integrand(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    q *= h / 3.0;
    let scale = q.abs().max();
    assert!((flown.covariance - q).abs().max() < 1e-12 * scale);
}

/// Without noise and with the bias known, the estimate is the truth: the truth turns at a
/// constant body rate (Λ(t) = Λ₀∘exp(ωt), tested against Λ̇ = ½Λ∘ω in attitude.rs), and the
/// gyro reads ω + β.
#[test]
fn a_noise_free_gyro_with_a_known_bias_flies_the_truth() {
    let s = start(0.0);
    let mut filter = Mekf::<4>::new(NOISE, s).unwrap();
    let w = Vector3::new(0.02, -0.01, 0.05);
    for k in 1..=1000 {
        filter.propagate(k as f64 * 0.1, &(w + s.bias)).unwrap();
    }
    let truth = s
        .attitude
        .compose(&Attitude::from_rotation_vector(&(w * 100.0)));
    let e = filter.estimate();
    assert!(e.attitude.relative_to(&truth).angle() < 1e-12);
    assert!((e.t - 100.0).abs() < 1e-9);
    // The attitude variance grows: by σ_v²·t and the bias's share (P₁₂ terms) at least.
    assert!(e.covariance[(0, 0)] > s.covariance[(0, 0)] + NOISE.arw.powi(2) * 100.0);
}

/// A tracker sample that arrives late counts exactly as one applied at its epoch: filter A
/// meets the epoch at an interval boundary and updates there; filter B flies past it and gets
/// the sample one and a half gyro intervals later.
#[test]
fn a_late_sample_counts_as_an_on_time_one() {
    let s = start(0.0);
    let gyro = |k: usize| Vector3::new(0.01 * (k as f64).sin(), 0.02, -0.015);
    let measured = Attitude::from_axis_angle(&Vector3::new(0.3, -1.0, 0.2), 0.69).unwrap();
    let r = Matrix3::from_diagonal(&Vector3::new(1e-9, 1e-9, 4e-8));
    let mut on_time = Mekf::<8>::new(NOISE, s).unwrap();
    on_time.propagate(0.1, &gyro(0)).unwrap();
    on_time.propagate(0.15, &gyro(1)).unwrap();
    on_time.update(&measured, 0.15, &r).unwrap();
    on_time.propagate(0.2, &gyro(1)).unwrap();
    on_time.propagate(0.3, &gyro(2)).unwrap();
    let mut late = Mekf::<8>::new(NOISE, s).unwrap();
    for (k, t) in [0.1, 0.2, 0.3].into_iter().enumerate() {
        late.propagate(t, &gyro(k)).unwrap();
    }
    let update = late.update(&measured, 0.15, &r).unwrap();
    assert_eq!(update.reflown, 2);
    let (a, b) = (on_time.estimate(), late.estimate());
    assert!(a.attitude.relative_to(&b.attitude).angle() < 1e-15);
    assert!((a.bias - b.bias).norm() < 1e-18);
    assert!((a.covariance - b.covariance).abs().max() < 1e-20);
    // The update did something: the estimate moved toward the measurement.
    let mut no_update = Mekf::<8>::new(NOISE, s).unwrap();
    for (k, t) in [0.1, 0.2, 0.3].into_iter().enumerate() {
        no_update.propagate(t, &gyro(k)).unwrap();
    }
    assert!(
        no_update
            .estimate()
            .attitude
            .relative_to(&b.attitude)
            .angle()
            > 1e-3
    );
}

/// A precise tracker sample pulls the estimate onto it, and its covariance to about R.
#[test]
fn an_update_weighs_the_sample_by_the_covariances() {
    let s = start(0.0);
    let mut filter = Mekf::<4>::new(NOISE, s).unwrap();
    let measured = s
        .attitude
        .compose(&Attitude::from_rotation_vector(&Vector3::new(
            0.01, -0.02, 0.005,
        )));
    let sigma: f64 = 1e-5;
    let r = Matrix3::identity() * sigma * sigma;
    let u = filter.update(&measured, 0.0, &r).unwrap();
    let e = filter.estimate();
    // The posterior of a scalar: P⁺ = P R/(P + R), the mean moved by P/(P + R) of the way.
    let p: f64 = 1e-4;
    let posterior = p * sigma * sigma / (p + sigma * sigma);
    assert!((e.covariance[(0, 0)] / posterior - 1.0).abs() < 1e-9);
    let left = measured.relative_to(&e.attitude).angle();
    let expected =
        Vector3::<f64>::new(0.01, -0.02, 0.005).norm() * sigma * sigma / (p + sigma * sigma);
    assert!(
        (left / expected - 1.0).abs() < 1e-3,
        "{left:e} vs {expected:e}"
    );
    // The innovation's χ²: |r|²/(P + R) per axis, summed.
    let nis = Vector3::<f64>::new(0.01, -0.02, 0.005).norm_squared() / (p + sigma * sigma);
    assert!((u.nis / nis - 1.0).abs() < 1e-6);
}

#[test]
fn bad_inputs_are_refused_and_change_nothing() {
    let s = start(10.0);
    let mut bad = s;
    bad.covariance[(2, 2)] = -1.0;
    assert!(matches!(
        Mekf::<4>::new(NOISE, bad),
        Err(MekfError::NotPositive { .. })
    ));
    let noisy = GyroNoise {
        arw: f64::NAN,
        rrw: 0.0,
    };
    assert!(Mekf::<4>::new(noisy, s).is_err());
    let mut filter = Mekf::<2>::new(NOISE, s).unwrap();
    let before = *filter.estimate();
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    let r = Matrix3::identity() * 1e-10;
    assert!(filter.propagate(10.1, &nan).is_err());
    assert_eq!(
        filter.propagate(10.0, &Vector3::zeros()),
        Err(MekfError::NotAfter { t: 10.0, now: 10.0 })
    );
    assert!(matches!(
        filter.update(&s.attitude, 10.5, &r),
        Err(MekfError::Ahead { .. })
    ));
    assert!(matches!(
        filter.update(&s.attitude, 10.0, &(Matrix3::identity() * -1.0)),
        Err(MekfError::NotPositive { .. })
    ));
    assert_eq!(*filter.estimate(), before);
    // Two kept intervals: a sample three intervals old is too old.
    for k in 1..=3 {
        filter
            .propagate(10.0 + 0.1 * k as f64, &Vector3::zeros())
            .unwrap();
    }
    assert!(matches!(
        filter.update(&s.attitude, 10.05, &r),
        Err(MekfError::TooOld { .. })
    ));
    filter.update(&s.attitude, 10.25, &r).unwrap();
    assert!(matches!(
        filter.update(&s.attitude, 10.22, &r),
        Err(MekfError::OutOfOrder { .. })
    ));
}

/// A covariance with every block full: a random lower-triangular factor, squared.
fn full_covariance(seed: u64) -> Matrix6<f64> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut l = Matrix6::zeros();
    for i in 0..6 {
        for j in 0..=i {
            l[(i, j)] = next() * if i < 3 { 1e-2 } else { 1e-5 };
        }
        l[(i, i)] = l[(i, i)].abs() + if i < 3 { 1e-3 } else { 1e-6 };
    }
    l * l.transpose()
}

/// The block forms of the propagation and of the Joseph update equal the plain 6×6 products
/// they stand for: `ΦPΦᵀ + Q` with the whole Φ, and `(I − KH)P(I − KH)ᵀ + KRKᵀ` with
/// `K = P Hᵀ S⁻¹`, for covariances with every block full.
#[test]
fn the_block_forms_equal_the_plain_products() {
    let r = Matrix3::new(2e-9, 1e-10, 0.0, 1e-10, 3e-9, -2e-10, 0.0, -2e-10, 4e-8);
    for seed in 1..20u64 {
        let p = full_covariance(seed);
        let from = Estimate {
            covariance: p,
            ..start(0.0)
        };
        let gyro = Vector3::new(0.3, -0.1 * seed as f64, 0.05);
        let dt = 0.1 + 0.01 * seed as f64;
        let flown = fly(&NOISE, &from, &gyro, dt);
        let phi = transition(&(gyro - from.bias), dt);
        let mut q = Matrix6::zeros();
        let (v2, u2) = (NOISE.arw.powi(2), NOISE.rrw.powi(2));
        for k in 0..3 {
            q[(k, k)] = v2 * dt + u2 * dt.powi(3) / 3.0;
            q[(k, k + 3)] = -u2 * dt.powi(2) / 2.0;
            q[(k + 3, k)] = -u2 * dt.powi(2) / 2.0;
            q[(k + 3, k + 3)] = u2 * dt;
        }
        let plain = phi * p * phi.transpose() + q;
        let scale = plain.abs().max();
        assert!(
            (flown.covariance - plain).abs().max() < 1e-14 * scale,
            "seed {seed}"
        );

        let measured = from
            .attitude
            .compose(&Attitude::from_rotation_vector(&Vector3::new(
                1e-3, -2e-3, 5e-4,
            )));
        let (updated, nis) = correct(&from, &measured, &r).unwrap();
        let mut h = nalgebra::Matrix3x6::<f64>::zeros();
        h.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        let s: Matrix3<f64> = h * p * h.transpose() + r;
        let s_inv = s.try_inverse().unwrap();
        let k = p * h.transpose() * s_inv;
        let i_kh = Matrix6::identity() - k * h;
        let joseph = i_kh * p * i_kh.transpose() + k * r * k.transpose();
        let scale = joseph.abs().max();
        assert!(
            (updated.covariance - joseph).abs().max() < 1e-12 * scale,
            "seed {seed}"
        );
        let innovation = measured.relative_to(&from.attitude).rotation_vector();
        let dx = k * innovation;
        let dtheta = Vector3::new(dx[0], dx[1], dx[2]);
        let expected = from
            .attitude
            .compose(&Attitude::from_rotation_vector(&dtheta));
        assert!(updated.attitude.relative_to(&expected).angle() < 1e-15);
        let dbeta = Vector3::new(dx[3], dx[4], dx[5]);
        let size = from.bias.norm() + dbeta.norm();
        assert!((updated.bias - from.bias - dbeta).norm() < 1e-12 * size);
        assert!((nis - innovation.dot(&(s_inv * innovation))).abs() < 1e-9 * nis);
    }
}

/// `Estimate::is_finite` (one test of a sum) against its plain form (a test of each number):
/// equal for the estimate as it is and with any one of its numbers made NaN or ±∞.
#[test]
fn is_finite_is_each_number_finite() {
    let plain = |e: &Estimate| {
        e.t.is_finite()
            && e.bias.iter().all(|b| b.is_finite())
            && e.attitude.scalar_first().iter().all(|q| q.is_finite())
            && e.covariance.iter().all(|p| p.is_finite())
    };
    let base = start(3.0);
    assert!(base.is_finite() && plain(&base));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut cases = Vec::new();
        cases.push(Estimate { t: bad, ..base });
        for i in 0..3 {
            let mut e = base;
            e.bias[i] = bad;
            cases.push(e);
        }
        for i in 0..36 {
            let mut e = base;
            e.covariance[i] = bad;
            cases.push(e);
        }
        for e in &cases {
            assert_eq!(e.is_finite(), plain(e), "{e:?}");
        }
    }
}

/// A filter resumed from another's estimate, kept intervals and last applied epoch (what an
/// FMU state holds) flies on bit for bit with it: through more propagations than its ring
/// holds, and late samples that re-fly intervals kept before and after the resume, whether
/// the ring had wrapped or not. Bad parts are refused.
#[test]
fn a_resumed_filter_flies_on_as_the_original() {
    let gyro = |k: usize| Vector3::new(0.01 * (k as f64).sin(), 0.02, -0.015 * (k as f64).cos());
    let measured =
        |k: usize| Attitude::from_axis_angle(&Vector3::new(0.3, -1.0, 0.2), 0.69 + 1e-3 * k as f64);
    let r = Matrix3::from_diagonal(&Vector3::new(1e-9, 1e-9, 4e-8));
    // Gyro samples every 0.1 s; a tracker sample describing t − 0.15 s every third one.
    let step = |f: &mut Mekf<8>, k: usize| {
        f.propagate(0.1 * (k + 1) as f64, &gyro(k)).unwrap();
        if k % 3 == 2 {
            f.update(&measured(k).unwrap(), 0.1 * (k + 1) as f64 - 0.15, &r)
                .unwrap();
        }
    };
    for resume_at in [3, 8, 13] {
        let mut original = Mekf::<8>::new(NOISE, start(0.0)).unwrap();
        for k in 0..resume_at {
            step(&mut original, k);
        }
        assert_eq!(original.kept().count(), resume_at.min(8));
        let kept: Vec<Interval> = original.kept().copied().collect();
        // Oldest first (an interval a correction split keeps only its part after the epoch,
        // so the next may start after the one before it ends, never before).
        for pair in kept.windows(2) {
            let end = pair[0].before.t + pair[0].duration;
            assert!(pair[1].before.t >= end - 1e-12);
        }
        let mut resumed = Mekf::<8>::resume(
            original.noise(),
            *original.estimate(),
            kept,
            original.applied(),
        )
        .unwrap();
        for k in resume_at..resume_at + 12 {
            step(&mut original, k);
            step(&mut resumed, k);
            assert_eq!(
                original.estimate(),
                resumed.estimate(),
                "resumed at {resume_at}, step {k}"
            );
        }
    }
    let filter = Mekf::<2>::new(NOISE, start(0.0)).unwrap();
    let interval = Interval {
        before: start(0.0),
        duration: 0.1,
        gyro: Vector3::zeros(),
    };
    assert!(matches!(
        Mekf::<2>::resume(NOISE, start(0.3), [interval; 3], f64::NEG_INFINITY),
        Err(MekfError::Kept { index: 2, .. })
    ));
    let nothing = Interval {
        duration: 0.0,
        ..interval
    };
    assert!(matches!(
        Mekf::<2>::resume(NOISE, start(0.3), [nothing], f64::NEG_INFINITY),
        Err(MekfError::Kept { index: 0, .. })
    ));
    assert!(Mekf::<2>::resume(NOISE, start(0.3), [], f64::NAN).is_err());
    assert_eq!(
        Mekf::<2>::resume(NOISE, *filter.estimate(), [], f64::NEG_INFINITY)
            .unwrap()
            .estimate(),
        filter.estimate()
    );
}
