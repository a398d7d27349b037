//! Orbits in files: circular or Keplerian, refused when not an ellipse, inside the Earth, or
//! reaching past the Earth's Hill sphere.

use super::locator::{positive, Locator};
use crate::error::ScenarioError;
use lyra_plant::env::orbit::{CircularOrbit, EarthOrbit};
use lyra_plant::env::MU_EARTH;
use serde::Deserialize;

/// An orbit: circular (`radius`), or Keplerian from `semi_major_axis` and `eccentricity`, or
/// from `perigee_radius` and `apogee_radius`; exactly one of the three forms.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OrbitFile {
    pub(super) radius: Option<f64>,
    pub(super) semi_major_axis: Option<f64>,
    pub(super) eccentricity: Option<f64>,
    pub(super) perigee_radius: Option<f64>,
    pub(super) apogee_radius: Option<f64>,
    #[serde(default)]
    pub(super) inclination_deg: f64,
    #[serde(default)]
    pub(super) raan_deg: f64,
    /// Circular orbits: the argument of latitude at t = 0.
    #[serde(default)]
    pub(super) arg_latitude_deg: f64,
    /// Keplerian orbits: the argument of perigee.
    #[serde(default)]
    pub(super) arg_perigee_deg: f64,
    /// Keplerian orbits: the mean anomaly at t = 0.
    #[serde(default)]
    pub(super) mean_anomaly_deg: f64,
}

/// The Earth's polar radius, m: no orbit may dip under it.
pub(super) const EARTH_POLAR_RADIUS: f64 = 6.356e6;

/// The radius of the Earth's Hill sphere, m: `AU (μ_E / 3μ_S)^{1/3}`, with the Sun's μ_S from
/// Kepler's third law on the sidereal year, `4π² AU³ / year²` (about 1.5e9 m). Past it the
/// Sun, not the Earth, holds a body, and the two-body orbit the runs fly means nothing.
pub(super) fn earth_hill_radius() -> f64 {
    use lyra_plant::env::sun::{AU, SIDEREAL_YEAR};
    let mu_sun = 4.0 * std::f64::consts::PI.powi(2) * AU.powi(3) / SIDEREAL_YEAR.powi(2);
    AU * (MU_EARTH / (3.0 * mu_sun)).cbrt()
}

/// Refuse a farthest radius `r` (m) past the Earth's Hill sphere.
fn within_hill_sphere(loc: &Locator, field: &str, r: f64) -> Result<(), ScenarioError> {
    let hill = earth_hill_radius();
    if r > hill {
        return Err(loc.error(
            field,
            format!(
                "the orbit reaches {r:e} m from the Earth, past its Hill sphere ({hill:.3e} m): there the Sun, not the Earth, holds the orbit"
            ),
        ));
    }
    Ok(())
}

/// An Earth orbit from its file form, refused when it is not an ellipse, dips into the Earth
/// or reaches past its Hill sphere.
pub(super) fn earth_orbit(
    loc: &Locator,
    field: &str,
    orbit: &OrbitFile,
) -> Result<EarthOrbit, ScenarioError> {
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
        within_hill_sphere(loc, &format!("{field}.radius"), radius)?;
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
    if e < 1.0 {
        let farthest = match size_field {
            "semi_major_axis" => "semi_major_axis",
            _ => "apogee_radius",
        };
        within_hill_sphere(loc, &format!("{field}.{farthest}"), a * (1.0 + e))?;
    }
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
