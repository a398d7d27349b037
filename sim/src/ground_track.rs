//! Routes and ground tracks as GeoJSON (RFC 7946): positions are `[longitude, latitude]` in
//! degrees, latitude geodetic, with an optional height above the ellipsoid (m) as a third
//! coordinate. Parsing and writing go through the `geojson` crate; the controller crate sees
//! only [`Waypoint`]s.

use geojson::{Feature, FeatureCollection, GeoJson, Geometry, GeometryValue, JsonObject};
use lyra_controller::guidance::route::Waypoint;
use thiserror::Error;

/// Why a GeoJSON route was refused.
#[derive(Debug, Error)]
pub enum GeoJsonError {
    /// Not GeoJSON at all (the parser's message, with its line and column).
    #[error("not GeoJSON: {0}")]
    Parse(#[from] geojson::Error),
    /// A geometry other than a LineString.
    #[error("the geometry is a {0}, not a LineString")]
    NotLineString(String),
    /// No geometry where one was expected.
    #[error("no GeoJSON geometry found (expected a LineString)")]
    NoGeometry,
    /// A position that is not a longitude and latitude.
    #[error("position {index}: {position:?} is not [longitude, latitude] in degrees (latitude within ±90°)")]
    Position {
        /// Its index in the LineString.
        index: usize,
        /// As given.
        position: Vec<f64>,
    },
}

/// The waypoints of a LineString, given as the geometry itself, a Feature, or the first
/// Feature of a FeatureCollection.
pub fn read_waypoints(text: &str) -> Result<Vec<Waypoint>, GeoJsonError> {
    let doc: GeoJson = text.parse().map_err(GeoJsonError::Parse)?;
    let geometry = match doc {
        GeoJson::Geometry(g) => Some(g),
        GeoJson::Feature(f) => f.geometry,
        GeoJson::FeatureCollection(c) => c.features.into_iter().next().and_then(|f| f.geometry),
    }
    .ok_or(GeoJsonError::NoGeometry)?;
    let coordinates = match geometry.value {
        GeometryValue::LineString { coordinates } => coordinates,
        other => return Err(GeoJsonError::NotLineString(other.type_name().to_string())),
    };
    coordinates
        .iter()
        .enumerate()
        .map(|(index, p)| {
            let p = p.as_slice();
            let bad = || GeoJsonError::Position {
                index,
                position: p.to_vec(),
            };
            let (lon, lat) = (p[0], p[1]);
            let height = p.get(2).copied().unwrap_or(0.0);
            if !(lon.is_finite() && (-90.0..=90.0).contains(&lat) && height.is_finite()) {
                return Err(bad());
            }
            Ok(Waypoint {
                lat: lat.to_radians(),
                lon: lon.to_radians(),
                height,
            })
        })
        .collect()
}

/// A FeatureCollection holding one LineString named `name`, through `positions`
/// (`[longitude, latitude]`, degrees, geodetic); positions with a non-finite coordinate are
/// left out.
pub fn line_collection(name: &str, positions: &[[f64; 2]]) -> String {
    let mut properties = JsonObject::new();
    properties.insert("name".into(), name.into());
    properties.insert("source".into(), "lyra".into());
    let line = positions
        .iter()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .copied();
    let feature = Feature {
        geometry: Some(Geometry::new_line_string(line)),
        properties: Some(properties),
        ..Feature::default()
    };
    let collection = FeatureCollection {
        features: vec![feature],
        ..FeatureCollection::default()
    };
    serde_json::to_string_pretty(&collection).expect("a FeatureCollection serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What lyra writes it reads back: the same positions, in degrees to rounding.
    #[test]
    fn a_written_line_reads_back_as_the_same_waypoints() {
        let positions = [[5.74, 75.10], [4.59, 74.53], [-179.9, 0.0], [179.9, -89.5]];
        let text = line_collection("route", &positions);
        let back = read_waypoints(&text).unwrap();
        assert_eq!(back.len(), positions.len());
        for (w, p) in back.iter().zip(&positions) {
            assert!((w.lon.to_degrees() - p[0]).abs() < 1e-12, "{w:?} {p:?}");
            assert!((w.lat.to_degrees() - p[1]).abs() < 1e-12, "{w:?} {p:?}");
            assert_eq!(w.height, 0.0);
        }
        let with_height = r#"{"type": "LineString", "coordinates": [[1, 2, 350.5], [3, 4]]}"#;
        let w = read_waypoints(with_height).unwrap();
        assert_eq!((w[0].height, w[1].height), (350.5, 0.0));
    }

    #[test]
    fn bad_geojson_is_refused_naming_what_is_wrong() {
        let polygon = r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1],[0,0]]]}"#;
        assert!(matches!(
            read_waypoints(polygon),
            Err(GeoJsonError::NotLineString(kind)) if kind == "Polygon"
        ));
        assert!(matches!(
            read_waypoints("{nope"),
            Err(GeoJsonError::Parse(_))
        ));
        let text = r#"{"type": "LineString", "coordinates": [[0, 10], [0, 95]]}"#;
        let err = read_waypoints(text).unwrap_err();
        assert!(
            matches!(&err, GeoJsonError::Position { index: 1, position } if position == &[0.0, 95.0]),
            "{err:?}"
        );
        assert!(err.to_string().contains("position 1"));
        let empty = r#"{"type": "FeatureCollection", "features": []}"#;
        assert!(matches!(
            read_waypoints(empty),
            Err(GeoJsonError::NoGeometry)
        ));
    }
}
