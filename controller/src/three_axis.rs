//! Three-axis Lyapunov tracking laws of chapter 1: the DCM law (1.4)–(1.5), the quaternion law
//! (1.6) and the MRP feedback law in the form of Basilisk's `mrpFeedback` (`controlLawType = 1`).
//!
//! All three share one structure. With `A = D Bᵀ`, `ω_r = A ω_ref` (the reference rate in body
//! axes) and `ω_rel = ω − ω_r` (1.3), the closed loop `J ω̇ + ω×Jω = M_ctrl + M_ext` under
//!
//! ```text
//! M_ctrl = −M_ext + ω×Jω − J(ω_rel × ω_r) + J A ω̇_ref − k_ω ω_rel − ∇
//! ```
//!
//! gives `J ω̇_rel = −k_ω ω_rel − ∇`, where ∇ is the attitude-restoring term of each law. Each
//! law's Lyapunov function `V = ½(ω_rel, Jω_rel) + U(A)` then has `V̇ = −k_ω |ω_rel|²`, because
//! `U̇ = (∇, ω_rel)` along `Ȧ = −[ω_rel]× A`.
//!
//! | law | ∇ | U |
//! |---|---|---|
//! | DCM (1.5) | `k_a S`, `S = (A23−A32, A31−A13, A12−A21) = 4 q0 q` | `k_a (3 − Tr A)` |
//! | quaternion (1.6) | `k_q q` | `2 k_q (1 − q0)` |
//! | MRP | `K σ` | `2 K ln(1 + |σ|²)` |
//!
//! **Derived, not transcribed:** the digest prints `V_q = ½(ω_rel,Jω_rel) + k_q(1 − q0)` for the
//! quaternion law. With the torque `−k_q q` and `q̇0 = −½(q, ω_rel)` the potential whose rate
//! cancels the feedback is `2 k_q (1 − q0)`; only that choice gives `V̇ = −k_ω|ω_rel|²`, which the
//! tests check numerically.
//!
//! **Basilisk's MRP law.** `mrpFeedback` (controlLawType 1) commands the body torque
//! `u = −Kσ − Pω_rel + ω×(Jω + H) − J(ω×ω_r − ω̇_r) − L`. lyra's `M_ctrl` leaves out the `ω×H`
//! part because the wheel realisation (1.8), `Ḣ = −M_ctrl − ω×H`, supplies it; so
//! `u = M_ctrl + ω×H` and `Ḣ = −u`: the two loops are the same. [`basilisk_torque`] converts.
//! Basilisk's `ω×ω_r` equals lyra's `ω_rel×ω_r`, and its `ω̇_r` (inertial derivative in body axes)
//! is `A ω̇_ref`.

use crate::attitude::{skew, Attitude};
use crate::figure::Figure;
use nalgebra::{Matrix3, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use thiserror::Error;

/// The body's kinematic state as the controller sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Attitude of the body relative to inertial (the seed's D).
    pub attitude: Attitude,
    /// Body rate ω, body axes, rad/s.
    pub w: Vector3<f64>,
    /// Total wheel momentum H relative to the body, body axes, N·m·s.
    pub h: Vector3<f64>,
}

/// A moving three-axis reference: B(t), ω_ref, ω̇_ref.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Attitude of the reference frame relative to inertial (its matrix is B).
    pub attitude: Attitude,
    /// ω_ref, reference axes, rad/s.
    pub w: Vector3<f64>,
    /// ω̇_ref, reference axes, rad/s².
    pub dw: Vector3<f64>,
}

impl Reference {
    /// A fixed inertial attitude.
    pub fn inertial(attitude: Attitude) -> Self {
        Self {
            attitude,
            w: Vector3::zeros(),
            dw: Vector3::zeros(),
        }
    }
}

/// How the quaternion law picks between Q and −Q (the unwinding problem, sec. 1.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Unwinding {
    /// Use Q as given: globally asymptotically stable in the quaternion sphere, but it may turn
    /// the long way round (up to 360°) to reach +Q.
    None,
    /// `k_q sign(q0) q`, with sign(0) = 0: discontinuous at q0 = 0.
    SignQ0,
    /// Always the q0 ≥ 0 representative of Q. Identical to `SignQ0` except on q0 = 0, where it
    /// keeps the torque `−k_q q` instead of zero.
    #[default]
    PositiveScalar,
}

/// A three-axis Lyapunov law and its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ThreeAxisLaw {
    /// The DCM law (1.5): attitude gain `k_a` (N·m), rate gain `k_w` (N·m·s).
    Dcm { k_a: f64, k_w: f64 },
    /// The quaternion law (1.6): `k_q` (N·m), `k_w` (N·m·s).
    Quaternion {
        k_q: f64,
        k_w: f64,
        unwinding: Unwinding,
    },
    /// Basilisk's `mrpFeedback`, controlLawType 1: `k` (N·m) on σ, `p` (N·m·s) on ω_rel.
    Mrp { k: f64, p: f64 },
}

/// A gain the Lyapunov argument cannot use: every gain of (1.5), (1.6) and the MRP law must be
/// finite and positive for V to be positive definite and V̇ ≤ 0.
#[derive(Debug, Error, Clone, Copy, PartialEq)]
#[error("{gain} = {value} must be finite and positive", value = Figure::of(.value))]
pub struct GainError {
    /// The gain's name as the law writes it (`k_a`, `k_q`, `k_w`, `k`, `p`).
    pub gain: &'static str,
    /// As given.
    pub value: f64,
}

/// What a law returns for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawOutput {
    /// Commanded control torque on the body, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// The law's Lyapunov function value, J.
    pub lyapunov: f64,
    /// Principal angle of the attitude error, rad in [0, π].
    pub err_angle: f64,
    /// ω_rel = ω − A ω_ref, body axes, rad/s.
    pub w_rel: Vector3<f64>,
}

impl ThreeAxisLaw {
    /// The law, if every gain is finite and positive; the one check of the gains that every
    /// front end (scenario files, the FMUs and the C API through them) calls.
    pub fn checked(self) -> Result<Self, GainError> {
        let gains: [(&'static str, f64); 2] = match self {
            ThreeAxisLaw::Dcm { k_a, k_w } => [("k_a", k_a), ("k_w", k_w)],
            ThreeAxisLaw::Quaternion { k_q, k_w, .. } => [("k_q", k_q), ("k_w", k_w)],
            ThreeAxisLaw::Mrp { k, p } => [("k", k), ("p", p)],
        };
        match gains.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some(&(gain, value)) => Err(GainError { gain, value }),
            None => Ok(self),
        }
    }

    /// The rate-damping gain (k_ω, or P for the MRP law), N·m·s.
    pub fn damping(&self) -> f64 {
        match *self {
            ThreeAxisLaw::Dcm { k_w, .. } | ThreeAxisLaw::Quaternion { k_w, .. } => k_w,
            ThreeAxisLaw::Mrp { p, .. } => p,
        }
    }

    /// The control torque alone (the per-sample hot path, inlined into callers).
    ///
    /// - `inertia`: J, body axes, kg·m² (the whole spacecraft with the wheels locked);
    /// - `m_ext`: the *modelled* external torque that the law cancels, body axes, N·m.
    #[inline(always)]
    pub fn torque(
        &self,
        state: &BodyState,
        reference: &Reference,
        inertia: &Matrix3<f64>,
        m_ext: &Vector3<f64>,
    ) -> LawTorque {
        // Regulation to the inertial axes (an identity reference) needs no product: it would
        // return the attitude unchanged.
        let rel = if reference.attitude == Attitude::identity() {
            state.attitude
        } else {
            state.attitude.relative_to(&reference.attitude)
        };
        let w = state.w;
        let gyroscopic = w.cross(&(inertia * w)) - m_ext;
        // A maps reference components to body components. An inertial hold (the common case)
        // has ω_r = 0: ω_rel = ω and the tracking terms vanish, so it takes one branch and no
        // rotation (a branch per term cost the closed loop more than the terms).
        let (w_rel, feedforward) =
            if reference.w == Vector3::zeros() && reference.dw == Vector3::zeros() {
                (w, gyroscopic)
            } else {
                let (w_r, dw_r) = (rel.to_body(&reference.w), rel.to_body(&reference.dw));
                let w_rel = w - w_r;
                (w_rel, gyroscopic + inertia * (dw_r - w_rel.cross(&w_r)))
            };
        let (restoring, damping) = match *self {
            ThreeAxisLaw::Dcm { k_a, k_w } => {
                // S = (A23 − A32, A31 − A13, A12 − A21) = 4 q0 q.
                (rel.vector() * (4.0 * k_a * rel.q0()), k_w)
            }
            ThreeAxisLaw::Quaternion {
                k_q,
                k_w,
                unwinding,
            } => {
                let q0 = rel.q0();
                let s = match unwinding {
                    Unwinding::None => 1.0,
                    Unwinding::SignQ0 if q0 == 0.0 => 0.0,
                    Unwinding::SignQ0 | Unwinding::PositiveScalar if q0 < 0.0 => -1.0,
                    _ => 1.0,
                };
                (rel.vector() * (k_q * s), k_w)
            }
            ThreeAxisLaw::Mrp { k, p } => (rel.scaled_mrp(k), p),
        };
        LawTorque {
            m_ctrl: feedforward - w_rel * damping - restoring,
            w_rel,
            error: rel,
        }
    }

    /// The attitude part U of the Lyapunov function for an error attitude `A` (see the table
    /// in the module documentation), J.
    pub fn potential(&self, error: &Attitude) -> f64 {
        let q = error.vector();
        let q0 = error.q0();
        // 1 − |q0| = |q|²/(1 + |q0|) and 3 − Tr A = 4|q|²: no cancellation near zero error.
        let one_minus_abs_q0 = q.norm_squared() / (1.0 + q0.abs());
        match *self {
            ThreeAxisLaw::Dcm { k_a, .. } => 4.0 * k_a * q.norm_squared(),
            ThreeAxisLaw::Quaternion { k_q, unwinding, .. } => match unwinding {
                Unwinding::None if q0 < 0.0 => 2.0 * k_q * (1.0 - q0),
                _ => 2.0 * k_q * one_minus_abs_q0,
            },
            ThreeAxisLaw::Mrp { k, .. } => 2.0 * k * error.mrp().norm_squared().ln_1p(),
        }
    }

    /// The torque with the Lyapunov function value and the error angle.
    pub fn evaluate(
        &self,
        state: &BodyState,
        reference: &Reference,
        inertia: &Matrix3<f64>,
        m_ext: &Vector3<f64>,
    ) -> LawOutput {
        self.diagnose(&self.torque(state, reference, inertia, m_ext), inertia)
    }

    /// Complete a [`LawTorque`] with the Lyapunov function value and the error angle.
    pub fn diagnose(&self, t: &LawTorque, inertia: &Matrix3<f64>) -> LawOutput {
        let kinetic = 0.5 * t.w_rel.dot(&(inertia * t.w_rel));
        LawOutput {
            m_ctrl: t.m_ctrl,
            lyapunov: kinetic + self.potential(&t.error),
            err_angle: t.error.angle(),
            w_rel: t.w_rel,
        }
    }
}

/// What [`ThreeAxisLaw::torque`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawTorque {
    /// Commanded control torque on the body, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// ω_rel = ω − A ω_ref, body axes, rad/s.
    pub w_rel: Vector3<f64>,
    /// The error attitude Q = Λ_ref̃ ∘ Λ (its matrix is A).
    pub error: Attitude,
}

/// Basilisk's commanded body torque `u` (mrpFeedback's output) for a lyra `M_ctrl`:
/// `u = M_ctrl + ω×H`. The wheel realisation then satisfies `Ḣ = −u`.
pub fn basilisk_torque(m_ctrl: &Vector3<f64>, w: &Vector3<f64>, h: &Vector3<f64>) -> Vector3<f64> {
    m_ctrl + skew(w) * h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_checked_finite_and_positive_naming_the_gain() {
        let dcm = ThreeAxisLaw::Dcm { k_a: 0.1, k_w: 1.2 };
        assert_eq!(dcm.checked(), Ok(dcm));
        let bad = ThreeAxisLaw::Quaternion {
            k_q: 0.4,
            k_w: -1.0,
            unwinding: Unwinding::None,
        };
        assert_eq!(
            bad.checked(),
            Err(GainError {
                gain: "k_w",
                value: -1.0
            })
        );
        let nan = ThreeAxisLaw::Mrp {
            k: f64::NAN,
            p: 1.0,
        };
        assert_eq!(nan.checked().unwrap_err().gain, "k");
        assert!(ThreeAxisLaw::Mrp { k: 1.0, p: 0.0 }
            .checked()
            .unwrap_err()
            .to_string()
            .contains("p = 0 must be finite and positive"));
    }
    use crate::attitude::quaternion_rate;
    use nalgebra::Vector4;

    fn inertia() -> Matrix3<f64> {
        Matrix3::new(2.0, 0.1, -0.05, 0.1, 3.0, 0.2, -0.05, 0.2, 4.0)
    }

    /// A moving reference with a non-zero ω̇_ref, and its exact propagation.
    fn moving_reference(t: f64) -> Reference {
        let axis = Vector3::new(0.2, -0.6, 0.7).normalize();
        let angle = 0.4 * (0.05 * t).sin() + 0.01 * t;
        let rate = 0.4 * 0.05 * (0.05 * t).cos() + 0.01;
        let acc = -0.4 * 0.05 * 0.05 * (0.05 * t).sin();
        let base = Attitude::from_scalar_first([0.9, 0.1, -0.3, 0.2]).unwrap();
        Reference {
            attitude: base.compose(&Attitude::from_axis_angle(&axis, angle).unwrap()),
            w: axis * rate,
            dw: axis * acc,
        }
    }

    /// Right-hand side of the closed loop `J ω̇ + ω×Jω = M_ctrl` (no wheels, no disturbance).
    fn closed_loop_rate(
        law: &ThreeAxisLaw,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
    ) -> (Vector4<f64>, Vector3<f64>, LawOutput) {
        let j = inertia();
        let state = BodyState {
            attitude: Attitude::from_unit_vector4(q),
            w: *w,
            h: Vector3::zeros(),
        };
        let out = law.evaluate(&state, &moving_reference(t), &j, &Vector3::zeros());
        let dw = j.try_inverse().unwrap() * (out.m_ctrl - w.cross(&(j * w)));
        (quaternion_rate(q, w), dw, out)
    }

    /// dV/dt computed by a central difference along the exact closed-loop flow must equal
    /// −k_ω|ω_rel|². This checks the sign of every term of every law and the factor 2 in V_q.
    #[test]
    fn lyapunov_rate_equals_minus_damping_times_rate_error_squared() {
        let laws = [
            ThreeAxisLaw::Dcm { k_a: 0.3, k_w: 0.7 },
            ThreeAxisLaw::Quaternion {
                k_q: 0.8,
                k_w: 0.5,
                unwinding: Unwinding::None,
            },
            ThreeAxisLaw::Quaternion {
                k_q: 0.8,
                k_w: 0.5,
                unwinding: Unwinding::PositiveScalar,
            },
            ThreeAxisLaw::Quaternion {
                k_q: 0.8,
                k_w: 0.5,
                unwinding: Unwinding::SignQ0,
            },
            ThreeAxisLaw::Mrp { k: 0.4, p: 0.9 },
        ];
        let q = Attitude::from_scalar_first([0.4, 0.5, -0.6, 0.3])
            .unwrap()
            .as_vector4();
        let w = Vector3::new(0.05, -0.08, 0.03);
        let t = 7.0;
        for law in laws {
            let (dq, dw, out) = closed_loop_rate(&law, t, &q, &w);
            let h = 1e-5;
            let v_at = |s: f64| {
                let qs = (q + dq * s).normalize();
                closed_loop_rate(&law, t + s, &qs, &(w + dw * s)).2.lyapunov
            };
            let v_dot = (v_at(h) - v_at(-h)) / (2.0 * h);
            let expected = -law.damping() * out.w_rel.norm_squared();
            assert!(
                (v_dot - expected).abs() < 1e-6 * expected.abs(),
                "{law:?}: dV/dt = {v_dot}, expected {expected}"
            );
        }
    }

    /// The DCM law's restoring torque is −k_a S with S read off the matrix A itself (1.5); the
    /// law computes it as 4 q0 q.
    #[test]
    fn dcm_restoring_torque_is_minus_ka_s_from_the_matrix() {
        let rel = Attitude::from_scalar_first([0.6, 0.2, -0.7, 0.33]).unwrap();
        let state = BodyState {
            attitude: rel,
            w: Vector3::zeros(),
            h: Vector3::zeros(),
        };
        let k_a = 0.7;
        let out = ThreeAxisLaw::Dcm { k_a, k_w: 1.0 }.evaluate(
            &state,
            &Reference::inertial(Attitude::identity()),
            &Matrix3::identity(),
            &Vector3::zeros(),
        );
        let a = rel.dcm();
        let s = Vector3::new(
            a[(1, 2)] - a[(2, 1)],
            a[(2, 0)] - a[(0, 2)],
            a[(0, 1)] - a[(1, 0)],
        );
        assert!((out.m_ctrl + k_a * s).norm() < 1e-14);
        assert!((out.lyapunov - k_a * (3.0 - a.trace())).abs() < 1e-14);
    }

    #[test]
    fn remedies_pick_the_short_way_round() {
        // 200° about x is the same attitude as −160°: the remedies must push towards −x rotation.
        let att = Attitude::from_axis_angle(&Vector3::x(), 200f64.to_radians()).unwrap();
        let state = BodyState {
            attitude: att,
            w: Vector3::zeros(),
            h: Vector3::zeros(),
        };
        let r = Reference::inertial(Attitude::identity());
        let j = Matrix3::identity();
        let z = Vector3::zeros();
        let none = ThreeAxisLaw::Quaternion {
            k_q: 1.0,
            k_w: 1.0,
            unwinding: Unwinding::None,
        }
        .evaluate(&state, &r, &j, &z);
        let pos = ThreeAxisLaw::Quaternion {
            k_q: 1.0,
            k_w: 1.0,
            unwinding: Unwinding::PositiveScalar,
        }
        .evaluate(&state, &r, &j, &z);
        let sign = ThreeAxisLaw::Quaternion {
            k_q: 1.0,
            k_w: 1.0,
            unwinding: Unwinding::SignQ0,
        }
        .evaluate(&state, &r, &j, &z);
        assert!(
            none.m_ctrl.x < 0.0,
            "unremedied law unwinds the long way: {}",
            none.m_ctrl
        );
        assert!(pos.m_ctrl.x > 0.0 && sign.m_ctrl.x > 0.0);
        assert!((pos.m_ctrl - sign.m_ctrl).norm() < 1e-15);
        assert!((pos.err_angle - 160f64.to_radians()).abs() < 1e-12);
    }

    /// The MRP law forms Kσ with the sign and K inside its division
    /// ([`Attitude::scaled_mrp`]); it must equal K times σ of the q0 ≥ 0 representative in both
    /// hemispheres and at q0 = ±0, the 180° error where the switch decides.
    #[test]
    fn mrp_restoring_torque_is_minus_k_sigma_of_the_short_representative() {
        let (k, p) = (0.05, 0.5);
        let law = ThreeAxisLaw::Mrp { k, p };
        let w = Vector3::new(0.02, -0.01, 0.03);
        let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
        let r = Reference::inertial(Attitude::identity());
        let z = Vector3::zeros();
        for q in [
            [0.6, 0.2, -0.7, 0.33],
            [-0.6, 0.2, -0.7, 0.33],
            [0.0, 0.6, 0.0, 0.8],
            [-0.0, 0.6, 0.0, 0.8],
            [-0.999, 0.01, 0.02, -0.03],
        ] {
            let attitude = Attitude::from_unit_vector4(&Vector4::from(q).normalize());
            let state = BodyState { attitude, w, h: z };
            let out = law.torque(&state, &r, &j, &z);
            let sigma = attitude.mrp();
            let short = attitude.positive_scalar();
            let by_definition = short.vector() / (1.0 + short.q0());
            // At q0 = ±0 both representatives are short (|σ| = 1), so either sign is right.
            let off = if q[0] == 0.0 {
                (sigma - by_definition)
                    .norm()
                    .min((sigma + by_definition).norm())
            } else {
                (sigma - by_definition).norm()
            };
            assert!(
                off < 1e-16,
                "q = {q:?}: σ = {sigma} against {by_definition}"
            );
            assert!(sigma.norm() <= 1.0 + 1e-15, "|σ| = {} > 1", sigma.norm());
            let expected = w.cross(&(j * w)) - w * p - sigma * k;
            assert!(
                (out.m_ctrl - expected).norm() < 1e-16,
                "q = {q:?}: {} against {expected}",
                out.m_ctrl
            );
        }
    }

    #[test]
    fn basilisk_torque_is_minus_wheel_rate() {
        let w = Vector3::new(0.1, -0.2, 0.3);
        let h = Vector3::new(1.0, 2.0, -0.5);
        let m = Vector3::new(0.01, 0.02, -0.03);
        let hdot = -m - w.cross(&h);
        assert!((basilisk_torque(&m, &w, &h) + hdot).norm() < 1e-15);
    }
}
