//! Geometry on the sphere for planning: areas, enclosing ellipses, ring narrowing and the
//! path search between zones.

use super::super::zone::{angle_between, Region};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Area fraction of the sphere where `inside` holds (Fibonacci lattice of `n` points).
pub(super) fn area_fraction(n: usize, inside: impl Fn(&Vector3<f64>) -> bool) -> f64 {
    let golden = PI * (3.0 - 5f64.sqrt());
    let count = (0..n)
        .filter(|&i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rho = (1.0 - z * z).sqrt();
            let phi = i as f64 * golden;
            inside(&Vector3::new(rho * phi.cos(), rho * phi.sin(), z))
        })
        .count();
    count as f64 / n as f64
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

/// Influence caps of two regions intersect.
pub(super) fn influences_meet(a: &Region, b: &Region) -> bool {
    let (ca, _, ra) = a.bounding_caps();
    let (cb, _, rb) = b.bounding_caps();
    angle_between(&ca, &cb) < ra + rb
}

/// Is there a path from `start` to `target` outside every region? Breadth-first search over a
/// 1° latitude–longitude grid with the poles joined.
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
    // Cones by a dot product against a cosine computed once.
    let cones: Vec<(Vector3<f64>, f64)> = regions
        .iter()
        .filter_map(|r| match r {
            Region::Cone { axis, alpha, .. } => Some((axis.into_inner(), alpha.cos())),
            Region::Ellipse { .. } => None,
        })
        .collect();
    let free: Vec<bool> = centres
        .iter()
        .map(|x| {
            !cones.iter().any(|(h, c)| x.dot(h) >= *c)
                && !regions
                    .iter()
                    .any(|r| matches!(r, Region::Ellipse { .. }) && r.contains(x))
        })
        .collect();
    let cell = |x: &Vector3<f64>| {
        let lat = x.z.clamp(-1.0, 1.0).asin().to_degrees() + 90.0;
        let lon = x.y.atan2(x.x).to_degrees() + 180.0;
        ((lat as usize).min(NLAT - 1), (lon as usize).min(NLON - 1))
    };
    let neighbours = |i: usize, j: usize| {
        let mut out = Vec::with_capacity(8);
        for di in [-1i64, 0, 1] {
            for dj in [-1i64, 0, 1] {
                let ii = i as i64 + di;
                if (di, dj) == (0, 0) || ii < 0 || ii >= NLAT as i64 {
                    continue;
                }
                let jj = (j as i64 + dj).rem_euclid(NLON as i64) as usize;
                out.push(ii as usize * NLON + jj);
            }
        }
        if i == 0 || i == NLAT - 1 {
            out.extend((0..NLON).map(|jj| i * NLON + jj));
        }
        out
    };
    // Seed from the start's cell and its free neighbours: the start may sit in a cell whose
    // centre is inside a zone.
    let (si, sj) = cell(start);
    let (ti, tj) = cell(target);
    let goal: Vec<usize> = std::iter::once(ti * NLON + tj)
        .chain(neighbours(ti, tj))
        .collect();
    let mut seen = vec![false; NLAT * NLON];
    let mut queue = std::collections::VecDeque::new();
    for k in std::iter::once(si * NLON + sj).chain(neighbours(si, sj)) {
        if free[k] && !seen[k] {
            seen[k] = true;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        if goal.contains(&k) {
            return true;
        }
        for m in neighbours(k / NLON, k % NLON) {
            if free[m] && !seen[m] {
                seen[m] = true;
                queue.push_back(m);
            }
        }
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
