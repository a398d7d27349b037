//! The search for the spurious equilibria (sec. 2.4.3): each zone's meridian through n_ref is
//! sampled for local minima of P, and each is refined to a critical point of P on the sphere by
//! Newton's method on the tangent plane, then classified by the Hessian's eigenvalues.
//!
//! Planning, not the sample path: it allocates, and runs before the slew.

use super::super::screen::PotentialField;
use super::super::zone::{angle_between, Region};
use super::super::KeepOutLaw;
use super::{tangent_basis, Saddle};
use core::f64::consts::PI;
use nalgebra::{Matrix2, SymmetricEigen, Unit, Vector2, Vector3};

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
