//! Keep-out cones with the local cubic potential of sec. 2.4, and the slew law that never lets
//! the body axis n enter them (errata 1 applied).
//!
//! For a rest-to-rest slew (`n_ref` fixed, `ω_ref = 0`) the Lyapunov function is (2.5)
//! `V_r = ½(ω, Jω) + k_r g (1 + F)`, `g = 1 − (n, D n_ref)`, `F = Σ f_i(λ_i)`, with
//! `λ_i = (arccos(n, D h_i) − α_i)/(β_i − α_i)` and the cubic `f = H(1 − 3λ² + 2λ³)` on [0, 1]
//! (H inside, 0 outside the influence radius β_i).
//!
//! Since `d(Dh)/dt = −ω × Dh`, `d arccos(n, Dh)/dt = (ω, Dh × n)/√(1 − (n, Dh)²)` and
//! `ġ = (ω, Dn_ref × n)`. Then `V̇ = −k_ω|ω|²` for
//!
//! ```text
//! M_ctrl = −M_ext + ω×Jω − k_ω ω − k_r (1 + F) (Dn_ref × n)
//!          − k_r g Σ f_i'(λ_i)/(β_i − α_i) · (Dh_i × n)/√(1 − (n, Dh_i)²)
//! ```
//!
//! The last term equals `+k_r g Σ f'/(β−α) (n × Dh)/√…`, the sign of errata 1: with f' ≤ 0 it
//! pushes n away from h_i. (2.6), (2.7) and (2.10) print the opposite sign; the tests show that
//! sign makes V grow as the axis nears a cone.

use crate::attitude::Attitude;
use nalgebra::{Matrix3, Unit, Vector3};
use thiserror::Error;

/// Why a cone is refused.
#[derive(Debug, Error, PartialEq)]
pub enum ConeError {
    #[error("cone axis {0:?} has zero length")]
    ZeroAxis([f64; 3]),
    #[error("half-angle {0} rad must be in (0, π)")]
    HalfAngle(f64),
    #[error("influence radius β = {beta} rad must exceed the half-angle α = {alpha} rad (and be below π)")]
    Influence { alpha: f64, beta: f64 },
    #[error("height H = {0} must be positive")]
    Height(f64),
}

/// A keep-out cone fixed in inertial space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// Axis h, unit, inertial axes.
    pub axis: Unit<Vector3<f64>>,
    /// Half-angle α, rad.
    pub alpha: f64,
    /// Influence radius β > α, rad.
    pub beta: f64,
    /// Height H of the potential inside the cone.
    pub height: f64,
}

impl Cone {
    /// A validated cone.
    pub fn new(axis: Vector3<f64>, alpha: f64, beta: f64, height: f64) -> Result<Self, ConeError> {
        let axis = Unit::try_new(axis, 1e-12).ok_or(ConeError::ZeroAxis(axis.into()))?;
        if !(alpha > 0.0 && alpha < std::f64::consts::PI) {
            return Err(ConeError::HalfAngle(alpha));
        }
        if !(beta > alpha && beta < std::f64::consts::PI) {
            return Err(ConeError::Influence { alpha, beta });
        }
        if !(height.is_finite() && height > 0.0) {
            return Err(ConeError::Height(height));
        }
        Ok(Self {
            axis,
            alpha,
            beta,
            height,
        })
    }

    /// `(f, df/dλ)` at λ.
    pub fn cubic(&self, lambda: f64) -> (f64, f64) {
        if lambda < 0.0 {
            (self.height, 0.0)
        } else if lambda > 1.0 {
            (0.0, 0.0)
        } else {
            let l2 = lambda * lambda;
            (
                self.height * (1.0 - 3.0 * l2 + 2.0 * l2 * lambda),
                self.height * (6.0 * l2 - 6.0 * lambda),
            )
        }
    }

    /// Angular distance of the axis `n_inertial` (unit) from the cone's boundary, rad (negative
    /// inside).
    pub fn margin(&self, n_inertial: &Vector3<f64>) -> f64 {
        n_inertial.dot(&self.axis).clamp(-1.0, 1.0).acos() - self.alpha
    }
}

/// The sign of the potential-gradient term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GradientSign {
    /// The derived sign (errata 1): V̇ = −k_ω|ω|².
    #[default]
    Derived,
    /// As (2.6) prints it; kept only so a regression test can show that it is wrong.
    AsPrinted,
}

/// The keep-out slew law with its gains.
#[derive(Clone, Debug, PartialEq)]
pub struct KeepOutLaw {
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// The cones.
    pub cones: Vec<Cone>,
    /// The gradient term's sign (always [`GradientSign::Derived`] outside tests).
    pub gradient_sign: GradientSign,
}

/// What the keep-out law returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeepOutOutput {
    /// Control torque, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// V_r, J.
    pub lyapunov: f64,
}

impl KeepOutLaw {
    /// Evaluate for attitude `attitude`, rate `w` (body axes, rad/s), body axis `n` and target
    /// `n_ref` (inertial), cancelling the modelled torque `m_ext`.
    pub fn evaluate(
        &self,
        attitude: &Attitude,
        w: &Vector3<f64>,
        n: &Unit<Vector3<f64>>,
        n_ref: &Unit<Vector3<f64>>,
        inertia: &Matrix3<f64>,
        m_ext: &Vector3<f64>,
    ) -> KeepOutOutput {
        let n = n.into_inner();
        let b = attitude.to_body(n_ref);
        let g = 0.5 * (b - n).norm_squared();
        let mut f_sum = 0.0;
        let mut gradient = Vector3::zeros();
        for c in &self.cones {
            let dh = attitude.to_body(&c.axis);
            let cos = n.dot(&dh).clamp(-1.0, 1.0);
            let angle = dh.cross(&n).norm().atan2(cos);
            let lambda = (angle - c.alpha) / (c.beta - c.alpha);
            let (f, df) = c.cubic(lambda);
            f_sum += f;
            let sin = (1.0 - cos * cos).sqrt();
            if df != 0.0 && sin > 0.0 {
                gradient += dh.cross(&n) * (df / (c.beta - c.alpha) / sin);
            }
        }
        let sign = match self.gradient_sign {
            GradientSign::Derived => 1.0,
            GradientSign::AsPrinted => -1.0,
        };
        let m_ctrl = w.cross(&(inertia * w))
            - m_ext
            - w * self.k_w
            - b.cross(&n) * (self.k_r * (1.0 + f_sum))
            - gradient * (sign * self.k_r * g);
        KeepOutOutput {
            m_ctrl,
            lyapunov: 0.5 * w.dot(&(inertia * w)) + self.k_r * g * (1.0 + f_sum),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_rate;
    use nalgebra::Vector4;

    fn worked_example() -> (KeepOutLaw, Matrix3<f64>) {
        // Sec. 2.4 worked example: J = diag(2,3,4), k_r = 0.002, k_ω = 0.2, h = x, α = 15°, β = 25°.
        let cone = Cone::new(Vector3::x(), 15f64.to_radians(), 25f64.to_radians(), 40.0).unwrap();
        (
            KeepOutLaw {
                k_r: 0.002,
                k_w: 0.2,
                cones: vec![cone],
                gradient_sign: GradientSign::Derived,
            },
            Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
        )
    }

    #[test]
    fn cubic_is_continuous_and_flat_at_both_ends() {
        let c = Cone::new(Vector3::z(), 0.2, 0.5, 3.0).unwrap();
        assert_eq!(c.cubic(0.0), (3.0, 0.0));
        assert_eq!(c.cubic(1.0), (0.0, 0.0));
        let h = 1e-7;
        let fd = (c.cubic(0.4 + h).0 - c.cubic(0.4 - h).0) / (2.0 * h);
        assert!((fd - c.cubic(0.4).1).abs() < 1e-6);
    }

    #[test]
    fn bad_cones_are_refused() {
        assert_eq!(
            Cone::new(Vector3::zeros(), 0.1, 0.2, 1.0),
            Err(ConeError::ZeroAxis([0.0; 3]))
        );
        assert_eq!(
            Cone::new(Vector3::x(), 0.0, 0.2, 1.0),
            Err(ConeError::HalfAngle(0.0))
        );
        assert_eq!(
            Cone::new(Vector3::x(), 3.2, 3.3, 1.0),
            Err(ConeError::HalfAngle(3.2))
        );
        assert_eq!(
            Cone::new(Vector3::x(), 0.3, 0.3, 1.0),
            Err(ConeError::Influence {
                alpha: 0.3,
                beta: 0.3
            })
        );
    }

    fn rates(
        law: &KeepOutLaw,
        j: &Matrix3<f64>,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
        errata: bool,
    ) -> (Vector4<f64>, Vector3<f64>, KeepOutOutput) {
        let att = Attitude::from_unit_vector4(q);
        let law = KeepOutLaw {
            gradient_sign: if errata {
                GradientSign::Derived
            } else {
                GradientSign::AsPrinted
            },
            ..law.clone()
        };
        let out = law.evaluate(
            &att,
            w,
            &Vector3::z_axis(),
            &Vector3::z_axis(),
            j,
            &Vector3::zeros(),
        );
        (
            quaternion_rate(q, w),
            j.try_inverse().unwrap() * (out.m_ctrl - w.cross(&(j * w))),
            out,
        )
    }

    /// Inside the influence zone, dV/dt = −k_ω|ω|² with the derived sign; with the printed sign
    /// (2.6) it is not, and V rises as the axis moves toward the cone.
    #[test]
    fn derived_sign_gives_lyapunov_decrease_and_printed_sign_does_not() {
        let (law, j) = worked_example();
        // n = body z at 20° from the cone axis x (inside the influence ring), moving toward it.
        let att = Attitude::from_axis_angle(&Vector3::y(), 70f64.to_radians()).unwrap();
        let q = att.as_vector4();
        let n_in = att.to_inertial(&Vector3::z());
        assert!((n_in.dot(&Vector3::x()).acos().to_degrees() - 20.0).abs() < 1e-9);
        let w = Vector3::new(0.0, 0.01, 0.0);
        for (errata, should_match) in [(true, true), (false, false)] {
            let (dq, dw, _) = rates(&law, &j, &q, &w, errata);
            let h = 1e-6;
            let v = |s: f64| {
                rates(&law, &j, &(q + dq * s).normalize(), &(w + dw * s), errata)
                    .2
                    .lyapunov
            };
            let v_dot = (v(h) - v(-h)) / (2.0 * h);
            let expected = -law.k_w * w.norm_squared();
            // Central differences of V here (H = 40) are good to ~1e-5; the printed sign is off by O(1).
            let matches = (v_dot - expected).abs() < 1e-4 * expected.abs();
            assert_eq!(
                matches, should_match,
                "errata sign {errata}: dV/dt {v_dot:e} vs {expected:e}"
            );
            if !errata {
                assert!(v_dot > 0.0, "the printed sign makes V grow here: {v_dot:e}");
            }
        }
    }

    /// The worked example's φ = 1° start (θ = 162°) slews around the cone and never enters it.
    #[test]
    fn slew_from_the_worked_example_start_never_enters_the_cone() {
        let (law, j) = worked_example();
        let (theta, phi) = (162f64.to_radians(), 1f64.to_radians());
        let n0 = Vector3::new(
            phi.cos() * theta.sin(),
            phi.sin() * theta.sin(),
            theta.cos(),
        );
        // An attitude whose body z axis is n0 (shortest turn from inertial z).
        let axis = Vector3::z().cross(&n0);
        let mut q = Attitude::from_axis_angle(&axis, n0.z.acos())
            .unwrap()
            .as_vector4();
        let mut w = Vector3::zeros();
        let h = 0.05;
        let mut min_margin = f64::MAX;
        let mut v_prev = rates(&law, &j, &q, &w, true).2.lyapunov;
        let mut v_rise: f64 = 0.0;
        for _ in 0..(6000.0 / h) as usize {
            let (a1, b1, _) = rates(&law, &j, &q, &w, true);
            let (a2, b2, _) = rates(&law, &j, &(q + a1 * h / 2.0), &(w + b1 * h / 2.0), true);
            let (a3, b3, _) = rates(&law, &j, &(q + a2 * h / 2.0), &(w + b2 * h / 2.0), true);
            let (a4, b4, _) = rates(&law, &j, &(q + a3 * h), &(w + b3 * h), true);
            q = (q + (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0)).normalize();
            w += (b1 + (b2 + b3) * 2.0 + b4) * (h / 6.0);
            let att = Attitude::from_unit_vector4(&q);
            min_margin = min_margin.min(law.cones[0].margin(&att.to_inertial(&Vector3::z())));
            let v = rates(&law, &j, &q, &w, true).2.lyapunov;
            v_rise = v_rise.max(v - v_prev);
            v_prev = v;
        }
        assert!(
            min_margin > 0.0,
            "the axis entered the cone (margin {min_margin})"
        );
        assert!(v_rise < 1e-12, "V rose by {v_rise:e}");
    }
}
