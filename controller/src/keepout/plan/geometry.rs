//! Geometry on the sphere for planning: areas, enclosing ellipses, ring narrowing and the
//! path search between zones.

use super::super::screen::ScreenedRegion;
use super::super::zone::{angle_between, Region};
use core::f64::consts::PI;
use nalgebra::Vector3;

/// Area fraction of the sphere where `inside` holds, on a Fibonacci lattice of 40,000 points
/// (made once): a 1-in-40,000 resolution is ample for the merged-area warning it feeds.
pub(super) fn area_fraction(inside: impl Fn(&Vector3<f64>) -> bool) -> f64 {
    const N: usize = 40_000;
    static LATTICE: std::sync::OnceLock<Vec<Vector3<f64>>> = std::sync::OnceLock::new();
    let lattice = LATTICE.get_or_init(|| {
        let golden = PI * (3.0 - 5f64.sqrt());
        (0..N)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / N as f64;
                let rho = (1.0 - z * z).sqrt();
                let phi = i as f64 * golden;
                Vector3::new(rho * phi.cos(), rho * phi.sin(), z)
            })
            .collect()
    });
    lattice.iter().filter(|x| inside(x)).count() as f64 / N as f64
}

/// The ring width of a region in angle (β − α for a cone, (B − A)/2 for an ellipse), rad.
pub(super) fn ring_angle(region: &Region) -> f64 {
    match region {
        Region::Cone { .. } => region.width(),
        Region::Ellipse { .. } => region.width() / 2.0,
    }
}

/// The smallest ellipse (or cone, when all centres coincide) enclosing the members.
pub(super) fn enclose(members: &[&Region]) -> Result<Region, f64> {
    let caps: Vec<_> = members.iter().map(|r| r.bounding_caps()).collect();
    let ring = members.iter().map(|r| ring_angle(r)).fold(0.0, f64::max);
    let (mut f1, mut f2, mut d) = (caps[0].0, caps[0].0, 0.0);
    for a in &caps {
        for b in &caps {
            let ab = angle_between(&a.0, &b.0);
            if ab > d {
                (f1, f2, d) = (a.0, b.0, ab);
            }
        }
    }
    if d < 1e-6 {
        let r = caps.iter().map(|c| c.1).fold(0.0, f64::max);
        return Region::cone(f1.into_inner(), r, (r + ring).min(PI - 1e-9)).map_err(|_| 2.0 * r);
    }
    let size = caps
        .iter()
        .map(|(c, r, _)| angle_between(c, &f1) + angle_between(c, &f2) + 2.0 * r)
        .fold(0.0, f64::max);
    if size >= PI {
        return Err(size);
    }
    let influence = (size + 2.0 * ring).min(2.0 * PI - d - 1e-9);
    Region::ellipse(f1.into_inner(), f2.into_inner(), size, influence).map_err(|_| size)
}

/// Influence caps of two regions intersect ([`Region::influence_meets`]).
pub(super) fn influences_meet(a: &Region, b: &Region) -> bool {
    a.influence_meets(b)
}

/// Is there a path from `start` to `target` outside every region? A search over a 1°
/// latitude–longitude grid with the poles joined, which always expands the reached free cell
/// nearest the target: when the way is open it runs nearly straight there, and when it is not
/// it still visits every cell it can reach before answering no. A cell is tested against the
/// zones only when the search reaches it.
pub(super) fn path_exists(regions: &[Region], start: &Vector3<f64>, target: &Vector3<f64>) -> bool {
    const NLAT: usize = 180;
    const NLON: usize = 360;
    static CENTRES: std::sync::OnceLock<Vec<Vector3<f64>>> = std::sync::OnceLock::new();
    let centres = CENTRES.get_or_init(|| {
        (0..NLAT * NLON)
            .map(|k| {
                let lat = ((k / NLON) as f64 + 0.5 - 90.0).to_radians();
                let lon = ((k % NLON) as f64 + 0.5 - 180.0).to_radians();
                Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin())
            })
            .collect()
    });
    let screened: Vec<ScreenedRegion> = regions.iter().copied().map(ScreenedRegion::new).collect();
    let free = |k: usize| !screened.iter().any(|r| r.contains(&centres[k]));
    let cell = |x: &Vector3<f64>| {
        let lat = x.z.clamp(-1.0, 1.0).asin().to_degrees() + 90.0;
        let lon = x.y.atan2(x.x).to_degrees() + 180.0;
        let (i, j) = ((lat as usize).min(NLAT - 1), (lon as usize).min(NLON - 1));
        i * NLON + j
    };
    // The eight neighbours of cell k, and every cell of its row at a pole.
    let for_each_neighbour = |k: usize, visit: &mut dyn FnMut(usize)| {
        let (i, j) = (k / NLON, k % NLON);
        for di in [-1i64, 0, 1] {
            for dj in [-1i64, 0, 1] {
                let ii = i as i64 + di;
                if (di, dj) == (0, 0) || ii < 0 || ii >= NLAT as i64 {
                    continue;
                }
                let jj = (j as i64 + dj).rem_euclid(NLON as i64) as usize;
                visit(ii as usize * NLON + jj);
            }
        }
        if i == 0 || i == NLAT - 1 {
            (0..NLON).for_each(|jj| visit(i * NLON + jj));
        }
    };
    // Cells waiting to be expanded, nearest the target first: 1 − cos of the angle is
    // non-negative, so its bit pattern orders as the number does.
    type Frontier = std::collections::BinaryHeap<std::cmp::Reverse<(u64, usize)>>;
    let key = |k: usize| (1.0 - centres[k].dot(target)).max(0.0).to_bits();
    let mut reached = vec![false; NLAT * NLON];
    let mut frontier = Frontier::new();
    let reach = |m: usize, reached: &mut Vec<bool>, frontier: &mut Frontier| {
        if !reached[m] {
            reached[m] = true;
            if free(m) {
                frontier.push(std::cmp::Reverse((key(m), m)));
            }
        }
    };
    // The goal is the target's cell and its neighbours; the search starts from the start's cell
    // and its free neighbours, since either point may sit in a cell whose centre is inside a zone.
    let mut goal = vec![cell(target)];
    for_each_neighbour(goal[0], &mut |m| goal.push(m));
    let s = cell(start);
    reach(s, &mut reached, &mut frontier);
    for_each_neighbour(s, &mut |m| reach(m, &mut reached, &mut frontier));
    while let Some(std::cmp::Reverse((_, k))) = frontier.pop() {
        if goal.contains(&k) {
            return true;
        }
        for_each_neighbour(k, &mut |m| reach(m, &mut reached, &mut frontier));
    }
    false
}

/// Lower bound of the angular distance from `x` to the region (negative inside).
pub(super) fn distance_lower_bound(region: &Region, x: &Vector3<f64>) -> f64 {
    region.margin(x)
}

/// The fraction of the way from the zone's edge to a direction that a narrowed ring keeps.
pub(super) const RING_KEEP: f64 = 0.9;

/// The region with its ring narrowed so that it ends at `keep` of the way from the keep-out
/// boundary to `x` (which lies outside the keep-out region).
pub(super) fn narrowed(region: &Region, x: &Vector3<f64>, keep: f64) -> Region {
    match *region {
        Region::Cone { axis, alpha, beta } => {
            let to_x = angle_between(x, &axis);
            let b = (alpha + keep * (to_x - alpha)).min(beta);
            Region::cone(axis.into_inner(), alpha, b.max(alpha * (1.0 + 1e-9))).unwrap_or(*region)
        }
        Region::Ellipse {
            focus1,
            focus2,
            size,
            influence,
        } => {
            let to_x = angle_between(x, &focus1) + angle_between(x, &focus2);
            let b = (size + keep * (to_x - size)).min(influence);
            Region::ellipse(
                focus1.into_inner(),
                focus2.into_inner(),
                size,
                b.max(size * (1.0 + 1e-9)),
            )
            .unwrap_or(*region)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The plain form of [`path_exists`]: every cell tested up front, then breadth first.
    fn path_exists_reference(
        regions: &[Region],
        start: &Vector3<f64>,
        target: &Vector3<f64>,
    ) -> bool {
        const NLAT: usize = 180;
        const NLON: usize = 360;
        let centre = |k: usize| {
            let lat = ((k / NLON) as f64 + 0.5 - 90.0).to_radians();
            let lon = ((k % NLON) as f64 + 0.5 - 180.0).to_radians();
            Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin())
        };
        let free: Vec<bool> = (0..NLAT * NLON)
            .map(|k| !regions.iter().any(|r| r.contains(&centre(k))))
            .collect();
        let cell = |x: &Vector3<f64>| {
            let lat = x.z.clamp(-1.0, 1.0).asin().to_degrees() + 90.0;
            let lon = x.y.atan2(x.x).to_degrees() + 180.0;
            (lat as usize).min(NLAT - 1) * NLON + (lon as usize).min(NLON - 1)
        };
        let neighbours = |k: usize| {
            let (i, j) = (k / NLON, k % NLON);
            let mut out = Vec::new();
            for di in [-1i64, 0, 1] {
                for dj in [-1i64, 0, 1] {
                    let ii = i as i64 + di;
                    if (di, dj) != (0, 0) && (0..NLAT as i64).contains(&ii) {
                        out.push(
                            ii as usize * NLON + (j as i64 + dj).rem_euclid(NLON as i64) as usize,
                        );
                    }
                }
            }
            if i == 0 || i == NLAT - 1 {
                out.extend((0..NLON).map(|jj| i * NLON + jj));
            }
            out
        };
        let t = cell(target);
        let mut goal = neighbours(t);
        goal.push(t);
        let s = cell(start);
        let mut seen = vec![false; NLAT * NLON];
        let mut queue = std::collections::VecDeque::new();
        for k in std::iter::once(s).chain(neighbours(s)) {
            if free[k] && !seen[k] {
                seen[k] = true;
                queue.push_back(k);
            }
        }
        while let Some(k) = queue.pop_front() {
            if goal.contains(&k) {
                return true;
            }
            for m in neighbours(k) {
                if free[m] && !seen[m] {
                    seen[m] = true;
                    queue.push_back(m);
                }
            }
        }
        false
    }

    fn unit(theta: f64, phi: f64) -> Vector3<f64> {
        Vector3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    }

    /// A ring of twelve 20° cones 35° around the start, which leaves it no way out.
    fn fence(start: &Vector3<f64>) -> Vec<Region> {
        let (e1, e2) = crate::keepout::saddle::tangent_basis(start);
        (0..12)
            .map(|k| {
                let a = k as f64 * PI / 6.0;
                let axis = start * 35f64.to_radians().cos()
                    + (e1 * a.cos() + e2 * a.sin()) * 35f64.to_radians().sin();
                Region::cone(axis, 20f64.to_radians(), 30f64.to_radians()).unwrap()
            })
            .collect()
    }

    #[test]
    fn a_fenced_start_has_no_path_either_way() {
        let start = unit(1.0, 2.0);
        let target = -start;
        let regions = fence(&start);
        assert!(!path_exists_reference(&regions, &start, &target));
        assert!(!path_exists(&regions, &start, &target));
        // Taking three neighbouring cones away (their neighbours overlap across one gap, not
        // across three) opens the way.
        assert!(path_exists_reference(&regions[3..], &start, &target));
        assert!(path_exists(&regions[3..], &start, &target));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The search finds a path exactly when the plain breadth-first search does, for
        /// random cones and ellipses, fenced starts among them.
        #[test]
        fn path_exists_equals_the_plain_search(
            cones in prop::collection::vec((0.0..PI, 0.0..2.0 * PI, 5.0..60.0f64), 1..6),
            ellipse in prop::option::of((0.0..PI, 0.0..2.0 * PI, 10.0..60.0f64, 5.0..40.0f64)),
            (st, sp, tt, tp) in (0.0..PI, 0.0..2.0 * PI, 0.0..PI, 0.0..2.0 * PI),
            fenced in any::<bool>(),
        ) {
            let (start, target) = (unit(st, sp), unit(tt, tp));
            let mut regions: Vec<Region> = cones
                .iter()
                .map(|&(t, p, a)| Region::cone(unit(t, p), a.to_radians(), (a + 10.0).to_radians()).unwrap())
                .collect();
            if let Some((t, p, sep, extra)) = ellipse {
                let f1 = unit(t, p);
                let f2 = unit(t + sep.to_radians(), p);
                let size = crate::keepout::zone::angle_between(&f1, &f2) + extra.to_radians();
                if let Ok(e) = Region::ellipse(f1, f2, size, size + 0.2) {
                    regions.push(e);
                }
            }
            if fenced {
                regions.extend(fence(&start));
            }
            prop_assert_eq!(
                path_exists(&regions, &start, &target),
                path_exists_reference(&regions, &start, &target)
            );
        }
    }
}
