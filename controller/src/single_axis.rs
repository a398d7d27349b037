//! Single-axis pointing of chapter 2: a body axis n follows an inertial direction n_ref(t) with a
//! spin Ω(t) about it. The standard law (2.3) and the modified half-angle law (2.4).
//!
//! With `b = D n_ref` (the target direction in body axes), `e0 = (n, b)`,
//! `ω_ref = n_ref × ṅ_ref + Ω n_ref` and `ω_rel = ω − D ω_ref` (2.2), one has
//! `ṅ_ref = ω_ref × n_ref`, hence `ė0 = −(ω_rel, b × n)`. Both laws share the three-axis
//! feed-forward (with D in place of A) and differ in the restoring term ∇:
//!
//! | law | U | ∇ |
//! |---|---|---|
//! | standard (2.3) | `k_c (1 − e0)` | `k_c b × n` |
//! | modified (2.4) | `k_m (1 − √((1+e0)/2))` | `k_m/(2√2) · b × n / √(1+e0)` |
//!
//! so that `J ω̇_rel = −k_ω ω_rel − ∇` and `V̇ = −k_ω |ω_rel|²`. The standard law has an unstable
//! equilibrium at e0 = −1; the modified law's term, of magnitude `√2 sin(φ/2)`, is undefined
//! there and is replaced, for `e0 < −1 + ξ`, by `√2 ω_rel/|ω_rel|` when `|ω_rel| > ζ` (pure
//! extra damping: V̇ ≤ −k_ω|ω_rel|² still) and by `√2 j` otherwise, j a body unit vector ⟂ n,
//! which pushes the axis off the antipode.

use crate::attitude::{perpendicular, Attitude};
use crate::three_axis::BodyState;
use nalgebra::{Matrix3, Unit, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The reference of single-axis pointing at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisReference {
    /// n_ref, unit, inertial axes.
    pub n_ref: Vector3<f64>,
    /// ṅ_ref, inertial axes, 1/s.
    pub dn_ref: Vector3<f64>,
    /// n̈_ref, inertial axes, 1/s².
    pub ddn_ref: Vector3<f64>,
    /// Spin Ω about n_ref, rad/s.
    pub spin: f64,
    /// Ω̇, rad/s².
    pub dspin: f64,
}

impl AxisReference {
    /// ω_ref = n_ref × ṅ_ref + Ω n_ref (2.2), inertial axes.
    pub fn w_ref(&self) -> Vector3<f64> {
        self.n_ref.cross(&self.dn_ref) + self.n_ref * self.spin
    }

    /// ω̇_ref = n_ref × n̈_ref + Ω̇ n_ref + Ω ṅ_ref, inertial axes.
    pub fn dw_ref(&self) -> Vector3<f64> {
        self.n_ref.cross(&self.ddn_ref) + self.n_ref * self.dspin + self.dn_ref * self.spin
    }
}

/// A single-axis law and its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SingleAxisLaw {
    /// (2.3): `k_c` (N·m), `k_w` (N·m·s).
    Standard { k_c: f64, k_w: f64 },
    /// (2.4): `k_m` (N·m), `k_w` (N·m·s), regularised for `e0 < −1 + xi` with the rate threshold
    /// `zeta` (rad/s).
    HalfAngle {
        k_m: f64,
        k_w: f64,
        xi: f64,
        zeta: f64,
    },
}

/// What a single-axis law returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleAxisOutput {
    /// Control torque, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// The Lyapunov function, J.
    pub lyapunov: f64,
    /// Angle between n and n_ref, rad.
    pub err_angle: f64,
    /// ω_rel = ω − D ω_ref, body axes, rad/s.
    pub w_rel: Vector3<f64>,
    /// True when the modified law's regularisation near e0 = −1 acted.
    pub regularised: bool,
}

impl SingleAxisLaw {
    /// Evaluate the law for the body axis `n` (unit, body axes), inertia J and the modelled
    /// external torque `m_ext` to cancel.
    pub fn evaluate(
        &self,
        state: &BodyState,
        n: &Unit<Vector3<f64>>,
        r: &AxisReference,
        inertia: &Matrix3<f64>,
        m_ext: &Vector3<f64>,
    ) -> SingleAxisOutput {
        let att: &Attitude = &state.attitude;
        let n = n.into_inner();
        let b = att.to_body(&r.n_ref);
        let w_r = att.to_body(&r.w_ref());
        let dw_r = att.to_body(&r.dw_ref());
        let w = state.w;
        let w_rel = w - w_r;
        let feedforward = w.cross(&(inertia * w)) - m_ext + inertia * (dw_r - w_rel.cross(&w_r));
        let e0 = n.dot(&b).clamp(-1.0, 1.0);
        let cross = b.cross(&n);
        let kinetic = 0.5 * w_rel.dot(&(inertia * w_rel));
        let err_angle = cross.norm().atan2(e0);
        let (restoring, potential, k_w, regularised) = match *self {
            SingleAxisLaw::Standard { k_c, k_w } => {
                // 1 − e0 = |b − n|²/2 keeps precision near alignment.
                (cross * k_c, 0.5 * k_c * (b - n).norm_squared(), k_w, false)
            }
            SingleAxisLaw::HalfAngle { k_m, k_w, xi, zeta } => {
                let half = ((1.0 + e0) / 2.0).sqrt();
                let potential = k_m * (1.0 - half);
                if e0 < -1.0 + xi {
                    let dir = if w_rel.norm() > zeta {
                        w_rel.normalize()
                    } else {
                        perpendicular(&n)
                    };
                    // k_m/(2√2) · √2 · dir.
                    (dir * (0.5 * k_m), potential, k_w, true)
                } else {
                    let s = core::f64::consts::SQRT_2;
                    (
                        cross * (k_m / (2.0 * s) / (1.0 + e0).sqrt()),
                        potential,
                        k_w,
                        false,
                    )
                }
            }
        };
        SingleAxisOutput {
            m_ctrl: feedforward - w_rel * k_w - restoring,
            lyapunov: kinetic + potential,
            err_angle,
            w_rel,
            regularised,
        }
    }

    /// The rate gain k_ω, N·m·s.
    pub fn damping(&self) -> f64 {
        match *self {
            SingleAxisLaw::Standard { k_w, .. } | SingleAxisLaw::HalfAngle { k_w, .. } => k_w,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_rate;
    use nalgebra::Vector4;

    fn inertia() -> Matrix3<f64> {
        Matrix3::new(2.0, 0.05, 0.0, 0.05, 3.0, -0.1, 0.0, -0.1, 4.0)
    }

    /// n_ref sweeping a cone about z with a harmonic spin: exact derivatives.
    fn reference(t: f64) -> AxisReference {
        let (a, wc) = (0.6f64, 0.02f64);
        let (s, c) = (wc * t).sin_cos();
        let (sa, ca) = a.sin_cos();
        AxisReference {
            n_ref: Vector3::new(sa * c, sa * s, ca),
            dn_ref: Vector3::new(-sa * s * wc, sa * c * wc, 0.0),
            ddn_ref: Vector3::new(-sa * c * wc * wc, -sa * s * wc * wc, 0.0),
            spin: 0.01 * (0.03 * t).cos(),
            dspin: -0.0003 * (0.03 * t).sin(),
        }
    }

    fn flow(
        law: &SingleAxisLaw,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
    ) -> (Vector4<f64>, Vector3<f64>, SingleAxisOutput) {
        let j = inertia();
        let state = BodyState {
            attitude: Attitude::from_unit_vector4(q),
            w: *w,
            h: Vector3::zeros(),
        };
        let out = law.evaluate(
            &state,
            &Vector3::z_axis(),
            &reference(t),
            &j,
            &Vector3::zeros(),
        );
        let dw = j.try_inverse().unwrap() * (out.m_ctrl - w.cross(&(j * w)));
        (quaternion_rate(q, w), dw, out)
    }

    #[test]
    fn reference_rate_derivative_is_consistent() {
        let (t, h) = (40.0, 1e-4);
        let dw = (reference(t + h).w_ref() - reference(t - h).w_ref()) / (2.0 * h);
        assert!((dw - reference(t).dw_ref()).norm() < 1e-10);
        let dn = (reference(t + h).n_ref - reference(t - h).n_ref) / (2.0 * h);
        assert!((dn - reference(t).dn_ref).norm() < 1e-10);
        // ṅ_ref = ω_ref × n_ref, the identity the derivation uses.
        let r = reference(t);
        assert!((r.w_ref().cross(&r.n_ref) - r.dn_ref).norm() < 1e-15);
    }

    /// dV/dt along the exact closed-loop flow equals −k_ω|ω_rel|² for both laws (away from the
    /// modified law's regularised cap).
    #[test]
    fn lyapunov_rate_is_minus_kw_w_rel_squared() {
        let laws = [
            SingleAxisLaw::Standard { k_c: 0.3, k_w: 0.8 },
            SingleAxisLaw::HalfAngle {
                k_m: 0.5,
                k_w: 0.8,
                xi: 1e-3,
                zeta: 1e-4,
            },
        ];
        let q = Attitude::from_scalar_first([0.5, 0.6, -0.4, 0.3])
            .unwrap()
            .as_vector4();
        let w = Vector3::new(0.03, -0.05, 0.02);
        for law in laws {
            let t = 13.0;
            let (dq, dw, out) = flow(&law, t, &q, &w);
            assert!(!out.regularised);
            let h = 1e-5;
            let v = |s: f64| {
                flow(&law, t + s, &(q + dq * s).normalize(), &(w + dw * s))
                    .2
                    .lyapunov
            };
            let v_dot = (v(h) - v(-h)) / (2.0 * h);
            let expected = -law.damping() * out.w_rel.norm_squared();
            assert!(
                (v_dot - expected).abs() < 1e-6 * expected.abs(),
                "{law:?}: {v_dot} vs {expected}"
            );
        }
    }

    fn simulate(
        law: SingleAxisLaw,
        q0: Vector4<f64>,
        w0: Vector3<f64>,
        duration: f64,
    ) -> (f64, f64, f64) {
        let (mut q, mut w) = (q0, w0);
        let h = 0.02;
        let mut v_max_rise: f64 = 0.0;
        let mut v_prev = flow(&law, 0.0, &q, &w).2.lyapunov;
        let steps = (duration / h) as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            let (a1, b1, _) = flow(&law, t, &q, &w);
            let (a2, b2, _) = flow(&law, t + h / 2.0, &(q + a1 * h / 2.0), &(w + b1 * h / 2.0));
            let (a3, b3, _) = flow(&law, t + h / 2.0, &(q + a2 * h / 2.0), &(w + b2 * h / 2.0));
            let (a4, b4, _) = flow(&law, t + h, &(q + a3 * h), &(w + b3 * h));
            q = (q + (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0)).normalize();
            w += (b1 + (b2 + b3) * 2.0 + b4) * (h / 6.0);
            let v = flow(&law, t + h, &q, &w).2.lyapunov;
            v_max_rise = v_max_rise.max(v - v_prev);
            v_prev = v;
        }
        let out = flow(&law, duration, &q, &w).2;
        (out.err_angle, out.w_rel.norm(), v_max_rise)
    }

    /// Both laws bring the axis onto the moving n_ref with the commanded spin, V never rising
    /// (beyond RK4's local error), from a 150° start.
    #[test]
    fn both_laws_track_a_moving_axis_with_spin() {
        let start = Attitude::from_axis_angle(&Vector3::new(1.0, 0.3, 0.0), 150f64.to_radians())
            .unwrap()
            .as_vector4();
        for law in [
            SingleAxisLaw::Standard { k_c: 0.2, k_w: 1.0 },
            SingleAxisLaw::HalfAngle {
                k_m: 0.4,
                k_w: 1.0,
                xi: 1e-3,
                zeta: 1e-4,
            },
        ] {
            let (err, w_rel, rise) = simulate(law, start, Vector3::zeros(), 600.0);
            assert!(err < 1e-5, "{law:?}: axis error {err}");
            assert!(w_rel < 1e-6, "{law:?}: rate error {w_rel}");
            assert!(rise < 1e-9, "{law:?}: V rose by {rise}");
        }
    }

    /// Exactly at the antipode and at rest, the standard law applies no torque (an equilibrium);
    /// the modified law's regularisation pushes the axis off it.
    #[test]
    fn half_angle_law_pushes_off_the_antipode_where_the_standard_law_rests() {
        // Body z axis pointing along inertial −z: turn 180° about x. Reference fixed at +z.
        let at_antipode = Attitude::from_axis_angle(&Vector3::x(), core::f64::consts::PI).unwrap();
        let fixed = AxisReference {
            n_ref: Vector3::z(),
            dn_ref: Vector3::zeros(),
            ddn_ref: Vector3::zeros(),
            spin: 0.0,
            dspin: 0.0,
        };
        let state = BodyState {
            attitude: at_antipode,
            w: Vector3::zeros(),
            h: Vector3::zeros(),
        };
        let j = inertia();
        let std_out = SingleAxisLaw::Standard { k_c: 0.2, k_w: 1.0 }.evaluate(
            &state,
            &Vector3::z_axis(),
            &fixed,
            &j,
            &Vector3::zeros(),
        );
        assert!(std_out.m_ctrl.norm() < 1e-15);
        let mod_out = SingleAxisLaw::HalfAngle {
            k_m: 0.4,
            k_w: 1.0,
            xi: 1e-3,
            zeta: 1e-4,
        }
        .evaluate(&state, &Vector3::z_axis(), &fixed, &j, &Vector3::zeros());
        assert!(mod_out.regularised);
        // Magnitude k_m/2 and perpendicular to n.
        assert!((mod_out.m_ctrl.norm() - 0.2).abs() < 1e-12 && mod_out.m_ctrl.z.abs() < 1e-15);
    }
}
