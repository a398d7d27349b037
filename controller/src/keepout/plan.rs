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

mod certify;
mod failure;
pub mod gains;
mod geometry;
mod heights;
mod merge;
#[cfg(test)]
mod tests;

pub use certify::{Actuation, Certificate};
pub use failure::Failure;

use super::saddle::{self, Antipode, Escape, Saddle};
use super::zone::{self, Region, Zone, ZoneError, ZoneMotion};
use super::{GradientSign, KeepOutLaw, MAX_ZONES, ZONE_NAME_LEN};
use crate::attitude::Attitude;
use crate::figure::Figure;
use arrayvec::{ArrayString, ArrayVec};
use geometry::{influences_meet, narrowed, path_exists, ring_angle, RING_KEEP};
use nalgebra::{Matrix3, Unit, Vector3};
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
    /// The wheels and the hold, for the certificate; None for the continuous law.
    pub actuation: Option<Actuation>,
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
    /// Whether the guarantee holds in the sampled, saturating loop (None without actuation).
    pub certificate: Option<Certificate>,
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
    #[error(
        "the target {axis:?} is inside zone `{zone}` at t = {t} s (margin {margin_deg:.3}°)",
        t = Figure::of(.t),
    )]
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
    /// More zones than a law holds, after merging.
    #[error("{count} zones after merging: a law holds at most {max} (MAX_ZONES)", max = super::MAX_ZONES)]
    TooManyZones {
        /// The zones to plan.
        count: usize,
    },
    /// More spurious equilibria than an escape holds.
    #[error("{count} spurious equilibria: an escape holds at most {max} (MAX_SADDLES)", max = super::MAX_SADDLES)]
    TooManySaddles {
        /// The equilibria found.
        count: usize,
    },
    /// Neither the merged nor the unmerged zones could be planned.
    #[error("{0}; unmerged, the zones cannot be planned either (or their rings cannot be narrowed apart): move the start or the target, or shrink the zones")]
    Merged(Box<PlanError>),
}

/// What every planning step reads: the spec, the start and target directions, and the times
/// at which moving zones are checked (the start only, when every zone is fixed).
struct Context<'a> {
    spec: &'a SlewSpec,
    /// n at the start, inertial.
    n0: Vector3<f64>,
    /// n_ref, inertial.
    target: Vector3<f64>,
    samples: Vec<f64>,
}

impl<'a> Context<'a> {
    fn new(spec: &'a SlewSpec) -> Self {
        let samples = if spec.zones.iter().any(|z| z.motion.is_some()) {
            (0..=200)
                .map(|k| spec.duration * k as f64 / 200.0)
                .collect()
        } else {
            vec![0.0]
        };
        Self {
            spec,
            n0: spec.start.to_inertial(&spec.body_axis),
            target: spec.target.into_inner(),
            samples,
        }
    }

    /// The zone's region at time t.
    fn region_at(&self, z: &ZoneSpec, t: f64) -> Region {
        match &z.motion {
            None => z.region,
            Some(m) => z.region.rotated(&m.at(t)),
        }
    }

    /// ½(ω0, Jω0), J.
    fn kinetic(&self) -> f64 {
        0.5 * self.spec.w0.dot(&(self.spec.inertia * self.spec.w0))
    }

    /// The start must lie outside the region.
    fn check_start(
        &self,
        index: Option<usize>,
        name: &str,
        region: &Region,
    ) -> Result<(), PlanError> {
        let m = region.margin(&self.n0);
        if m <= 0.0 {
            return Err(PlanError::StartInside {
                index,
                zone: name.to_string(),
                axis: self.n0.into(),
                margin_deg: m.to_degrees(),
            });
        }
        Ok(())
    }

    /// The target must lie outside the zone at every checked time.
    fn check_target(
        &self,
        index: Option<usize>,
        name: &str,
        z: &ZoneSpec,
    ) -> Result<(), PlanError> {
        for &t in &self.samples {
            let m = self.region_at(z, t).margin(&self.target);
            if m <= 0.0 {
                return Err(PlanError::TargetInside {
                    index,
                    zone: name.to_string(),
                    axis: self.target.into(),
                    t,
                    margin_deg: m.to_degrees(),
                });
            }
        }
        Ok(())
    }

    /// Every zone as given: a valid explicit height, the start and the target outside it.
    fn check_zones(&self) -> Result<(), PlanError> {
        for (i, z) in self.spec.zones.iter().enumerate() {
            if z.name.len() > ZONE_NAME_LEN {
                return Err(PlanError::Zone {
                    index: i,
                    name: z.name.clone(),
                    source: ZoneError::NameLength {
                        length: z.name.len(),
                    },
                });
            }
            if let Some(h) = z.height {
                if !(h.is_finite() && h > 0.0) {
                    return Err(PlanError::Zone {
                        index: i,
                        name: z.name.clone(),
                        source: ZoneError::Height(h),
                    });
                }
            }
            self.check_start(Some(i), &z.name, &z.region)?;
            self.check_target(Some(i), &z.name, z)?;
        }
        Ok(())
    }
}

/// A target inside a ring puts a ridge of the potential between it and the ring's outer edge,
/// and a stable spurious equilibrium on that edge: such fixed rings are narrowed to end short
/// of the target (module docs); a moving zone's gets a warning.
fn narrow_rings_holding_target(
    planned: &mut [ZoneSpec],
    target: &Vector3<f64>,
    report: &mut PlanReport,
) {
    for z in planned.iter_mut() {
        if z.region.lambda(target) >= 1.0 {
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
        z.region = narrowed(&old, target, RING_KEEP);
        report.warnings.push(format!(
            "the target lies in the influence ring of `{}`: its ring was narrowed from {:.2}° to {:.2}°",
            z.name,
            ring_angle(&old).to_degrees(),
            ring_angle(&z.region).to_degrees()
        ));
    }
}

/// Plan a slew: validate, merge, narrow rings, check a path exists, set heights, check the
/// guarantee, certify it for the actuation, find saddles, build the law.
///
/// Merging never refuses a feasible input: when the merged zones hold the start or the target,
/// leave no path, grow past a hemisphere or do not certify, the zones are planned unmerged with
/// their rings narrowed until no influence regions meet ([`merge::separated`]: no overlap, so no
/// trap of Fig. 2.8), and that plan is used, with warnings, when it does better (it is planned,
/// or it certifies).
pub fn plan(spec: &SlewSpec) -> Result<SlewPlan, PlanError> {
    let merged = plan_once(spec);
    if !spec.merge || !any_zones_meet(spec) {
        return merged;
    }
    let certifies = |p: &SlewPlan| !matches!(&p.report.certificate, Some(c) if !c.holds());
    let merged_fails = match &merged {
        Ok(p) => !certifies(p),
        Err(e) => e.is_from_merging(),
    };
    if !merged_fails {
        return merged;
    }
    let Some((zones, notes)) = merge::separated(&spec.zones) else {
        return merged.map_err(|e| PlanError::Merged(Box::new(e)));
    };
    let separate = plan_once(&SlewSpec {
        merge: false,
        zones,
        ..spec.clone()
    });
    let explain = |mut p: SlewPlan, why: String| {
        let mut lead = vec![why];
        lead.extend(notes.iter().cloned());
        lead.append(&mut p.report.warnings);
        p.report.warnings = lead;
        p
    };
    match (merged, separate) {
        (Err(e), Ok(p)) => Ok(explain(
            p,
            format!("with merged zones: {e}; the zones were planned unmerged, with narrower rings, instead"),
        )),
        (Err(e), Err(_)) => Err(PlanError::Merged(Box::new(e))),
        (Ok(_), Ok(p)) if certifies(&p) => Ok(explain(
            p,
            "the merged zones do not certify; the unmerged zones, with narrower rings, do".into(),
        )),
        (merged, _) => merged,
    }
}

/// True when some two zones' influence regions meet, so that merging changes anything.
fn any_zones_meet(spec: &SlewSpec) -> bool {
    let z = &spec.zones;
    (0..z.len()).any(|i| (i + 1..z.len()).any(|j| influences_meet(&z[i].region, &z[j].region)))
}

impl PlanError {
    /// True for the errors a merged zone can cause where its members would not.
    fn is_from_merging(&self) -> bool {
        matches!(
            self,
            PlanError::StartInside { index: None, .. }
                | PlanError::TargetInside { index: None, .. }
                | PlanError::MergeTooLarge { .. }
                | PlanError::NoPath
        )
    }
}

/// The escape axis at the antipode: the normal of the great circle through n_ref that keeps
/// farthest from the zones' influence caps (candidates every 5°).
fn antipode_axis(law: &KeepOutLaw) -> Unit<Vector3<f64>> {
    let target = law.target.into_inner();
    let (e1, e2) = saddle::tangent_basis(&target);
    let clearance = |normal: &Vector3<f64>| {
        law.zones
            .iter()
            .map(|z| {
                let (centre, _, influence) = z.region.bounding_caps();
                centre.dot(normal).abs().min(1.0).asin() - influence
            })
            .fold(f64::INFINITY, f64::min)
    };
    (0..36)
        .map(|k| {
            let a = (k as f64 * 5.0).to_radians();
            e1 * a.cos() + e2 * a.sin()
        })
        .max_by(|a, b| clearance(a).total_cmp(&clearance(b)))
        .map(Unit::new_normalize)
        .unwrap_or(Unit::new_normalize(e1))
}

/// A zone's name as a law holds it: the user's names passed `check_zones`; a merged zone's
/// (its members' names joined) is cut at a character boundary to fit.
fn fitted_name(name: &str) -> ArrayString<ZONE_NAME_LEN> {
    let mut fitted = ArrayString::new();
    for c in name.chars() {
        if fitted.try_push(c).is_err() {
            break;
        }
    }
    fitted
}

/// [`plan`] for the zones as the spec gives them (merged when it says so).
fn plan_once(spec: &SlewSpec) -> Result<SlewPlan, PlanError> {
    let cx = Context::new(spec);
    let mut report = PlanReport::default();
    cx.check_zones()?;
    let mut planned = merge::merge_intersecting(&cx, &mut report)?;
    narrow_rings_holding_target(&mut planned, &cx.target, &mut report);
    let regions0: Vec<Region> = planned.iter().map(|z| z.region).collect();
    if !path_exists(&regions0, &cx.n0, &cx.target) {
        return Err(PlanError::NoPath);
    }

    let g_min = heights::least_distance_terms(&cx, &planned);
    let heights = heights::solve_heights(&cx, &mut planned, &g_min, &mut report);
    if planned.len() > MAX_ZONES {
        return Err(PlanError::TooManyZones {
            count: planned.len(),
        });
    }
    let mut zones = ArrayVec::new();
    for (z, &h) in planned.iter().zip(&heights) {
        zones.push(Zone {
            name: fitted_name(&z.name),
            region: z.region,
            height: h,
            motion: z.motion,
        });
    }
    let mut law = KeepOutLaw {
        k_r: spec.k_r,
        k_w: spec.k_w,
        body_axis: spec.body_axis,
        target: spec.target,
        zones,
        escape: None,
        gradient_sign: GradientSign::Derived,
    };
    let v0 = cx.kinetic() + spec.k_r * law.potential_at(&cx.n0, 0.0);
    report.v0 = v0;
    heights::check_guarantee(&cx, &law, &g_min, &mut report);
    let v_in = report
        .heights
        .iter()
        .map(|h| h.2)
        .fold(f64::INFINITY, f64::min);
    report.saddles = saddle::find(&law, 0.0);
    let antipode = -spec.target.into_inner();
    let antipode_free = law.zones.iter().all(|z| !z.region.contains(&antipode));
    if let Some(act) = &spec.actuation {
        let mut escape_points: Vec<Vector3<f64>> = report
            .saddles
            .iter()
            .map(|s| s.direction.into_inner())
            .collect();
        escape_points.push(antipode);
        report.certificate = Some(certify::certify(&cx, &law, v0, act, &escape_points));
    }

    for s in report.saddles.iter().filter(|s| s.stable) {
        report.warnings.push(format!(
            "a stable spurious equilibrium at {:?} (near `{}`): a slew can stop there",
            s.direction.into_inner().as_slice(),
            law.zones[s.zone].name
        ));
    }
    if let Some((max_torque, radius)) = spec.escape {
        let saddles = ArrayVec::try_from(report.saddles.as_slice()).map_err(|_| {
            PlanError::TooManySaddles {
                count: report.saddles.len(),
            }
        })?;
        law.escape = Some(Escape {
            max_torque,
            radius,
            saddles,
            gate: v0,
            antipode: antipode_free.then(|| Antipode {
                axis: antipode_axis(&law),
                gate: v_in.min((1.0 + spec.height_margin) * v0),
            }),
        });
    } else if zone::angle_between(&cx.n0, &-cx.target) < 1e-3 {
        report.warnings.push(
            "the start is at the antipode of the target and `escape` is off: the law asks for no torque there"
                .into(),
        );
    }
    Ok(SlewPlan { law, report })
}
