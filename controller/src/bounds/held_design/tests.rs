//! The held design against the sampled loop flown exactly, the continuous design, and its
//! refusals.

use super::*;
use crate::bounds::held::tests::flown_peaks;
use rand::SeedableRng;

const INERTIA: [f64; 3] = [2.0, 3.0, 4.0];
const TRUTH: AxisKnowledge = AxisKnowledge {
    attitude: 0.0,
    bias: 0.0,
    arw: 0.0,
    gyro_period: 0.0,
};

fn problem(m_max: f64, attitude: f64, rate: f64, period: f64, delay: f64) -> Problem {
    Problem {
        inertia: INERTIA,
        m_max: [m_max; 3],
        attitude,
        rate,
        period,
        delay,
        knowledge: [TRUTH; 3],
        floor: 1.0,
    }
}

/// At periods where the continuous design's gains do not certify, the held design's do:
/// each axis's held bounds, taken again axis by axis, meet the requirement, the sampled
/// loop flown exactly under worst-case and random torques stays within it, and a k_a just
/// below the design's meets it with no k_ω of the scan.
#[test]
fn the_held_design_certifies_the_sampled_loop() {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
    let (m, attitude, rate) = (1e-4, 1e-3, 2e-4);
    let continuous = crate::bounds::design(INERTIA, [m; 3], attitude, rate).unwrap();
    for (period, delay) in [(0.25, 0.0), (0.2, 0.1)] {
        let d = held_design(INERTIA, [m; 3], attitude, rate, period, delay, &[TRUTH; 3]).unwrap();
        let mut flown_max = 0.0_f64;
        for (i, &inertia) in INERTIA.iter().enumerate() {
            let axis = AxisLoop {
                inertia,
                k_a: d.k_a,
                k_w: d.k_w,
            };
            let held = axis.held_attitude_bound(m, period, delay).unwrap();
            let held_rate = axis.held_rate_bound(m, period, delay).unwrap();
            assert!(held <= attitude && held_rate <= rate, "{d:?}");
            assert_eq!(
                (held, held_rate),
                (d.held.attitude_rad[i], d.held.rate_rad_s[i])
            );
            let (flown, flown_rate) = flown_peaks(&axis, period, delay, &mut rng);
            assert!(
                flown * m <= attitude,
                "J {inertia}: {} > {attitude}",
                flown * m
            );
            assert!(
                flown_rate * m <= rate,
                "J {inertia}: {} > {rate}",
                flown_rate * m
            );
            flown_max = flown_max.max(flown * m);
            // The continuous design's gains leave no certificate at this period.
            let c = AxisLoop {
                inertia,
                k_a: continuous.k_a,
                k_w: continuous.k_w,
            };
            assert!(c
                .held_attitude_bound(m, period, delay)
                .is_none_or(|b| b > attitude));
        }
        assert!(d.k_a > continuous.k_a);
        let p = problem(m, attitude, rate, period, delay);
        assert!(
            p.rate_gain(d.k_a * (1.0 - 2.0 * TOLERANCE)).is_err(),
            "{d:?}"
        );
        println!(
            "T {period} d {delay}: k_a {:.4} k_w {:.4} (continuous design {:.4}, {:.4}), held attitude {:.3e} (flown {flown_max:.3e}), factor {:.3}",
            d.k_a,
            d.k_w,
            continuous.k_a,
            continuous.k_w,
            d.held.attitude_rad.iter().cloned().fold(0.0, f64::max),
            d.hold_factor.iter().cloned().fold(0.0, f64::max)
        );
    }
}

/// On an estimate the attitude requirement is the true error's: the knowledge errors as
/// held torques and the gyro noise's 3σ add to it. The design's pointing bound, taken again
/// through [`AxisLoop::sampled_pointing_bound`], meets it on every axis; the sampled loop
/// flown exactly under the bounded inputs (at their combined torque) plus that 3σ stays
/// within it; the design needs more k_a than on the true state; and knowledge off by the
/// requirement itself is refused.
#[test]
fn the_held_design_on_an_estimate_certifies_the_pointing() {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
    let (m, attitude, rate, period, delay) = (1e-4, 1e-3, 2e-4, 0.2, 0.0);
    let knowledge = AxisKnowledge {
        attitude: 1e-4,
        bias: 1e-6,
        arw: 1e-6,
        gyro_period: 0.05,
    };
    let truth = held_design(INERTIA, [m; 3], attitude, rate, period, delay, &[TRUTH; 3]).unwrap();
    let d = held_design(
        INERTIA,
        [m; 3],
        attitude,
        rate,
        period,
        delay,
        &[knowledge; 3],
    )
    .unwrap();
    assert!(d.k_a > truth.k_a, "{d:?} against {truth:?}");
    let torque = m + 2.0 * d.k_a * knowledge.attitude + d.k_w * knowledge.bias;
    let mut flown_max = 0.0_f64;
    for (i, &inertia) in INERTIA.iter().enumerate() {
        let axis = AxisLoop {
            inertia,
            k_a: d.k_a,
            k_w: d.k_w,
        };
        let (pointing, _) = axis
            .sampled_pointing_bound(m, &knowledge, period, delay)
            .unwrap();
        assert!(pointing <= attitude, "J {inertia}: {pointing}");
        assert_eq!(pointing, d.pointing_rad[i]);
        let noise = axis
            .held_noise_3sigma(knowledge.arw, period, delay, knowledge.gyro_period)
            .unwrap();
        assert!(noise > 0.0 && d.pointing_rad[i] > d.held.attitude_rad[i]);
        let (peak, peak_rate) = flown_peaks(&axis, period, delay, &mut rng);
        let flown = peak * torque + noise;
        assert!(flown <= attitude, "J {inertia}: {flown}");
        assert!(
            peak_rate * torque <= rate,
            "J {inertia}: {}",
            peak_rate * torque
        );
        flown_max = flown_max.max(flown);
    }
    println!(
        "on an estimate: k_a {:.4} k_w {:.4} (true state {:.4}, {:.4}), pointing bound {:.3e} (flown {flown_max:.3e})",
        d.k_a,
        d.k_w,
        truth.k_a,
        truth.k_w,
        d.pointing_rad.iter().cloned().fold(0.0, f64::max)
    );
    let blind = AxisKnowledge {
        attitude,
        ..knowledge
    };
    assert!(matches!(
        held_design(INERTIA, [m; 3], attitude, rate, period, delay, &[blind; 3]),
        Err(HeldDesignError::KnowledgeExceeds { .. })
    ));
}

/// As the period shrinks the hold's factor 1/(1 − T V) → 1 + T V, and the held design tends
/// to the continuous one: its k_a is the continuous k_a times that factor, within 1 % at
/// T V ≈ 4e-3.
#[test]
fn a_short_period_gives_the_continuous_design() {
    let (m, attitude, rate, period) = (1e-3, 1e-3, 1e-3, 1e-3);
    let continuous = crate::bounds::design(INERTIA, [m; 3], attitude, rate).unwrap();
    let d = held_design(INERTIA, [m; 3], attitude, rate, period, 0.0, &[TRUTH; 3]).unwrap();
    assert!(
        d.k_a >= continuous.k_a && d.k_a <= 1.01 * continuous.k_a,
        "{d:?}"
    );
    assert!((d.k_w / continuous.k_w - 1.0).abs() < 0.01, "{d:?}");
    assert!(d.hold_factor.iter().all(|&f| f > 1.0 && f < 1.01), "{d:?}");
}

/// What cannot be certified is refused naming the limit: a period past the longest the
/// least gains of the wider family allow (and the limit is where the hold's factor stops
/// existing), a requirement below what any gain of either family reaches at the period, a
/// delay that destabilises the loop, and arguments out of their domain.
#[test]
fn what_cannot_be_certified_is_refused_naming_the_limit() {
    let (m, attitude, rate) = (1e-3, 1e-3, 1e-3);
    match held_design(INERTIA, [m; 3], attitude, rate, 5.0, 0.0, &[TRUTH; 3]) {
        Err(
            e @ HeldDesignError::HoldTooLong {
                k_a,
                k_w,
                longest_period_s,
                ..
            },
        ) => {
            // The wider family's least gains: its floor of critical damping on J_max = 4.
            assert_eq!(k_a, m / (2.0 * attitude));
            assert_eq!(k_w, DAMPING_FLOOR * (8.0 * k_a * 4.0_f64).sqrt());
            for inertia in INERTIA {
                let axis = AxisLoop { inertia, k_a, k_w };
                assert!(axis.held_norms(longest_period_s * 0.999, 0.0).is_some());
            }
            assert!(INERTIA.iter().any(|&inertia| AxisLoop { inertia, k_a, k_w }
                .held_norms(longest_period_s * 1.001, 0.0)
                .is_none()));
            assert!(e.to_string().contains("period_s = 5 s"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    match held_design(INERTIA, [m; 3], attitude, rate, 0.4, 0.0, &[TRUTH; 3]) {
        Err(
            e @ HeldDesignError::HoldLimits {
                best_attitude_rad,
                damping_floor,
                ..
            },
        ) => {
            assert!(best_attitude_rad > attitude && best_attitude_rad.is_finite());
            assert_eq!(damping_floor, DAMPING_FLOOR);
            assert!(e.to_string().contains("period_s = 0.4 s"), "{e}");
            assert!(
                e.to_string().contains("from 0.2 of critical damping"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        held_design(INERTIA, [m; 3], attitude, rate, 0.01, 5.0, &[TRUTH; 3]),
        Err(HeldDesignError::UnstableDelay { .. })
    ));
    assert!(matches!(
        held_design(INERTIA, [m; 3], attitude, rate, f64::NAN, 0.0, &[TRUTH; 3]),
        Err(HeldDesignError::Argument(DesignError::NotPositive {
            field: "period_s",
            ..
        }))
    ));
    assert_eq!(
        held_design(INERTIA, [m; 3], attitude, rate, 0.1, -1.0, &[TRUTH; 3]),
        Err(HeldDesignError::Delay(-1.0))
    );
}

/// A requirement far past π rad (it asks for next to nothing of the attitude) is designed
/// like any other, in as many scan steps: it meets both requirements on every axis, above the
/// attitude rule's M/(2δα) (the hold's factor multiplies the continuous bound), and a k_a
/// just below it meets them with no k_ω of the scan. At the edge of f64 the design still
/// ends, with a design or a refusal.
#[test]
fn a_requirement_far_past_pi_is_designed_like_any_other() {
    let (m, rate, period) = (5e-4, 8.7e-4, 0.05);
    for attitude in [1e3, 1e9] {
        let d = held_design(INERTIA, [m; 3], attitude, rate, period, 0.0, &[TRUTH; 3]).unwrap();
        for i in 0..3 {
            assert!(d.held.attitude_rad[i] <= attitude, "{attitude}: {d:?}");
            assert!(d.held.rate_rad_s[i] <= rate, "{attitude}: {d:?}");
        }
        assert!(d.k_a > m / (2.0 * attitude), "{d:?}");
        let p = problem(m, attitude, rate, period, 0.0);
        assert!(
            p.rate_gain(d.k_a * (1.0 - 2.0 * TOLERANCE)).is_err(),
            "{d:?}"
        );
    }
    for attitude in [1e300, f64::MAX] {
        if let Ok(d) = held_design(INERTIA, [m; 3], attitude, rate, period, 0.0, &[TRUTH; 3]) {
            assert!(d.held.rate_rad_s.iter().all(|&r| r <= rate), "{d:?}");
        }
    }
}

/// Each axis is held to its own disturbance bound. With the demo's 5e-4 N·m about z alone and
/// a tenth of it about x and y, 2.5e-5 rad is certified at T = 0.05 s, where taking 5e-4 N·m on
/// every axis finds no gains, damped or not (x, the least inertia, has the largest hold
/// factor, and would bind at the largest bound). The design's bounds, taken again axis by
/// axis from the held module at its gains, meet the requirement, the binding axis within the
/// bisection's width.
#[test]
fn each_axis_held_to_its_own_bound_certifies_what_the_worst_everywhere_cannot() {
    let (m, attitude, rate, period) = (5e-4, 2.5e-5, 0.05_f64.to_radians(), 0.05);
    let own = [m / 10.0, m / 10.0, m];
    assert!(matches!(
        held_design(INERTIA, [m; 3], attitude, rate, period, 0.0, &[TRUTH; 3]),
        Err(HeldDesignError::HoldLimits { .. })
    ));
    let d = held_design(INERTIA, own, attitude, rate, period, 0.0, &[TRUTH; 3]).unwrap();
    let mut largest = 0.0_f64;
    for i in 0..3 {
        let axis = AxisLoop {
            inertia: INERTIA[i],
            k_a: d.k_a,
            k_w: d.k_w,
        };
        let bound = axis.held_attitude_bound(own[i], period, 0.0).unwrap();
        assert!(
            (bound - d.pointing_rad[i]).abs() <= 1e-12 * bound,
            "axis {i}"
        );
        assert!(bound <= attitude, "axis {i}: {bound}");
        largest = largest.max(bound);
    }
    assert!(largest >= attitude * (1.0 - 10.0 * TOLERANCE), "{largest}");
    // A bound of zero on an axis is allowed; a negative or non-finite one is refused by name.
    assert!(held_design(
        INERTIA,
        [0.0, 0.0, m],
        attitude,
        rate,
        period,
        0.0,
        &[TRUTH; 3]
    )
    .is_ok());
    assert_eq!(
        held_design(
            INERTIA,
            [m, -1.0, m],
            attitude,
            rate,
            period,
            0.0,
            &[TRUTH; 3]
        ),
        Err(HeldDesignError::Argument(DesignError::NotNonNegative {
            field: "m_max[1]",
            value: -1.0
        }))
    );
}

/// Where no gains from critical damping up certify, an under-damped pair may: 1 mrad and
/// 1 mrad/s under 1e-3 N·m at 0.1 s (and with a 0.02 s delay), which the damped family alone
/// refuses, is certified with every axis under-damped. Each axis's held bounds, taken again
/// from the held module, meet the requirement, and the sampled loop flown exactly under
/// worst-case and random torques stays within them.
#[test]
fn an_under_damped_pair_certifies_what_the_damped_family_cannot() {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
    let (m, attitude, rate) = (1e-3, 1e-3, 1e-3);
    for (period, delay) in [(0.1, 0.0), (0.1, 0.02)] {
        assert!(matches!(
            search(&problem(m, attitude, rate, period, delay)),
            Err(HeldDesignError::HoldLimits {
                damping_floor: 1.0,
                ..
            })
        ));
        let d = held_design(INERTIA, [m; 3], attitude, rate, period, delay, &[TRUTH; 3]).unwrap();
        assert!(d.k_w < (8.0 * d.k_a * 4.0_f64).sqrt(), "{d:?}");
        assert!(
            d.k_w >= DAMPING_FLOOR * (8.0 * d.k_a * 4.0_f64).sqrt(),
            "{d:?}"
        );
        for (i, &inertia) in INERTIA.iter().enumerate() {
            let axis = AxisLoop {
                inertia,
                k_a: d.k_a,
                k_w: d.k_w,
            };
            assert_eq!(axis.damping(), crate::bounds::Damping::Under);
            assert_eq!(d.damping[i], crate::bounds::Damping::Under);
            let held = axis.held_attitude_bound(m, period, delay).unwrap();
            let held_rate = axis.held_rate_bound(m, period, delay).unwrap();
            assert!(held <= attitude && held_rate <= rate, "{d:?}");
            let (flown, flown_rate) = flown_peaks(&axis, period, delay, &mut rng);
            assert!(
                flown * m <= held && flown_rate * m <= held_rate,
                "J {inertia}: {d:?}"
            );
            println!(
                "T {period} d {delay} J {inertia}: k_a {:.4} k_w {:.4}: held {held:.3e} rad, flown {:.3e}",
                d.k_a,
                d.k_w,
                flown * m
            );
        }
    }
}

/// [`DAMPING_FLOOR`]'s figure: the continuous loop's ∫|g| (the bounds module's closed form) at
/// ζ = 0.2 and 0.1 is coth(πζ/(2√(1 − ζ²))) times the damped loop's 1/(2k_a), 3.2 and 6.4.
#[test]
fn the_floors_ringing_is_its_closed_form() {
    let (j, k_a) = (4.0, 0.5);
    for (zeta, times) in [(0.2, 3.2), (0.1, 6.4)] {
        let k_w = zeta * (8.0_f64 * k_a * j).sqrt();
        let l1 = AxisLoop {
            inertia: j,
            k_a,
            k_w,
        }
        .attitude_bound(1.0);
        let ratio = l1 * 2.0 * k_a;
        let coth = 1.0 / (core::f64::consts::PI * zeta / (2.0 * (1.0 - zeta * zeta).sqrt())).tanh();
        assert!(
            (ratio - coth).abs() <= 1e-9 * coth,
            "ζ {zeta}: {ratio} against {coth}"
        );
        assert!((ratio - times).abs() < 0.05, "ζ {zeta}: {ratio}");
    }
}

/// [`Problem::widest_margin`]'s premise: an axis's delay margin is `f(ζ)/ω_n`, and f rises to
/// one peak near ζ = 0.64 and falls past it. On a grid of ζ from 0.01 to 10 at ω_n = 1 (J = 1,
/// 2k_a = 1, k_ω = 2ζ) it rises strictly to its peak and falls strictly after, and at a
/// quarter of the attitude gain (ω_n halved) every margin doubles.
#[test]
fn the_delay_margin_peaks_once_in_the_damping_ratio() {
    let f = |zeta: f64, k_a: f64| {
        AxisLoop {
            inertia: 1.0,
            k_a,
            k_w: 2.0 * zeta * (2.0 * k_a).sqrt(),
        }
        .delay_margin()
    };
    let zetas: Vec<f64> = (0..=3000)
        .map(|i| 0.01 * 1000f64.powf(i as f64 / 3000.0))
        .collect();
    let margins: Vec<f64> = zetas.iter().map(|&z| f(z, 0.5)).collect();
    let peak = (0..margins.len())
        .max_by(|&a, &b| margins[a].total_cmp(&margins[b]))
        .unwrap();
    assert!(
        (0.6..0.7).contains(&zetas[peak]),
        "peak at ζ = {}",
        zetas[peak]
    );
    println!(
        "the margin peaks at ζ = {:.3}, {:.4} times its value at critical damping",
        zetas[peak],
        margins[peak] / f(1.0, 0.5)
    );
    assert!(margins[..=peak].windows(2).all(|w| w[0] < w[1]));
    assert!(margins[peak..].windows(2).all(|w| w[0] > w[1]));
    for &z in &zetas[..10] {
        assert!((f(z, 0.125) / f(z, 0.5) - 2.0).abs() < 1e-12);
    }
}

/// A delay is refused for itself only past the longest any gains that could meet the
/// requirement stand: at the least k_a, the widest margin over the wider family's rate gains,
/// which is the largest on a fine grid of them (an independent route to the golden-section
/// search) and longer than at either end of the family. Below it the delay is not blamed:
/// the delayed response at that rate gain decays on every axis (integrated, not the closed
/// form), the design goes on to find the best bounds the delay leaves, and a shorter delay
/// still certifies.
#[test]
fn a_delay_is_refused_only_past_the_widest_margin_of_any_damping() {
    let (m, attitude, rate, period) = (1e-3, 1e-3, 1.0, 0.01);
    let design = |delay| held_design(INERTIA, [m; 3], attitude, rate, period, delay, &[TRUTH; 3]);
    let k_a = m / (2.0 * attitude);
    let critical = (8.0 * k_a * 4.0_f64).sqrt();
    let least = |k_w| {
        INERTIA
            .map(|inertia| AxisLoop { inertia, k_a, k_w }.delay_margin())
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    };
    let on_grid = (0..=4000)
        .map(|i| least(DAMPING_FLOOR * critical * 25f64.powf(i as f64 / 4000.0)))
        .fold(0.0, f64::max);
    let Err(HeldDesignError::UnstableDelay {
        k_a: refused_k_a,
        k_w,
        margin_s,
        damping_floor,
        ..
    }) = design(1.2)
    else {
        panic!("{:?}", design(1.2));
    };
    assert_eq!((refused_k_a, damping_floor), (k_a, DAMPING_FLOOR));
    // At least the grid's best, and above it by less than one grid step: the margin, f(ζ)/ω_n
    // with f ≈ atan 2ζ at small ζ and flatter above, moves relatively no faster than k_ω.
    assert!(margin_s >= on_grid && margin_s <= on_grid * 25f64.powf(1.0 / 4000.0));
    assert_eq!(margin_s, least(k_w));
    assert!(margin_s > 1.1 * least(critical) && margin_s > 1.1 * least(DAMPING_FLOOR * critical));
    for delay in [0.95 * margin_s, 0.8] {
        match design(delay) {
            Err(HeldDesignError::HoldLimits {
                best_attitude_rad, ..
            }) => assert!(best_attitude_rad.is_finite() && best_attitude_rad > attitude),
            other => panic!("delay {delay}: {other:?}"),
        }
    }
    // So near the margin that no loop of the scans rings down within the bound's
    // integration, the delay is still what binds, and the refusal says so.
    match design(0.99 * margin_s) {
        Err(e @ HeldDesignError::UnstableDelay { .. }) => {
            assert!(e.to_string().contains("all but destabilises"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // 0.8 s is past the margin of the family's least rate gain: its scans start above it.
    assert!(least(DAMPING_FLOOR * critical) < 0.8);
    for inertia in INERTIA {
        assert!(AxisLoop { inertia, k_a, k_w }.delayed_norms(0.8).is_some());
    }
    assert!(design(0.6).is_ok());
}
