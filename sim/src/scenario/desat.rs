//! The file form of a desaturation scenario (chapter 4): a file with a `[desaturation]` table.

use super::attitude::{attitude, AttitudeFile};
use super::orbit::{earth_orbit, OrbitFile};
use super::{positive, validate_inertia, vector, Locator};
use crate::desat::DesatScenario;
use crate::error::ScenarioError;
use lyra_controller::guidance::desaturation::{Method, Settings, Spacecraft};
use lyra_controller::solar_pressure::{Panel, TwoPanelModel, SOLAR_FLUX, SPEED_OF_LIGHT};
use lyra_controller::{ThreeAxisLaw, Unwinding};
use nalgebra::Matrix3;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    /// Length, s; or `orbits`, in orbital periods.
    duration: Option<f64>,
    orbits: Option<f64>,
    #[serde(default = "default_record")]
    record_period: f64,
    #[serde(default = "yes")]
    plots: bool,
    spacecraft: SpacecraftFile,
    wheels: WheelsFile,
    controller: ControllerFile,
    panel: Vec<PanelFile>,
    sun: super::sun::SunFile,
    orbit: OrbitFile,
    desaturation: DesatFile,
    #[serde(default)]
    integrator: IntegratorFile,
}

fn default_record() -> f64 {
    600.0
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpacecraftFile {
    inertia: [[f64; 3]; 3],
    /// The attitude at t = 0 (default: the body axes along the inertial ones).
    #[serde(default)]
    attitude: AttitudeFile,
    #[serde(default)]
    rate_deg_s: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelsFile {
    /// Per-axis torque limit of the three body-axis wheels, N·m.
    max_torque: f64,
    /// H at t = 0, body axes, N·m·s.
    initial_momentum: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFile {
    k_q: f64,
    k_w: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PanelFile {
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
struct DesatFile {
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

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum IntegratorFile {
    /// Dormand–Prince 5(4) (the default).
    Adaptive {
        #[serde(default = "default_rtol")]
        rtol: f64,
        #[serde(default = "default_atol")]
        atol: f64,
        #[serde(default = "default_max_step")]
        max_step: f64,
    },
    /// Fixed-step RK4 (for cross-checks and the cost comparison).
    Rk4 { dt: f64 },
}

impl Default for IntegratorFile {
    fn default() -> Self {
        Self::Adaptive {
            rtol: default_rtol(),
            atol: default_atol(),
            max_step: default_max_step(),
        }
    }
}

fn default_rtol() -> f64 {
    1e-8
}

fn default_atol() -> f64 {
    1e-10
}

fn default_max_step() -> f64 {
    200.0
}

/// True when the TOML text is a desaturation scenario (has a `[desaturation]` table).
pub fn is_desaturation(text: &str) -> bool {
    toml::de::DeTable::parse(text)
        .map(|t| t.get_ref().contains_key("desaturation"))
        .unwrap_or(false)
}

/// Read and validate a desaturation scenario.
pub fn load(path: &Path) -> Result<DesatScenario, ScenarioError> {
    let text = super::read_file(path)?;
    from_toml(&text, &path.display().to_string())
}

/// Validate a desaturation scenario given as TOML text (`file` names it in errors).
pub fn from_toml(text: &str, file: &str) -> Result<DesatScenario, ScenarioError> {
    let loc = Locator::new(text, file)?;
    loc.reject_non_finite()?;
    let raw: File = toml::from_str(text).map_err(|e| loc.toml_error(&e))?;
    build(raw, &loc)
}

fn build(raw: File, loc: &Locator) -> Result<DesatScenario, ScenarioError> {
    let inertia = Matrix3::from_fn(|i, j| raw.spacecraft.inertia[i][j]);
    validate_inertia(&inertia)
        .map_err(|e| loc.error("spacecraft.inertia", e.to_string()).caused_by(e))?;
    let orbit = earth_orbit(loc, "orbit", &raw.orbit)?;
    let period = match orbit {
        lyra_plant::env::orbit::EarthOrbit::Kepler(k) => k.period(),
        lyra_plant::env::orbit::EarthOrbit::Circular(c) => std::f64::consts::TAU / c.mean_motion(),
    };
    let duration = match (raw.duration, raw.orbits) {
        (Some(d), None) => positive(loc, "duration", d)?,
        (None, Some(n)) => positive(loc, "orbits", n)? * period,
        _ => {
            return Err(loc.error(
                "duration",
                "give exactly one of duration (s) or orbits".into(),
            ))
        }
    };
    let record_period = positive(loc, "record_period", raw.record_period)?;
    let d = &raw.desaturation;
    let theta_max_deg = d.theta_max_deg;
    if !(theta_max_deg > 0.0 && theta_max_deg < 90.0) {
        return Err(loc.error(
            "desaturation.theta_max_deg",
            format!("{theta_max_deg} must be in (0, 90)"),
        ));
    }
    let pressure = SOLAR_FLUX / SPEED_OF_LIGHT;
    let mut panels = Vec::new();
    for (i, p) in raw.panel.iter().enumerate() {
        let panel = Panel::new(
            p.area,
            vector(p.centre),
            vector(p.normal),
            p.reflectivity,
            p.specular,
        )
        .map_err(|e| {
            let field = match &e {
                lyra_controller::solar_pressure::PanelError::Coefficient { field, .. } => field,
                lyra_controller::solar_pressure::PanelError::Normal(..) => "normal",
                lyra_controller::solar_pressure::PanelError::Value { field, .. } => field,
            };
            loc.error(&format!("panel[{i}].{field}"), e.to_string())
        })?;
        panels.push(panel);
    }
    let srp =
        TwoPanelModel::new(&panels, pressure).map_err(|e| loc.error("panel", e.to_string()))?;
    let spacecraft = Spacecraft::new(&inertia, srp)
        .map_err(|e| loc.error("spacecraft.inertia", e.to_string()))?;
    let settings = Settings {
        theta_max: theta_max_deg.to_radians(),
        method: match d.method {
            MethodName::Exact => Method::Exact,
            MethodName::Approximate => Method::Approximate,
        },
        target: vector(d.target),
        regime_radius: positive(loc, "desaturation.regime_radius", d.regime_radius)?,
        replan_period: positive(loc, "desaturation.replan_period", d.replan_period)?,
        high_orbit_bias: if d.high_orbit_bias >= 0.0 {
            d.high_orbit_bias
        } else {
            return Err(loc.error(
                "desaturation.high_orbit_bias",
                format!("{} must be ≥ 0", d.high_orbit_bias),
            ));
        },
        singular_guard: {
            let g = d.singular_guard_deg;
            if !(g > 0.0 && g < 90.0) {
                return Err(loc.error(
                    "desaturation.singular_guard_deg",
                    format!("{g} must be in (0, 90)"),
                ));
            }
            g.to_radians()
        },
        mu: lyra_plant::env::MU_EARTH,
    };
    let sun = super::sun::sun_model(loc, &raw.sun)?;
    let max_torque = positive(loc, "wheels.max_torque", raw.wheels.max_torque)?;
    Ok(DesatScenario {
        name: raw.name,
        description: raw.description,
        duration,
        orbit_period: period,
        record_period,
        plots: raw.plots,
        inertia,
        initial_attitude: attitude(loc, "spacecraft.attitude", &raw.spacecraft.attitude)?,
        initial_rate: vector(raw.spacecraft.rate_deg_s).map(f64::to_radians),
        initial_wheel_momentum: vector(raw.wheels.initial_momentum),
        wheels: lyra_controller::WheelArray::orthogonal(
            1e-2,
            max_torque,
            f64::INFINITY,
            lyra_controller::wheels::MinimumTorque::None,
        )
        .map_err(|e| loc.error("wheels", e.to_string()))?,
        law: ThreeAxisLaw::Quaternion {
            k_q: positive(loc, "controller.k_q", raw.controller.k_q)?,
            k_w: positive(loc, "controller.k_w", raw.controller.k_w)?,
            unwinding: Unwinding::PositiveScalar,
        },
        panels,
        sun,
        orbit,
        eclipse: d.eclipse,
        gravity_gradient: d.gravity_gradient,
        spacecraft,
        settings,
        integrator: match raw.integrator {
            IntegratorFile::Adaptive {
                rtol,
                atol,
                max_step,
            } => crate::desat::DesatIntegrator::Adaptive {
                rtol: positive(loc, "integrator.rtol", rtol)?,
                atol: positive(loc, "integrator.atol", atol)?,
                max_step: positive(loc, "integrator.max_step", max_step)?,
            },
            IntegratorFile::Rk4 { dt } => crate::desat::DesatIntegrator::Rk4 {
                dt: positive(loc, "integrator.dt", dt)?,
            },
        },
    })
}
