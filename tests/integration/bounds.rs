//! The closed-form accuracy bounds of sec. 1.5–1.6 checked three ways on the nonlinear closed
//! loop (analytic plant, wheels, RK4): a constant disturbance's steady error, random bounded
//! disturbances that never exceed the bounds, and the worst-case bang-bang that reaches them.

use crate::common;

use common::{diag, max_abs_after, Loop};
use lyra_controller::bounds::{bounds, AxisLoop};
use lyra_controller::{Attitude, ThreeAxisLaw, Unwinding};
use lyra_plant::env::torque::{FnTorque, TorqueModel};
use nalgebra::Vector3;
use std::sync::Arc;

const J: [f64; 3] = [2.0, 3.0, 4.0];
const M_MAX: f64 = 1e-3;

/// The bounds of the loop as flown, sampled every `period` with the command held: sec. 1.5's
/// continuous bounds times the hold's factor (`lyra_controller::bounds` held module), which
/// the sampled loop may approach and the continuous bounds alone do not cover. They are for the
/// linearised loop; the nonlinear terms are O(α²) ≈ 1e-5 relative here, well inside the
/// factor's first-order term T V(φ) ≈ 1e-2.
fn held_bounds(k_a: f64, k_w: f64, period: f64) -> ([f64; 3], [f64; 3]) {
    let axis = |i: usize| AxisLoop {
        inertia: J[i],
        k_a,
        k_w,
    };
    let held = |i: usize| axis(i).held_norms(period, 0.0).expect("a short period");
    (
        core::array::from_fn(|i| axis(i).held_attitude_bound(M_MAX, period, 0.0).unwrap()),
        core::array::from_fn(|i| held(i).rate_l1 * held(i).amplification * M_MAX),
    )
}

/// The MRP law's K as `lyra bounds --law mrp` takes it: its DCM equivalent k_a, which the
/// closed loops below hold to the MRP law itself.
fn mrp_equivalent(k: f64, p: f64) -> f64 {
    let gains = lyra::answers::Gains {
        k: Some(k),
        p: Some(p),
        ..Default::default()
    };
    lyra::answers::bounds(
        &J,
        lyra::answers::Law::Mrp,
        gains,
        &[M_MAX],
        Default::default(),
        Default::default(),
    )
    .unwrap()["k_a_equivalent"]
        .as_f64()
        .unwrap()
}

/// (law, equivalent k_a, k_w): an underdamped quaternion loop, an overdamped DCM loop and an
/// underdamped MRP loop, whose k_a is the bounds tool's.
fn loops() -> [(ThreeAxisLaw, f64, f64); 3] {
    [
        (
            ThreeAxisLaw::Quaternion {
                k_q: 0.4,
                k_w: 1.2,
                unwinding: Unwinding::PositiveScalar,
            },
            0.1,
            1.2,
        ),
        (ThreeAxisLaw::Dcm { k_a: 0.1, k_w: 3.0 }, 0.1, 3.0),
        (
            ThreeAxisLaw::Mrp { k: 0.8, p: 1.2 },
            mrp_equivalent(0.8, 1.2),
            1.2,
        ),
    ]
}

fn disturbed(
    law: ThreeAxisLaw,
    torque: Arc<dyn TorqueModel>,
    duration: f64,
    period: f64,
) -> lyra::recording::Recording {
    let mut l = Loop::regulate(
        diag(J[0], J[1], J[2]),
        law,
        Attitude::identity(),
        Vector3::zeros(),
    );
    l.disturbance = Some(torque);
    l.duration = duration;
    l.control_period = period;
    l.dt = period;
    l.run().0
}

#[test]
fn constant_disturbance_gives_steady_error_m_over_2ka() {
    let m = Vector3::new(1e-3, -0.5e-3, 0.8e-3);
    for (law, k_a, _) in loops() {
        let rec = disturbed(law, Arc::new(FnTorque(move |_| m)), 400.0, 0.05);
        for (i, axis) in ["err_x", "err_y", "err_z"].iter().enumerate() {
            let steady = *rec.column(axis).unwrap().last().unwrap();
            let expected = m[i] / (2.0 * k_a);
            assert!(
                (steady - expected).abs() < 0.01 * expected.abs(),
                "{law:?} {axis}: {steady:e} vs {expected:e}"
            );
        }
    }
}

/// A fixed-seed generator for reproducible cases (SplitMix64).
struct SplitMix64(u64);

impl SplitMix64 {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Piecewise-constant levels in [−M, M] or ±M bang-bang, switching on the control grid at random.
fn random_disturbance(
    rng: &mut SplitMix64,
    bang_bang: bool,
    duration: f64,
    period: f64,
) -> Arc<dyn TorqueModel> {
    let mut uniform = move || rng.uniform();
    let mut times = vec![0.0];
    let mut levels = Vec::new();
    let mut t = 0.0;
    while t < duration {
        let level = Vector3::from_fn(|_, _| {
            let u: f64 = 2.0 * uniform() - 1.0;
            if bang_bang {
                M_MAX * u.signum()
            } else {
                M_MAX * u
            }
        });
        levels.push(level);
        t += period * (1.0 + (uniform() * 200.0).floor());
        times.push(t);
    }
    Arc::new(FnTorque(move |t: f64| {
        let k = times
            .partition_point(|&s| s <= t)
            .saturating_sub(1)
            .min(levels.len() - 1);
        levels[k]
    }))
}

#[test]
fn random_bounded_disturbances_never_exceed_the_bounds() {
    let mut rng = SplitMix64(0x5eed);
    let (duration, period) = (100.0, 0.01);
    let mut closest: f64 = 0.0;
    // Each loop's bounds, continuous and held, taken once: the cases alternate two loops.
    let figures = loops().map(|(law, k_a, k_w)| {
        (
            law,
            bounds(J, k_a, k_w, [M_MAX; 3]),
            held_bounds(k_a, k_w, period),
        )
    });
    for case in 0..1000 {
        let (law, b, (held_attitude, held_rate)) = &figures[case % 2];
        let (law, b) = (*law, b);
        let d = random_disturbance(&mut rng, case % 4 >= 2, duration, period);
        let rec = disturbed(law, d, duration, period);
        for i in 0..3 {
            let att = max_abs_after(&rec, ["err_x", "err_y", "err_z"][i], 0.0);
            let rate = max_abs_after(&rec, ["w_rel_x", "w_rel_y", "w_rel_z"][i], 0.0);
            assert!(
                att <= held_attitude[i],
                "case {case} axis {i}: attitude {att:e} > {:e}",
                held_attitude[i]
            );
            assert!(
                rate <= held_rate[i],
                "case {case} axis {i}: rate {rate:e} > {:e}",
                held_rate[i]
            );
            closest = closest
                .max(att / b.attitude_rad[i])
                .max(rate / b.rate_rad_s[i]);
        }
    }
    // The test must be able to fail: random cases come near the bounds.
    assert!(
        closest > 0.5,
        "random cases reached only {closest} of the bounds"
    );
}

/// `M sign g(T − t)` drives the error at T to `M ∫|g|`, the bound; the loop reaches ≥ 95% of it.
#[test]
fn bang_bang_from_the_impulse_response_reaches_the_bounds() {
    let period = 0.01;
    for (law, k_a, k_w) in loops() {
        let b = bounds(J, k_a, k_w, [M_MAX; 3]);
        let (held_attitude, held_rate) = held_bounds(k_a, k_w, period);
        for i in 0..3 {
            let axis = AxisLoop {
                inertia: J[i],
                k_a,
                k_w,
            };
            let horizon = (axis.settling_horizon() * 0.5 / period).round() * period;
            for rate in [false, true] {
                let d = Arc::new(FnTorque(move |t: f64| {
                    let (g, gd) = axis.impulse_response(horizon - t);
                    let s = if rate { gd } else { g };
                    let mut m = Vector3::zeros();
                    m[i] = if t <= horizon {
                        M_MAX * s.signum()
                    } else {
                        0.0
                    };
                    m
                }));
                let rec = disturbed(law, d, horizon, period);
                let (name, bound, held) = if rate {
                    (
                        ["w_rel_x", "w_rel_y", "w_rel_z"][i],
                        b.rate_rad_s[i],
                        held_rate[i],
                    )
                } else {
                    (
                        ["err_x", "err_y", "err_z"][i],
                        b.attitude_rad[i],
                        held_attitude[i],
                    )
                };
                let reached = rec.column(name).unwrap().last().unwrap().abs();
                assert!(
                    reached >= 0.95 * bound,
                    "{law:?} axis {i} {name}: reached {reached:e} of {bound:e}"
                );
                assert!(
                    reached <= held,
                    "{law:?} axis {i} {name}: {reached:e} beyond the sampled loop's bound {held:e}"
                );
            }
        }
    }
}
