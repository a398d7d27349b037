//! Earth ellipsoids of revolution: the surface point (sec. 3.7) and the ray hit (3.7)–(3.8).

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
