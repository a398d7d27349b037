//! Merging (module docs of `plan`): every cluster of zones with the same motion whose influence
//! caps intersect becomes one enclosing spherical ellipse, until no two caps intersect. Its
//! tighter alternative, [`separated`], keeps the zones and narrows their rings instead.

use super::geometry::{area_fraction, enclose, influences_meet, RING_KEEP};
use super::{Context, MergedZone, PlanError, PlanReport, ZoneSpec};
use crate::keepout::screen::ScreenedRegion;
use crate::keepout::zone::{angle_between, Region};

/// The zones to plan with: the user's, with intersecting clusters merged when `merge` is on
/// (otherwise each intersection gets a warning). A merged zone must leave the start and the
/// target outside; one of more than twice its members' area gets a warning.
pub(super) fn merge_intersecting(
    cx: &Context,
    report: &mut PlanReport,
) -> Result<Vec<ZoneSpec>, PlanError> {
    let spec = cx.spec;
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
        let described = format!("{} (merging {names:?})", merged.name);
        cx.check_start(None, &described, &region)?;
        cx.check_target(None, &described, &merged)?;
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
        let members_screened: Vec<ScreenedRegion> = cluster
            .iter()
            .map(|&i| ScreenedRegion::new(spec.zones[i].region))
            .collect();
        let merged_screened = ScreenedRegion::new(z.region);
        let area = area_fraction(|x| merged_screened.contains(x));
        // The members lie inside the zone that encloses them, so only points inside it can be
        // in their union.
        let union = area_fraction(|x| {
            merged_screened.contains(x) && members_screened.iter().any(|r| r.contains(x))
        });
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
    Ok(planned)
}

/// The zones with their rings narrowed until no two influence caps meet, so that no stable
/// spurious equilibrium forms where they would overlap (Fig. 2.8) and nothing needs merging.
///
/// For two fixed cones a, b with axes δ apart and `α_a + α_b < δ`, both ring widths are scaled
/// by `s = 0.9 (δ − α_a − α_b)/(w_a + w_b)`, which leaves `β_a + β_b < δ`. None when a pair
/// that meets is not two fixed cones with that room. Each narrowing is returned as a message.
pub(super) fn separated(zones: &[ZoneSpec]) -> Option<(Vec<ZoneSpec>, Vec<String>)> {
    let mut out = zones.to_vec();
    let mut notes = Vec::new();
    loop {
        let pair = (0..out.len())
            .flat_map(|a| (a + 1..out.len()).map(move |b| (a, b)))
            .find(|&(a, b)| influences_meet(&out[a].region, &out[b].region));
        let Some((a, b)) = pair else {
            return Some((out, notes));
        };
        let (
            Region::Cone {
                axis: ha,
                alpha: aa,
                beta: ba,
            },
            Region::Cone {
                axis: hb,
                alpha: ab,
                beta: bb,
            },
        ) = (out[a].region, out[b].region)
        else {
            return None;
        };
        let room = angle_between(&ha, &hb) - aa - ab;
        if out[a].motion.is_some() || out[b].motion.is_some() || room <= 0.0 {
            return None;
        }
        let scale = RING_KEEP * room / ((ba - aa) + (bb - ab));
        for (i, axis, alpha, beta) in [(a, ha, aa, ba), (b, hb, ab, bb)] {
            let beta_new = alpha + (beta - alpha) * scale;
            out[i].region = Region::cone(axis.into_inner(), alpha, beta_new).ok()?;
            notes.push(format!(
                "the ring of `{}` was narrowed from {:.2}° to {:.2}° so that no influence regions meet",
                out[i].name,
                (beta - alpha).to_degrees(),
                (beta_new - alpha).to_degrees()
            ));
        }
    }
}
