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

use super::screen::PotentialField;
use super::zone::{angle_between, Region, ZoneMotion};
use super::KeepOutLaw;
use crate::attitude::Attitude;
use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Unit, Vector2, Vector3};
use std::f64::consts::PI;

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
    pub saddles: Vec<Saddle>,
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
pub(crate) fn tangent_basis(x: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let seed = if x.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = x.cross(&seed).normalize();
    (e1, x.cross(&e1))
}

/// Gradient and Hessian of P on the tangent plane at x, by central differences.
fn derivatives(
    p: &impl Fn(&Vector3<f64>) -> f64,
    x: &Vector3<f64>,
) -> (Vector2<f64>, Matrix2<f64>) {
    let (e1, e2) = tangent_basis(x);
    let at = |a: f64, b: f64| p(&(x + e1 * a + e2 * b).normalize());
    let h = 1e-5;
    let grad = Vector2::new(
        (at(h, 0.0) - at(-h, 0.0)) / (2.0 * h),
        (at(0.0, h) - at(0.0, -h)) / (2.0 * h),
    );
    let p0 = at(0.0, 0.0);
    let hess = Matrix2::new(
        (at(h, 0.0) - 2.0 * p0 + at(-h, 0.0)) / (h * h),
        (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4.0 * h * h),
        (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4.0 * h * h),
        (at(0.0, h) - 2.0 * p0 + at(0.0, -h)) / (h * h),
    );
    (grad, hess)
}

/// Newton stops once its step is this short, rad. The central differences of [`derivatives`]
/// (h = 1e-5 on P of order 1) carry a gradient error near 1e-16/h = 1e-11, so steps stall
/// about there; a tighter figure only runs the iteration to its cap.
const NEWTON_TOLERANCE: f64 = 1e-9;

/// Samples along each searched great circle.
const SAMPLES: usize = 2048;

/// (cos s, sin s) at the [`SAMPLES`] angles s = 2πk/SAMPLES, made once.
fn circle() -> &'static [(f64, f64)] {
    static TABLE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..SAMPLES)
            .map(|k| (2.0 * PI * k as f64 / SAMPLES as f64).sin_cos())
            .map(|(sin, cos)| (cos, sin))
            .collect()
    })
}

/// The spurious equilibria of `law`'s potential at time t, one search per zone, deduplicated.
pub fn find(law: &KeepOutLaw, t: f64) -> Vec<Saddle> {
    let target = law.target.into_inner();
    let field = PotentialField::new(law, t);
    let p = |x: &Vector3<f64>| field.at(x);
    let mut found: Vec<Saddle> = Vec::new();
    // Meridians through each zone's centre, and through the midpoint of every pair of zones
    // whose influence regions meet (where two rings together can hold a minimum, Fig. 2.8).
    // Where they do not meet, at most one zone acts at any point, and a single zone's critical
    // points are found from its own meridian.
    let regions: Vec<Region> = law.zones.iter().map(|z| z.region_at(t)).collect();
    let centres: Vec<Vector3<f64>> = regions
        .iter()
        .map(|r| r.bounding_caps().0.into_inner())
        .collect();
    let mut circles: Vec<(usize, Vector3<f64>)> = centres.iter().copied().enumerate().collect();
    for a in 0..centres.len() {
        for b in a + 1..centres.len() {
            if !regions[a].influence_meets(&regions[b]) {
                continue;
            }
            if let Some(m) = Unit::try_new(centres[a] + centres[b], 1e-9) {
                circles.push((a, m.into_inner()));
            }
        }
    }
    for (zi, centre) in circles {
        let zone = &law.zones[zi];
        let (fallback, _) = tangent_basis(&target);
        let u = Unit::try_new(centre - target * target.dot(&centre), 1e-9)
            .map(|u| u.into_inner())
            .unwrap_or(fallback);
        let on_circle = |(cos, sin): (f64, f64)| target * cos + u * sin;
        let values: Vec<f64> = circle().iter().map(|&cs| p(&on_circle(cs))).collect();
        for k in 1..SAMPLES {
            let (prev, here, next) = (values[k - 1], values[k], values[(k + 1) % SAMPLES]);
            if !(here < prev && here <= next) {
                continue;
            }
            let mut x = on_circle(circle()[k]);
            // Newton on the tangent plane, steps limited to 0.5°.
            for _ in 0..40 {
                let (grad, hess) = derivatives(&p, &x);
                let Some(step) = hess.try_inverse().map(|h| -(h * grad)) else {
                    break;
                };
                let step = if step.norm() > 0.00873 {
                    step * (0.00873 / step.norm())
                } else {
                    step
                };
                let (e1, e2) = tangent_basis(&x);
                x = (x + e1 * step.x + e2 * step.y).normalize();
                if step.norm() < NEWTON_TOLERANCE {
                    break;
                }
            }
            let (grad, hess) = derivatives(&p, &x);
            // Keep only true critical points outside the zones and away from the target.
            if grad.norm() > 1e-6 * (1.0 + p(&x)) || angle_between(&x, &target) < 1e-3 {
                continue;
            }
            if found.iter().any(|s| angle_between(&s.direction, &x) < 1e-3) {
                continue;
            }
            let eig = SymmetricEigen::new(hess).eigenvalues;
            found.push(Saddle {
                direction: Unit::new_normalize(x),
                zone: zi,
                stable: eig.min() > 0.0,
                potential: p(&x),
                motion: zone.motion,
            });
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keepout::{GradientSign, Region, Zone};

    fn single_cone(height: f64) -> KeepOutLaw {
        let cone = Region::cone(Vector3::x(), 15f64.to_radians(), 25f64.to_radians()).unwrap();
        KeepOutLaw {
            k_r: 0.002,
            k_w: 0.2,
            body_axis: Vector3::z_axis(),
            target: Vector3::z_axis(),
            zones: vec![Zone::new("cone", cone, height, None).unwrap()],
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
            saddles,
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
