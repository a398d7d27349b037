//! The sensors against their specifications, and the MEKF against the truth they see. Every
//! tolerance is derived from the number of samples drawn, not fitted to a run.

use super::*;
use lyra_controller::attitude::quaternion_rate;
use lyra_controller::mekf::{Estimate, GyroNoise, Mekf};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3, Vector4};
use rand::RngExt;
use rand_distr::StandardNormal;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// 0.005 °/√h and 0.02 °/h/√h, the gyro, in rad/√s and rad/s/√s.
const ARW: f64 = 0.005 * DEG / 60.0;
const RRW: f64 = 0.02 * DEG / 3600.0 / 60.0;

fn gyro_spec(rate_hz: f64) -> GyroSpec {
    GyroSpec {
        rate_hz,
        arw: ARW,
        rrw: RRW,
        bias: Vector3::new(1.0, -0.5, 0.3) * (DEG / 3600.0),
        scale_factor: Vector3::zeros(),
    }
}

/// The true attitude under a smooth, tumbling body rate, by RK4 of `Λ̇ = ½Λ∘ω` at 0.01 s: an
/// independent route from the MEKF's exponential turns.
struct Truth {
    t: f64,
    q: Vector4<f64>,
}

impl Truth {
    fn rate(t: f64) -> Vector3<f64> {
        Vector3::new(
            0.01 * (0.01 * t).sin(),
            0.02 * (0.013 * t).cos(),
            0.005 + 0.003 * (0.007 * t).sin(),
        )
    }

    fn new() -> Self {
        let a = Attitude::from_axis_angle(&Vector3::new(0.2, 1.0, -0.4), 1.1).unwrap();
        Self {
            t: 0.0,
            q: a.as_vector4(),
        }
    }

    fn attitude(&self) -> Attitude {
        Attitude::from_unit_vector4(&self.q.normalize())
    }

    fn advance(&mut self, dt: f64) {
        let n = (dt / 0.01).ceil() as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let (t, q) = (self.t, self.q);
            let k1 = quaternion_rate(&q, &Self::rate(t));
            let k2 = quaternion_rate(&(q + k1 * (h / 2.0)), &Self::rate(t + h / 2.0));
            let k3 = quaternion_rate(&(q + k2 * (h / 2.0)), &Self::rate(t + h / 2.0));
            let k4 = quaternion_rate(&(q + k3 * h), &Self::rate(t + h));
            self.q = (q + (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0)).normalize();
            self.t += h;
        }
    }
}

/// The overlapping Allan variance at τ = m·Δt of the integrated angle `theta` (rad).
fn allan_variance(theta: &[f64], m: usize, dt: f64) -> f64 {
    let tau = m as f64 * dt;
    let n = theta.len() - 2 * m;
    let sum: f64 = (0..n)
        .map(|k| (theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k]).powi(2))
        .sum();
    sum / (2.0 * tau * tau * n as f64)
}

/// The gyro's Allan deviation at 1 s and 1000 s is √(N²/τ + K²τ/3), within 10 %, over 21
/// series of 2 h at 10 Hz, three axes each. The estimate at 1000 s from one 7200 s series has
/// a relative standard deviation of about 0.5 in variance (few independent clusters), so the
/// mean of 63 is good to about 6 % in variance, 3 % in deviation: 10 % is above three sigma.
#[test]
fn the_gyro_allan_deviation_is_its_arw_and_rrw() {
    let dt = 0.1;
    let samples = 72_000;
    let mut theta = vec![vec![0.0; samples + 1]; 63];
    let still = Attitude::identity();
    for series in 0..21 {
        let mut gyro = Gyro::new(gyro_spec(10.0), stream(series, 1, 0)).unwrap();
        for k in 0..samples {
            let w = gyro.sample(&still, &still, dt);
            for axis in 0..3 {
                let th = &mut theta[3 * series as usize + axis];
                th[k + 1] = th[k] + w[axis] * dt;
            }
        }
    }
    for (tau, m) in [(1.0, 10), (1000.0, 10_000)] {
        let mean = theta
            .iter()
            .map(|th| allan_variance(th, m, dt))
            .sum::<f64>()
            / 63.0;
        let expected = (ARW * ARW / tau + RRW * RRW * tau / 3.0).sqrt();
        let ratio = mean.sqrt() / expected;
        eprintln!("gyro Allan deviation at {tau} s: {ratio:.4} of the spec");
        assert!(
            (ratio - 1.0).abs() < 0.10,
            "σ({tau} s): {ratio:.4} of the spec"
        );
    }
}

/// A rate the gyro turns through is read back: a constant body rate with a scale-factor error
/// reads (1 + s)ω plus the bias, to the noise.
#[test]
fn the_gyro_reads_the_rate_through_its_scale_factor() {
    let spec = GyroSpec {
        arw: 0.0,
        rrw: 0.0,
        scale_factor: Vector3::new(100e-6, -50e-6, 20e-6),
        ..gyro_spec(10.0)
    };
    let mut gyro = Gyro::new(spec, stream(3, 1, 0)).unwrap();
    let w = Vector3::new(0.05, -0.02, 0.1);
    let from = Attitude::from_axis_angle(&Vector3::new(1.0, 0.0, 1.0), 0.3).unwrap();
    let to = from.compose(&Attitude::from_rotation_vector(&(w * 0.1)));
    let read = gyro.sample(&from, &to, 0.1);
    let expected = w + spec.scale_factor.component_mul(&w) + spec.bias;
    assert!((read - expected).norm() < 1e-15, "{read:?}");
}

fn tilted_tracker(latency: f64, exclusions: Vec<Exclusion>) -> StarTrackerSpec {
    StarTrackerSpec {
        boresight: Vector3::new(0.0, -0.5, 0.866),
        x_axis: None,
        noise_cross: 5.0 / 3600.0 * DEG,
        noise_about: 40.0 / 3600.0 * DEG,
        rate_hz: 5.0,
        latency,
        exclusions,
    }
}

/// The tracker's errors, turned back into its own frame, have the specified 1σ across and
/// about the boresight, within 5 %: over 20 000 samples the standard error of a standard
/// deviation is 1/√(2·20 000) = 0.5 %, so 5 % is ten of them; the three are uncorrelated.
#[test]
fn the_tracker_noise_is_its_spec_in_its_own_frame() {
    let spec = tilted_tracker(0.0, Vec::new());
    let mut tracker = StarTracker::new(spec.clone(), stream(11, 2, 0)).unwrap();
    let c = *tracker.body_from_tracker();
    assert!((c.column(2) - spec.boresight.normalize()).norm() < 1e-12);
    assert!((c.transpose() * c - Matrix3::identity()).abs().max() < 1e-12);
    let mut truth = Truth::new();
    let n = 20_000;
    let mut sums = Matrix3::zeros();
    for _ in 0..n {
        truth.advance(0.2);
        let a = truth.attitude();
        let m = tracker.measure(&a, truth.t).unwrap();
        let e = c.transpose() * m.relative_to(&a).rotation_vector();
        sums += e * e.transpose();
    }
    let cov = sums / n as f64;
    let sigma = [spec.noise_cross, spec.noise_cross, spec.noise_about];
    for k in 0..3 {
        let ratio = cov[(k, k)].sqrt() / sigma[k];
        eprintln!("tracker noise, axis {k}: {ratio:.4} of the spec");
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "axis {k}: {ratio:.4} of the spec"
        );
    }
    let corr = cov[(0, 1)] / (cov[(0, 0)] * cov[(1, 1)]).sqrt();
    assert!(corr.abs() < 0.03, "{corr}");
    // The covariance the filter is given is this one, in body axes.
    let body = tracker.covariance();
    let expected = c * Matrix3::from_diagonal(&Vector3::from(sigma.map(|s| s * s))) * c.transpose();
    assert!((body - expected).abs().max() < 1e-24);
}

/// Sample by sample, the tracker answers exactly while its boresight is outside every cone:
/// the angle to each cone's axis computed here from the truth's DCM, not the tracker's code.
/// One cone is fixed, the other follows a Sun turning once in 40 000 s (a uniform Sun made
/// fast, so that it sweeps the sky in the test), its direction written here from the ecliptic
/// longitude λ = λ₀ + rate·t and the obliquity ε as `(cos λ, cos ε sin λ, sin ε sin λ)`.
#[test]
fn the_tracker_is_blind_exactly_inside_its_exclusions() {
    let moon = Vector3::new(-0.3, 0.9, 0.3).normalize();
    let (lambda0, rate, eps) = (0.3, std::f64::consts::TAU / 40_000.0, 23.44 * DEG);
    let sun_model = lyra_plant::env::sun::SunModel::Uniform {
        longitude0: lambda0,
        rate,
        obliquity: eps,
    };
    let sun_at = |t: f64| {
        let l = lambda0 + rate * t;
        Vector3::new(l.cos(), eps.cos() * l.sin(), eps.sin() * l.sin())
    };
    let cones = vec![
        Exclusion {
            direction: Bright::Sun(sun_model),
            half_angle: 30.0 * DEG,
        },
        Exclusion {
            direction: Bright::Inertial(moon),
            half_angle: 20.0 * DEG,
        },
    ];
    let spec = tilted_tracker(0.0, cones);
    let mut tracker = StarTracker::new(spec.clone(), stream(5, 2, 0)).unwrap();
    let mut truth = Truth::new();
    let (mut blind, mut seen) = (0, 0);
    for _ in 0..40_000 {
        truth.advance(1.0);
        let a = truth.attitude();
        let boresight = a.dcm().transpose() * spec.boresight.normalize();
        let (to_sun, to_moon) = (
            boresight.dot(&sun_at(truth.t)).acos(),
            boresight.dot(&moon).acos(),
        );
        let inside = to_sun < 30.0 * DEG || to_moon < 20.0 * DEG;
        // The margin is the nearer cone's, negative exactly inside.
        let margin = tracker.margin(&a, truth.t).unwrap();
        assert!((margin - (to_sun - 30.0 * DEG).min(to_moon - 20.0 * DEG)).abs() < 1e-9);
        assert_eq!(margin < 0.0, inside);
        let got = tracker.measure(&a, truth.t);
        assert_eq!(got.is_none(), inside, "t = {}", truth.t);
        if inside {
            blind += 1;
        } else {
            seen += 1;
        }
    }
    assert!(blind > 1000 && seen > 1000, "{blind} blind, {seen} seen");
}

/// The Earth blinds the tracker exactly while its boresight is within the exclusion's angle of
/// the Earth's limb: on a circular equatorial orbit of radius r, nadir written here as
/// `−(cos nt, sin nt, 0)` with `n = √(μ/r³)`, and the disc's radius `asin(R⊕/r)`, sample by
/// sample under the tumbling truth. A boresight held along inertial x, in the orbit's plane,
/// is then blind for the fraction `(α + asin(R⊕/r))/π` of an orbit.
#[test]
fn the_earth_blinds_the_tracker_within_its_angle_of_the_limb() {
    use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
    let (r, alpha): (f64, f64) = (7.0e6, 25.0 * DEG);
    let n = (lyra_plant::env::MU_EARTH / r.powi(3)).sqrt();
    let disc = (6.378_137e6_f64 / r).asin();
    let nadir = |t: f64| -Vector3::new((n * t).cos(), (n * t).sin(), 0.0);
    let earth = Exclusion {
        direction: Bright::Earth(EarthOrbit::Circular(CircularOrbit::earth(r, 0.0))),
        half_angle: alpha,
    };
    let spec = tilted_tracker(0.0, vec![earth]);
    blind_exactly_where(&spec, 12_000, |t, boresight| {
        boresight.dot(&nadir(t)).acos() < alpha + disc
    });
    // Held inertial, boresight along x: blind while nt is within α + disc of π.
    let along_x = StarTracker::new(
        StarTrackerSpec {
            boresight: Vector3::x(),
            ..spec
        },
        stream(5, 2, 1),
    )
    .unwrap();
    let samples = 100_000;
    let period = std::f64::consts::TAU / n;
    let blind = (0..samples)
        .filter(|k| along_x.blinded(&Attitude::identity(), period * *k as f64 / samples as f64))
        .count();
    let expected = (alpha + disc) / std::f64::consts::PI;
    assert!(
        (blind as f64 / samples as f64 - expected).abs() < 2.0 / samples as f64,
        "{blind} of {samples}, expected {expected}"
    );
}

/// The Moon blinds the tracker exactly while its boresight is within the exclusion's angle of
/// the Moon's limb, seen from a geostationary orbit (its parallax up to 7°): the Moon's sight
/// and disc from the ephemeris (held to the almanac and the eclipse catalogue in
/// `lyra_plant::env::moon`), the angle computed here from the truth's DCM, sample by sample.
#[test]
fn the_moon_blinds_the_tracker_within_its_angle_of_the_limb() {
    use lyra_plant::env::moon::{MoonEphemeris, MoonSight};
    use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
    let sight = MoonSight {
        moon: MoonEphemeris {
            epoch_jd: 2_461_000.5,
        },
        from: Some(EarthOrbit::Circular(CircularOrbit::earth(4.2164e7, 0.1))),
    };
    let alpha = 25.0 * DEG;
    let moon = Exclusion {
        direction: Bright::Moon(sight),
        half_angle: alpha,
    };
    let spec = tilted_tracker(0.0, vec![moon]);
    blind_exactly_where(&spec, 12_000, |t, boresight| {
        let disc = sight.angular_radius(t);
        assert!(disc > 0.2 * DEG && disc < 0.3 * DEG, "{disc}");
        boresight.dot(&sight.direction(t)).acos() < alpha + disc
    });
}

/// Flies `spec`'s tracker under the tumbling truth for `seconds` samples of 1 s and checks that
/// each sample is blinded exactly where `inside(t, inertial boresight)` says, and that both
/// kinds of sample occur (over 500 of each).
fn blind_exactly_where(
    spec: &StarTrackerSpec,
    seconds: usize,
    inside: impl Fn(f64, &Vector3<f64>) -> bool,
) {
    let mut tracker = StarTracker::new(spec.clone(), stream(5, 2, 0)).unwrap();
    let mut truth = Truth::new();
    let (mut blind, mut seen) = (0, 0);
    for _ in 0..seconds {
        truth.advance(1.0);
        let a = truth.attitude();
        let boresight = a.dcm().transpose() * spec.boresight.normalize();
        let expected = inside(truth.t, &boresight);
        assert_eq!(
            tracker.measure(&a, truth.t).is_none(),
            expected,
            "t = {}",
            truth.t
        );
        if expected {
            blind += 1;
        } else {
            seen += 1;
        }
    }
    assert!(blind > 500 && seen > 500, "{blind} blind, {seen} seen");
}

/// Wilson–Hilferty: the p-quantile of χ² with k degrees of freedom from the normal z_p,
/// within 0.1 % for k ≥ 100.
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// The MEKF on the sensors above, consistent with the truth: over 50 seeds, each with its true
/// initial bias and attitude error drawn from the filter's prior, the mean NEES (6 states) lies
/// inside the χ²(300)/50 two-sided 95 % band at least 90 % of the time, each axis's error is
/// within 3σ in at least 99 % of samples (99.73 % for a Gaussian), and the bias estimate
/// converges: the RMS bias error at the end is under a tenth of the prior's σ, and within 3σ
/// of the filter's own final σ. The tracker arrives 0.05 s late at 5 Hz, the gyro at 10 Hz.
#[test]
fn the_mekf_is_consistent_with_the_truth() {
    let seeds = 50;
    let (dt, duration) = (0.1, 600.0);
    let steps = (duration / dt) as usize;
    let sigma_theta0 = 0.5 * DEG;
    let sigma_beta0 = 2.0 * DEG / 3600.0;
    let noise = GyroNoise { arw: ARW, rrw: RRW };
    let mut nees = vec![0.0; steps];
    let (mut within, mut checked) = (0usize, 0usize);
    let mut final_bias_error2 = 0.0;
    let mut final_bias_sigma = 0.0;
    for seed in 0..seeds {
        let mut draws = stream(seed, 9, 0);
        let mut draw3 = |s: f64| {
            Vector3::new(
                draws.sample::<f64, _>(StandardNormal),
                draws.sample::<f64, _>(StandardNormal),
                draws.sample::<f64, _>(StandardNormal),
            ) * s
        };
        let bias = draw3(sigma_beta0);
        let attitude_error = draw3(sigma_theta0);
        let mut gyro = Gyro::new(
            GyroSpec {
                bias,
                ..gyro_spec(10.0)
            },
            stream(seed, 1, 0),
        )
        .unwrap();
        let mut tracker =
            StarTracker::new(tilted_tracker(0.05, Vec::new()), stream(seed, 2, 0)).unwrap();
        let r = tracker.covariance();
        let mut truth = Truth::new();
        let start = Estimate {
            t: 0.0,
            attitude: truth
                .attitude()
                .compose(&Attitude::from_rotation_vector(&(-attitude_error))),
            bias: Vector3::zeros(),
            covariance: Mekf::<8>::diagonal_covariance(sigma_theta0, sigma_beta0),
        };
        let mut filter = Mekf::<8>::new(noise, start).unwrap();
        // The truth at each tracker epoch, which a sample arriving later describes.
        let mut pending: Option<(f64, Attitude)> = None;
        for (k, nees_k) in nees.iter_mut().enumerate() {
            let before = truth.attitude();
            let t0 = truth.t;
            // A tracker epoch falls 0.05 s into every other gyro interval (epochs 0.05, 0.25, …
            // arriving at 0.1, 0.3, …).
            let epoch = t0 + 0.05;
            let tracker_now = k % 2 == 0;
            if tracker_now {
                truth.advance(0.05);
                pending = Some((epoch, truth.attitude()));
                truth.advance(dt - 0.05);
            } else {
                truth.advance(dt);
            }
            let now = truth.attitude();
            let t = (k + 1) as f64 * dt;
            filter
                .propagate(t, &gyro.sample(&before, &now, dt))
                .unwrap();
            if let Some((epoch, at)) = pending.take() {
                let m = tracker.measure(&at, epoch).unwrap();
                filter.update(&m, epoch, &r).unwrap();
            }
            let e = filter.estimate();
            let err = e.error_against(&now, &gyro.bias());
            let p_inv = e.covariance.cholesky().unwrap().inverse();
            *nees_k += err.dot(&(p_inv * err)) / seeds as f64;
            for axis in 0..6 {
                checked += 1;
                within += (err[axis].abs() <= 3.0 * e.covariance[(axis, axis)].sqrt()) as usize;
            }
        }
        let e = filter.estimate();
        final_bias_error2 += (gyro.bias() - e.bias).norm_squared() / (3.0 * seeds as f64);
        final_bias_sigma += e.bias_sigma().norm() / (3f64.sqrt() * seeds as f64);
    }
    let k = 6.0 * seeds as f64;
    let band = (
        chi2_quantile(k, -1.959964) / seeds as f64,
        chi2_quantile(k, 1.959964) / seeds as f64,
    );
    let inside = nees
        .iter()
        .filter(|n| (band.0..=band.1).contains(*n))
        .count() as f64
        / steps as f64;
    assert!(
        inside >= 0.90,
        "mean NEES inside {band:?} {:.1} % of the time",
        inside * 100.0
    );
    let share = within as f64 / checked as f64;
    let rms = final_bias_error2.sqrt();
    eprintln!(
        "MEKF over {seeds} seeds: mean NEES inside {band:.3?} {:.1} % of the time, \
         within 3σ {:.2} % of samples, final bias error {:.3} of the prior σ",
        inside * 100.0,
        share * 100.0,
        rms / sigma_beta0
    );
    assert!(share >= 0.99, "within 3σ: {:.3} %", share * 100.0);
    assert!(
        rms < 0.1 * sigma_beta0,
        "bias error {rms:e} against a prior σ {sigma_beta0:e}"
    );
    assert!(
        rms < 3.0 * final_bias_sigma,
        "{rms:e} against σ {final_bias_sigma:e}"
    );
}

#[test]
fn bad_specifications_name_the_field() {
    let e = Gyro::new(
        GyroSpec {
            arw: -1.0,
            ..gyro_spec(10.0)
        },
        stream(0, 1, 0),
    )
    .unwrap_err();
    assert_eq!((e.field, e.value.as_str()), ("gyro.arw", "-1"));
    let e = StarTracker::new(
        StarTrackerSpec {
            x_axis: Some(Vector3::new(0.0, -1.0, 1.732)),
            ..tilted_tracker(0.0, Vec::new())
        },
        stream(0, 2, 0),
    )
    .unwrap_err();
    assert_eq!(e.field, "star_tracker.x_axis");
    let e = StarTracker::new(
        StarTrackerSpec {
            latency: f64::NAN,
            ..tilted_tracker(0.0, Vec::new())
        },
        stream(0, 2, 0),
    )
    .unwrap_err();
    assert_eq!(e.field, "star_tracker.latency");
}
