//! The spurious equilibria the zones add, and the escape torque M_add (sec. 2.4.3).
//!
//! Each zone adds a saddle on the great circle through its centre and n_ref, beyond the zone:
//! along that meridian the potential `P = g (1 + F)` has a minimum there (the extremum
//! condition of `g(ψ) = (1 + f(λ))(1 − cos ψ)`), across it a maximum. Intersecting influence
//! regions can turn it into a true minimum: a stable spurious equilibrium (Fig. 2.8).
//!
//! The saddles are found numerically: the meridian is sampled for local minima of P, and each
//! is refined to a critical point of P on the sphere by Newton's method on the tangent plane,
//! then classified by the Hessian's eigenvalues. Fixed zones make this exact to the solver's
//! tolerance; for a moving zone the saddle is carried with the zone's rotation, which is exact
//! only while the zone has moved little relative to n_ref (its motion is slow against a slew).
//!
//! Escape: within the radius d of a saddle s,
//! `M_add = sign(ω, e) · G(μ) J e/|J e|`, `e = D(n_ref − s (n_ref, s))/|…|`,
//! `G(μ) = M_max (2μ³ − 3μ² + 1)`, `μ = ∠(n, s)/d`, sign + when (ω, e) = 0. A torque about e
//! turns n across the meridian, along the saddle's unstable direction. The seed writes the
//! gain as a constant G times `J e`; scaling by `|J e|` makes `M_max` the largest torque
//! M_add ever asks for, which is how the worked example states it (5·10⁻³ N·m).

use super::zone::{angle_between, ZoneMotion};
use crate::attitude::Attitude;
use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Unit, Vector3};

#[cfg(feature = "std")]
mod search;
#[cfg(feature = "std")]
pub use search::find;

/// The most saddles an escape holds (each zone's meridian and each meeting pair's add some).
pub const MAX_SADDLES: usize = 32;

/// A spurious equilibrium of the position part of V.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saddle {
    /// Its direction at t = 0, unit, inertial.
    pub direction: Unit<Vector3<f64>>,
    /// The zone whose meridian it lies on.
    pub zone: usize,
    /// True when it is a minimum of P (a stable spurious equilibrium), not a saddle.
    pub stable: bool,
    /// `P = g (1 + F)` there.
    pub potential: f64,
    /// The motion of its zone, carried along.
    pub motion: Option<ZoneMotion>,
}

impl Saddle {
    /// Its direction at time t.
    pub fn direction_at(&self, t: f64) -> Vector3<f64> {
        match &self.motion {
            None => self.direction.into_inner(),
            Some(m) => m.at(t) * self.direction.into_inner(),
        }
    }
}

/// The saddle-escape torque M_add and where it acts.
#[derive(Clone, Debug, PartialEq)]
pub struct Escape {
    /// Largest |M_add|, N·m.
    pub max_torque: f64,
    /// Radius d around each saddle, rad.
    pub radius: f64,
    /// The saddles.
    pub saddles: ArrayVec<Saddle, MAX_SADDLES>,
    /// M_add acts only while V is below this, J.
    pub gate: f64,
    /// The escape from the antipode of n_ref, None when the antipode is inside a zone.
    pub antipode: Option<Antipode>,
}

/// The escape from `n = −n_ref`, a maximum of g where `b × n` vanishes and so does every zone's
/// gradient outside its ring: the law alone asks for no torque there, whatever the zones.
///
/// Near it `M_add` has the saddles' form with a fixed axis e ⊥ n_ref, which turns n off the
/// antipode along the great circle normal to e; `plan` picks the e whose circle keeps farthest
/// from the zones. A start at rest on the antipode has V = V(0), so this escape has its own
/// gate, the certificate's level V_c < V_in: (ω, M_add) may raise V up to it, never into a zone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Antipode {
    /// e, inertial, unit, perpendicular to n_ref.
    pub axis: Unit<Vector3<f64>>,
    /// M_add acts here only while V is below this, J.
    pub gate: f64,
}

impl Escape {
    /// M_add (body axes, N·m) and the saddle n is near, if any. `axis_inertial` is n in inertial
    /// axes, `lyapunov` the current V.
    #[allow(clippy::too_many_arguments)]
    pub fn torque(
        &self,
        t: f64,
        axis_inertial: &Vector3<f64>,
        target: &Vector3<f64>,
        attitude: &Attitude,
        w: &Vector3<f64>,
        inertia: &Matrix3<f64>,
        lyapunov: f64,
    ) -> (Vector3<f64>, Option<usize>) {
        if let Some(a) = &self.antipode {
            let mu = angle_between(axis_inertial, &-target) / self.radius;
            if mu < 1.0 && lyapunov < a.gate {
                let e = attitude.to_body(&a.axis);
                return (self.shaped(&e, mu, w, inertia), None);
            }
        }
        for (i, s) in self.saddles.iter().enumerate() {
            let s = s.direction_at(t);
            let mu = angle_between(axis_inertial, &s) / self.radius;
            if mu >= 1.0 {
                continue;
            }
            if lyapunov >= self.gate {
                return (Vector3::zeros(), Some(i));
            }
            let e = target - s * target.dot(&s);
            let Some(e) = Unit::try_new(attitude.to_body(&e), 1e-12) else {
                return (Vector3::zeros(), Some(i));
            };
            return (self.shaped(&e.into_inner(), mu, w, inertia), Some(i));
        }
        (Vector3::zeros(), None)
    }

    /// `sign(ω, e) · G(μ) J e/|J e|` for the body axis e (unit).
    fn shaped(
        &self,
        e: &Vector3<f64>,
        mu: f64,
        w: &Vector3<f64>,
        inertia: &Matrix3<f64>,
    ) -> Vector3<f64> {
        let je = inertia * e;
        let sign = if w.dot(e) < 0.0 { -1.0 } else { 1.0 };
        let g = self.max_torque * (2.0 * mu * mu * mu - 3.0 * mu * mu + 1.0);
        je * (sign * g / je.norm())
    }
}

/// Two unit vectors that with the unit `x` make a right-handed orthonormal triad: a basis of the
/// tangent plane at x.
#[cfg(feature = "std")]
pub(crate) fn tangent_basis(x: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let seed = if x.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = x.cross(&seed).normalize();
    (e1, x.cross(&e1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keepout::{GradientSign, KeepOutLaw, Region, Zone};
    use core::f64::consts::PI;

    fn single_cone(height: f64) -> KeepOutLaw {
        let cone = Region::cone(Vector3::x(), 15f64.to_radians(), 25f64.to_radians()).unwrap();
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
        }
    }

    /// The saddle of the worked example's cone lies on the meridian through h and n_ref where
    /// the seed's extremum condition of g(ψ) holds, solved here independently by bisection.
    #[test]
    fn single_cone_saddle_solves_the_meridian_extremum_condition() {
        let height = 2.0;
        let law = single_cone(height);
        let saddles = find(&law, 0.0);
        assert_eq!(saddles.len(), 1, "{saddles:?}");
        let s = saddles[0];
        assert!(!s.stable, "a single cone adds a saddle, not a minimum");
        assert!(
            s.direction.y.abs() < 1e-9,
            "off the meridian: {:?}",
            s.direction
        );
        let psi = s.direction.x.atan2(s.direction.z);
        // g'(ψ) = sin ψ (1 + f) + (1 − cos ψ) f'(λ)/(β − α), λ = (ψ − γ − α)/(β − α), γ = 90°.
        let (a, b) = (15f64.to_radians(), 25f64.to_radians());
        let dg = |psi: f64| {
            let lambda = (psi - PI / 2.0 - a) / (b - a);
            let (f, df) = super::super::zone::cubic(height, lambda);
            psi.sin() * (1.0 + f) + (1.0 - psi.cos()) * df / (b - a)
        };
        // The minimum is where g' crosses from − to +; bracket it in the outer ring.
        let (mut lo, mut hi) = (PI / 2.0 + a + 0.5 * (b - a), PI / 2.0 + b);
        assert!(dg(lo) < 0.0 && dg(hi) > 0.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if dg(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        assert!(
            (psi - lo).abs() < 1e-6,
            "saddle at ψ = {psi}, condition at {lo}"
        );
    }

    /// Within d of the saddle M_add is bounded by its maximum and turns n across the meridian.
    #[test]
    fn escape_torque_is_bounded_and_crosses_the_meridian() {
        let law = single_cone(2.0);
        let saddles = find(&law, 0.0);
        let esc = Escape {
            max_torque: 5e-3,
            radius: 0.1,
            saddles: saddles.into_iter().collect(),
            gate: f64::INFINITY,
            antipode: None,
        };
        let s = esc.saddles[0].direction.into_inner();
        // An attitude whose body z points at the saddle.
        let att = Attitude::from_axis_angle(&Vector3::z().cross(&s), s.z.acos()).unwrap();
        let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
        let (m, near) = esc.torque(0.0, &s, &Vector3::z(), &att, &Vector3::zeros(), &j, 0.0);
        assert_eq!(near, Some(0));
        assert!((m.norm() - 5e-3).abs() < 1e-15);
        // The induced acceleration J⁻¹ M_add turns body z (= s) out of the x–z plane.
        let dw = j.try_inverse().unwrap() * m;
        let dn = att.to_inertial(&dw.cross(&Vector3::z()));
        assert!(dn.y.abs() > 0.99 * dn.norm(), "{dn:?}");
        let (m_gated, _) = Escape {
            gate: 0.0,
            ..esc.clone()
        }
        .torque(0.0, &s, &Vector3::z(), &att, &Vector3::zeros(), &j, 1.0);
        assert_eq!(m_gated, Vector3::zeros());
    }
}
