//! Planning a keep-out slew: zone heights, merging of intersecting zones, and the checks that
//! must pass before the law may run.
//!
//! # Heights (the rule)
//!
//! Inside zone i, `f_i = H_i` and every other `f_j ≥ 0`, so `V ≥ k_r g_min,i (1 + H_i)`, with
//! `g_min,i = 1 − cos d_i` and d_i the angular distance from n_ref to the zone (for an ellipse,
//! the lower bound `(θ1 + θ2 − A)/2` at n_ref; for a moving zone, the least over the run).
//! Since V never increases, n can never enter zone i if that value exceeds V(0). The rule picks
//! the least heights with margin ε (`height_margin`, default 0.25):
//!
//! `k_r g_min,i (1 + H_i) = (1 + ε) V(0)`, `V(0) = ½(ω0, Jω0) + k_r g0 (1 + Σ_j c_j H_j)`,
//!
//! where `c_j = f_j(λ_j(n0))/H_j` ∈ [0, 1) is how deep the start lies in zone j's influence
//! ring. This is linear in H and solved by fixed-point iteration (it converges when
//! `(1 + ε) g0 Σ c_j/g_min,j < 1`). When it does not (a start deep in a ring, on the far side of
//! the zone from the target), the rings holding the start are narrowed until the start is on
//! their edge (c_j = 0), with a warning. Heights are at least [`MIN_HEIGHT`].
//!
//! The seed's worked example sets `g_min (1 + H) = 1`; that is this rule exactly when
//! `(1 + ε)V(0)/k_r = 1`, and it meets the Lyapunov guarantee only for `V(0) < k_r`. The worked
//! example's start (θ = 162°, at rest) has `V(0)/k_r = 1 − cos 162° = 1.95`, so lyra's rule
//! gives a larger H there.
//!
//! # A target inside a ring
//!
//! P vanishes at the target, but a ring holding the target raises P between the target and the
//! ring's outer edge: a ridge, with a stable spurious equilibrium on the edge (found in the
//! Monte Carlo). So a fixed zone's ring is narrowed to end 90% of the way from the zone to the
//! target, with a warning; for a moving zone only the warning is given.
//!
//! # Moving zones
//!
//! A zone turning at rate ω_z adds `∂V/∂t = k_r g f' ∂λ/∂t` with `|∂V/∂t| ≤ 3 k_r H ω_z m/w`
//! (g ≤ 2, |f'| ≤ 1.5H, m = 1 direction for a cone and 2 for an ellipse, w the ring width).
//! The guarantee is then: n stays out of every zone at least until
//! `t_safe = (min_i V_in,i − V(0)) / Σ_i 3 k_r H_i ω_z,i m_i/w_i`, reported in the plan (and
//! warned about when shorter than the run). For the Sun (2·10⁻⁷ rad/s) and the worked example
//! t_safe is about 17 hours, against a slew of under an hour.
//!
//! # Merging
//!
//! Zones whose influence regions intersect can create a stable spurious equilibrium (Fig. 2.8).
//! With `merge`, every cluster of zones (with the same motion) whose influence caps intersect
//! is replaced by one enclosing spherical ellipse, repeatedly until no two influence caps
//! intersect. The foci are the two member centres farthest apart and
//! `A = max_k(∠(c_k, F1) + ∠(c_k, F2) + 2 r_k)`, which encloses each member's cap (c_k, r_k)
//! by the triangle inequality; `B = A + 2 max_k w_k`. A merged zone larger than a hemisphere,
//! or one holding the start or the target, is an error; one more than twice the area of its
//! members gets a warning.

use super::saddle::{self, Escape, Saddle};
use super::zone::{angle_between, cubic, Region, Zone, ZoneError, ZoneMotion};
use super::{GradientSign, KeepOutLaw};
use crate::attitude::Attitude;
use nalgebra::{Matrix3, Unit, Vector3};
use std::f64::consts::PI;
use thiserror::Error;

/// The least zone height the rule sets.
pub const MIN_HEIGHT: f64 = 0.05;

/// A zone as the user gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct ZoneSpec {
    /// Name, for messages and output columns.
    pub name: String,
    /// The region at t = 0.
    pub region: Region,
    /// An explicit height, or None for the rule.
    pub height: Option<f64>,
    /// None for a zone fixed in inertial space.
    pub motion: Option<ZoneMotion>,
}

/// Everything a slew plan needs.
#[derive(Clone, Debug)]
pub struct SlewSpec {
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// The body axis n, body axes.
    pub body_axis: Unit<Vector3<f64>>,
    /// The target n_ref, inertial axes.
    pub target: Unit<Vector3<f64>>,
    /// The zones.
    pub zones: Vec<ZoneSpec>,
    /// The attitude at the start.
    pub start: Attitude,
    /// The body rate at the start, rad/s.
    pub w0: Vector3<f64>,
    /// The controller's J, kg·m².
    pub inertia: Matrix3<f64>,
    /// Replace intersecting zones by enclosing ellipses.
    pub merge: bool,
    /// ε of the height rule.
    pub height_margin: f64,
    /// (largest |M_add| in N·m, radius d in rad), or None for no escape torque.
    pub escape: Option<(f64, f64)>,
    /// How long the slew runs, s (moving zones are checked over it).
    pub duration: f64,
}

/// A zone made by merging others.
#[derive(Clone, Debug, PartialEq)]
pub struct MergedZone {
    /// Its name.
    pub name: String,
    /// The names of the zones it replaces.
    pub members: Vec<String>,
    /// Its area over the area of the union of its members.
    pub area_ratio: f64,
}

/// What planning found, for the outputs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanReport {
    /// Things a user should know.
    pub warnings: Vec<String>,
    /// The merged zones.
    pub merged: Vec<MergedZone>,
    /// V(0), J.
    pub v0: f64,
    /// Per planned zone: (name, H, the least V inside in J).
    pub heights: Vec<(String, f64, f64)>,
    /// The guaranteed safe time with moving zones, s (None when all zones are fixed).
    pub safe_time: Option<f64>,
    /// The spurious equilibria found at t = 0.
    pub saddles: Vec<Saddle>,
}

/// A planned slew.
#[derive(Clone, Debug)]
pub struct SlewPlan {
    /// The law, ready to run.
    pub law: KeepOutLaw,
    /// The findings.
    pub report: PlanReport,
}

/// Why a slew cannot be planned.
#[derive(Debug, Error, PartialEq)]
pub enum PlanError {
    /// A zone is invalid.
    #[error("zone {index} ({name}): {source}")]
    Zone {
        /// Index in the user's list.
        index: usize,
        /// Its name.
        name: String,
        /// Why.
        source: ZoneError,
    },
    /// The start is inside a zone.
    #[error("the start direction {axis:?} is inside zone `{zone}` (margin {margin_deg:.3}°)")]
    StartInside {
        /// Index in the user's list (None for a merged zone).
        index: Option<usize>,
        /// The zone.
        zone: String,
        /// n at the start, inertial.
        axis: [f64; 3],
        /// Its margin, deg.
        margin_deg: f64,
    },
    /// The target is inside a zone (at some time of the run for a moving one).
    #[error("the target {axis:?} is inside zone `{zone}` at t = {t} s (margin {margin_deg:.3}°)")]
    TargetInside {
        /// Index in the user's list (None for a merged zone).
        index: Option<usize>,
        /// The zone.
        zone: String,
        /// n_ref, inertial.
        axis: [f64; 3],
        /// Time, s.
        t: f64,
        /// Its margin, deg.
        margin_deg: f64,
    },
    /// Merging made a zone no convex ellipse can hold.
    #[error("zones {members:?} intersect and no enclosing ellipse smaller than a hemisphere holds them (A = {size_deg:.1}°); separate them or turn `merge` off")]
    MergeTooLarge {
        /// The zones.
        members: Vec<String>,
        /// A, deg.
        size_deg: f64,
    },
    /// The zones leave no way from the start to the target.
    #[error("the zones leave no path from the start to the target (checked on a 1° grid)")]
    NoPath,
}

/// Area fraction of the sphere where `inside` holds (Fibonacci lattice of `n` points).
fn area_fraction(n: usize, inside: impl Fn(&Vector3<f64>) -> bool) -> f64 {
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
fn ring_angle(region: &Region) -> f64 {
    match region {
        Region::Cone { .. } => region.width(),
        Region::Ellipse { .. } => region.width() / 2.0,
    }
}

/// The smallest ellipse (or cone, when all centres coincide) enclosing the members.
fn enclose(members: &[&Region]) -> Result<Region, f64> {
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
fn influences_meet(a: &Region, b: &Region) -> bool {
    let (ca, _, ra) = a.bounding_caps();
    let (cb, _, rb) = b.bounding_caps();
    angle_between(&ca, &cb) < ra + rb
}

/// Is there a path from `start` to `target` outside every region? Breadth-first search over a
/// 1° latitude–longitude grid with the poles joined.
fn path_exists(regions: &[Region], start: &Vector3<f64>, target: &Vector3<f64>) -> bool {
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
fn distance_lower_bound(region: &Region, x: &Vector3<f64>) -> f64 {
    region.margin(x)
}

/// The fraction of the way from the zone's edge to a direction that a narrowed ring keeps.
const RING_KEEP: f64 = 0.9;

/// The region with its ring narrowed so that it ends at `keep` of the way from the keep-out
/// boundary to `x` (which lies outside the keep-out region).
fn narrowed(region: &Region, x: &Vector3<f64>, keep: f64) -> Region {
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

/// Plan a slew: validate, merge, set heights, find saddles, build the law.
pub fn plan(spec: &SlewSpec) -> Result<SlewPlan, PlanError> {
    let mut report = PlanReport::default();
    let n0 = spec.start.to_inertial(&spec.body_axis);
    let target = spec.target.into_inner();
    let samples: Vec<f64> = if spec.zones.iter().any(|z| z.motion.is_some()) {
        (0..=200)
            .map(|k| spec.duration * k as f64 / 200.0)
            .collect()
    } else {
        vec![0.0]
    };
    let at = |z: &ZoneSpec, t: f64| match &z.motion {
        None => z.region,
        Some(m) => z.region.rotated(&m.at(t)),
    };
    let target_check = |index: Option<usize>, name: &str, z: &ZoneSpec| {
        for &t in &samples {
            let m = at(z, t).margin(&target);
            if m <= 0.0 {
                return Err(PlanError::TargetInside {
                    index,
                    zone: name.to_string(),
                    axis: target.into(),
                    t,
                    margin_deg: m.to_degrees(),
                });
            }
        }
        Ok(())
    };
    for (i, z) in spec.zones.iter().enumerate() {
        if let Some(h) = z.height {
            if !(h.is_finite() && h > 0.0) {
                return Err(PlanError::Zone {
                    index: i,
                    name: z.name.clone(),
                    source: ZoneError::Height(h),
                });
            }
        }
        let m = z.region.margin(&n0);
        if m <= 0.0 {
            return Err(PlanError::StartInside {
                index: Some(i),
                zone: z.name.clone(),
                axis: n0.into(),
                margin_deg: m.to_degrees(),
            });
        }
        target_check(Some(i), &z.name, z)?;
    }

    // Merge clusters with intersecting influence caps and the same motion.
    let mut clusters: Vec<Vec<usize>> = (0..spec.zones.len()).map(|i| vec![i]).collect();
    let mut planned: Vec<ZoneSpec> = spec.zones.clone();
    loop {
        let mut pair = None;
        'search: for a in 0..planned.len() {
            for b in a + 1..planned.len() {
                if influences_meet(&planned[a].region, &planned[b].region) {
                    if spec.merge && planned[a].motion == planned[b].motion {
                        pair = Some((a, b));
                        break 'search;
                    }
                    let w = format!(
                        "zones `{}` and `{}` have intersecting influence regions and are not merged{}: a stable spurious equilibrium may exist (Fig. 2.8)",
                        planned[a].name,
                        planned[b].name,
                        if spec.merge { " (they move differently)" } else { "" }
                    );
                    if !report.warnings.contains(&w) {
                        report.warnings.push(w);
                    }
                }
            }
        }
        let Some((a, b)) = pair else { break };
        let mut members = clusters[a].clone();
        members.extend(clusters[b].iter().copied());
        let regions: Vec<&Region> = members.iter().map(|&i| &spec.zones[i].region).collect();
        let names: Vec<String> = members
            .iter()
            .map(|&i| spec.zones[i].name.clone())
            .collect();
        let region = enclose(&regions).map_err(|size| PlanError::MergeTooLarge {
            members: names.clone(),
            size_deg: size.to_degrees(),
        })?;
        let merged = ZoneSpec {
            name: format!("merged_{}", names.join("_")),
            region,
            height: None,
            motion: planned[a].motion,
        };
        let m = region.margin(&n0);
        if m <= 0.0 {
            return Err(PlanError::StartInside {
                index: None,
                zone: format!("{} (merging {names:?})", merged.name),
                axis: n0.into(),
                margin_deg: m.to_degrees(),
            });
        }
        target_check(
            None,
            &format!("{} (merging {names:?})", merged.name),
            &merged,
        )?;
        // b > a: remove b first.
        planned.remove(b);
        clusters.remove(b);
        planned[a] = merged;
        clusters[a] = members;
    }
    for (cluster, z) in clusters.iter().zip(&planned) {
        if cluster.len() < 2 {
            continue;
        }
        let union = area_fraction(40_000, |x| {
            cluster
                .iter()
                .any(|&i| spec.zones[i].region.margin(x) <= 0.0)
        });
        let area = area_fraction(40_000, |x| z.region.contains(x));
        let ratio = area / union.max(1e-12);
        let members: Vec<String> = cluster
            .iter()
            .map(|&i| spec.zones[i].name.clone())
            .collect();
        if ratio > 2.0 {
            report.warnings.push(format!(
                "merging {members:?} into `{}` made a zone {ratio:.1}× the area of its parts",
                z.name
            ));
        }
        report.merged.push(MergedZone {
            name: z.name.clone(),
            members,
            area_ratio: ratio,
        });
    }
    // A target inside a ring puts a ridge of the potential between it and the ring's outer
    // edge, and a stable spurious equilibrium on that edge: narrow such rings to end short of
    // the target.
    for z in planned.iter_mut() {
        if z.region.lambda(&target) >= 1.0 {
            continue;
        }
        if z.motion.is_some() {
            report.warnings.push(format!(
                "the target lies in the influence ring of the moving zone `{}`: a stable spurious equilibrium may exist",
                z.name
            ));
            continue;
        }
        let old = z.region;
        z.region = narrowed(&old, &target, RING_KEEP);
        report.warnings.push(format!(
            "the target lies in the influence ring of `{}`: its ring was narrowed from {:.2}° to {:.2}°",
            z.name,
            ring_angle(&old).to_degrees(),
            ring_angle(&z.region).to_degrees()
        ));
    }
    let regions0: Vec<Region> = planned.iter().map(|z| z.region).collect();
    if !path_exists(&regions0, &n0, &target) {
        return Err(PlanError::NoPath);
    }

    // Heights.
    let eps = spec.height_margin;
    let kinetic = 0.5 * spec.w0.dot(&(spec.inertia * spec.w0));
    let g0 = 1.0 - n0.dot(&target);
    let g_min: Vec<f64> = planned
        .iter()
        .map(|z| {
            samples
                .iter()
                .map(|&t| 1.0 - distance_lower_bound(&at(z, t), &target).min(PI).cos())
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let solve = |planned: &[ZoneSpec]| -> Option<Vec<f64>> {
        let c: Vec<f64> = planned
            .iter()
            .map(|z| cubic(1.0, z.region.lambda(&n0)).0)
            .collect();
        let heights_for = |s: f64| -> Vec<f64> {
            planned
                .iter()
                .zip(&g_min)
                .map(|(z, gm)| {
                    z.height.unwrap_or_else(|| {
                        ((1.0 + eps) * (kinetic / spec.k_r + g0 * (1.0 + s)) / gm - 1.0)
                            .max(MIN_HEIGHT)
                    })
                })
                .collect()
        };
        let mut s = 0.0;
        for _ in 0..500 {
            let h = heights_for(s);
            let next: f64 = c.iter().zip(&h).map(|(c, h)| c * h).sum();
            if !next.is_finite() || next > 1e9 {
                return None;
            }
            if (next - s).abs() <= 1e-13 * next.max(1.0) {
                return Some(h);
            }
            s = next;
        }
        None
    };
    let heights = match solve(&planned) {
        Some(h) => h,
        None => {
            for z in planned.iter_mut() {
                if z.height.is_some() || z.region.lambda(&n0) >= 1.0 {
                    continue;
                }
                let old = z.region;
                z.region = narrowed(&old, &n0, 1.0);
                report.warnings.push(format!(
                    "the start lies deep in the influence ring of `{}`: its ring was narrowed from {:.2}° to {:.2}° so the height rule has a solution",
                    z.name,
                    ring_angle(&old).to_degrees(),
                    ring_angle(&z.region).to_degrees()
                ));
            }
            solve(&planned).unwrap_or_else(|| {
                planned
                    .iter()
                    .map(|z| z.height.unwrap_or(MIN_HEIGHT))
                    .collect()
            })
        }
    };
    let zones: Vec<Zone> = planned
        .iter()
        .zip(&heights)
        .map(|(z, &h)| Zone {
            name: z.name.clone(),
            region: z.region,
            height: h,
            motion: z.motion,
        })
        .collect();
    let mut law = KeepOutLaw {
        k_r: spec.k_r,
        k_w: spec.k_w,
        body_axis: spec.body_axis,
        target: spec.target,
        zones,
        escape: None,
        gradient_sign: GradientSign::Derived,
    };
    let v0 = kinetic + spec.k_r * law.potential_at(&n0, 0.0);
    report.v0 = v0;
    let mut explicit_bound = 0.0;
    for ((z, &h), gm) in law.zones.iter().zip(&heights).zip(&g_min) {
        let v_in = spec.k_r * gm * (1.0 + h);
        if v_in <= v0 {
            report.warnings.push(format!(
                "zone `{}`: its height {h} gives V inside ≥ {v_in:.3e} J, not above V(0) = {v0:.3e} J; the slew is not guaranteed to stay out",
                z.name
            ));
        }
        report.heights.push((z.name.clone(), h, v_in));
        if let Some(m) = &z.motion {
            let directions = if matches!(z.region, Region::Cone { .. }) {
                1.0
            } else {
                2.0
            };
            explicit_bound += 3.0 * spec.k_r * h * m.rate.abs() * directions / z.region.width();
        }
    }
    if explicit_bound > 0.0 {
        let v_in_min = report
            .heights
            .iter()
            .map(|h| h.2)
            .fold(f64::INFINITY, f64::min);
        let t_safe = ((v_in_min - v0) / explicit_bound).max(0.0);
        if t_safe < spec.duration {
            report.warnings.push(format!(
                "with the zones moving, the guarantee holds for {t_safe:.0} s, less than the run's {} s",
                spec.duration
            ));
        }
        report.safe_time = Some(t_safe);
    }
    report.saddles = saddle::find(&law, 0.0);
    for s in report.saddles.iter().filter(|s| s.stable) {
        report.warnings.push(format!(
            "a stable spurious equilibrium at {:?} (near `{}`): a slew can stop there",
            s.direction.into_inner().as_slice(),
            law.zones[s.zone].name
        ));
    }
    if let Some((max_torque, radius)) = spec.escape {
        law.escape = Some(Escape {
            max_torque,
            radius,
            saddles: report.saddles.clone(),
            gate: v0,
        });
    }
    Ok(SlewPlan { law, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn polar(theta_deg: f64, phi_deg: f64) -> Vector3<f64> {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vector3::new(p.cos() * t.sin(), p.sin() * t.sin(), t.cos())
    }

    /// An attitude whose body z axis points along `n` (the shortest turn from inertial z).
    fn pointing(n: &Vector3<f64>) -> Attitude {
        let axis = Vector3::z().cross(n);
        if axis.norm() < 1e-12 {
            return Attitude::identity();
        }
        Attitude::from_axis_angle(&axis, n.z.clamp(-1.0, 1.0).acos()).unwrap()
    }

    fn cone(name: &str, axis: Vector3<f64>, alpha_deg: f64, beta_deg: f64) -> ZoneSpec {
        ZoneSpec {
            name: name.into(),
            region: Region::cone(axis, alpha_deg.to_radians(), beta_deg.to_radians()).unwrap(),
            height: None,
            motion: None,
        }
    }

    fn spec(zones: Vec<ZoneSpec>, start: Vector3<f64>, merge: bool) -> SlewSpec {
        SlewSpec {
            k_r: 0.002,
            k_w: 0.2,
            body_axis: Vector3::z_axis(),
            target: Vector3::z_axis(),
            zones,
            start: pointing(&start),
            w0: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
            merge,
            height_margin: 0.25,
            escape: Some((5e-3, 5f64.to_radians())),
            duration: 3000.0,
        }
    }

    /// The rule puts the least V inside the zone at (1 + ε) V(0), for the worked example.
    #[test]
    fn heights_put_the_zone_above_the_start_by_the_margin() {
        let p = plan(&spec(
            vec![cone("sun", Vector3::x(), 15.0, 25.0)],
            polar(162.0, 1.0),
            true,
        ))
        .unwrap();
        let (_, h, v_in) = &p.report.heights[0];
        assert!((v_in / p.report.v0 - 1.25).abs() < 1e-12);
        // g_min = 1 − cos 75°, V(0)/k_r = 1 − cos 162°.
        let expected =
            1.25 * (1.0 - 162f64.to_radians().cos()) / (1.0 - 75f64.to_radians().cos()) - 1.0;
        assert!((h - expected).abs() < 1e-12, "{h} vs {expected}");
        // Sampling the cone confirms V there exceeds V(0).
        let min_inside = (0..20000)
            .filter_map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
                let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
                let x = Vector3::new(
                    (1.0 - z * z).sqrt() * phi.cos(),
                    (1.0 - z * z).sqrt() * phi.sin(),
                    z,
                );
                (p.law.zones[0].region.margin(&x) <= 0.0)
                    .then(|| 0.002 * p.law.potential_at(&x, 0.0))
            })
            .fold(f64::INFINITY, f64::min);
        assert!(min_inside > p.report.v0, "{min_inside} vs {}", p.report.v0);
        assert_eq!(p.report.saddles.len(), 1);
        assert!(!p.report.saddles[0].stable);
    }

    /// A start deep in a ring on the far side of the zone gets a narrowed ring and a warning.
    #[test]
    fn start_deep_in_a_ring_narrows_it() {
        // The cone at 90° from the target, the start 16° beyond its axis (α = 15°, β = 40°).
        let p = plan(&spec(
            vec![cone("c", Vector3::x(), 15.0, 40.0)],
            polar(106.0, 0.0),
            true,
        ))
        .unwrap();
        assert!(
            p.report.warnings.iter().any(|w| w.contains("narrowed")),
            "{:?}",
            p.report.warnings
        );
        assert!(p.report.heights[0].2 > p.report.v0);
    }

    /// Fig. 2.8: two cones with intersecting influence make a stable spurious equilibrium;
    /// merged into one ellipse they do not.
    #[test]
    fn intersecting_cones_make_a_stable_equilibrium_unless_merged() {
        let g = 20f64.to_radians();
        let zones = || {
            vec![
                cone("a", Vector3::new(g.cos(), -g.sin(), 0.0), 12.0, 25.0),
                cone("b", Vector3::new(g.cos(), g.sin(), 0.0), 12.0, 25.0),
            ]
        };
        let apart = plan(&spec(zones(), polar(162.0, 0.0), false)).unwrap();
        assert!(
            apart.report.saddles.iter().any(|s| s.stable),
            "{:?}",
            apart.report.saddles
        );
        assert!(apart
            .report
            .warnings
            .iter()
            .any(|w| w.contains("not merged")));
        let merged = plan(&spec(zones(), polar(162.0, 0.0), true)).unwrap();
        assert_eq!(merged.law.zones.len(), 1);
        assert!(matches!(merged.law.zones[0].region, Region::Ellipse { .. }));
        assert!(
            merged.report.saddles.iter().all(|s| !s.stable),
            "{:?}",
            merged.report.saddles
        );
        // The merged ellipse holds both cones.
        for i in 0..20000 {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
            let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
            let x = Vector3::new(
                (1.0 - z * z).sqrt() * phi.cos(),
                (1.0 - z * z).sqrt() * phi.sin(),
                z,
            );
            if zones().iter().any(|c| c.region.margin(&x) <= 0.0) {
                assert!(merged.law.zones[0].region.margin(&x) <= 0.0);
            }
        }
    }

    #[test]
    fn bad_slews_are_refused() {
        let start_inside = plan(&spec(
            vec![cone("sun", Vector3::x(), 15.0, 25.0)],
            polar(85.0, 3.0),
            true,
        ));
        assert!(
            matches!(
                start_inside,
                Err(PlanError::StartInside { index: Some(0), .. })
            ),
            "{start_inside:?}"
        );
        let target_inside = plan(&spec(
            vec![cone("earth", Vector3::z(), 10.0, 20.0)],
            polar(120.0, 0.0),
            true,
        ));
        assert!(matches!(
            target_inside,
            Err(PlanError::TargetInside { index: Some(0), .. })
        ));
        // A moving zone that drifts over the target during the run.
        let mut drifting = cone("moon", polar(30.0, 0.0), 10.0, 20.0);
        drifting.motion =
            Some(ZoneMotion::new(Vector3::y(), -(30f64.to_radians()) / 1000.0).unwrap());
        let e = plan(&spec(vec![drifting], polar(120.0, 180.0), true));
        assert!(
            matches!(e, Err(PlanError::TargetInside { t, .. }) if t > 0.0),
            "{e:?}"
        );
        // A closed belt of cones around the equator separates the poles.
        let belt: Vec<ZoneSpec> = (0..12)
            .map(|k| cone(&format!("b{k}"), polar(90.0, 30.0 * k as f64), 17.0, 20.0))
            .collect();
        assert_eq!(
            plan(&spec(belt.clone(), polar(170.0, 0.0), false)).unwrap_err(),
            PlanError::NoPath
        );
        // Merged, the belt is larger than any convex ellipse.
        assert!(matches!(
            plan(&spec(belt, polar(170.0, 0.0), true)),
            Err(PlanError::MergeTooLarge { .. })
        ));
    }

    /// A zone turning slowly gets a finite guaranteed time, which shrinks as it turns faster.
    #[test]
    fn moving_zones_get_a_safe_time() {
        let mut sun = cone("sun", Vector3::x(), 15.0, 25.0);
        sun.motion = Some(ZoneMotion::new(Vector3::z(), 2e-7).unwrap());
        let slow = plan(&spec(vec![sun.clone()], polar(162.0, 1.0), true)).unwrap();
        let t_slow = slow.report.safe_time.unwrap();
        assert!(t_slow > 3e4, "{t_slow}");
        sun.motion = Some(ZoneMotion::new(Vector3::z(), 2e-4).unwrap());
        let fast = plan(&spec(vec![sun], polar(162.0, 1.0), true)).unwrap();
        let t_fast = fast.report.safe_time.unwrap();
        assert!((t_slow / t_fast - 1000.0).abs() < 50.0, "{t_slow} {t_fast}");
    }
}
