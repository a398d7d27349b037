//! Lyapunov behaviour of the chapter-1 laws along closed-loop trajectories.
//!
//! The theory's loop is continuous: the law is evaluated inside the right-hand side and
//! realised through (1.8) exactly. There V̇ = −k_ω|ω_rel|² (sec. 1.5–1.6), so V never increases.

use crate::common;

use common::Loop;
use lyra_controller::guidance::profiles::AxisProfile;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::{Attitude, ThreeAxisLaw, Unwinding};
use lyra_plant::analytic::{pack, unpack, RigidBody, StateVector};
use lyra_plant::integrate::DormandPrince;
use nalgebra::{Matrix3, Unit, Vector3};

fn inertia() -> Matrix3<f64> {
    Matrix3::new(2.0, 0.05, -0.02, 0.05, 3.0, 0.1, -0.02, 0.1, 4.0)
}

fn laws() -> [ThreeAxisLaw; 4] {
    [
        ThreeAxisLaw::Dcm {
            k_a: 0.05,
            k_w: 0.6,
        },
        ThreeAxisLaw::Quaternion {
            k_q: 0.2,
            k_w: 0.6,
            unwinding: Unwinding::PositiveScalar,
        },
        ThreeAxisLaw::Quaternion {
            k_q: 0.2,
            k_w: 0.6,
            unwinding: Unwinding::None,
        },
        ThreeAxisLaw::Mrp { k: 0.1, p: 0.6 },
    ]
}

fn reference() -> AxisProfile {
    AxisProfile {
        initial: Attitude::from_scalar_first([0.9, -0.2, 0.3, 0.1]).unwrap(),
        axis: Unit::new_normalize(Vector3::new(0.3, 1.0, -0.5)),
        rate: 0.002,
        amplitude: 0.4,
        period: 300.0,
    }
}

/// The continuous closed loop: (1.7) with Ḣ = −M_ctrl − ω×H evaluated at every stage.
fn closed_loop(
    law: &ThreeAxisLaw,
    t: f64,
    x: &StateVector,
) -> (StateVector, lyra_controller::LawOutput) {
    let j = inertia();
    let s = unpack(x);
    let out = law.evaluate(&s, &reference().at(t), &j, &Vector3::zeros());
    let hdot = -out.m_ctrl - s.w.cross(&s.h);
    (
        RigidBody::new(j)
            .unwrap()
            .derivatives(x, &hdot, &Vector3::zeros()),
        out,
    )
}

#[test]
fn lyapunov_never_increases_and_its_rate_is_minus_kw_w_rel_squared() {
    for law in laws() {
        let x0 = pack(
            &Attitude::from_axis_angle(&Vector3::new(1.0, -1.0, 2.0), 2.5).unwrap(),
            &Vector3::new(0.02, -0.03, 0.01),
            &Vector3::new(0.1, 0.0, -0.2),
        );
        let mut dp = DormandPrince::new(1e-12, 1e-14, 1.0);
        let mut f = |t: f64, x: &StateVector| closed_loop(&law, t, x).0;
        let (mut t, mut x) = (0.0, x0);
        let v0 = closed_loop(&law, 0.0, &x0).1.lyapunov;
        let mut v_prev = v0;
        let mut worst_rate_error: f64 = 0.0;
        let mut checked = 0;
        for _ in 0..2000 {
            x = dp.integrate(&mut f, t, &x, t + 0.5).unwrap();
            let q = x.fixed_rows::<4>(0).normalize();
            x.fixed_rows_mut::<4>(0).copy_from(&q);
            t += 0.5;
            let (dx, out) = closed_loop(&law, t, &x);
            assert!(
                out.lyapunov <= v_prev + 1e-11 * v0,
                "{law:?}: V rose from {v_prev:e} to {:e} at t = {t}",
                out.lyapunov
            );
            v_prev = out.lyapunov;
            // dV/dt along the flow, by a central difference in time and state.
            let expected = -law.damping() * out.w_rel.norm_squared();
            // The error quaternion is only known to 1e-16 absolute (a product of two unit
            // quaternions), so once V is small, or |V̇| tiny beside V, a difference quotient of V
            // is rounding: check where it is meaningful.
            if expected.abs() > 1e-2 * out.lyapunov && out.lyapunov > 1e-6 * v0 {
                let h = 3e-4;
                let v_at = |s: f64| {
                    let mut y = x + dx * s;
                    let q = y.fixed_rows::<4>(0).normalize();
                    y.fixed_rows_mut::<4>(0).copy_from(&q);
                    closed_loop(&law, t + s, &y).1.lyapunov
                };
                let v_dot = (v_at(h) - v_at(-h)) / (2.0 * h);
                worst_rate_error = worst_rate_error.max((v_dot - expected).abs() / expected.abs());
                checked += 1;
            }
        }
        assert!(checked >= 100, "{law:?}: only {checked} points checked");
        assert!(
            worst_rate_error < 1e-6,
            "{law:?}: dV/dt differs from −k_ω|ω_rel|² by {worst_rate_error:e}"
        );
        assert!(
            v_prev < 1e-6 * v0,
            "{law:?}: V only fell to {v_prev:e} of {v0:e}"
        );
    }
}

/// The sampled loop (zero-order hold at 0.1 s) inherits the decrease up to the hold's O(T)
/// defect: V at the samples never rises by more than 1e-4 of its start.
#[test]
fn sampled_loop_keeps_lyapunov_decrease() {
    for law in laws() {
        let mut l = Loop::regulate(
            inertia(),
            law,
            Attitude::from_axis_angle(&Vector3::new(1.0, 2.0, -1.0), 2.0).unwrap(),
            Vector3::new(0.01, 0.0, -0.02),
        );
        l.duration = 400.0;
        let (rec, _) = l.run();
        let v = rec.column("lyapunov").unwrap();
        let rise = v.windows(2).map(|w| w[1] - w[0]).fold(f64::MIN, f64::max);
        assert!(
            rise <= 1e-4 * v[0],
            "{law:?}: V rose by {rise:e} (V0 = {:e})",
            v[0]
        );
        assert!(v.last().unwrap() < &(1e-6 * v[0]));
    }
}
