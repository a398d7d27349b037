//! The `[sun]` section: where the Sun is, for desaturation runs (chapter 4) and for star
//! trackers that the Sun blinds (`exclusions = [{ body = "sun", .. }]`).

use super::locator::Locator;
use crate::error::ScenarioError;
use lyra_plant::env::sun::SunModel;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum SunFile {
    /// The seed's: uniform in the ecliptic, one turn a sidereal year.
    Uniform {
        #[serde(default)]
        longitude_deg: f64,
    },
    /// The analytic ephemeris from an epoch (Julian date of t = 0).
    Ephemeris { epoch_jd: f64 },
}

/// The Sun a `[sun]` section describes.
pub(super) fn sun_model(loc: &Locator, file: &SunFile) -> Result<SunModel, ScenarioError> {
    Ok(match *file {
        SunFile::Uniform { longitude_deg } => SunModel::uniform(longitude_deg.to_radians()),
        SunFile::Ephemeris { epoch_jd } => {
            if !lyra_plant::env::sun::EPHEMERIS_SPAN_JD.contains(&epoch_jd) {
                return Err(loc.error(
                    "sun.epoch_jd",
                    format!("{epoch_jd} is outside 1900–2100, where the ephemeris holds"),
                ));
            }
            SunModel::Ephemeris { epoch_jd }
        }
    })
}
