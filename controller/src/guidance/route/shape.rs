//! Route shapes: the seed's route (3.10) and routes through waypoints, written over jets so
//! that the route point is differentiated exactly.

use super::gaussian_fit::{self, Fit};
use super::Ellipsoid;
use crate::jet::Jet;
use nalgebra::Vector3;

/// A ground route: the route point as a function of the parameter p, written over [`Jet`]s so
/// that r_p is differentiated exactly.
pub trait Route: Send + Sync {
    /// r_p(p), Greenwich axes, m, for the Earth `earth`.
    fn point(&self, p: Jet, earth: &Ellipsoid) -> [Jet; 3];
    /// The parameter at the route's end, where it has one (a waypoint route's last point).
    fn end(&self) -> Option<f64> {
        None
    }
}

/// A waypoint: geodetic latitude and longitude (rad) and height above the ellipsoid (m), as
/// maps and GeoJSON (RFC 7946) give them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// Geodetic latitude φ, rad.
    pub lat: f64,
    /// Longitude λ, rad.
    pub lon: f64,
    /// Height above the ellipsoid, m.
    pub height: f64,
}

/// The seed's route (3.10): `φ = π/2 − k p`, `λ = α sin(l p)/sin(k p)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedRoute {
    /// α, rad.
    pub alpha: f64,
    /// l.
    pub l: f64,
    /// k.
    pub k: f64,
}

impl SeedRoute {
    /// (ψ(p), λ(p)): the seed's latitude is geocentric (sec. 3.7).
    pub fn lat_lon(&self, p: Jet) -> (Jet, Jet) {
        let lat = (p * -self.k) + core::f64::consts::FRAC_PI_2;
        let lon = (p * self.l).sin() * self.alpha / (p * self.k).sin();
        (lat, lon)
    }
}

impl Route for SeedRoute {
    fn point(&self, p: Jet, earth: &Ellipsoid) -> [Jet; 3] {
        let (lat, lon) = self.lat_lon(p);
        earth.surface(lat, lon)
    }
}

/// A route through [`Waypoint`]s (geodetic latitude, longitude, height), each interpolated by
/// Gaussian radial basis functions plus a linear term in the cumulative arc length p (rad,
/// between the waypoints' directions on the unit sphere): infinitely smooth,
/// so r_p is three times differentiable as the method needs, and exact at every waypoint.
/// The width is twice the mean spacing (the smallest that keeps the curvature of a
/// well-sampled route: measured on route (3.10)). Refused: fewer than 4 points, a repeated point, spacing that
/// varies more than 10× between neighbours (the interpolant would oscillate), or a system too
/// ill-conditioned to solve.
///
/// A radial-basis interpolant bends most near its ends, where it has points on one side only.
/// So the route is extended past each end by [`PHANTOMS`] points, the first (last) waypoints
/// reflected through the end point (`P₋ₖ = 2P₀ − Pₖ` in latitude, longitude and height): the
/// curve then passes each end as it passes an interior point, with the tangent kept and no
/// curvature made up. The pass flies from the first waypoint ([`WaypointRoute::start`]) to
/// the last ([`Route::end`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointRoute {
    pub(super) knots: Vec<f64>,
    pub(super) width: f64,
    lat: Fit,
    lon: Fit,
    height: Fit,
    /// The waypoints' parameters (arc, rad, from the first phantom point).
    waypoints: core::ops::Range<usize>,
    /// The route's length in arc from the first waypoint to the last, rad.
    pub length: f64,
}

/// The points reflected past each end of a waypoint route (at most the waypoints less one).
pub const PHANTOMS: usize = 4;

/// Why waypoints cannot make a smooth route.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum WaypointError {
    /// Fewer than four.
    #[error("{0} waypoints: a route needs at least 4")]
    TooFew(usize),
    /// Two neighbours at the same place.
    #[error("waypoints {0} and {1} coincide")]
    Coincide(usize, usize),
    /// Neighbouring spacings more than 10× apart.
    #[error("the spacing changes {ratio:.1}× at waypoint {at}: resample the route more evenly (the interpolant would oscillate, not smooth enough)")]
    Uneven {
        /// The waypoint.
        at: usize,
        /// The larger spacing over the smaller.
        ratio: f64,
    },
    /// The interpolation system is singular or ill-conditioned.
    #[error("the waypoint interpolation is {0}")]
    Conditioning(&'static str),
}

impl WaypointRoute {
    /// Interpolate the waypoints, in order.
    pub fn new(points: &[Waypoint]) -> Result<Self, WaypointError> {
        if points.len() < 4 {
            return Err(WaypointError::TooFew(points.len()));
        }
        for i in 1..points.len() {
            let (a, b) = (points[i - 1], points[i]);
            if a == b {
                return Err(WaypointError::Coincide(i - 1, i));
            }
        }
        // The reflections, with the longitude unwrapped towards the end point so that a route
        // across ±180° reflects through it.
        let phantoms = PHANTOMS.min(points.len() - 1);
        let reflect = |end: Waypoint, p: Waypoint| {
            let mut lon = p.lon;
            while lon - end.lon > core::f64::consts::PI {
                lon -= core::f64::consts::TAU;
            }
            while lon - end.lon < -core::f64::consts::PI {
                lon += core::f64::consts::TAU;
            }
            Waypoint {
                lat: 2.0 * end.lat - p.lat,
                lon: 2.0 * end.lon - lon,
                height: 2.0 * end.height - p.height,
            }
        };
        let (first, last) = (points[0], points[points.len() - 1]);
        let mut extended: Vec<Waypoint> = (1..=phantoms)
            .rev()
            .map(|k| reflect(first, points[k]))
            .collect();
        extended.extend_from_slice(points);
        extended.extend((1..=phantoms).map(|k| reflect(last, points[points.len() - 1 - k])));
        let waypoints = phantoms..phantoms + points.len();
        let points = &extended[..];
        let unit = |w: Waypoint| {
            Vector3::new(
                w.lat.cos() * w.lon.cos(),
                w.lat.cos() * w.lon.sin(),
                w.lat.sin(),
            )
        };
        let mut knots = vec![0.0];
        let mut lons = vec![points[0].lon];
        for i in 1..points.len() {
            let d = unit(points[i - 1])
                .cross(&unit(points[i]))
                .norm()
                .atan2(unit(points[i - 1]).dot(&unit(points[i])));
            if d < 1e-9 {
                let at = |k: usize| k.saturating_sub(waypoints.start).min(waypoints.len() - 1);
                return Err(WaypointError::Coincide(at(i - 1), at(i)));
            }
            knots.push(knots[i - 1] + d);
            // Unwrap the longitude across ±180°.
            let mut lo = points[i].lon;
            while lo - lons[i - 1] > core::f64::consts::PI {
                lo -= core::f64::consts::TAU;
            }
            while lo - lons[i - 1] < -core::f64::consts::PI {
                lo += core::f64::consts::TAU;
            }
            lons.push(lo);
        }
        for i in waypoints.start + 1..waypoints.end - 1 {
            let (a, b) = (knots[i] - knots[i - 1], knots[i + 1] - knots[i]);
            if a / b > 10.0 || b / a > 10.0 {
                return Err(WaypointError::Uneven {
                    at: i - waypoints.start,
                    ratio: (a / b).max(b / a),
                });
            }
        }
        let length = knots[waypoints.end - 1] - knots[waypoints.start];
        let width = 2.0 * length / (waypoints.len() - 1) as f64;
        let lats: Vec<f64> = points.iter().map(|p| p.lat).collect();
        let heights: Vec<f64> = points.iter().map(|p| p.height).collect();
        let [lat, lon, height] = gaussian_fit::fit(&knots, width, [&lats, &lons, &heights])
            .map_err(|_| WaypointError::Conditioning("ill-conditioned"))?;
        Ok(Self {
            lat,
            lon,
            height,
            knots,
            width,
            waypoints,
            length,
        })
    }

    /// Where a pass starts: the first waypoint.
    pub fn start(&self) -> f64 {
        self.knots[self.waypoints.start]
    }

    /// The parameter p of waypoint `i` (from 0), if there is one.
    pub fn waypoint_parameter(&self, i: usize) -> Option<f64> {
        (i < self.waypoints.len()).then(|| self.knots[self.waypoints.start + i])
    }

    /// (φ(p), λ(p), h(p)): geodetic latitude and longitude (rad), height (m).
    pub fn geodetic(&self, p: Jet) -> (Jet, Jet, Jet) {
        (
            self.lat.value(&self.knots, self.width, p),
            self.lon.value(&self.knots, self.width, p),
            self.height.value(&self.knots, self.width, p),
        )
    }
}

impl Route for WaypointRoute {
    fn point(&self, p: Jet, earth: &Ellipsoid) -> [Jet; 3] {
        let (lat, lon, height) = self.geodetic(p);
        earth.geodetic_point(lat, lon, height)
    }

    fn end(&self) -> Option<f64> {
        Some(self.knots[self.waypoints.end - 1])
    }
}
