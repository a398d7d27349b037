//! The `[keepout]` section: zones for a slew (chapter 2), validated and planned.
//!
//! ```toml
//! [keepout]
//! merge = true            # replace intersecting zones by enclosing ellipses (default)
//! height_margin = 0.25    # ε of the height rule (keepout::plan)
//! escape = true           # the saddle-escape torque M_add (default on)
//! escape_torque = 5e-3    # its largest |M_add|, N·m (default: the worked example's 5e-3), or
//!                         # "auto": the planner picks it, as it does `[controller] k_r` and
//!                         # `k_w` set to "auto" (keepout::plan::gains: the fastest that certify)
//! escape_radius_deg = 5   # d, where it acts (default 5°)
//! allow_uncertified = false  # fly a slew the planner cannot certify, with a warning
//! knowledge_bound_deg = 0.5  # δ for estimated knowledge: each zone is planned grown by δ
//!                            # (omitted: derived from the estimator, knowledge_bound::derived_bound)
//!
//! [[keepout.zones]]
//! name = "sun"
//! kind = "cone"           # axis, half_angle_deg, influence_deg
//! axis = [1, 0, 0]
//! half_angle_deg = 15
//! influence_deg = 25
//! # height = 3.0                  # explicit H instead of the rule
//! # rotation_axis = [0, 0, 1]     # a moving zone, turning uniformly
//! # rotation_rate_deg_s = 1.14e-5
//!
//! [[keepout.zones]]
//! kind = "ellipse"        # focus1, focus2, size_deg (A), influence_deg (B)
//! ```

use super::controller::GainValue;
use super::{positive, vector, Locator};
use crate::control::{Control, Slew};
use crate::error::ScenarioError;
use lyra_controller::keepout::plan::gains::{plan_with_gains, Gain, GainError, GainRequest};
use lyra_controller::keepout::plan::{Actuation, PlanError, SlewSpec, ZoneSpec};
use lyra_controller::keepout::{Region, ZoneMotion};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Unit, Vector3};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct KeepoutFile {
    #[serde(default = "default_true")]
    merge: bool,
    #[serde(default = "default_margin")]
    height_margin: f64,
    #[serde(default = "default_true")]
    escape: bool,
    #[serde(default = "default_escape_torque")]
    escape_torque: GainValue,
    #[serde(default = "default_escape_radius")]
    escape_radius_deg: f64,
    #[serde(default)]
    allow_uncertified: bool,
    /// δ, deg: the attitude knowledge error the guarantee allows for (estimated knowledge).
    pub(super) knowledge_bound_deg: Option<f64>,
    #[serde(default)]
    zones: Vec<ZoneFile>,
}

fn default_true() -> bool {
    true
}
fn default_margin() -> f64 {
    0.25
}
fn default_escape_torque() -> GainValue {
    GainValue::Number(5e-3)
}
fn default_escape_radius() -> f64 {
    5.0
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum ZoneKind {
    Cone,
    Ellipse,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ZoneFile {
    name: Option<String>,
    kind: ZoneKind,
    axis: Option<[f64; 3]>,
    half_angle_deg: Option<f64>,
    focus1: Option<[f64; 3]>,
    focus2: Option<[f64; 3]>,
    size_deg: Option<f64>,
    influence_deg: f64,
    height: Option<f64>,
    rotation_axis: Option<[f64; 3]>,
    rotation_rate_deg_s: Option<f64>,
}

/// A keep-out zone as a star-tracker exclusion names it: its name and, for a cone, its axis at
/// t = 0 and its motion (an ellipse has no one direction).
pub(super) struct ZoneDirection {
    pub name: String,
    pub cone: Option<(Vector3<f64>, Option<ZoneMotion>)>,
}

/// The zones of `file` as exclusions see them, in file order (a zone the slew's validation
/// refuses is refused there, by field; here it has no direction).
pub(super) fn zone_directions(file: Option<&KeepoutFile>) -> Vec<ZoneDirection> {
    file.map_or(&[][..], |k| &k.zones[..])
        .iter()
        .enumerate()
        .map(|(i, z)| {
            let motion = match (z.rotation_axis, z.rotation_rate_deg_s) {
                (Some(a), Some(rate)) => ZoneMotion::new(vector(a), rate.to_radians()).ok(),
                _ => None,
            };
            ZoneDirection {
                name: z.name.clone().unwrap_or_else(|| format!("zone{}", i + 1)),
                cone: match (z.kind, z.axis) {
                    (ZoneKind::Cone, Some(a)) if vector(a).norm() > 1e-9 => {
                        Some((vector(a), motion))
                    }
                    _ => None,
                },
            }
        })
        .collect()
}

/// The spacecraft as the certificate sees it.
pub(super) struct Craft {
    /// The controller's J, kg·m².
    pub inertia: Matrix3<f64>,
    /// The wheels and the control period.
    pub actuation: Actuation,
}

/// What the slew needs from the rest of the scenario.
pub(super) struct Setup<'a> {
    /// (k_r, k_ω), each a value or "auto".
    pub gains: (Gain, Gain),
    pub body_axis: [f64; 3],
    /// The target's field name and value.
    pub target: (&'static str, Vector3<f64>),
    pub start: Attitude,
    pub w0: Vector3<f64>,
    pub craft: Craft,
    pub duration: f64,
    /// Estimated knowledge: the sensors, and δ derived from the estimator with every tracker
    /// that has an exclusion counted blinded.
    pub knowledge: Option<(
        &'a super::KnowledgeSpec,
        &'a crate::knowledge_bound::DerivedBound,
    )>,
}

fn zone(loc: &Locator, i: usize, z: &ZoneFile) -> Result<ZoneSpec, ScenarioError> {
    let f = |name: &str| format!("keepout.zones[{i}].{name}");
    let name = z.name.clone().unwrap_or_else(|| format!("zone{}", i + 1));
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(loc.error(
            &f("name"),
            format!("{name:?} must be letters, digits and underscores (it names a column)"),
        ));
    }
    let unit = |field: &str, v: [f64; 3]| -> Result<Vector3<f64>, ScenarioError> {
        let u = vector(v);
        if u.norm() < 1e-9 {
            Err(loc.error(&f(field), format!("{v:?} has zero length")))
        } else {
            Ok(u)
        }
    };
    let need = |field: &str, v: Option<f64>| -> Result<f64, ScenarioError> {
        v.ok_or_else(|| {
            loc.error(
                &f("kind"),
                format!("a {:?} zone needs `{field}`", z.kind).to_lowercase(),
            )
        })
    };
    let refuse = |field: &str, present: bool| -> Result<(), ScenarioError> {
        if present {
            Err(loc.error(
                &f(field),
                format!("a {:?} zone does not use `{field}`", z.kind).to_lowercase(),
            ))
        } else {
            Ok(())
        }
    };
    let influence = z.influence_deg;
    let region = match z.kind {
        ZoneKind::Cone => {
            refuse("focus1", z.focus1.is_some())?;
            refuse("focus2", z.focus2.is_some())?;
            refuse("size_deg", z.size_deg.is_some())?;
            let axis = unit(
                "axis",
                z.axis
                    .ok_or_else(|| loc.error(&f("kind"), "a cone zone needs `axis`".into()))?,
            )?;
            let alpha = need("half_angle_deg", z.half_angle_deg)?;
            if !(alpha > 0.0 && alpha < 180.0) {
                return Err(loc.error(&f("half_angle_deg"), format!("{alpha} must be in (0, 180)")));
            }
            if !(influence > alpha && influence < 180.0) {
                return Err(loc.error(
                    &f("influence_deg"),
                    format!("{influence} must exceed half_angle_deg = {alpha} and be below 180"),
                ));
            }
            Region::cone(axis, alpha.to_radians(), influence.to_radians())
                .map_err(|e| loc.error(&f("kind"), e.to_string()))?
        }
        ZoneKind::Ellipse => {
            refuse("axis", z.axis.is_some())?;
            refuse("half_angle_deg", z.half_angle_deg.is_some())?;
            let f1 = unit(
                "focus1",
                z.focus1.ok_or_else(|| {
                    loc.error(&f("kind"), "an ellipse zone needs `focus1`".into())
                })?,
            )?;
            let f2 = unit(
                "focus2",
                z.focus2.ok_or_else(|| {
                    loc.error(&f("kind"), "an ellipse zone needs `focus2`".into())
                })?,
            )?;
            let size = need("size_deg", z.size_deg)?;
            let d = f1
                .normalize()
                .cross(&f2.normalize())
                .norm()
                .atan2(f1.normalize().dot(&f2.normalize()))
                .to_degrees();
            if !(d > 1e-6 && d < 180.0 - 1e-6) {
                return Err(loc.error(
                    &f("focus2"),
                    format!(
                        "the foci are {d:.6}° apart: they must be neither coincident nor antipodal"
                    ),
                ));
            }
            if size.is_nan() || size <= d {
                return Err(loc.error(
                    &f("size_deg"),
                    format!("{size} must exceed the distance between the foci, {d:.4}°"),
                ));
            }
            if !(influence > size && influence < 360.0 - d) {
                return Err(loc.error(
                    &f("influence_deg"),
                    format!(
                        "{influence} must exceed size_deg = {size} and be below 360° − {d:.4}°"
                    ),
                ));
            }
            Region::ellipse(f1, f2, size.to_radians(), influence.to_radians())
                .map_err(|e| loc.error(&f("kind"), e.to_string()))?
        }
    };
    let height = match z.height {
        Some(h) => Some(positive(loc, &f("height"), h)?),
        None => None,
    };
    let motion = match (z.rotation_axis, z.rotation_rate_deg_s) {
        (None, None) => None,
        (Some(a), Some(rate)) => Some(
            ZoneMotion::new(unit("rotation_axis", a)?, rate.to_radians())
                .map_err(|e| loc.error(&f("rotation_rate_deg_s"), e.to_string()))?,
        ),
        _ => {
            return Err(loc.error(
                &f("rotation_axis"),
                "a moving zone needs both `rotation_axis` and `rotation_rate_deg_s`".into(),
            ))
        }
    };
    Ok(ZoneSpec {
        name,
        region,
        height,
        motion,
    })
}

/// Validate the zones and plan the slew.
pub(super) fn build(
    loc: &Locator,
    file: Option<&KeepoutFile>,
    setup: Setup,
) -> Result<Control, ScenarioError> {
    let empty = KeepoutFile {
        merge: true,
        height_margin: default_margin(),
        escape: true,
        escape_torque: default_escape_torque(),
        escape_radius_deg: default_escape_radius(),
        allow_uncertified: false,
        knowledge_bound_deg: None,
        zones: Vec::new(),
    };
    let k = file.unwrap_or(&empty);
    let body_axis = Unit::try_new(vector(setup.body_axis), 1e-9).ok_or_else(|| {
        loc.error(
            "reference.body_axis",
            format!("{:?} has zero length", setup.body_axis),
        )
    })?;
    let (target_field, target) = setup.target;
    let target = Unit::try_new(target, 1e-9)
        .ok_or_else(|| loc.error(target_field, format!("{target:?} has zero length")))?;
    if !(k.height_margin.is_finite() && k.height_margin >= 0.0) {
        return Err(loc.error(
            "keepout.height_margin",
            format!("{} must be zero or positive", k.height_margin),
        ));
    }
    let d = k.escape_radius_deg;
    if !(d > 0.0 && d < 90.0) {
        return Err(loc.error(
            "keepout.escape_radius_deg",
            format!("{d} must be in (0, 90)"),
        ));
    }
    let escape = if k.escape {
        let torque = match k.escape_torque.gain() {
            Gain::Given(m) => Gain::Given(positive(loc, "keepout.escape_torque", m)?),
            Gain::Auto => Gain::Auto,
        };
        Some((torque, d.to_radians()))
    } else {
        None
    };
    let mut names = std::collections::HashSet::new();
    let mut zones = Vec::new();
    for (i, z) in k.zones.iter().enumerate() {
        let spec = zone(loc, i, z)?;
        if !names.insert(spec.name.clone()) {
            return Err(loc.error(
                &format!("keepout.zones[{i}].name"),
                format!("{:?} is already used by another zone", spec.name),
            ));
        }
        zones.push(spec);
    }
    if let Some(d) = k.knowledge_bound_deg {
        if !(d.is_finite() && (0.0..30.0).contains(&d)) {
            return Err(loc.error(
                "keepout.knowledge_bound_deg",
                format!("{d} must be at least 0 and under 30"),
            ));
        }
    }
    let request = GainRequest {
        k_r: setup.gains.0,
        k_w: setup.gains.1,
        escape,
    };
    let spec = SlewSpec {
        // Set by the gain request.
        k_r: 0.0,
        k_w: 0.0,
        escape: None,
        body_axis,
        target,
        zones: Vec::new(),
        start: setup.start,
        w0: setup.w0,
        inertia: setup.craft.inertia,
        merge: k.merge,
        height_margin: k.height_margin,
        duration: setup.duration,
        actuation: Some(setup.craft.actuation),
    };
    // The trackers' exclusions planned as zones of the slewed axis keep those trackers working
    // all the slew, and δ is derived with them counted: tried with each band of the trackers'
    // cones, widest first. Where no such plan can be made and certified, the slew is planned
    // without them, those trackers counted blinded.
    let taken: Vec<String> = zones.iter().map(|z| z.name.clone()).collect();
    let mut attempt = None;
    for band in super::tracker_zones::INFLUENCE_BANDS {
        let Some((known, _)) = setup.knowledge else {
            break;
        };
        let tz = super::tracker_zones::tracker_zones(
            &known.trackers,
            &body_axis,
            &setup.start,
            &target,
            setup.duration,
            band,
            &taken,
        );
        if tz.kept_clear.is_empty() {
            continue;
        }
        let derived = crate::knowledge_bound::derived_bound(
            &crate::knowledge_bound::Sensors {
                gyro: &known.gyro,
                trackers: &known.trackers,
                attitude_sigma: known.attitude_sigma,
                bias_sigma: known.bias_sigma,
                kept_clear: &tz.kept_clear,
            },
            setup.duration,
        )
        .map_err(|e| loc.error("estimator", format!("deriving the knowledge bound: {e}")))?;
        let mut with = zones.clone();
        with.extend(tz.zones);
        attempt = plan_slew(loc, k, &spec, &request, with, Some(&derived), target_field)
            .ok()
            .filter(|p| p.certified);
        if attempt.is_some() {
            break;
        }
    }
    let done = match attempt {
        Some(done) => done,
        None => plan_slew(
            loc,
            k,
            &spec,
            &request,
            zones,
            setup.knowledge.map(|(_, d)| d),
            target_field,
        )?,
    };
    Ok(Control::Slew(Box::new(Slew {
        law: done.planned.law,
        report: done.planned.report,
        user_zones: done.zones,
        saddle_radius: k.escape_radius_deg.to_radians(),
        knowledge_bound: done.knowledge_bound,
        knowledge_derivation: done.derivation,
        gains: done.gains,
    })))
}

/// A slew planned: the plan, its gains, δ and its derivation, the zones the monitors watch
/// (as given), and whether the certificate holds.
struct Planned {
    planned: lyra_controller::keepout::plan::SlewPlan,
    gains: lyra_controller::keepout::plan::gains::ChosenGains,
    knowledge_bound: Option<f64>,
    derivation: Option<crate::knowledge_bound::DerivedBound>,
    zones: Vec<ZoneSpec>,
    certified: bool,
}

/// Plan `spec` around `zones`. With estimated knowledge the certificate keeps the axis the law
/// steers (the estimate's) δ out of every zone: each is planned inflated by δ (the file's, or
/// `derived`), and the monitors watch the true axis against the zones as given. An uncertified
/// slew is refused unless `keepout.allow_uncertified`.
fn plan_slew(
    loc: &Locator,
    k: &KeepoutFile,
    spec: &SlewSpec,
    request: &GainRequest,
    zones: Vec<ZoneSpec>,
    derived: Option<&crate::knowledge_bound::DerivedBound>,
    target_field: &'static str,
) -> Result<Planned, ScenarioError> {
    let knowledge_bound = match k.knowledge_bound_deg {
        None => derived.map(|b| b.delta_rad),
        Some(d) => Some(d.to_radians()),
    };
    let mut planned_zones = zones.clone();
    if let Some(delta) = knowledge_bound.filter(|d| *d > 0.0) {
        for (i, z) in planned_zones.iter_mut().enumerate() {
            z.region = z.region.inflated(delta).map_err(|e| {
                loc.error(
                    &format!("keepout.zones[{i}]"),
                    format!("inflated by keepout.knowledge_bound_deg: {e}"),
                )
            })?;
        }
    }
    let spec = SlewSpec {
        zones: planned_zones,
        ..spec.clone()
    };
    let (mut planned, gains) = plan_with_gains(&spec, request).map_err(|e| {
        let field = match &e {
            GainError::Plan(PlanError::Zone { index, .. }) => format!("keepout.zones[{index}]"),
            GainError::Plan(PlanError::StartInside { .. }) => "initial.attitude".into(),
            GainError::Plan(PlanError::TargetInside { .. }) => target_field.into(),
            GainError::Plan(PlanError::MergeTooLarge { .. }) => "keepout.merge".into(),
            GainError::Plan(
                PlanError::NoPath
                | PlanError::Merged(_)
                | PlanError::TooManyZones { .. }
                | PlanError::TooManySaddles { .. },
            ) => "keepout.zones".into(),
            GainError::Binding { .. } => "keepout".into(),
        };
        loc.error(&field, e.to_string())
    })?;
    let mut certified = true;
    if let Some(c) = planned.report.certificate.as_ref().filter(|c| !c.holds()) {
        certified = false;
        let reasons: Vec<String> = c.failures.iter().map(|f| f.to_string()).collect();
        if !k.allow_uncertified {
            return Err(loc.error(
                "keepout",
                format!(
                    "the slew cannot be certified to stay out of the zones in the sampled, saturating loop: {}. Set `keepout.allow_uncertified = true` to fly it anyway",
                    reasons.join("; ")
                ),
            ));
        }
        for r in reasons {
            planned
                .report
                .warnings
                .push(format!("not certified (allow_uncertified): {r}"));
        }
    }
    Ok(Planned {
        planned,
        gains,
        knowledge_bound,
        derivation: derived.filter(|_| k.knowledge_bound_deg.is_none()).cloned(),
        zones,
        certified,
    })
}
