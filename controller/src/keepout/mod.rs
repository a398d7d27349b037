//! Rest-to-rest slews of a body axis that never enter keep-out zones (sec. 2.4), with the
//! gradient sign derived (errata 1).
//!
//! - [`zone`]: cones (2.4.1) and spherical ellipses (2.4.4) with the local cubic potential;
//! - [`saddle`]: the spurious equilibria each zone adds, and the escape torque M_add;
//! - [`plan`]: zone heights, merging of intersecting zones, and the checks before a slew;
//! - [`screen`]: the zone tests and potential that the planner's searches evaluate.
//!
//! For `n_ref` fixed and `ω_ref = 0` the Lyapunov function is (2.5), generalised at the end of
//! 2.4.4 to cones and ellipses together:
//! `V_r = ½(ω, Jω) + k_r g (1 + F)`, `g = 1 − (n, D n_ref)`, `F = Σ f_i(λ_i)`.
//!
//! With `b = D n_ref`, `ġ = (ω, b × n)` and `λ̇_i = (ω, u_i) + ∂λ_i/∂t` ([`zone::ZoneTerm`]),
//! `V̇ = (ω, J ω̇ + k_r(1 + F) b × n + k_r g Σ f_i' u_i) + k_r g Σ f_i' ∂λ_i/∂t`, and the plant's
//! `J ω̇ = M_ctrl − ω × Jω + M_ext` gives `V̇ = −k_ω|ω|² + k_r g Σ f_i' ∂λ_i/∂t` for
//!
//! ```text
//! M_ctrl = −M_ext + ω×Jω − k_ω ω − k_r (1 + F) (b × n) − k_r g Σ f_i' u_i  (+ M_add)
//! ```
//!
//! For a cone `u = (Dh × n)/((β − α) sin∠(n, Dh))`, so the last term is
//! `+k_r g Σ f'/(β−α) (n × Dh)/sin∠`: the sign of errata 1, pushing n away from h_i when f' ≤ 0.
//! (2.6), (2.7) and (2.10) print the opposite sign; a test shows it makes V grow near a cone.
//! For an ellipse u sums the same term over both foci, the law printed at the end of 2.4.4
//! (with errata 2's `(n, D F)` under the root).
//!
//! Fixed zones give `V̇ = −k_ω|ω|² ≤ 0`. A moving zone adds `k_r g Σ f' ∂λ/∂t`, bounded by
//! `3 k_r H |ḣ|/(β − α)` per zone; [`plan`] turns that into a guaranteed safe time.
//! M_add adds `(ω, M_add)`; it acts only while V is below the gate [`plan`] sets, so V stays
//! below every zone's interior value.

#[cfg(feature = "std")]
pub mod plan;
pub mod saddle;
#[cfg(feature = "std")]
pub mod screen;
pub mod zone;

use crate::attitude::Attitude;
use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Unit, Vector3};
pub use saddle::{Escape, Saddle, MAX_SADDLES};
pub use zone::{Region, Zone, ZoneError, ZoneMotion, ZONE_NAME_LEN};

/// The most zones a law holds, after merging: the law is a fixed-size value, so that its
/// sample needs no allocation.
pub const MAX_ZONES: usize = 8;

/// The sign of the potential-gradient term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GradientSign {
    /// The derived sign (errata 1): V̇ = −k_ω|ω|².
    #[default]
    Derived,
    /// As (2.6) prints it; kept only so a regression test can show that it is wrong.
    AsPrinted,
}

/// The keep-out slew law with its gains, axis, target and zones.
#[derive(Clone, Debug, PartialEq)]
pub struct KeepOutLaw {
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// The body axis n, unit, body axes.
    pub body_axis: Unit<Vector3<f64>>,
    /// The target n_ref, unit, inertial axes.
    pub target: Unit<Vector3<f64>>,
    /// The zones the potential is built from (after any merging).
    pub zones: ArrayVec<Zone, MAX_ZONES>,
    /// The saddle-escape torque, if enabled.
    pub escape: Option<Escape>,
    /// The gradient term's sign (always [`GradientSign::Derived`] outside tests).
    pub gradient_sign: GradientSign,
}

/// What the keep-out law returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeepOutOutput {
    /// Control torque including M_add, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// The escape torque M_add alone, body axes, N·m.
    pub m_add: Vector3<f64>,
    /// V_r, J.
    pub lyapunov: f64,
    /// ∂V/∂t from moving zones, W.
    pub lyapunov_explicit_rate: f64,
    /// ∠(n, n_ref), rad.
    pub err_angle: f64,
    /// The axis n in inertial axes.
    pub axis_inertial: Vector3<f64>,
    /// Index into the escape's saddles when n is within its radius d of one.
    pub near_saddle: Option<usize>,
}

impl KeepOutLaw {
    /// The position part `P = g (1 + F)` of V/k_r at the inertial direction `x` (unit), time t.
    pub fn potential_at(&self, x: &Vector3<f64>, t: f64) -> f64 {
        let f: f64 = self
            .zones
            .iter()
            .map(|z| zone::cubic(z.height, z.region_at(t).lambda(x)).0)
            .sum();
        (1.0 - x.dot(&self.target)) * (1.0 + f)
    }

    /// Evaluate at time t for attitude `attitude` and rate `w` (body axes, rad/s), with the
    /// controller's inertia model and the modelled torque `m_ext` (cancelled).
    pub fn evaluate(
        &self,
        t: f64,
        attitude: &Attitude,
        w: &Vector3<f64>,
        inertia: &Matrix3<f64>,
        m_ext: &Vector3<f64>,
    ) -> KeepOutOutput {
        let n = self.body_axis.into_inner();
        let b = attitude.to_body(&self.target);
        let g = 0.5 * (b - n).norm_squared();
        let mut f_sum = 0.0;
        let mut gradient = Vector3::zeros();
        let mut explicit = 0.0;
        for z in &self.zones {
            let term = z.term(&n, t, |v| attitude.to_body(v));
            f_sum += term.f;
            gradient += term.u * term.df;
            explicit += term.df * term.dlambda_dt;
        }
        let sign = match self.gradient_sign {
            GradientSign::Derived => 1.0,
            GradientSign::AsPrinted => -1.0,
        };
        let kinetic = 0.5 * w.dot(&(inertia * w));
        let lyapunov = kinetic + self.k_r * g * (1.0 + f_sum);
        let axis_inertial = attitude.to_inertial(&n);
        let (m_add, near_saddle) = match &self.escape {
            Some(e) => e.torque(
                t,
                &axis_inertial,
                &self.target,
                attitude,
                w,
                inertia,
                lyapunov,
            ),
            None => (Vector3::zeros(), None),
        };
        let m_ctrl = w.cross(&(inertia * w))
            - m_ext
            - w * self.k_w
            - b.cross(&n) * (self.k_r * (1.0 + f_sum))
            - gradient * (sign * self.k_r * g)
            + m_add;
        KeepOutOutput {
            m_ctrl,
            m_add,
            lyapunov,
            lyapunov_explicit_rate: self.k_r * g * explicit,
            err_angle: zone::angle_between(&n, &b),
            axis_inertial,
            near_saddle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion_rate;
    use nalgebra::Vector4;

    /// Sec. 2.4 worked example: J = diag(2,3,4), k_r = 0.002, k_ω = 0.2, h = x, α = 15°, β = 25°.
    fn worked_example(height: f64) -> (KeepOutLaw, Matrix3<f64>) {
        let cone = Region::cone(Vector3::x(), 15f64.to_radians(), 25f64.to_radians()).unwrap();
        (
            KeepOutLaw {
                k_r: 0.002,
                k_w: 0.2,
                body_axis: Vector3::z_axis(),
                target: Vector3::z_axis(),
                zones: [Zone::new("cone", cone, height, None).unwrap()]
                    .into_iter()
                    .collect(),
                escape: None,
                gradient_sign: GradientSign::Derived,
            },
            Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
        )
    }

    /// Rigid-body rates under the law (no wheels, no disturbance).
    fn rates(
        law: &KeepOutLaw,
        j: &Matrix3<f64>,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
    ) -> (Vector4<f64>, Vector3<f64>, KeepOutOutput) {
        let att = Attitude::from_unit_vector4(q);
        let out = law.evaluate(t, &att, w, j, &Vector3::zeros());
        (
            quaternion_rate(q, w),
            j.try_inverse().unwrap() * (out.m_ctrl - w.cross(&(j * w))),
            out,
        )
    }

    /// dV/dt along the closed loop by central differences.
    fn v_dot(
        law: &KeepOutLaw,
        j: &Matrix3<f64>,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
    ) -> f64 {
        let (dq, dw, _) = rates(law, j, t, q, w);
        let h = 1e-6;
        let v = |s: f64| {
            rates(law, j, t + s, &(q + dq * s).normalize(), &(w + dw * s))
                .2
                .lyapunov
        };
        (v(h) - v(-h)) / (2.0 * h)
    }

    /// Inside the influence zone, dV/dt = −k_ω|ω|² with the derived sign; with the printed sign
    /// (2.6) it is not, and V rises as the axis moves toward the cone.
    #[test]
    fn derived_sign_gives_lyapunov_decrease_and_printed_sign_does_not() {
        let (law, j) = worked_example(40.0);
        // n = body z at 20° from the cone axis x (inside the influence ring), moving toward it.
        let att = Attitude::from_axis_angle(&Vector3::y(), 70f64.to_radians()).unwrap();
        let q = att.as_vector4();
        let n_in = att.to_inertial(&Vector3::z());
        assert!((n_in.dot(&Vector3::x()).acos().to_degrees() - 20.0).abs() < 1e-9);
        let w = Vector3::new(0.0, 0.01, 0.0);
        let expected = -law.k_w * w.norm_squared();
        let derived = v_dot(&law, &j, 0.0, &q, &w);
        // Central differences of V here (H = 40) are good to ~1e-5.
        assert!(
            (derived - expected).abs() < 1e-4 * expected.abs(),
            "{derived:e} vs {expected:e}"
        );
        let printed = KeepOutLaw {
            gradient_sign: GradientSign::AsPrinted,
            ..law.clone()
        };
        let v = v_dot(&printed, &j, 0.0, &q, &w);
        assert!(v > 0.0, "the printed sign makes V grow here: {v:e}");
    }

    /// With a spherical ellipse and a moving cone, dV/dt = −k_ω|ω|² + ∂V/∂t, the explicit part
    /// being what the law reports.
    #[test]
    fn lyapunov_rate_with_ellipse_and_moving_cone() {
        let ellipse = Region::ellipse(
            Vector3::new(1.0, -0.2, 0.3),
            Vector3::new(1.0, 0.3, 0.2),
            0.9,
            1.3,
        )
        .unwrap();
        let cone = Region::cone(Vector3::new(-0.2, 1.0, 0.1), 0.3, 0.6).unwrap();
        let motion = ZoneMotion::new(Vector3::z(), 0.02).unwrap();
        let (mut law, j) = worked_example(1.0);
        law.zones = [
            Zone::new("e", ellipse, 3.0, None).unwrap(),
            Zone::new("c", cone, 2.0, Some(motion)).unwrap(),
        ]
        .into_iter()
        .collect();
        let mut checked = 0;
        for k in 0..200 {
            let a = k as f64 * 0.731;
            let att = Attitude::from_axis_angle(
                &Vector3::new(a.sin(), (2.0 * a).cos(), 0.5),
                0.3 + 2.5 * ((k as f64 * 0.37).sin()).abs(),
            )
            .unwrap();
            let w = Vector3::new(0.01 * a.cos(), -0.02 * (3.0 * a).sin(), 0.005);
            let out = law.evaluate(7.0, &att, &w, &j, &Vector3::zeros());
            let n = out.axis_inertial;
            // Skip points where a term is not differentiable (ring edges).
            if law.zones.iter().any(|z| {
                z.region_at(7.0).lambda(&n).abs() < 1e-3
                    || (z.region_at(7.0).lambda(&n) - 1.0).abs() < 1e-3
            }) {
                continue;
            }
            let expected = -law.k_w * w.norm_squared() + out.lyapunov_explicit_rate;
            let got = v_dot(&law, &j, 7.0, &att.as_vector4(), &w);
            assert!(
                (got - expected).abs() < 1e-6 * (1e-4 + expected.abs()),
                "case {k}: {got:e} vs {expected:e}"
            );
            checked += 1;
        }
        assert!(checked > 150);
    }

    /// The worked example's φ = 1° start (θ = 162°) slews around the cone and never enters it,
    /// with V never rising.
    #[test]
    fn slew_from_the_worked_example_start_never_enters_the_cone() {
        let (law, j) = worked_example(2.0);
        let (theta, phi) = (162f64.to_radians(), 1f64.to_radians());
        let n0 = Vector3::new(
            phi.cos() * theta.sin(),
            phi.sin() * theta.sin(),
            theta.cos(),
        );
        let axis = Vector3::z().cross(&n0);
        let mut q = Attitude::from_axis_angle(&axis, n0.z.acos())
            .unwrap()
            .as_vector4();
        let mut w = Vector3::zeros();
        let h = 0.05;
        let mut min_margin = f64::MAX;
        let mut v_prev = rates(&law, &j, 0.0, &q, &w).2.lyapunov;
        let mut v_rise: f64 = 0.0;
        for _ in 0..(6000.0 / h) as usize {
            let (a1, b1, _) = rates(&law, &j, 0.0, &q, &w);
            let (a2, b2, _) = rates(&law, &j, 0.0, &(q + a1 * h / 2.0), &(w + b1 * h / 2.0));
            let (a3, b3, _) = rates(&law, &j, 0.0, &(q + a2 * h / 2.0), &(w + b2 * h / 2.0));
            let (a4, b4, _) = rates(&law, &j, 0.0, &(q + a3 * h), &(w + b3 * h));
            q = (q + (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0)).normalize();
            w += (b1 + (b2 + b3) * 2.0 + b4) * (h / 6.0);
            let out = rates(&law, &j, 0.0, &q, &w).2;
            min_margin = min_margin.min(law.zones[0].region.margin(&out.axis_inertial));
            v_rise = v_rise.max(out.lyapunov - v_prev);
            v_prev = out.lyapunov;
        }
        assert!(
            min_margin > 0.0,
            "the axis entered the cone (margin {min_margin})"
        );
        assert!(v_rise < 1e-12, "V rose by {v_rise:e}");
        assert!(v_prev < 1e-8, "did not converge: V = {v_prev:e}");
    }
}
