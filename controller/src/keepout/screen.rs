//! Zone tests for the planner's searches (the 1° path grid, the saddle meridians, the area
//! lattice), which ask the same question of tens of thousands of points.
//!
//! [`Region::bounding_caps`] gives a cap around the keep-out region and one around the influence
//! region. A point outside a cap is outside what it bounds, and telling that takes one dot
//! product against the cap's cosine, computed once; only points inside the cap pay for the
//! angles (two `atan2` for an ellipse). The answers equal the plain forms in [`super::zone`]
//! and [`KeepOutLaw::potential_at`]; the tests below hold them equal.

use super::zone::{cubic, Region};
use super::KeepOutLaw;
use nalgebra::Vector3;

/// How far inside a cap's cosine a point must be before the cap alone decides, so that rounding
/// on the cap's edge never decides against the exact test.
const EDGE: f64 = 1e-12;

/// A region with the cosines of its bounding caps.
#[derive(Clone, Copy, Debug)]
pub struct ScreenedRegion {
    /// The region.
    pub region: Region,
    centre: Vector3<f64>,
    cos_keep_out: f64,
    cos_influence: f64,
}

impl ScreenedRegion {
    /// The region, with its caps' cosines.
    pub fn new(region: Region) -> Self {
        let (centre, keep_out, influence) = region.bounding_caps();
        Self {
            region,
            centre: centre.into_inner(),
            cos_keep_out: keep_out.cos(),
            cos_influence: influence.cos(),
        }
    }

    /// [`Region::contains`].
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        let d = x.dot(&self.centre);
        match self.region {
            // The cap is the cone, and this is `Region::contains` to the bit.
            Region::Cone { .. } => d >= self.cos_keep_out,
            Region::Ellipse {
                focus1,
                focus2,
                size,
                ..
            } => d >= self.cos_keep_out - EDGE && focal_sum_within(x, &focus1, &focus2, size),
        }
    }

    /// False only where x is surely outside the influence region (λ > 1), so that a zone's
    /// potential and its gradient vanish there.
    pub fn may_influence(&self, x: &Vector3<f64>) -> bool {
        x.dot(&self.centre) >= self.cos_influence - EDGE
    }

    /// f(λ(x)) of a zone of this region with height `height`: zero outside the influence cap,
    /// where λ ≥ 1.
    pub fn potential(&self, height: f64, x: &Vector3<f64>) -> f64 {
        if !self.may_influence(x) {
            return 0.0;
        }
        cubic(height, self.region.lambda(x)).0
    }
}

/// `∠(x, F1) + ∠(x, F2) ≤ A`, told from the sum's cosine and sine, `cos Σ = c1 c2 − s1 s2` and
/// `sin Σ = s1 c2 + c1 s2` (c, s the cosine and sine of each angle), without computing either
/// angle. Σ lies in [0, 2π), where the sine's sign says whether Σ passes π and the cosine
/// orders Σ on each half.
fn focal_sum_within(x: &Vector3<f64>, f1: &Vector3<f64>, f2: &Vector3<f64>, size: f64) -> bool {
    let (c1, s1) = (x.dot(f1), x.cross(f1).norm());
    let (c2, s2) = (x.dot(f2), x.cross(f2).norm());
    let (cos_sum, sin_sum) = (c1 * c2 - s1 * s2, s1 * c2 + c1 * s2);
    let below_pi = sin_sum >= 0.0;
    if size <= core::f64::consts::PI {
        below_pi && cos_sum >= size.cos()
    } else {
        below_pi || cos_sum <= size.cos()
    }
}

/// The position part `P = g (1 + F)` of the law's V at one instant, with screened zones:
/// [`KeepOutLaw::potential_at`] at that instant, summed in the same order.
#[derive(Clone, Debug)]
pub struct PotentialField {
    target: Vector3<f64>,
    zones: Vec<(ScreenedRegion, f64)>,
}

impl PotentialField {
    /// The field of `law` at time t.
    pub fn new(law: &KeepOutLaw, t: f64) -> Self {
        Self {
            target: law.target.into_inner(),
            zones: law
                .zones
                .iter()
                .map(|z| (ScreenedRegion::new(z.region_at(t)), z.height))
                .collect(),
        }
    }

    /// P at the inertial direction x (unit).
    pub fn at(&self, x: &Vector3<f64>) -> f64 {
        let f: f64 = self.zones.iter().map(|(r, h)| r.potential(*h, x)).sum();
        (1.0 - x.dot(&self.target)) * (1.0 + f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keepout::{GradientSign, Zone, ZoneMotion};
    use nalgebra::Unit;

    /// Points on a Fibonacci lattice, dense near every zone edge at this count.
    fn lattice(n: usize) -> impl Iterator<Item = Vector3<f64>> {
        let golden = core::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n).map(move |i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rho = (1.0 - z * z).sqrt();
            let phi = i as f64 * golden;
            Vector3::new(rho * phi.cos(), rho * phi.sin(), z)
        })
    }

    fn regions() -> Vec<Region> {
        let deg = f64::to_radians;
        vec![
            Region::cone(Vector3::new(1.0, 0.2, 0.1), deg(15.0), deg(25.0)).unwrap(),
            Region::cone(Vector3::new(-0.3, 1.0, 0.5), deg(60.0), deg(100.0)).unwrap(),
            // A narrow ellipse, a wide one, and one whose influence passes a hemisphere.
            Region::ellipse(
                Vector3::new(0.0, 0.1, 1.0),
                Vector3::new(0.3, 0.0, 1.0),
                deg(25.0),
                deg(45.0),
            )
            .unwrap(),
            Region::ellipse(Vector3::x(), Vector3::y(), deg(120.0), deg(170.0)).unwrap(),
            Region::ellipse(Vector3::x(), -Vector3::z(), deg(150.0), deg(200.0)).unwrap(),
            // Larger than a hemisphere.
            Region::ellipse(Vector3::y(), Vector3::z(), deg(200.0), deg(260.0)).unwrap(),
        ]
    }

    /// The screen decides every point of a dense lattice as the plain test does, the points
    /// near each edge included.
    #[test]
    fn contains_equals_the_plain_test() {
        for region in regions() {
            let screened = ScreenedRegion::new(region);
            let mut inside = 0;
            for x in lattice(200_000) {
                assert_eq!(
                    screened.contains(&x),
                    region.contains(&x),
                    "{region:?} at {x:?}"
                );
                inside += usize::from(region.contains(&x));
            }
            assert!(inside > 0, "the lattice must reach inside {region:?}");
        }
    }

    /// Wherever the screen rules influence out, λ exceeds 1.
    #[test]
    fn ruled_out_points_lie_beyond_the_influence_region() {
        for region in regions() {
            let screened = ScreenedRegion::new(region);
            let mut ruled_out = 0;
            for x in lattice(100_000).filter(|x| !screened.may_influence(x)) {
                assert!(region.lambda(&x) > 1.0, "{region:?} at {x:?}");
                ruled_out += 1;
            }
            assert!(ruled_out > 0, "the screen must rule out some of {region:?}");
        }
    }

    /// The screened potential, fixed and moving zones together, equals `potential_at` to the bit
    /// at every lattice point: the screen only skips terms that are exactly zero.
    #[test]
    fn potential_field_equals_potential_at() {
        let motion = ZoneMotion::new(Vector3::new(0.2, 0.3, 1.0), 1e-3).unwrap();
        let zones = regions()
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                let moving = (i % 2 == 1).then_some(motion);
                Zone::new(&format!("z{i}"), r, 0.5 + i as f64, moving).unwrap()
            })
            .collect();
        let law = KeepOutLaw {
            k_r: 0.002,
            k_w: 0.2,
            body_axis: Vector3::z_axis(),
            target: Unit::new_normalize(Vector3::new(0.1, -1.0, 0.2)),
            zones,
            escape: None,
            gradient_sign: GradientSign::Derived,
        };
        for t in [0.0, 700.0] {
            let field = PotentialField::new(&law, t);
            for x in lattice(100_000) {
                assert_eq!(field.at(&x), law.potential_at(&x, t), "t = {t}, x = {x:?}");
            }
        }
    }
}
