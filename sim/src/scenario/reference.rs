//! The `[reference]` section: an inertial hold, an axis profile, a ground route (chapter 3)
//! or a keep-out pointing target (chapter 2).

use super::attitude::{attitude, polar_deg, rotation_matrix, AttitudeFile};
use super::controller::GainValue;
use super::locator::{positive, vector, Locator};
use super::orbit::{earth_orbit, OrbitFile};
use super::{slew, File};
use crate::control::Control;
use crate::error::ScenarioError;
use crate::ground_track::read_waypoints;
use lyra_controller::guidance::profiles::{AxisProfile, InertialHold};
use lyra_controller::guidance::route::{
    Camera, Ellipsoid, Route, RouteError, RouteReference, SeedRoute, WaypointRoute,
};
use lyra_controller::keepout::plan::gains::Gain;
use lyra_controller::{Attitude, ThreeAxisLaw};
use lyra_plant::env::orbit::Orbit;
use nalgebra::{Matrix3, Unit, Vector3};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum ReferenceFile {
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
    Route(RouteFile),
    /// A body axis pointed at a fixed inertial target (the keep-out slew).
    Pointing {
        #[serde(default = "default_z")]
        body_axis: [f64; 3],
        target: Option<[f64; 3]>,
        target_polar_deg: Option<[f64; 2]>,
    },
}

pub(super) fn default_off_nadir() -> f64 {
    60.0
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
pub(super) enum EllipsoidName {
    Krasovsky,
    Wgs84,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RouteShapeFile {
    /// (3.10): φ = π/2 − k p, λ = α sin(l p)/sin(k p).
    Seed { alpha: f64, l: f64, k: f64, p0: f64 },
    /// Waypoints from a GeoJSON LineString file (relative to the scenario), smoothly
    /// interpolated; the pass starts at the fifth (the interpolant bends most at its ends).
    Geojson { file: String },
}

pub(super) fn default_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

pub(super) fn default_period() -> f64 {
    1.0
}

/// The ground route, its Earth, the camera and the orbit of chapter 3's reference.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RouteFile {
    pub(super) route: RouteShapeFile,
    /// Default: Krasovsky for the seed's route, WGS-84 for a GeoJSON one.
    pub(super) ellipsoid: Option<EllipsoidName>,
    pub(super) focal_length: f64,
    pub(super) image_speed: f64,
    #[serde(default = "default_off_nadir")]
    pub(super) max_off_nadir_deg: f64,
    pub(super) orbit: OrbitFile,
    #[serde(default)]
    pub(super) greenwich_deg: f64,
    /// G, rows: body components of a camera-axis vector are `G v_camera`. Default E.
    pub(super) camera_to_body: Option<[[f64; 3]; 3]>,
}

/// What the run controls by: a three-axis law tracking the reference, or the keep-out slew to
/// a pointing target (which takes the keep-out law's gains and the `[keepout]` zones).
#[allow(clippy::too_many_arguments)]
pub(super) fn control(
    loc: &Locator,
    raw: &File,
    file: &ReferenceFile,
    law: Option<ThreeAxisLaw>,
    start: (Attitude, Vector3<f64>),
    craft: slew::Craft,
    duration: f64,
    base: &Path,
    knowledge: Option<(&super::KnowledgeSpec, &crate::knowledge_bound::DerivedBound)>,
) -> Result<Control, ScenarioError> {
    let c = &raw.controller;
    let (attitude0, w0) = start;
    Ok(match (file, law) {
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
            let gain = |name: &str, v: Option<GainValue>| -> Result<Gain, ScenarioError> {
                match c.gain(loc, name, v)?.gain() {
                    Gain::Given(x) => Ok(Gain::Given(positive(
                        loc,
                        &format!("controller.{name}"),
                        x,
                    )?)),
                    Gain::Auto => Ok(Gain::Auto),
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
                    craft,
                    duration,
                    knowledge,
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
        (ReferenceFile::Route(route), Some(law)) => Control::ThreeAxis {
            law,
            reference: Box::new(route_reference(loc, route, base, duration)?),
        },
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
    })
}

/// The push-broom camera's reference (3.4) along a ground route, from the route section.
fn route_reference(
    loc: &Locator,
    route: &RouteFile,
    base: &Path,
    duration: f64,
) -> Result<RouteReference, ScenarioError> {
    let RouteFile {
        route,
        ellipsoid,
        focal_length,
        image_speed,
        max_off_nadir_deg,
        orbit,
        greenwich_deg,
        camera_to_body,
    } = route;

    let o = earth_orbit(loc, "reference.orbit", orbit)?;
    let ephemeris = Box::new(move |t: f64| (o.position(t), o.velocity(t)));
    let (shape, p0): (Box<dyn Route>, f64) = match route {
        RouteShapeFile::Seed { alpha, l, k, p0 } => (
            Box::new(SeedRoute {
                alpha: *alpha,
                l: *l,
                k: *k,
            }),
            *p0,
        ),
        RouteShapeFile::Geojson { file } => {
            let path = base.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                loc.error(
                    "reference.route.file",
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            let points = read_waypoints(&text).map_err(|e| {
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
    // The seed's route is on its Krasovsky ellipsoid; GeoJSON positions are geodetic WGS-84
    // (RFC 7946). Either may be overridden: waypoints are then geodetic on the chosen Earth.
    let default = match route {
        RouteShapeFile::Seed { .. } => EllipsoidName::Krasovsky,
        RouteShapeFile::Geojson { .. } => EllipsoidName::Wgs84,
    };
    let earth = match ellipsoid.unwrap_or(default) {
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
            RouteError::Input { field, .. } => match *field {
                "camera.focal_length" => "reference.focal_length",
                "camera.image_speed" => "reference.image_speed",
                _ => "reference.orbit.radius",
            },
            _ => "reference.route",
        };
        loc.error(field, e.to_string())
    })?;
    Ok(reference)
}
