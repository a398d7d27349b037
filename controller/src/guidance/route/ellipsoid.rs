//! Earth ellipsoids of revolution: the surface point at a geocentric latitude (sec. 3.7), the
//! point at a geodetic latitude and height and back (the latitude of maps, GIS and RFC 7946
//! GeoJSON), and the ray hit (3.7)–(3.8).
//!
//! Geodetic latitude φ is the angle between the equator and the ellipsoid's normal; the
//! geocentric latitude ψ of a surface point is that of its radius vector. With
//! `e² = 1 − b²/a²` and `N(φ) = a/√(1 − e² sin²φ)` (the prime vertical radius), the point at
//! geodetic (φ, λ) and height h is
//!
//! ```text
//! ((N + h) cos φ cos λ, (N + h) cos φ sin λ, (N (1 − e²) + h) sin φ)
//! ```
//!
//! and on the surface `tan ψ = (b/a)² tan φ`.

use crate::jet::Jet;
use nalgebra::Vector3;

/// An Earth ellipsoid of revolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Equatorial radius a, m.
    pub a: f64,
    /// Polar radius b, m.
    pub b: f64,
}

impl Ellipsoid {
    /// Krasovsky 1940: a = 6378245 m, 1/f = 298.3 (the seed's).
    pub fn krasovsky() -> Self {
        Self::from_flattening(6_378_245.0, 298.3)
    }

    /// WGS-84: a = 6378137 m, 1/f = 298.257223563.
    pub fn wgs84() -> Self {
        Self::from_flattening(6_378_137.0, 298.257_223_563)
    }

    fn from_flattening(a: f64, inverse_f: f64) -> Self {
        Self {
            a,
            b: a * (1.0 - 1.0 / inverse_f),
        }
    }

    /// The surface point at geocentric latitude φ and longitude λ (jets of the route
    /// parameter), Greenwich axes: `h(φ)(cos λ cos φ, sin λ cos φ, sin φ)`,
    /// `h(φ) = 1/√(cos²φ/a² + sin²φ/b²)` (sec. 3.7).
    pub fn surface(&self, lat: Jet, lon: Jet) -> [Jet; 3] {
        let (cp, sp) = (lat.cos(), lat.sin());
        let h = (cp * cp * (1.0 / (self.a * self.a)) + sp * sp * (1.0 / (self.b * self.b)))
            .sqrt()
            .recip();
        [h * lon.cos() * cp, h * lon.sin() * cp, h * sp]
    }

    /// The first eccentricity squared, `e² = 1 − b²/a²`.
    pub fn eccentricity_squared(&self) -> f64 {
        1.0 - (self.b * self.b) / (self.a * self.a)
    }

    /// The point at geodetic latitude φ, longitude λ (rad) and height h above the ellipsoid
    /// (m), Greenwich axes, over jets of the route parameter (module docs).
    pub fn geodetic_point(&self, lat: Jet, lon: Jet, height: Jet) -> [Jet; 3] {
        let e2 = self.eccentricity_squared();
        let (cp, sp) = (lat.cos(), lat.sin());
        let n = (sp * sp * -e2 + 1.0).sqrt().recip() * self.a;
        let horizontal = (n + height) * cp;
        [
            horizontal * lon.cos(),
            horizontal * lon.sin(),
            (n * (1.0 - e2) + height) * sp,
        ]
    }

    /// Geodetic latitude, longitude (rad) and height (m) of a Greenwich point, the inverse of
    /// [`Ellipsoid::geodetic_point`]: Newton's iteration on `z = (N(1 − e²) + h) sin φ` with
    /// `p = (N + h) cos φ`, from the latitude the point would have at h = 0, to rounding.
    pub fn to_geodetic(&self, x: &Vector3<f64>) -> (f64, f64, f64) {
        let e2 = self.eccentricity_squared();
        let p = x.x.hypot(x.y);
        let lon = x.y.atan2(x.x);
        // φ from tan φ = z / (p (1 − e² N/(N + h))), iterated; N/(N + h) starts at 1.
        let mut lat = x.z.atan2(p * (1.0 - e2));
        let mut height = 0.0;
        for _ in 0..8 {
            let (s, c) = lat.sin_cos();
            let n = self.a / (1.0 - e2 * s * s).sqrt();
            // The better-conditioned of the two expressions for h.
            height = if c.abs() > s.abs() {
                p / c - n
            } else {
                x.z / s - n * (1.0 - e2)
            };
            let next = x.z.atan2(p * (1.0 - e2 * n / (n + height)));
            let done = (next - lat).abs() < 1e-15;
            lat = next;
            if done {
                break;
            }
        }
        (lat, lon, height)
    }

    /// True when the point (m) is outside the ellipsoid.
    pub fn is_outside(&self, x: &Vector3<f64>) -> bool {
        (x.x * x.x + x.y * x.y) / (self.a * self.a) + x.z * x.z / (self.b * self.b) > 1.0
    }

    /// The nearer intersection of the ray `origin + s·dir` (dir unit) with the ellipsoid:
    /// the smaller root s ≥ 0 of (3.7)–(3.8), or None if the ray misses it.
    pub fn ray_hit(&self, origin: &Vector3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let w = Vector3::new(
            1.0 / (self.a * self.a),
            1.0 / (self.a * self.a),
            1.0 / (self.b * self.b),
        );
        let qa = dir.component_mul(dir).dot(&w);
        let qb = 2.0 * origin.component_mul(dir).dot(&w);
        let qc = origin.component_mul(origin).dot(&w) - 1.0;
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let s = (-qb - disc.sqrt()) / (2.0 * qa);
        (s >= 0.0).then_some(s)
    }
}
