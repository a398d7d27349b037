//! Scenario files: TOML in, validated simulation objects out.
//!
//! Every error names the file, the TOML line, the field's path and its value. Validation is
//! complete before anything runs or is written.
//!
//! Units: SI. Angles carry `_deg` and rates `_deg_s` suffixes in files; they are converted to
//! radians here, once. See `scenarios/README.md` for the schema by example.

mod actuation;
mod attitude;
pub mod campaign;
mod controller;
mod desat;
mod designed_gains;
mod disturbance;
mod integrator;
mod knowledge;
mod locator;
mod orbit;
mod rapier;
mod reference;
mod slew;
mod spacecraft;
mod sun;
pub mod tracker_zones;

pub use attitude::{polar_deg, shortest_turn};
pub use disturbance::{read_torque_table, TableError};
pub use knowledge::KnowledgeSpec;
pub use lyra_controller::inertia::validate as validate_inertia;

use crate::control::Control;
use crate::error::ScenarioError;
use attitude::{attitude_with_axis, InitialFile};
use controller::ControllerFile;
use disturbance::DisturbanceFile;
use integrator::IntegratorFile;
use locator::{positive, vector, Locator};
use lyra_controller::keepout::plan::Actuation;
use lyra_controller::{Attitude, WheelArray};
use lyra_plant::analytic::Integrator;
use lyra_plant::env::torque::{TorqueModel, TorqueSum};
use nalgebra::{Matrix3, Vector3};
use reference::ReferenceFile;
use serde::Deserialize;
use spacecraft::{ActuatorFile, SpacecraftFile, WheelFile};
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
    /// Length, s; a desaturation run may give `orbits` instead.
    duration: Option<f64>,
    orbits: Option<f64>,
    control_period: f64,
    spacecraft: SpacecraftFile,
    wheels: Vec<WheelFile>,
    #[serde(default)]
    actuator: ActuatorFile,
    controller: ControllerFile,
    initial: InitialFile,
    /// Every scenario's but a desaturation one's, whose planner is its reference.
    reference: Option<ReferenceFile>,
    #[serde(default)]
    disturbance: Vec<DisturbanceFile>,
    integrator: IntegratorFile,
    #[serde(default)]
    output: OutputFile,
    keepout: Option<slew::KeepoutFile>,
    #[serde(default)]
    plant: rapier::PlantName,
    rapier: Option<rapier::RapierFile>,
    #[serde(default)]
    knowledge: knowledge::KnowledgeName,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    star_tracker: Vec<knowledge::StarTrackerFile>,
    gyro: Option<knowledge::GyroFile>,
    estimator: Option<knowledge::EstimatorFile>,
    /// Where the Sun is: for desaturation, and for star-tracker exclusions of the Sun.
    sun: Option<sun::SunFile>,
    /// Chapter 4: the planner's settings, the orbit and the panels.
    desaturation: Option<desat::DesatFile>,
    orbit: Option<orbit::OrbitFile>,
    #[serde(default)]
    panel: Vec<desat::PanelFile>,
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
    /// The spacecraft's true inertia with the wheels locked, about its centre of mass, kg·m²:
    /// the Rapier scene's when its bus is built from parts, else [`Scenario::inertia`]. The
    /// analytic plant integrates with it; the controller keeps `inertia`, its model.
    pub plant_inertia: Matrix3<f64>,
    /// The Rapier scene, when the scenario picks `plant = "rapier"`.
    pub rapier: Option<lyra_plant::rapier::RapierSpec>,
    /// That scene as validation built it, at the initial state: the simulation flies this one
    /// rather than building it again (None: built from `rapier` when the simulation starts).
    pub rapier_plant: Option<Box<lyra_plant::rapier::RapierPlant>>,
    /// Record every n-th control sample.
    pub record_every: u64,
    /// Write PNG plots.
    pub plots: bool,
    /// What the run should tell its user about how the file was read (for `summary.json`).
    pub notes: Vec<String>,
    /// How a three-axis law's "auto" gains were chosen, and what they certify.
    pub gain_design: Option<crate::control::GainDesign>,
    /// Estimated knowledge (sensors and the MEKF); None: the controller sees the truth.
    pub knowledge: Option<KnowledgeSpec>,
    /// Command delay and torque noise; None: the wheels get the command as it is computed.
    pub actuation: Option<crate::actuation::ActuationSpec>,
    /// The wheels' bearing friction; None: frictionless bearings.
    pub friction: Option<lyra_plant::friction::WheelFrictions>,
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
        desat::refuse_old_form(text, &locator)?;
        let raw: File = toml::from_str(text).map_err(|e| locator.toml_error(&e))?;
        build(raw, &locator, base)
    }
}

/// A scenario or campaign file's text, or an error naming the file.
pub(crate) fn read_file(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: path.display().to_string(),
        line: None,
        field: String::new(),
        value: None,
        message: format!("cannot read the file: {e}"),
        cause: None,
    })
}

/// The validated scenario from the file's sections, each checked by its own module.
fn build(raw: File, loc: &Locator, base: &Path) -> Result<Scenario, ScenarioError> {
    let inertia = spacecraft::inertia(loc, &raw.spacecraft)?;
    let desaturation = match &raw.desaturation {
        None => None,
        Some(file) => {
            let sections = desat::DesatSections {
                desaturation: file,
                orbit: raw.orbit.as_ref(),
                sun: raw.sun.as_ref(),
                panels: &raw.panel,
            };
            Some(desat::desaturation(loc, &sections, &inertia)?)
        }
    };
    if desaturation.is_none() && !raw.panel.is_empty() {
        return Err(loc.error(
            "panel",
            "is read only by a desaturation run: add its [desaturation] section".into(),
        ));
    }
    // Where the spacecraft is: a desaturation run's orbit, or one given for the trackers'
    // exclusions of the Earth alone.
    let orbit = match (&desaturation, &raw.orbit) {
        (Some(d), _) => Some(d.orbit),
        (None, Some(file)) => Some(orbit::earth_orbit(loc, "orbit", file)?),
        (None, None) => None,
    };
    let control_period = positive(loc, "control_period", raw.control_period)?;
    let replan_note = desaturation
        .as_ref()
        .and_then(|d| desat::replan_note(d, control_period));
    let duration = desat::duration(
        loc,
        raw.duration,
        raw.orbits,
        desaturation.as_ref().map(|d| d.orbit_period),
        control_period,
    )?;
    let (wheels, wheel_momenta0) = spacecraft::wheels(loc, &raw.wheels, &raw.actuator)?;
    // "auto" three-axis gains are designed once the loop's figures are known (below).
    let designs_gains = raw.controller.designs_gains(loc)?;
    let mut three_axis = match designs_gains {
        true => None,
        false => raw.controller.three_axis_law(loc, None)?,
    };

    // A pointing reference names the body axis an axis-and-target start turns.
    let pointing_axis = match &raw.reference {
        Some(ReferenceFile::Pointing { body_axis, .. }) => vector(*body_axis),
        _ => Vector3::z(),
    };
    let attitude0 = attitude_with_axis(
        loc,
        "initial.attitude",
        &raw.initial.attitude,
        &pointing_axis,
    )?;
    let w0 = vector(raw.initial.w_deg_s) * std::f64::consts::PI / 180.0;
    if raw.keepout.is_some() && (designs_gains || three_axis.is_some()) {
        return Err(loc.error(
            "keepout",
            format!(
                "keep-out zones need law = \"keepout\", not {:?}",
                raw.controller.law
            )
            .to_lowercase(),
        ));
    }
    // The delay is read before the slew is planned: its certificate takes it.
    let actuation = actuation::spec(loc, raw.controller.delay_s, &raw.wheels, raw.seed)?;
    let craft = slew::Craft {
        inertia,
        actuation: Actuation {
            torque: wheels.guaranteed_torque(),
            peak_torque: wheels.peak_torque(),
            momentum: wheels.guaranteed_momentum(&wheel_momenta0),
            h0: wheels.body_momentum(&wheel_momenta0),
            period: control_period,
            delay: actuation.as_ref().map_or(0.0, |a| a.delay),
        },
    };
    let files = knowledge::KnowledgeFiles {
        knowledge: raw.knowledge,
        seed: raw.seed,
        star_tracker: &raw.star_tracker,
        gyro: raw.gyro.as_ref(),
        estimator: raw.estimator.as_ref(),
        sun: match &raw.sun {
            Some(file) => Some(sun::sun_model(loc, file)?),
            None => None,
        },
        zones: slew::zone_directions(raw.keepout.as_ref()),
        orbit,
    };
    let knowledge = knowledge::knowledge(loc, &files, control_period)?;
    if raw.orbit.is_some() && desaturation.is_none() {
        knowledge::orbit_is_read(loc, &knowledge)?;
    }
    // With estimated knowledge, the estimator's covariance over the run (knowledge_bound::derived_bound):
    // a guarantee's knowledge bound δ that the file does not give, and the steady state the
    // pointing bound takes.
    let derived = match &knowledge {
        Some(k) => Some(
            crate::knowledge_bound::derived_bound(
                &crate::knowledge_bound::Sensors {
                    gyro: &k.gyro,
                    trackers: &k.trackers,
                    attitude_sigma: k.attitude_sigma,
                    bias_sigma: k.bias_sigma,
                    kept_clear: &[],
                },
                duration,
            )
            .map_err(|e| loc.error("estimator", format!("deriving the knowledge bound: {e}")))?,
        ),
        _ => None,
    };
    // The torques acting on the plant, and the bearings' friction: the law knows neither, and
    // the bounds (and a design of "auto" gains) take their bounds.
    let mut disturbances = disturbance::disturbances(loc, &raw.disturbance, base, &inertia)?;
    let friction = spacecraft::frictions(loc, &raw.wheels)?;
    let friction_bound = friction
        .as_ref()
        .map_or(Vector3::zeros(), |f| spacecraft::friction_bound(f, &wheels));
    let gain_design = match raw.controller.requirement.filter(|_| designs_gains) {
        None => None,
        Some(requirement) => {
            let d = designed_gains::design(
                loc,
                requirement,
                &designed_gains::DesignedLoop {
                    inertia: &inertia,
                    m_max: disturbance::unknown(&disturbances)
                        .bound()
                        .map(|m| m + friction_bound),
                    period: control_period,
                    delay: actuation.as_ref().map_or(0.0, |a| a.delay),
                    desaturation: desaturation.is_some(),
                    knowledge: knowledge
                        .as_ref()
                        .map(|k| (derived.as_ref().and_then(|d| d.steady), &k.gyro)),
                },
            )?;
            three_axis = raw.controller.three_axis_law(loc, Some((d.k_a, d.k_w)))?;
            Some(d)
        }
    };
    let desaturation = desaturation.map(|mut d| {
        if d.knowledge_bound.is_none() && knowledge.is_some() {
            d.knowledge_bound = derived.as_ref().map(|b| b.delta_rad);
            d.knowledge_derivation = derived.clone();
        }
        d
    });
    let control = match (desaturation, &raw.reference) {
        (None, Some(file)) => reference::control(
            loc,
            &raw,
            file,
            three_axis,
            (attitude0, w0),
            craft,
            duration,
            base,
            knowledge.as_ref().zip(derived.as_ref()),
        )?,
        (None, None) => return Err(loc.error(
            "reference",
            "missing: what the law tracks (a desaturation run, with [desaturation], plans its own)"
                .into(),
        )),
        (Some(_), Some(_)) => {
            return Err(loc.error(
                "reference",
                "a desaturation run's reference is its planner's: remove [reference]".into(),
            ))
        }
        (Some(desat), None) => {
            let Some(law) = three_axis else {
                return Err(loc.error(
                    "controller.law",
                    "a desaturation run tracks the planner's attitude with a three-axis law (dcm, quaternion or mrp)".into(),
                ));
            };
            let start = lyra_controller::BodyState {
                attitude: attitude0,
                w: w0,
                h: wheels.body_momentum(&wheel_momenta0),
            };
            Control::Desaturation {
                law,
                guidance: Box::new(crate::desat::DesatGuidance::new(
                    desat, &inertia, &wheels, &start,
                )),
            }
        }
    };
    let (attitude0, w0) = match (control.reference(), raw.initial.on_reference) {
        (_, false) => (attitude0, w0),
        (Some(reference), true) => {
            let r = reference.at(0.0);
            // ω_ref is in reference axes, which are the body's on the reference.
            (r.attitude, r.w)
        }
        (None, true) => {
            return Err(loc.error(
                "initial.on_reference",
                "a slew has no three-axis reference to start on".into(),
            ))
        }
    };
    if let Some(planner) = control.desaturation() {
        // Solar pressure and the gravity gradient act on the plant; the law does not cancel
        // them (the planner uses them).
        let d = &planner.desat;
        disturbances.push(Disturbance {
            model: Arc::new(d.solar_pressure()),
            known: false,
        });
        if d.gravity_gradient {
            disturbances.push(Disturbance {
                model: Arc::new(d.gravity_gradient(&inertia)),
                known: false,
            });
        }
    }
    let integrator = integrator::integrator(loc, &raw.integrator, control_period)?;
    // One key swaps the plant. A [rapier] section's scene is built whichever plant runs, so
    // that its errors carry the file and line: the Rapier plant runs it, and the analytic plant
    // takes its locked inertia when the bus is built from parts (otherwise the scene is made to
    // have exactly [spacecraft] inertia) and ignores the rest, with a note.
    let scene = match (raw.plant, raw.rapier.as_ref()) {
        (rapier::PlantName::Analytic, None) => None,
        (_, file) => Some(rapier::build(loc, file, &inertia, &wheels, control_period)?),
    };
    let mut plant_inertia = inertia;
    let mut notes = Vec::new();
    let mut built_scene = None;
    if let Some(spec) = &scene {
        let built = rapier::built(loc, spec, raw.plant, attitude0, w0, &wheel_momenta0)?;
        plant_inertia = built.inertia.unwrap_or(inertia);
        notes.extend(built.note);
        built_scene = Some(built.plant);
    }
    let rapier_spec = scene.filter(|_| raw.plant == rapier::PlantName::Rapier);
    let rapier_plant = built_scene
        .filter(|_| raw.plant == rapier::PlantName::Rapier)
        .map(Box::new);
    if raw.sun.is_some() && raw.desaturation.is_none() {
        notes.extend(knowledge::sun_unread(&knowledge));
    }
    notes.extend(replan_note);
    // A three-axis law on estimated knowledge: the pointing bound under the unmodelled
    // disturbances and the bearings' friction, when each has a bound.
    let unmodelled = disturbance::unknown(&disturbances);
    let mut knowledge = knowledge;
    let delay = actuation.as_ref().map_or(0.0, |a| a.delay);
    let mut no_pointing = None;
    if let (Some(k), Some(law), Some(m_max), Some(steady)) = (
        knowledge.as_mut(),
        three_axis.as_ref(),
        unmodelled
            .bound()
            .map(|m| m + friction_bound)
            .filter(|m| m.iter().all(|v| v.is_finite())),
        derived.as_ref().and_then(|d| d.steady),
    ) {
        if control.desaturation().is_none() {
            use crate::knowledge_bound::{delay_margin, longest_held_period, pointing_bound};
            k.pointing = pointing_bound(
                law,
                &inertia,
                &m_max,
                &steady,
                &k.gyro,
                control_period,
                delay,
            );
            // None for a coupled inertia too, at any period and delay: no note for that.
            no_pointing = k
                .pointing
                .is_none()
                .then(|| match longest_held_period(law, &inertia, delay) {
                    Some(longest) => Some(actuation::NoPointing::Hold { longest }),
                    None => longest_held_period(law, &inertia, 0.0)
                        .and(delay_margin(law, &inertia))
                        .map(|margin| actuation::NoPointing::Delay { margin }),
                })
                .flatten();
        }
    }
    let every_tracker_blinded = derived
        .as_ref()
        .is_some_and(|d| d.trackers_counted.is_empty());
    if three_axis.is_some() && control.desaturation().is_none() && every_tracker_blinded {
        no_pointing = Some(actuation::NoPointing::Blinded);
    }
    if friction.is_some() && rapier_spec.is_none() && matches!(integrator, Integrator::Adaptive(_))
    {
        return Err(loc.error(
            "integrator.kind",
            "\"dopri5\" holds each wheel's momentum rate constant over a period, and wheel friction makes it depend on the wheel's rate: friction needs kind = \"rk4\"".into(),
        ));
    }
    if let Some(planner) = control.desaturation() {
        if knowledge.is_none() && planner.desat.knowledge_bound.is_some() {
            return Err(loc.error(
                "desaturation.knowledge_bound_deg",
                "applies only with knowledge = \"estimated\": on the true state the Sun is watched against θ_max + 0.1°".into(),
            ));
        }
    }
    match &control {
        Control::Slew(slew) if knowledge.is_none() && slew.knowledge_bound.is_some() => {
            return Err(loc.error(
                "keepout.knowledge_bound_deg",
                "applies only with knowledge = \"estimated\": on the true state the zones are planned as given".into(),
            ));
        }
        _ => {}
    }
    if raw.output.every == 0 {
        return Err(loc.error("output.every", "0 must be at least 1".into()));
    }
    notes.extend(actuation::notes(
        actuation.as_ref(),
        duration,
        matches!(control, Control::Slew(_)),
        friction.is_some(),
        !unmodelled.0.is_empty(),
        no_pointing,
        control_period,
    ));
    Ok(Scenario {
        name: raw.name,
        description: raw.description,
        duration,
        control_period,
        inertia,
        plant_inertia,
        wheels,
        wheel_momenta0,
        control,
        attitude0,
        w0,
        disturbances,
        integrator,
        rapier: rapier_spec,
        rapier_plant,
        record_every: raw.output.every,
        plots: raw.output.plots,
        notes,
        gain_design,
        knowledge,
        actuation,
        friction,
    })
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
