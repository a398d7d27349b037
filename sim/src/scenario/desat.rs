//! Chapter 4's sections of a scenario: `[desaturation]`, `[orbit]`, `[sun]` and the
//! `[[panel]]`s (the rest is every scenario's: `[spacecraft]`, `[[wheels]]`, `[controller]`,
//! `[initial]`, `plant`).
//!
//! A desaturation scenario has no `[reference]`: the planner is its reference. Its length is
//! `duration` (s) or `orbits` (orbital periods).

use super::locator::{positive, vector, Locator};
use super::orbit::{earth_orbit, OrbitFile};
use super::sun::SunFile;
use crate::desat::Desaturation;
use crate::error::ScenarioError;
use lyra_controller::figure::Figure;
use lyra_controller::guidance::desaturation::{Method, Settings, Spacecraft};
use lyra_controller::solar_pressure::{
    Panel, PanelError, TwoPanelModel, SOLAR_FLUX, SPEED_OF_LIGHT,
};
use lyra_plant::env::orbit::EarthOrbit;
use nalgebra::Matrix3;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PanelFile {
    area: f64,
    centre: [f64; 3],
    normal: [f64; 3],
    reflectivity: f64,
    specular: f64,
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum MethodName {
    Exact,
    Approximate,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DesatFile {
    theta_max_deg: f64,
    method: MethodName,
    #[serde(default)]
    target: [f64; 3],
    #[serde(default = "default_regime")]
    regime_radius: f64,
    #[serde(default = "default_replan")]
    replan_period: f64,
    #[serde(default)]
    high_orbit_bias: f64,
    #[serde(default = "default_guard")]
    singular_guard_deg: f64,
    #[serde(default)]
    eclipse: bool,
    #[serde(default = "yes")]
    gravity_gradient: bool,
    /// δ for estimated knowledge: the Sun limit θ_max + 0.1° is widened by it, deg.
    knowledge_bound_deg: Option<f64>,
}

fn default_regime() -> f64 {
    1.5e7
}

fn default_replan() -> f64 {
    40_000.0
}

fn default_guard() -> f64 {
    10.0
}

fn yes() -> bool {
    true
}

/// The file's chapter-4 sections, as serde read them.
pub(super) struct DesatSections<'a> {
    pub(super) desaturation: &'a DesatFile,
    pub(super) orbit: Option<&'a OrbitFile>,
    pub(super) sun: Option<&'a SunFile>,
    pub(super) panels: &'a [PanelFile],
}

/// The keys of the desaturation scenario's earlier form, each with what replaced it: a file
/// that still has one is refused naming the new keys.
const OLD_FORM: [(&str, &str); 4] = [
    (
        "wheels",
        "is one table: give each wheel as its own [[wheels]] entry with `axis`, `axial_inertia`, `max_torque`, `max_momentum` and its initial momentum `momentum0`, as in every scenario",
    ),
    (
        "record_period",
        "is gone: give `control_period` (s) and space the records with [output] every",
    ),
    (
        "spacecraft.rate_deg_s",
        "is gone: the start goes in [initial] (`attitude`, `w_deg_s`), as in every scenario",
    ),
    (
        "integrator.kind",
        "\"adaptive\" is gone: give [integrator] kind = \"dopri5\" or \"rk4\", as in every scenario",
    ),
];

/// Refuses a desaturation scenario in its earlier form (a `[wheels]` table with
/// `initial_momentum`, `record_period`, …), naming the key and what replaces it.
pub(super) fn refuse_old_form(text: &str, loc: &Locator) -> Result<(), ScenarioError> {
    let Ok(table) = toml::de::DeTable::parse(text) else {
        return Ok(());
    };
    let table = table.get_ref();
    if !table.contains_key("desaturation") {
        return Ok(());
    }
    let get = |path: &str| {
        let mut parts = path.split('.');
        let first = table.get(parts.next()?)?;
        parts.try_fold(first, |v, key| v.get_ref().as_table()?.get(key))
    };
    for (key, message) in OLD_FORM {
        let old = match get(key) {
            None => false,
            Some(v) => match key {
                "wheels" => v.get_ref().as_table().is_some(),
                "integrator.kind" => v.get_ref().as_str() == Some("adaptive"),
                _ => true,
            },
        };
        if old {
            return Err(loc.error(key, format!("(the earlier desaturation form) {message}")));
        }
    }
    Ok(())
}

/// The most control samples a run may take: 2⁵³, past which the clock's sample times
/// t_k = k·control_period no longer tell consecutive samples apart in f64.
const MAX_SAMPLES: f64 = 9_007_199_254_740_992.0;

/// The run's length: `duration` (s), or `orbits` (orbital periods) of a desaturation run; at
/// most [`MAX_SAMPLES`] control periods.
/// The note for a re-plan period shorter than the control period: the guidance re-plans only
/// at control samples, so it re-plans at every one, the most it can.
pub(super) fn replan_note(desaturation: &Desaturation, control_period: f64) -> Option<String> {
    let replan = desaturation.settings.replan_period;
    (replan < control_period).then(|| {
        format!(
            "desaturation.replan_period = {} s is shorter than control_period = {} s: the plan is remade at every control sample, the most the guidance can",
            Figure(replan),
            Figure(control_period)
        )
    })
}

pub(super) fn duration(
    loc: &Locator,
    duration: Option<f64>,
    orbits: Option<f64>,
    orbit_period: Option<f64>,
    control_period: f64,
) -> Result<f64, ScenarioError> {
    let (field, length) = match (duration, orbits, orbit_period) {
        (Some(d), None, _) => ("duration", positive(loc, "duration", d)?),
        (None, Some(n), Some(period)) => ("orbits", positive(loc, "orbits", n)? * period),
        (None, Some(_), None) => {
            return Err(loc.error(
                "orbits",
                "counts the periods of a desaturation run's [orbit]; give duration (s)".into(),
            ))
        }
        (Some(_), Some(_), _) => {
            return Err(loc.error(
                "orbits",
                "give one of duration (s) or orbits, not both".into(),
            ))
        }
        (None, None, _) => return Err(loc.error("duration", "missing: the run's length, s".into())),
    };
    // Both are finite and positive: the ratio is positive, and infinite only past the limit.
    let samples = length / control_period;
    if samples > MAX_SAMPLES {
        return Err(loc.error(
            field,
            format!(
                "{length:e} s is {samples:e} control periods of {control_period} s, more than 2^53: the clock could not tell its samples apart"
            ),
        ));
    }
    Ok(length)
}

/// The orbit of a desaturation run and its period, s.
pub(super) fn orbit(loc: &Locator, file: &OrbitFile) -> Result<(EarthOrbit, f64), ScenarioError> {
    let orbit = earth_orbit(loc, "orbit", file)?;
    let period = match orbit {
        EarthOrbit::Kepler(k) => k.period(),
        EarthOrbit::Circular(c) => std::f64::consts::TAU / c.mean_motion(),
    };
    Ok((orbit, period))
}

/// Chapter 4's sections, validated, for a spacecraft of inertia `inertia` (kg·m², principal:
/// the planner's models assume it).
pub(super) fn desaturation(
    loc: &Locator,
    sections: &DesatSections,
    inertia: &Matrix3<f64>,
) -> Result<Desaturation, ScenarioError> {
    let d = sections.desaturation;
    let Some(orbit_file) = sections.orbit else {
        return Err(loc.error(
            "orbit",
            "missing: a desaturation run needs its [orbit]".into(),
        ));
    };
    let Some(sun_file) = sections.sun else {
        return Err(loc.error("sun", "missing: a desaturation run needs its [sun]".into()));
    };
    let (orbit, orbit_period) = orbit(loc, orbit_file)?;
    let theta_max_deg = d.theta_max_deg;
    if !(theta_max_deg > 0.0 && theta_max_deg < 90.0) {
        return Err(loc.error(
            "desaturation.theta_max_deg",
            format!("{theta_max_deg} must be in (0, 90)"),
        ));
    }
    let pressure = SOLAR_FLUX / SPEED_OF_LIGHT;
    let mut panels = Vec::new();
    for (i, p) in sections.panels.iter().enumerate() {
        let panel = Panel::new(
            p.area,
            vector(p.centre),
            vector(p.normal),
            p.reflectivity,
            p.specular,
        )
        .map_err(|e| {
            let field = match &e {
                PanelError::Coefficient { field, .. } => field,
                PanelError::Normal(..) => "normal",
                PanelError::Value { field, .. } => field,
            };
            loc.error(&format!("panel[{i}].{field}"), e.to_string())
        })?;
        panels.push(panel);
    }
    let srp =
        TwoPanelModel::new(&panels, pressure).map_err(|e| loc.error("panel", e.to_string()))?;
    let spacecraft = Spacecraft::new(inertia, srp)
        .map_err(|e| loc.error("spacecraft.inertia", e.to_string()))?;
    let guard = d.singular_guard_deg;
    if !(guard > 0.0 && guard < 90.0) {
        return Err(loc.error(
            "desaturation.singular_guard_deg",
            format!("{guard} must be in (0, 90)"),
        ));
    }
    if d.high_orbit_bias < 0.0 {
        return Err(loc.error(
            "desaturation.high_orbit_bias",
            format!("{} must be ≥ 0", d.high_orbit_bias),
        ));
    }
    let settings = Settings {
        theta_max: theta_max_deg.to_radians(),
        method: match d.method {
            MethodName::Exact => Method::Exact,
            MethodName::Approximate => Method::Approximate,
        },
        target: vector(d.target),
        regime_radius: positive(loc, "desaturation.regime_radius", d.regime_radius)?,
        replan_period: positive(loc, "desaturation.replan_period", d.replan_period)?,
        high_orbit_bias: d.high_orbit_bias,
        singular_guard: guard.to_radians(),
        mu: lyra_plant::env::MU_EARTH,
    };
    let knowledge_bound = match d.knowledge_bound_deg {
        None => None,
        Some(b) if b.is_finite() && (0.0..30.0).contains(&b) => Some(b.to_radians()),
        Some(b) => {
            return Err(loc.error(
                "desaturation.knowledge_bound_deg",
                format!("{b} must be at least 0 and under 30"),
            ))
        }
    };
    Ok(Desaturation {
        knowledge_bound,
        knowledge_derivation: None,
        orbit_period,
        panels,
        sun: super::sun::sun_model(loc, sun_file)?,
        orbit,
        eclipse: d.eclipse,
        gravity_gradient: d.gravity_gradient,
        spacecraft,
        settings,
    })
}
