//! Scenario files: TOML in, validated simulation objects out.
//!
//! Every error names the file, the TOML line, the field's path and its value. Validation is
//! complete before anything runs or is written.
//!
//! Units: SI. Angles carry `_deg` and rates `_deg_s` suffixes in files; they are converted to
//! radians here, once. See `scenarios/README.md` for the schema by example.

pub mod campaign;
pub mod desat;
mod rapier;
mod slew;

use crate::control::Control;
use crate::error::ScenarioError;
use lyra_controller::guidance::profiles::{AxisProfile, InertialHold};
use lyra_controller::{Attitude, MinimumTorque, ThreeAxisLaw, Unwinding, Wheel, WheelArray};
use lyra_plant::analytic::Integrator;
use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
use lyra_plant::env::torque::{
    ConstantTorque, GravityGradient, HarmonicTorque, Interpolation, TabulatedTorque, TorqueModel,
    TorqueSum,
};
use lyra_plant::env::MU_EARTH;
use lyra_plant::integrate::DormandPrince;
use nalgebra::{Matrix3, Unit, Vector3};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// The file's shape (serde). Unknown keys are errors everywhere.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    duration: f64,
    control_period: f64,
    spacecraft: SpacecraftFile,
    wheels: Vec<WheelFile>,
    #[serde(default)]
    actuator: ActuatorFile,
    controller: ControllerFile,
    initial: InitialFile,
    reference: ReferenceFile,
    #[serde(default)]
    disturbance: Vec<DisturbanceFile>,
    integrator: IntegratorFile,
    #[serde(default)]
    output: OutputFile,
    keepout: Option<slew::KeepoutFile>,
    #[serde(default)]
    plant: rapier::PlantName,
    rapier: Option<rapier::RapierFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpacecraftFile {
    inertia: InertiaFile,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum InertiaFile {
    Principal([f64; 3]),
    Full([[f64; 3]; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelFile {
    axis: [f64; 3],
    axial_inertia: f64,
    max_torque: f64,
    max_momentum: f64,
    #[serde(default)]
    momentum0: f64,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorFile {
    max_torque: Option<f64>,
    min_torque: Option<f64>,
    #[serde(default)]
    min_torque_mode: MinTorqueMode,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum MinTorqueMode {
    #[default]
    DeadBand,
    Quantum,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFile {
    law: LawName,
    k_a: Option<f64>,
    k_q: Option<f64>,
    k_w: Option<f64>,
    k_r: Option<f64>,
    k: Option<f64>,
    p: Option<f64>,
    #[serde(default)]
    unwinding: UnwindingName,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum LawName {
    Dcm,
    Quaternion,
    Mrp,
    Keepout,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum UnwindingName {
    None,
    SignQ0,
    #[default]
    PositiveScalar,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct AttitudeFile {
    quaternion: Option<[f64; 4]>,
    axis: Option<[f64; 3]>,
    angle_deg: Option<f64>,
    /// The shortest turn taking the body axis (`body_axis`, default the slew's axis or z) to
    /// this inertial direction.
    points_to: Option<[f64; 3]>,
    /// The same with the direction as (θ, φ), deg: `(cos φ sin θ, sin φ sin θ, cos θ)`.
    points_to_polar_deg: Option<[f64; 2]>,
    body_axis: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialFile {
    #[serde(default = "AttitudeFile::none")]
    attitude: AttitudeFile,
    /// Start exactly on the reference (attitude and rate); chapter 3's worked example does.
    #[serde(default)]
    on_reference: bool,
    #[serde(default)]
    w_deg_s: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum ReferenceFile {
    Inertial {
        attitude: AttitudeFile,
    },
    Axis {
        initial: AttitudeFile,
        axis: [f64; 3],
        #[serde(default)]
        rate_deg_s: f64,
        #[serde(default)]
        amplitude_deg: f64,
        #[serde(default = "default_period")]
        period: f64,
    },
    /// A push-broom camera imaging a ground route (chapter 3).
    Route {
        route: RouteShapeFile,
        #[serde(default)]
        ellipsoid: EllipsoidName,
        focal_length: f64,
        image_speed: f64,
        #[serde(default = "default_off_nadir")]
        max_off_nadir_deg: f64,
        orbit: OrbitFile,
        #[serde(default)]
        greenwich_deg: f64,
        /// G, rows: body components of a camera-axis vector are `G v_camera`. Default E.
        camera_to_body: Option<[[f64; 3]; 3]>,
    },
    /// A body axis pointed at a fixed inertial target (the keep-out slew).
    Pointing {
        #[serde(default = "default_z")]
        body_axis: [f64; 3],
        target: Option<[f64; 3]>,
        target_polar_deg: Option<[f64; 2]>,
    },
}

impl AttitudeFile {
    fn none() -> Self {
        Self::default()
    }
}

fn default_off_nadir() -> f64 {
    60.0
}

#[derive(Debug, Deserialize, Default, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum EllipsoidName {
    #[default]
    Krasovsky,
    Wgs84,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RouteShapeFile {
    /// (3.10): φ = π/2 − k p, λ = α sin(l p)/sin(k p).
    Seed { alpha: f64, l: f64, k: f64, p0: f64 },
    /// Waypoints from a GeoJSON LineString file (relative to the scenario), smoothly
    /// interpolated; the pass starts at the fifth (the interpolant bends most at its ends).
    Geojson { file: String },
}

fn default_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn default_period() -> f64 {
    1.0
}

/// An orbit: circular (`radius`), or Keplerian from `semi_major_axis` and `eccentricity`, or
/// from `perigee_radius` and `apogee_radius`; exactly one of the three forms.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OrbitFile {
    radius: Option<f64>,
    semi_major_axis: Option<f64>,
    eccentricity: Option<f64>,
    perigee_radius: Option<f64>,
    apogee_radius: Option<f64>,
    #[serde(default)]
    inclination_deg: f64,
    #[serde(default)]
    raan_deg: f64,
    /// Circular orbits: the argument of latitude at t = 0.
    #[serde(default)]
    arg_latitude_deg: f64,
    /// Keplerian orbits: the argument of perigee.
    #[serde(default)]
    arg_perigee_deg: f64,
    /// Keplerian orbits: the mean anomaly at t = 0.
    #[serde(default)]
    mean_anomaly_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum DisturbanceFile {
    Constant {
        torque: [f64; 3],
        #[serde(default)]
        known: bool,
    },
    Harmonic {
        amplitude: [f64; 3],
        period: f64,
        #[serde(default)]
        phase_deg: [f64; 3],
        #[serde(default)]
        known: bool,
    },
    Table {
        file: String,
        #[serde(default)]
        interpolation: InterpolationName,
        #[serde(default)]
        known: bool,
    },
    GravityGradient {
        orbit: OrbitFile,
        #[serde(default)]
        known: bool,
    },
    /// Drag in an exponential atmosphere about a centre-of-pressure offset.
    Aerodynamic {
        orbit: OrbitFile,
        /// kg/m³ at `altitude0`.
        density0: f64,
        altitude0: f64,
        scale_height: f64,
        area: f64,
        drag_coefficient: f64,
        cp_offset: [f64; 3],
        #[serde(default)]
        known: bool,
    },
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum InterpolationName {
    #[default]
    Hold,
    Linear,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum IntegratorFile {
    Rk4 {
        dt: f64,
    },
    Dopri5 {
        #[serde(default = "default_rtol")]
        rtol: f64,
        #[serde(default = "default_atol")]
        atol: f64,
        max_step: Option<f64>,
    },
}

fn default_rtol() -> f64 {
    1e-10
}
fn default_atol() -> f64 {
    1e-12
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputFile {
    #[serde(default = "default_every")]
    every: u64,
    #[serde(default = "default_true")]
    plots: bool,
}

impl Default for OutputFile {
    fn default() -> Self {
        Self {
            every: 1,
            plots: true,
        }
    }
}

fn default_every() -> u64 {
    1
}
fn default_true() -> bool {
    true
}

// ---------------------------------------------------------------------------------------------
// The validated scenario.

/// A disturbance torque and whether the law knows (and cancels) it.
pub struct Disturbance {
    /// The torque model.
    pub model: Arc<dyn TorqueModel>,
    /// If true, the law receives it as M_ext and cancels it.
    pub known: bool,
}

/// A validated scenario, ready to build a simulation.
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Control period (zero-order hold), s.
    pub control_period: f64,
    /// J, kg·m².
    pub inertia: Matrix3<f64>,
    /// The wheels and actuator limits.
    pub wheels: WheelArray,
    /// Initial h_i, N·m·s.
    pub wheel_momenta0: Vec<f64>,
    /// The law and its reference.
    pub control: Control,
    /// Initial attitude.
    pub attitude0: Attitude,
    /// Initial body rate, rad/s.
    pub w0: Vector3<f64>,
    /// Torques acting on the plant.
    pub disturbances: Vec<Disturbance>,
    /// The analytic plant's integrator.
    pub integrator: Integrator,
    /// The Rapier scene, when the scenario picks `plant = "rapier"`.
    pub rapier: Option<lyra_plant::rapier::RapierSpec>,
    /// Record every n-th control sample.
    pub record_every: u64,
    /// Write PNG plots.
    pub plots: bool,
}

impl Scenario {
    /// Read and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = read_file(path)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml(&text, &path.display().to_string(), &base)
    }

    /// Validate a scenario given as TOML text. `file` names it in errors; `base` resolves
    /// relative paths inside it.
    pub fn from_toml(text: &str, file: &str, base: &Path) -> Result<Self, ScenarioError> {
        let locator = Locator::new(text, file)?;
        locator.reject_non_finite()?;
        let raw: File = toml::from_str(text).map_err(|e| locator.toml_error(&e))?;
        build(raw, &locator, base)
    }
}

/// A scenario or campaign file's text, or an error naming the file.
fn read_file(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: path.display().to_string(),
        line: None,
        field: String::new(),
        message: format!("cannot read the file: {e}"),
    })
}

/// Maps a dotted field path to its line in the file.
struct Locator<'a> {
    text: &'a str,
    file: String,
    root: toml::Spanned<toml::de::DeTable<'a>>,
}

impl<'a> Locator<'a> {
    fn new(text: &'a str, file: &str) -> Result<Self, ScenarioError> {
        let root = toml::de::DeTable::parse(text).map_err(|e| ScenarioError {
            file: file.to_string(),
            line: e.span().map(|s| line_of(text, s.start)),
            field: String::new(),
            message: e.message().to_string(),
        })?;
        Ok(Self {
            text,
            file: file.to_string(),
            root,
        })
    }

    fn error(&self, field: &str, message: String) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: self.line(field),
            field: field.to_string(),
            message,
        }
    }

    fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: e.span().map(|s| line_of(self.text, s.start)),
            field: String::new(),
            message: e.message().trim().to_string(),
        }
    }

    /// The line of `field` (like `wheels[1].axis`), or of its nearest existing parent.
    fn line(&self, field: &str) -> Option<usize> {
        let mut best = None;
        let mut node: Option<&toml::de::DeValue> = None;
        let mut table = Some(self.root.get_ref());
        for part in field.split('.') {
            let (key, index) = match part.find('[') {
                Some(k) => (
                    &part[..k],
                    part[k + 1..part.len() - 1].parse::<usize>().ok(),
                ),
                None => (part, None),
            };
            let current = match (table, node) {
                (Some(t), _) => t.get(key),
                _ => None,
            };
            let Some(value) = current else { break };
            best = Some(value.span().start);
            let mut v = value.get_ref();
            if let (Some(i), toml::de::DeValue::Array(items)) = (index, v) {
                match items.get(i) {
                    Some(item) => {
                        best = Some(item.span().start);
                        v = item.get_ref();
                    }
                    None => break,
                }
            }
            node = Some(v);
            table = v.as_table();
        }
        best.map(|offset| line_of(self.text, offset))
    }

    /// NaN or Inf anywhere is an error, named by its path.
    fn reject_non_finite(&self) -> Result<(), ScenarioError> {
        fn walk(
            loc: &Locator,
            path: &str,
            value: &toml::Spanned<toml::de::DeValue>,
        ) -> Result<(), ScenarioError> {
            match value.get_ref() {
                toml::de::DeValue::Float(f) => {
                    let s = f.as_str().to_ascii_lowercase();
                    if s.contains("nan") || s.contains("inf") {
                        return Err(ScenarioError {
                            file: loc.file.clone(),
                            line: Some(line_of(loc.text, value.span().start)),
                            field: path.to_string(),
                            message: format!("{s} is not a finite number"),
                        });
                    }
                }
                toml::de::DeValue::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        walk(loc, &format!("{path}[{i}]"), item)?;
                    }
                }
                toml::de::DeValue::Table(t) => {
                    for (k, v) in t.iter() {
                        let p = if path.is_empty() {
                            k.get_ref().to_string()
                        } else {
                            format!("{path}.{}", k.get_ref())
                        };
                        walk(loc, &p, v)?;
                    }
                }
                _ => {}
            }
            Ok(())
        }
        for (k, v) in self.root.get_ref().iter() {
            walk(self, k.get_ref(), v)?;
        }
        Ok(())
    }
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

fn positive(loc: &Locator, field: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(loc.error(field, format!("{value} must be positive")))
    }
}

/// The Earth's polar radius, m: no orbit may dip under it.
const EARTH_POLAR_RADIUS: f64 = 6.356e6;

/// An Earth orbit from its file form, refused when it is not an ellipse or dips into the Earth.
fn earth_orbit(loc: &Locator, field: &str, orbit: &OrbitFile) -> Result<EarthOrbit, ScenarioError> {
    use lyra_plant::env::orbit::{KeplerOrbit, OrbitError};
    let angle = |name: &str, deg: f64| {
        if deg.is_finite() {
            Ok(deg.to_radians())
        } else {
            Err(loc.error(&format!("{field}.{name}"), format!("{deg} must be finite")))
        }
    };
    let (inclination, raan) = (
        angle("inclination_deg", orbit.inclination_deg)?,
        angle("raan_deg", orbit.raan_deg)?,
    );
    let forms = [
        orbit.radius.is_some(),
        orbit.semi_major_axis.is_some() || orbit.eccentricity.is_some(),
        orbit.perigee_radius.is_some() || orbit.apogee_radius.is_some(),
    ];
    if forms.iter().filter(|f| **f).count() != 1 {
        return Err(loc.error(
            field,
            "give exactly one of radius (circular), semi_major_axis and eccentricity, or perigee_radius and apogee_radius".into(),
        ));
    }
    if let Some(radius) = orbit.radius {
        let radius = positive(loc, &format!("{field}.radius"), radius)?;
        if radius <= EARTH_POLAR_RADIUS {
            return Err(loc.error(
                &format!("{field}.radius"),
                format!("{radius} m is inside the Earth"),
            ));
        }
        return Ok(EarthOrbit::Circular(CircularOrbit {
            radius,
            inclination,
            raan,
            arg_latitude0: angle("arg_latitude_deg", orbit.arg_latitude_deg)?,
            mu: MU_EARTH,
        }));
    }
    let (arg_perigee, mean_anomaly) = (
        angle("arg_perigee_deg", orbit.arg_perigee_deg)?,
        angle("mean_anomaly_deg", orbit.mean_anomaly_deg)?,
    );
    let (a, e, size_field) = if forms[1] {
        let need = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| loc.error(&format!("{field}.{name}"), "is missing".into()))
        };
        let a = need("semi_major_axis", orbit.semi_major_axis)?;
        let e = need("eccentricity", orbit.eccentricity)?;
        (
            positive(loc, &format!("{field}.semi_major_axis"), a)?,
            e,
            "semi_major_axis",
        )
    } else {
        let need = |name: &str, v: Option<f64>| {
            let v = v.ok_or_else(|| loc.error(&format!("{field}.{name}"), "is missing".into()))?;
            positive(loc, &format!("{field}.{name}"), v)
        };
        let rp = need("perigee_radius", orbit.perigee_radius)?;
        let ra = need("apogee_radius", orbit.apogee_radius)?;
        if ra < rp {
            return Err(loc.error(
                &format!("{field}.apogee_radius"),
                format!("{ra} m is under the perigee radius {rp} m"),
            ));
        }
        (0.5 * (rp + ra), (ra - rp) / (ra + rp), "perigee_radius")
    };
    KeplerOrbit::new(
        a,
        e,
        inclination,
        raan,
        arg_perigee,
        mean_anomaly,
        EARTH_POLAR_RADIUS,
    )
    .map(EarthOrbit::Kepler)
    .map_err(|err| {
        let name = match err {
            OrbitError::Eccentricity(_) => "eccentricity",
            OrbitError::Perigee { .. } => size_field,
            OrbitError::Value(_) => size_field,
        };
        loc.error(&format!("{field}.{name}"), err.to_string())
    })
}

/// A proper rotation matrix from its rows, refused unless orthonormal (to 1e-9) with det +1.
fn rotation_matrix(
    loc: &Locator,
    field: &str,
    rows: &[[f64; 3]; 3],
) -> Result<Matrix3<f64>, ScenarioError> {
    let m = Matrix3::from_fn(|i, j| rows[i][j]);
    if !m.iter().all(|x| x.is_finite()) {
        return Err(loc.error(field, format!("{rows:?} must be finite")));
    }
    let defect = (m * m.transpose() - Matrix3::identity()).abs().max();
    if defect > 1e-9 {
        return Err(loc.error(
            field,
            format!("{rows:?} is not orthonormal (|G Gᵀ − E| = {defect:.1e})"),
        ));
    }
    if m.determinant() < 0.0 {
        return Err(loc.error(field, format!("{rows:?} is a reflection (det = −1)")));
    }
    Ok(m)
}

fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

pub use lyra_controller::inertia::validate as validate_inertia;

/// `(cos φ sin θ, sin φ sin θ, cos θ)` for (θ, φ) in degrees (errata 2's corrected form).
pub fn polar_deg(theta_phi: [f64; 2]) -> Vector3<f64> {
    let (t, p) = (theta_phi[0].to_radians(), theta_phi[1].to_radians());
    Vector3::new(p.cos() * t.sin(), p.sin() * t.sin(), t.cos())
}

/// The shortest turn taking body vector `from` to inertial `to` (both non-zero).
pub fn shortest_turn(from: &Vector3<f64>, to: &Vector3<f64>) -> Attitude {
    let (a, b) = (from.normalize(), to.normalize());
    let axis = a.cross(&b);
    let angle = axis.norm().atan2(a.dot(&b));
    if axis.norm() > 1e-12 {
        return Attitude::from_axis_angle(&axis, angle).unwrap_or_else(Attitude::identity);
    }
    if a.dot(&b) > 0.0 {
        return Attitude::identity();
    }
    let other = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    Attitude::from_axis_angle(&a.cross(&other), std::f64::consts::PI)
        .unwrap_or_else(Attitude::identity)
}

fn attitude(loc: &Locator, field: &str, a: &AttitudeFile) -> Result<Attitude, ScenarioError> {
    attitude_with_axis(loc, field, a, &Vector3::z())
}

fn attitude_with_axis(
    loc: &Locator,
    field: &str,
    a: &AttitudeFile,
    default_axis: &Vector3<f64>,
) -> Result<Attitude, ScenarioError> {
    let pointing = match (a.points_to, a.points_to_polar_deg) {
        (Some(v), None) => Some(("points_to", vector(v))),
        (None, Some(tp)) => Some(("points_to_polar_deg", polar_deg(tp))),
        (None, None) => None,
        _ => {
            return Err(loc.error(
                field,
                "give `points_to` or `points_to_polar_deg`, not both".into(),
            ))
        }
    };
    if let Some((name, to)) = pointing {
        if a.quaternion.is_some() || a.axis.is_some() || a.angle_deg.is_some() {
            return Err(loc.error(
                field,
                format!("`{name}` cannot be combined with `quaternion`, `axis` or `angle_deg`"),
            ));
        }
        if to.norm() < 1e-9 {
            return Err(loc.error(
                &format!("{field}.{name}"),
                format!("{to:?} has zero length"),
            ));
        }
        let from = match a.body_axis {
            Some(b) if vector(b).norm() < 1e-9 => {
                return Err(loc.error(
                    &format!("{field}.body_axis"),
                    format!("{b:?} has zero length"),
                ))
            }
            Some(b) => vector(b),
            None => *default_axis,
        };
        return Ok(shortest_turn(&from, &to));
    }
    if a.body_axis.is_some() {
        return Err(loc.error(
            &format!("{field}.body_axis"),
            "`body_axis` only goes with `points_to` or `points_to_polar_deg`".into(),
        ));
    }
    match (a.quaternion, a.axis, a.angle_deg) {
        (Some(q), None, None) => Attitude::from_scalar_first(q).ok_or_else(|| {
            loc.error(
                &format!("{field}.quaternion"),
                format!("{q:?} has zero norm"),
            )
        }),
        (None, Some(axis), Some(angle)) => {
            Attitude::from_axis_angle(&vector(axis), angle.to_radians()).ok_or_else(|| {
                loc.error(
                    &format!("{field}.axis"),
                    format!("{axis:?} has zero length"),
                )
            })
        }
        (None, None, None) => Ok(Attitude::identity()),
        _ => Err(loc.error(
            field,
            "give either `quaternion = [q0, q1, q2, q3]` or both `axis` and `angle_deg`".into(),
        )),
    }
}

fn build(raw: File, loc: &Locator, base: &Path) -> Result<Scenario, ScenarioError> {
    let duration = positive(loc, "duration", raw.duration)?;
    let control_period = positive(loc, "control_period", raw.control_period)?;
    let inertia = match raw.spacecraft.inertia {
        InertiaFile::Principal(d) => Matrix3::from_diagonal(&vector(d)),
        InertiaFile::Full(m) => Matrix3::from_fn(|i, k| m[i][k]),
    };
    validate_inertia(&inertia).map_err(|m| loc.error("spacecraft.inertia", m))?;

    let mut wheels = Vec::new();
    let mut wheel_momenta0 = Vec::new();
    for (i, w) in raw.wheels.iter().enumerate() {
        let f = |name: &str| format!("wheels[{i}].{name}");
        if vector(w.axis).norm() < 1e-9 {
            return Err(loc.error(&f("axis"), format!("{:?} has zero length", w.axis)));
        }
        positive(loc, &f("axial_inertia"), w.axial_inertia)?;
        positive(loc, &f("max_torque"), w.max_torque)?;
        positive(loc, &f("max_momentum"), w.max_momentum)?;
        if w.momentum0.abs() > w.max_momentum {
            return Err(loc.error(
                &f("momentum0"),
                format!("{} exceeds max_momentum = {}", w.momentum0, w.max_momentum),
            ));
        }
        wheels.push(Wheel {
            axis: vector(w.axis),
            axial_inertia: w.axial_inertia,
            max_torque: w.max_torque,
            max_momentum: w.max_momentum,
        });
        wheel_momenta0.push(w.momentum0);
    }
    let m0 = match raw.actuator.max_torque {
        Some(m) => positive(loc, "actuator.max_torque", m)?,
        None => f64::INFINITY,
    };
    let minimum = match raw.actuator.min_torque {
        None => MinimumTorque::None,
        Some(m) => {
            let m = positive(loc, "actuator.min_torque", m)?;
            match raw.actuator.min_torque_mode {
                MinTorqueMode::DeadBand => MinimumTorque::DeadBand(m),
                MinTorqueMode::Quantum => MinimumTorque::Quantum(m),
            }
        }
    };
    let wheels =
        WheelArray::new(wheels, m0, minimum).map_err(|e| loc.error("wheels", e.to_string()))?;

    let c = &raw.controller;
    let gain = |name: &str, v: Option<f64>| -> Result<f64, ScenarioError> {
        let field = format!("controller.{name}");
        match v {
            Some(v) => positive(loc, &field, v),
            None => Err(loc.error(
                "controller",
                format!("the {:?} law needs `{name}`", c.law).to_lowercase(),
            )),
        }
    };
    let three_axis = match c.law {
        LawName::Dcm => Some(ThreeAxisLaw::Dcm {
            k_a: gain("k_a", c.k_a)?,
            k_w: gain("k_w", c.k_w)?,
        }),
        LawName::Quaternion => Some(ThreeAxisLaw::Quaternion {
            k_q: gain("k_q", c.k_q)?,
            k_w: gain("k_w", c.k_w)?,
            unwinding: match c.unwinding {
                UnwindingName::None => Unwinding::None,
                UnwindingName::SignQ0 => Unwinding::SignQ0,
                UnwindingName::PositiveScalar => Unwinding::PositiveScalar,
            },
        }),
        LawName::Mrp => Some(ThreeAxisLaw::Mrp {
            k: gain("k", c.k)?,
            p: gain("p", c.p)?,
        }),
        LawName::Keepout => None,
    };
    let extra: Vec<&str> = [
        ("k_a", c.k_a.is_some() && c.law != LawName::Dcm),
        ("k_q", c.k_q.is_some() && c.law != LawName::Quaternion),
        ("k_w", c.k_w.is_some() && c.law == LawName::Mrp),
        ("k_r", c.k_r.is_some() && c.law != LawName::Keepout),
        ("k", c.k.is_some() && c.law != LawName::Mrp),
        ("p", c.p.is_some() && c.law != LawName::Mrp),
    ]
    .into_iter()
    .filter_map(|(n, bad)| bad.then_some(n))
    .collect();
    if let Some(first) = extra.first() {
        return Err(loc.error(
            &format!("controller.{first}"),
            format!("the {:?} law does not use `{first}`", c.law).to_lowercase(),
        ));
    }

    let pointing_axis = match &raw.reference {
        ReferenceFile::Pointing { body_axis, .. } => vector(*body_axis),
        _ => Vector3::z(),
    };
    let attitude0 = attitude_with_axis(
        loc,
        "initial.attitude",
        &raw.initial.attitude,
        &pointing_axis,
    )?;
    let w0 = vector(raw.initial.w_deg_s) * std::f64::consts::PI / 180.0;
    if raw.keepout.is_some() && c.law != LawName::Keepout {
        return Err(loc.error(
            "keepout",
            format!("keep-out zones need law = \"keepout\", not {:?}", c.law).to_lowercase(),
        ));
    }
    let control = match (&raw.reference, three_axis) {
        (ReferenceFile::Pointing { .. }, Some(_)) => {
            return Err(loc.error(
                "reference.kind",
                "a \"pointing\" reference needs law = \"keepout\"".into(),
            ))
        }
        (
            ReferenceFile::Pointing {
                body_axis,
                target,
                target_polar_deg,
            },
            None,
        ) => {
            let target = match (target, target_polar_deg) {
                (Some(v), None) => ("reference.target", vector(*v)),
                (None, Some(tp)) => ("reference.target_polar_deg", polar_deg(*tp)),
                _ => {
                    return Err(loc.error(
                        "reference",
                        "give one of `target` or `target_polar_deg`".into(),
                    ))
                }
            };
            let gains = (gain("k_r", c.k_r)?, gain("k_w", c.k_w)?);
            slew::build(
                loc,
                raw.keepout.as_ref(),
                slew::Setup {
                    gains,
                    body_axis: *body_axis,
                    target,
                    start: attitude0,
                    w0,
                    inertia,
                    duration,
                },
            )?
        }
        (_, None) => {
            return Err(loc.error(
                "controller.law",
                "the keepout law needs `[reference] kind = \"pointing\"`".into(),
            ))
        }
        (ReferenceFile::Inertial { attitude: a }, Some(law)) => Control::ThreeAxis {
            law,
            reference: Box::new(InertialHold {
                attitude: attitude(loc, "reference.attitude", a)?,
            }),
        },
        (
            ReferenceFile::Route {
                route,
                ellipsoid,
                focal_length,
                image_speed,
                max_off_nadir_deg,
                orbit,
                greenwich_deg,
                camera_to_body,
            },
            Some(law),
        ) => {
            use lyra_controller::guidance::route::{Camera, Ellipsoid, RouteReference, SeedRoute};
            let o = earth_orbit(loc, "reference.orbit", orbit)?;
            use lyra_plant::env::orbit::Orbit;
            let ephemeris = Box::new(move |t: f64| (o.position(t), o.velocity(t)));
            let (shape, p0): (Box<dyn lyra_controller::guidance::route::Route>, f64) = match route {
                RouteShapeFile::Seed { alpha, l, k, p0 } => (
                    Box::new(SeedRoute {
                        alpha: *alpha,
                        l: *l,
                        k: *k,
                    }),
                    *p0,
                ),
                RouteShapeFile::Geojson { file } => {
                    use lyra_controller::guidance::route::{geojson_waypoints, WaypointRoute};
                    let path = base.join(file);
                    let text = std::fs::read_to_string(&path).map_err(|e| {
                        loc.error(
                            "reference.route.file",
                            format!("cannot read {}: {e}", path.display()),
                        )
                    })?;
                    let points = geojson_waypoints(&text).map_err(|e| {
                        loc.error("reference.route.file", format!("{}: {e}", path.display()))
                    })?;
                    let route = WaypointRoute::new(&points).map_err(|e| {
                        loc.error("reference.route.file", format!("{}: {e}", path.display()))
                    })?;
                    let start = route.start();
                    (Box::new(route), start)
                }
            };
            let camera = Camera {
                focal_length: *focal_length,
                image_speed: *image_speed,
                to_body: match camera_to_body {
                    Some(g) => rotation_matrix(loc, "reference.camera_to_body", g)?,
                    None => Matrix3::identity(),
                },
                max_off_nadir: max_off_nadir_deg.to_radians(),
            };
            let earth = match ellipsoid {
                EllipsoidName::Krasovsky => Ellipsoid::krasovsky(),
                EllipsoidName::Wgs84 => Ellipsoid::wgs84(),
            };
            let reference = RouteReference::synthesise(
                shape,
                earth,
                camera,
                ephemeris,
                greenwich_deg.to_radians(),
                0.0,
                p0,
                duration,
            )
            .map_err(|e| {
                let field = match &e {
                    lyra_controller::guidance::route::RouteError::Input { field, .. } => {
                        match *field {
                            "camera.focal_length" => "reference.focal_length",
                            "camera.image_speed" => "reference.image_speed",
                            _ => "reference.orbit.radius",
                        }
                    }
                    _ => "reference.route",
                };
                loc.error(field, e.to_string())
            })?;
            Control::ThreeAxis {
                law,
                reference: Box::new(reference),
            }
        }
        (
            ReferenceFile::Axis {
                initial,
                axis,
                rate_deg_s,
                amplitude_deg,
                period,
            },
            Some(law),
        ) => {
            let axis = Unit::try_new(vector(*axis), 1e-9)
                .ok_or_else(|| loc.error("reference.axis", format!("{axis:?} has zero length")))?;
            if *amplitude_deg != 0.0 {
                positive(loc, "reference.period", *period)?;
            }
            Control::ThreeAxis {
                law,
                reference: Box::new(AxisProfile {
                    initial: attitude(loc, "reference.initial", initial)?,
                    axis,
                    rate: rate_deg_s.to_radians(),
                    amplitude: amplitude_deg.to_radians(),
                    period: *period,
                }),
            }
        }
    };

    let (attitude0, w0) = match (&control, raw.initial.on_reference) {
        (_, false) => (attitude0, w0),
        (Control::ThreeAxis { reference, .. }, true) => {
            let r = reference.at(0.0);
            // ω_ref is in reference axes, which are the body's on the reference.
            (r.attitude, r.w)
        }
        (Control::Slew(_), true) => {
            return Err(loc.error(
                "initial.on_reference",
                "a slew has no three-axis reference to start on".into(),
            ))
        }
    };
    let mut disturbances = Vec::new();
    for (i, d) in raw.disturbance.iter().enumerate() {
        let f = |name: &str| format!("disturbance[{i}].{name}");
        let (model, known): (Arc<dyn TorqueModel>, bool) = match d {
            DisturbanceFile::Constant { torque, known } => {
                (Arc::new(ConstantTorque(vector(*torque))), *known)
            }
            DisturbanceFile::Harmonic {
                amplitude,
                period,
                phase_deg,
                known,
            } => (
                Arc::new(HarmonicTorque {
                    amplitude: vector(*amplitude),
                    period: positive(loc, &f("period"), *period)?,
                    phase: vector(*phase_deg) * std::f64::consts::PI / 180.0,
                }),
                *known,
            ),
            DisturbanceFile::Table {
                file,
                interpolation,
                known,
            } => {
                let path = base.join(file);
                let interpolation = match interpolation {
                    InterpolationName::Hold => Interpolation::Hold,
                    InterpolationName::Linear => Interpolation::Linear,
                };
                let table = read_torque_table(&path, interpolation)
                    .map_err(|m| loc.error(&f("file"), m))?;
                (Arc::new(table), *known)
            }
            DisturbanceFile::Aerodynamic {
                orbit,
                density0,
                altitude0,
                scale_height,
                area,
                drag_coefficient,
                cp_offset,
                known,
            } => {
                let o = earth_orbit(loc, &f("orbit"), orbit)?;
                (
                    Arc::new(lyra_plant::env::torque::AerodynamicTorque {
                        orbit: Box::new(o),
                        density0: positive(loc, &f("density0"), *density0)?,
                        altitude0: *altitude0,
                        scale_height: positive(loc, &f("scale_height"), *scale_height)?,
                        earth_radius: 6.371e6,
                        earth_rate: lyra_controller::guidance::route::EARTH_RATE,
                        area: positive(loc, &f("area"), *area)?,
                        drag_coefficient: positive(loc, &f("drag_coefficient"), *drag_coefficient)?,
                        cp_offset: vector(*cp_offset),
                    }),
                    *known,
                )
            }
            DisturbanceFile::GravityGradient { orbit, known } => {
                let o = earth_orbit(loc, &f("orbit"), orbit)?;
                (
                    Arc::new(GravityGradient {
                        orbit: Box::new(o),
                        inertia,
                        mu: MU_EARTH,
                    }),
                    *known,
                )
            }
        };
        disturbances.push(Disturbance { model, known });
    }

    let integrator = match raw.integrator {
        IntegratorFile::Rk4 { dt } => {
            let dt = positive(loc, "integrator.dt", dt)?;
            let n = (control_period / dt).round();
            if n < 1.0 || (n * dt - control_period).abs() > 1e-9 * control_period {
                return Err(loc.error(
                    "integrator.dt",
                    format!("{dt} s does not divide control_period = {control_period} s into whole steps"),
                ));
            }
            Integrator::Rk4 { dt }
        }
        IntegratorFile::Dopri5 {
            rtol,
            atol,
            max_step,
        } => {
            let rtol = positive(loc, "integrator.rtol", rtol)?;
            let atol = positive(loc, "integrator.atol", atol)?;
            let h_max = match max_step {
                Some(h) => positive(loc, "integrator.max_step", h)?,
                None => control_period,
            };
            Integrator::Adaptive(DormandPrince::new(rtol, atol, h_max))
        }
    };
    if raw.rapier.is_some() && raw.plant != rapier::PlantName::Rapier {
        return Err(loc.error(
            "rapier",
            "a [rapier] section needs plant = \"rapier\"".into(),
        ));
    }
    let rapier_spec = match raw.plant {
        rapier::PlantName::Analytic => None,
        rapier::PlantName::Rapier => Some(rapier::build(
            loc,
            raw.rapier.as_ref(),
            &inertia,
            &wheels,
            control_period,
        )?),
    };
    if let Some(spec) = &rapier_spec {
        // Build the scene once here, so its errors carry the file and line.
        use lyra_plant::rapier::{RapierPlant, SceneError};
        if let Err(e) = RapierPlant::new(spec, attitude0, w0, &wheel_momenta0) {
            let field = match &e {
                SceneError::ZeroAxis { index, .. } => format!("wheels[{index}].axis"),
                SceneError::NotPositive { field, .. }
                | SceneError::Negative { field, .. }
                | SceneError::Inertia { field, .. } => field.clone(),
                SceneError::StepTooLarge { .. } => "rapier.dt".into(),
            };
            return Err(loc.error(&field, e.to_string()));
        }
    }
    if raw.output.every == 0 {
        return Err(loc.error("output.every", "0 must be at least 1".into()));
    }
    Ok(Scenario {
        name: raw.name,
        description: raw.description,
        duration,
        control_period,
        inertia,
        wheels,
        wheel_momenta0,
        control,
        attitude0,
        w0,
        disturbances,
        integrator,
        rapier: rapier_spec,
        record_every: raw.output.every,
        plots: raw.output.plots,
    })
}

/// Read a torque table: CSV lines `t, m_x, m_y, m_z` (s, N·m), `#` comments and one optional
/// header line. Errors name the line.
pub fn read_torque_table(
    path: &Path,
    interpolation: Interpolation,
) -> Result<TabulatedTorque, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let (mut times, mut torques) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|s| s.parse::<f64>()).collect();
        match parsed {
            Err(_) if times.is_empty() && n == 0 => continue, // header
            Err(_) => {
                return Err(format!(
                    "{}:{}: `{line}` is not four numbers",
                    path.display(),
                    n + 1
                ))
            }
            Ok(v) if v.len() != 4 => {
                return Err(format!(
                    "{}:{}: expected 4 columns (t, m_x, m_y, m_z), found {}",
                    path.display(),
                    n + 1,
                    v.len()
                ))
            }
            Ok(v) if v.iter().any(|x| !x.is_finite()) => {
                return Err(format!(
                    "{}:{}: `{line}` holds a non-finite number",
                    path.display(),
                    n + 1
                ))
            }
            Ok(v) => {
                times.push(v[0]);
                torques.push(Vector3::new(v[1], v[2], v[3]));
            }
        }
    }
    TabulatedTorque::new(times, torques, interpolation)
        .map_err(|m| format!("{}: {m}", path.display()))
}

impl Scenario {
    /// The torques acting on the plant (all of them) and the part the law cancels (the known
    /// ones), sharing the same models.
    pub fn torque_sums(&self) -> (TorqueSum, TorqueSum) {
        let all = TorqueSum(self.disturbances.iter().map(|d| d.model.clone()).collect());
        let known = TorqueSum(
            self.disturbances
                .iter()
                .filter(|d| d.known)
                .map(|d| d.model.clone())
                .collect(),
        );
        (all, known)
    }
}
