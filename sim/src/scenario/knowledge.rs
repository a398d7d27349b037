//! What the controller knows: `knowledge = "truth"` (the default) or `"estimated"`, with the
//! `[[star_tracker]]`, `[gyro]` and `[estimator]` sections (scenarios/README.md). Datasheet
//! units in the file (arcsec, °/√h, °/h/√h, °/h, ppm), SI from here on.

use super::locator::{positive, vector, Locator};
use crate::error::ScenarioError;
use crate::sensors::{Bright, Exclusion, GyroSpec, StarTrackerSpec};
use lyra_plant::env::moon::{MoonEphemeris, MoonSight};
use lyra_plant::env::orbit::EarthOrbit;
use lyra_plant::env::sun::SunModel;
use nalgebra::Vector3;
use serde::Deserialize;

const DEG: f64 = std::f64::consts::PI / 180.0;
const ARCSEC: f64 = DEG / 3600.0;

/// `knowledge`.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum KnowledgeName {
    /// The controller sees the true state.
    #[default]
    Truth,
    /// The controller flies on the estimator's output.
    Estimated,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ExclusionFile {
    /// A fixed inertial direction,
    direction: Option<[f64; 3]>,
    /// or a body: "sun", with the scenario's `[sun]` model, "earth", seen from its `[orbit]`
    /// (the half-angle then from the Earth's limb), or "moon", on the date of its `[sun]`
    /// ephemeris, seen from its `[orbit]` if it has one (the half-angle from the Moon's limb),
    body: Option<String>,
    /// or a keep-out zone's name.
    zone: Option<String>,
    half_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StarTrackerFile {
    boresight: [f64; 3],
    x_axis: Option<[f64; 3]>,
    noise_cross_arcsec: f64,
    noise_about_arcsec: f64,
    rate_hz: f64,
    #[serde(default)]
    latency_s: f64,
    #[serde(default)]
    exclusions: Vec<ExclusionFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GyroFile {
    rate_hz: f64,
    arw_deg_rt_h: f64,
    rrw_deg_h_rt_h: f64,
    bias_deg_h: Option<[f64; 3]>,
    #[serde(default)]
    scale_factor_ppm: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EstimatorFile {
    kind: EstimatorKind,
    initial_attitude_sigma_deg: f64,
    initial_bias_sigma_deg_h: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum EstimatorKind {
    Mekf,
}

/// The file's knowledge keys, as they sit at its top level.
pub(super) struct KnowledgeFiles<'a> {
    pub knowledge: KnowledgeName,
    pub seed: u64,
    pub star_tracker: &'a [StarTrackerFile],
    pub gyro: Option<&'a GyroFile>,
    pub estimator: Option<&'a EstimatorFile>,
    /// The `[sun]` model, for exclusions of `body = "sun"`.
    pub sun: Option<SunModel>,
    /// The keep-out zones, for exclusions of `zone = "name"`.
    pub zones: Vec<super::slew::ZoneDirection>,
    /// The `[orbit]`, for exclusions of `body = "earth"` and where `body = "moon"` is seen
    /// from.
    pub orbit: Option<EarthOrbit>,
}

/// Whether some tracker of `knowledge` has an exclusion whose bright body is `of_kind`.
fn sees(knowledge: &Option<KnowledgeSpec>, of_kind: impl Fn(&Bright) -> bool) -> bool {
    knowledge
        .iter()
        .flat_map(|k| &k.trackers)
        .any(|t| t.exclusions.iter().any(|e| of_kind(&e.direction)))
}

/// Outside a desaturation run an `[orbit]` is read only by the trackers' exclusions of the
/// Earth and the Moon: refused by its name when none reads it.
pub(super) fn orbit_is_read(
    loc: &Locator,
    knowledge: &Option<KnowledgeSpec>,
) -> Result<(), ScenarioError> {
    if sees(knowledge, |b| {
        matches!(b, Bright::Earth(_) | Bright::Moon(_))
    }) {
        Ok(())
    } else {
        Err(loc.error(
            "orbit",
            "is read only by a desaturation run and by star-tracker exclusions of body = \"earth\" or \"moon\": add its [desaturation] section, or such an exclusion".into(),
        ))
    }
}

/// Outside a desaturation run a `[sun]` is read only by the trackers' exclusions of the Sun
/// and the Moon (its date): the note that it changes nothing when none reads it.
pub(super) fn sun_unread(knowledge: &Option<KnowledgeSpec>) -> Option<String> {
    let read = sees(knowledge, |b| matches!(b, Bright::Sun(_) | Bright::Moon(_)));
    (!read).then(|| {
        "the [sun] section is read only by a desaturation run and by star-tracker exclusions of body = \"sun\" or \"moon\", and this run has neither: it changes nothing".to_string()
    })
}

/// Validated estimated knowledge: the sensors, the filter's prior, and the run's seed.
#[derive(Clone, Debug, PartialEq)]
pub struct KnowledgeSpec {
    /// Every random stream of the run derives from it.
    pub seed: u64,
    /// The star trackers, in file order (`st1`, `st2`, … in the recording).
    pub trackers: Vec<StarTrackerSpec>,
    /// The gyro; its `bias` is the file's, or zero when `bias_drawn`.
    pub gyro: GyroSpec,
    /// The initial bias is drawn per seed from the estimator's prior.
    pub bias_drawn: bool,
    /// 1σ of the initial attitude error, rad, each axis.
    pub attitude_sigma: f64,
    /// 1σ of the initial bias error, rad/s, each axis.
    pub bias_sigma: f64,
    /// The pointing bound this knowledge allows a three-axis law (set once the law and the
    /// disturbances are read).
    pub pointing: Option<crate::knowledge_bound::PointingBound>,
}

fn finite3(loc: &Locator, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, ScenarioError> {
    let v = vector(v);
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(loc.error(field, "must be three finite numbers".into()))
    }
}

fn direction(loc: &Locator, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, ScenarioError> {
    let v = finite3(loc, field, v)?;
    let n = v.norm();
    if n > 1e-12 {
        Ok(v / n)
    } else {
        Err(loc.error(field, format!("{v:?} is not a direction (zero length)")))
    }
}

fn at_least_zero(loc: &Locator, field: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(loc.error(field, format!("{value} must be zero or more")))
    }
}

/// The knowledge the file asks for: None for truth. Sensor sections without
/// `knowledge = "estimated"` are refused, so that nobody believes a run flew them.
pub(super) fn knowledge(
    loc: &Locator,
    files: &KnowledgeFiles,
    control_period: f64,
) -> Result<Option<KnowledgeSpec>, ScenarioError> {
    if files.knowledge == KnowledgeName::Truth {
        let given = [
            ("star_tracker", !files.star_tracker.is_empty()),
            ("gyro", files.gyro.is_some()),
            ("estimator", files.estimator.is_some()),
        ];
        if let Some((section, _)) = given.iter().find(|(_, g)| *g) {
            return Err(loc.error(
                section,
                format!(
                    "[{section}] is flown only with knowledge = \"estimated\" (knowledge is \"truth\": the controller sees the true state)"
                ),
            ));
        }
        return Ok(None);
    }
    let missing = |section: &str| {
        loc.error(
            "knowledge",
            format!("knowledge = \"estimated\" needs a [{section}] section"),
        )
    };
    let gyro_file = files.gyro.ok_or_else(|| missing("gyro"))?;
    let estimator = files.estimator.ok_or_else(|| missing("estimator"))?;
    if files.star_tracker.is_empty() {
        return Err(missing("[star_tracker]"));
    }
    // The one kind there is; the key is there so that a file says which filter it wants.
    match estimator.kind {
        EstimatorKind::Mekf => {}
    }
    let attitude_sigma = positive(
        loc,
        "estimator.initial_attitude_sigma_deg",
        estimator.initial_attitude_sigma_deg,
    )? * DEG;
    let bias_sigma = positive(
        loc,
        "estimator.initial_bias_sigma_deg_h",
        estimator.initial_bias_sigma_deg_h,
    )? * DEG
        / 3600.0;

    let rate_hz = positive(loc, "gyro.rate_hz", gyro_file.rate_hz)?;
    // An estimate must exist at every control sample: the gyro samples there.
    let per_sample = rate_hz * control_period;
    if (per_sample - per_sample.round()).abs() > 1e-9 * per_sample.max(1.0) || per_sample < 0.5 {
        return Err(loc.error(
            "gyro.rate_hz",
            format!(
                "{rate_hz} Hz must be a whole multiple of the control rate {} Hz, so that the gyro samples at every control sample",
                1.0 / control_period
            ),
        ));
    }
    let gyro = GyroSpec {
        rate_hz,
        arw: at_least_zero(loc, "gyro.arw_deg_rt_h", gyro_file.arw_deg_rt_h)? * DEG / 60.0,
        rrw: at_least_zero(loc, "gyro.rrw_deg_h_rt_h", gyro_file.rrw_deg_h_rt_h)? * DEG
            / 3600.0
            / 60.0,
        bias: match gyro_file.bias_deg_h {
            Some(b) => finite3(loc, "gyro.bias_deg_h", b)? * (DEG / 3600.0),
            None => Vector3::zeros(),
        },
        scale_factor: finite3(loc, "gyro.scale_factor_ppm", gyro_file.scale_factor_ppm)? * 1e-6,
    };

    let mut trackers = Vec::with_capacity(files.star_tracker.len());
    for (i, t) in files.star_tracker.iter().enumerate() {
        let field = |name: &str| format!("star_tracker[{i}].{name}");
        let boresight = direction(loc, &field("boresight"), t.boresight)?;
        let x_axis = match t.x_axis {
            Some(x) => {
                let x = direction(loc, &field("x_axis"), x)?;
                if (x - boresight * boresight.dot(&x)).norm() < 1e-6 {
                    return Err(loc.error(
                        &field("x_axis"),
                        "lies along the boresight: it must have a part across it".into(),
                    ));
                }
                Some(x)
            }
            None => None,
        };
        let mut exclusions = Vec::with_capacity(t.exclusions.len());
        for (j, e) in t.exclusions.iter().enumerate() {
            let f = |name: &str| field(&format!("exclusions[{j}].{name}"));
            let half = e.half_angle_deg;
            if !(half.is_finite() && (0.0..180.0).contains(&half)) {
                return Err(loc.error(
                    &f("half_angle_deg"),
                    format!("{half} must be at least 0 and under 180"),
                ));
            }
            let bright = match (&e.direction, &e.body, &e.zone) {
                (Some(d), None, None) => Bright::Inertial(direction(loc, &f("direction"), *d)?),
                (None, Some(body), None) if body == "sun" => match files.sun {
                    Some(sun) => Bright::Sun(sun),
                    None => {
                        return Err(loc.error(
                            &f("body"),
                            "\"sun\" needs the scenario's [sun] section (kind = \"uniform\" or \"ephemeris\") to know where the Sun is".into(),
                        ))
                    }
                },
                (None, Some(body), None) if body == "earth" => match files.orbit {
                    Some(orbit) => Bright::Earth(orbit),
                    None => {
                        return Err(loc.error(
                            &f("body"),
                            "\"earth\" needs the scenario's [orbit] section (radius, or semi_major_axis with eccentricity, or perigee_radius with apogee_radius) to know where the Earth is".into(),
                        ))
                    }
                },
                (None, Some(body), None) if body == "moon" => match files.sun {
                    Some(SunModel::Ephemeris { epoch_jd }) => Bright::Moon(MoonSight {
                        moon: MoonEphemeris { epoch_jd },
                        from: files.orbit,
                    }),
                    _ => {
                        return Err(loc.error(
                            &f("body"),
                            "\"moon\" needs the run's date, the epoch_jd of the scenario's [sun] section with kind = \"ephemeris\", to know where the Moon is".into(),
                        ))
                    }
                },
                (None, Some(body), None) => {
                    return Err(loc.error(
                        &f("body"),
                        format!("\"{body}\" is not a body lyra knows: \"sun\", \"earth\" or \"moon\""),
                    ))
                }
                (None, None, Some(zone)) => {
                    let Some(named) = files.zones.iter().find(|z| &z.name == zone) else {
                        let names: Vec<&str> = files.zones.iter().map(|z| z.name.as_str()).collect();
                        return Err(loc.error(
                            &f("zone"),
                            if names.is_empty() {
                                format!("\"{zone}\": the scenario has no keep-out zone (they are [[keepout.zones]] of a keep-out slew)")
                            } else {
                                format!("\"{zone}\" is none of the keep-out zones: {}", names.join(", "))
                            },
                        ));
                    };
                    match named.cone {
                        Some((direction, motion)) => Bright::Zone { direction, motion },
                        None => {
                            return Err(loc.error(
                                &f("zone"),
                                format!("\"{zone}\" is an ellipse, which has no one direction: name a cone zone, or give a direction"),
                            ))
                        }
                    }
                }
                _ => {
                    return Err(loc.error(
                        &field(&format!("exclusions[{j}]")),
                        "needs exactly one of direction, body or zone".into(),
                    ))
                }
            };
            exclusions.push(Exclusion {
                direction: bright,
                half_angle: half * DEG,
            });
        }
        let latency = at_least_zero(loc, &field("latency_s"), t.latency_s)?;
        // A late sample is re-flown from the interval holding its epoch, which must still be
        // among those the estimator keeps.
        let rates: f64 = files.star_tracker.iter().map(|t| t.rate_hz.max(0.0)).sum();
        let needed = crate::sensors::intervals_needed(latency, rate_hz, rates);
        let kept = crate::sensors::KEPT_INTERVALS;
        if needed > kept as f64 {
            return Err(loc.error(
                &field("latency_s"),
                format!(
                    "{latency} s is later than the estimator can re-fly: with the gyro at {rate_hz} Hz and the trackers at {rates} Hz in all it needs {needed:.0} propagation intervals, and keeps {kept}"
                ),
            ));
        }
        trackers.push(StarTrackerSpec {
            boresight,
            x_axis,
            noise_cross: positive(loc, &field("noise_cross_arcsec"), t.noise_cross_arcsec)?
                * ARCSEC,
            noise_about: positive(loc, &field("noise_about_arcsec"), t.noise_about_arcsec)?
                * ARCSEC,
            rate_hz: positive(loc, &field("rate_hz"), t.rate_hz)?,
            latency,
            exclusions,
        });
    }
    Ok(Some(KnowledgeSpec {
        seed: files.seed,
        trackers,
        gyro,
        bias_drawn: gyro_file.bias_deg_h.is_none(),
        pointing: None,
        attitude_sigma,
        bias_sigma,
    }))
}
