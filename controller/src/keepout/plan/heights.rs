//! The height rule (module docs of `plan`): `k_r g_min,i (1 + H_i) = (1 + ε) V(0)`, solved by
//! fixed-point iteration, and the guarantee it gives, with the safe time for moving zones.

use super::geometry::{distance_lower_bound, narrowed, ring_angle};
use super::{Context, PlanReport, ZoneSpec, MIN_HEIGHT};
use crate::keepout::zone::{cubic, Region};
use crate::keepout::KeepOutLaw;
use core::f64::consts::PI;

/// `g_min,i = 1 − cos d_i`, d_i the least angular distance from n_ref to zone i over the run.
pub(super) fn least_distance_terms(cx: &Context, planned: &[ZoneSpec]) -> Vec<f64> {
    planned
        .iter()
        .map(|z| {
            cx.samples
                .iter()
                .map(|&t| {
                    1.0 - distance_lower_bound(&cx.region_at(z, t), &cx.target)
                        .min(PI)
                        .cos()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// The heights by the rule. When the fixed point does not converge (a start deep in a ring),
/// the rings holding the start are narrowed to put it on their edge, with a warning, and the
/// rule is solved again; explicit heights are kept as given.
pub(super) fn solve_heights(
    cx: &Context,
    planned: &mut [ZoneSpec],
    g_min: &[f64],
    report: &mut PlanReport,
) -> Vec<f64> {
    if let Some(h) = fixed_point(cx, planned, g_min) {
        return h;
    }
    for z in planned.iter_mut() {
        if z.height.is_some() || z.region.lambda(&cx.n0) >= 1.0 {
            continue;
        }
        let old = z.region;
        z.region = narrowed(&old, &cx.n0, 1.0);
        report.warnings.push(format!(
            "the start lies deep in the influence ring of `{}`: its ring was narrowed from {:.2}° to {:.2}° so the height rule has a solution",
            z.name,
            ring_angle(&old).to_degrees(),
            ring_angle(&z.region).to_degrees()
        ));
    }
    fixed_point(cx, planned, g_min).unwrap_or_else(|| {
        planned
            .iter()
            .map(|z| z.height.unwrap_or(MIN_HEIGHT))
            .collect()
    })
}

/// `s = Σ c_j H_j(s)` with `H_i(s) = (1 + ε)(K/k_r + g0 (1 + s))/g_min,i − 1`, iterated.
fn fixed_point(cx: &Context, planned: &[ZoneSpec], g_min: &[f64]) -> Option<Vec<f64>> {
    let spec = cx.spec;
    let eps = spec.height_margin;
    let kinetic = cx.kinetic();
    let g0 = 1.0 - cx.n0.dot(&cx.target);
    let c: Vec<f64> = planned
        .iter()
        .map(|z| cubic(1.0, z.region.lambda(&cx.n0)).0)
        .collect();
    let heights_for = |s: f64| -> Vec<f64> {
        planned
            .iter()
            .zip(g_min)
            .map(|(z, gm)| {
                z.height.unwrap_or_else(|| {
                    ((1.0 + eps) * (kinetic / spec.k_r + g0 * (1.0 + s)) / gm - 1.0).max(MIN_HEIGHT)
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
}

/// Each zone's least V inside, `k_r g_min (1 + H)`, against V(0) (a warning where it is not
/// above), and for moving zones the safe time `t_safe = (min V_in − V(0)) / Σ 3 k_r H ω_z m/w`.
pub(super) fn check_guarantee(
    cx: &Context,
    law: &KeepOutLaw,
    g_min: &[f64],
    report: &mut PlanReport,
) {
    let spec = cx.spec;
    let v0 = report.v0;
    let mut explicit_bound = 0.0;
    for (z, gm) in law.zones.iter().zip(g_min) {
        let h = z.height;
        let v_in = spec.k_r * gm * (1.0 + h);
        if v_in <= v0 {
            report.warnings.push(format!(
                "zone `{}`: its height {h} gives V inside ≥ {v_in:.3e} J, not above V(0) = {v0:.3e} J; the slew is not guaranteed to stay out",
                z.name
            ));
        }
        report.heights.push((z.name.to_string(), h, v_in));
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
}
