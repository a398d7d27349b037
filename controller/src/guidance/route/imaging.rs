//! What the camera sees for an actual attitude: the image-motion conditions (3.2), the
//! ground-point map of sec. 3.5, and the rate and curvature limits of sec. 3.6 and (3.9).

use super::{Camera, Ellipsoid, RoutePoint, RouteReference, EARTH_RATE};
use crate::attitude::Attitude;
use nalgebra::{Matrix3, Vector3};

impl RouteReference {
    /// The image-motion conditions (3.2) at a point: `((V_rel, e3), (V_rel, e2) f/ρ + V)`,
    /// both zero on the reference.
    pub fn image_motion_residuals(&self, pt: &RoutePoint) -> (f64, f64) {
        let (_, vs) = (self.ephemeris)(pt.t);
        let b = pt.b;
        let w_inertial = b.transpose() * pt.w;
        let z = Vector3::z() * self.earth_rate;
        let v_rel = z.cross(&pt.route_point) - vs - w_inertial.cross(&pt.rho);
        let e2 = b.row(1).transpose();
        let e3 = b.row(2).transpose();
        (
            v_rel.dot(&e3),
            v_rel.dot(&e2) * self.camera.focal_length / pt.rho.norm() + self.camera.image_speed,
        )
    }

    /// The linear map of sec. 3.5 from attitude and rate errors (δψ, δω), body axes, to the
    /// image-motion errors (δV2, δV3), m/s, at time t about the actual attitude and rate:
    /// the derivative of [`RouteReference::imaging`]'s `(dv2, dv3)`, in closed form. With
    /// `φ = Dᵀδψ`: δc_i = φ × c_i, δg = δρ = M_ψ δψ ([`ground_point_map`]),
    /// δω_in = φ × ω_in + Dᵀδω and `δV_rel = Ω_E ẑ × δg − δω_in × ρ − ω_in × δρ`, then
    /// `δ(V_rel·c f/|ρ|) = f((δV_rel·c + V_rel·δc)/|ρ| − (V_rel·c)(ρ·δρ)/|ρ|³)`.
    pub fn image_motion_map(
        &self,
        t: f64,
        attitude: &Attitude,
        w: &Vector3<f64>,
    ) -> Option<nalgebra::Matrix2x6<f64>> {
        let (rs, vs) = (self.ephemeris)(t);
        let axis = |k: usize| attitude.to_inertial(&(self.camera.to_body * Vector3::ith(k, 1.0)));
        let (c1, c2, c3) = (axis(0), axis(1), axis(2));
        let s = self.earth.ray_hit(&rs, &c1)?;
        let rho = c1 * s;
        let g = rs + rho;
        let m = ground_point_map(
            &self.earth,
            &rs,
            attitude,
            &(self.camera.to_body * Vector3::x()),
        )?;
        let m_psi = m.fixed_view::<3, 3>(0, 0).into_owned();
        let z = Vector3::z() * self.earth_rate;
        let w_in = attitude.to_inertial(w);
        let v_rel = z.cross(&g) - vs - w_in.cross(&rho);
        let f = self.camera.focal_length;
        let r = rho.norm();
        let to_inertial = attitude.dcm().transpose();
        let mut out = nalgebra::Matrix2x6::zeros();
        for j in 0..6 {
            let (dpsi, dw) = if j < 3 {
                (Vector3::ith(j, 1.0), Vector3::zeros())
            } else {
                (Vector3::zeros(), Vector3::ith(j - 3, 1.0))
            };
            let phi = to_inertial * dpsi;
            let d_rho = m_psi * dpsi;
            let d_w_in = phi.cross(&w_in) + to_inertial * dw;
            let d_v = z.cross(&d_rho) - d_w_in.cross(&rho) - w_in.cross(&d_rho);
            for (row, c) in [(0usize, c2), (1usize, c3)] {
                let dc = phi.cross(&c);
                out[(row, j)] = f
                    * ((d_v.dot(&c) + v_rel.dot(&dc)) / r
                        - v_rel.dot(&c) * rho.dot(&d_rho) / (r * r * r));
            }
        }
        Some(out)
    }
}

/// The columns a route adds to `timeseries.csv` (ARCHITECTURE.md, chapter 3). Latitudes are
/// geodetic on the scenario's ellipsoid (`_gd`), longitudes east of Greenwich: `lat_gd_deg,
/// lon_deg` are the boresight's ground point, `route_*` the route point the reference aims at,
/// `sub_*` the satellite's sub-point.
pub const ROUTE_COLUMNS: [&str; 12] = [
    "lat_gd_deg",
    "lon_deg",
    "dev_along_m",
    "dev_cross_m",
    "dv2",
    "dv3",
    "curvature",
    "off_nadir_deg",
    "route_lat_gd_deg",
    "route_lon_deg",
    "sub_lat_gd_deg",
    "sub_lon_deg",
];

/// Where the camera actually looks, and how the image moves, for an actual attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imaging {
    /// The boresight's ground point, inertial, m (None when it misses the Earth).
    pub ground_point: Option<Vector3<f64>>,
    /// Its geodetic latitude and longitude, rad.
    pub lat_lon: Option<(f64, f64)>,
    /// Deviation from the route point along the route, m.
    pub along: f64,
    /// Deviation across the route on the surface, m.
    pub cross: f64,
    /// Image-motion speed error along the focal plane's y2 axis (−V is the required motion),
    /// m/s: `(V_rel, e2) f/ρ + V`.
    pub dv2: f64,
    /// Image-motion speed error across it, m/s: `(V_rel, e3) f/ρ`.
    pub dv3: f64,
}

impl RouteReference {
    /// The imaging at time t for the actual attitude (body relative to inertial) and body rate.
    pub fn imaging(&self, t: f64, attitude: &Attitude, w: &Vector3<f64>) -> Option<Imaging> {
        let pt = self.at_time(t)?;
        let (rs, vs) = (self.ephemeris)(t);
        // Camera axes in inertial components: body → inertial of G times the unit vectors.
        let axis = |k: usize| attitude.to_inertial(&(self.camera.to_body * Vector3::ith(k, 1.0)));
        let (c1, c2, c3) = (axis(0), axis(1), axis(2));
        let hit = self.earth.ray_hit(&rs, &c1).map(|s| rs + c1 * s);
        let f = self.camera.focal_length;
        let (mut along, mut cross, mut dv2, mut dv3) = (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        let mut lat_lon = None;
        if let Some(g) = hit {
            let n = self.n(t);
            let (_, tau_g, _) = self.route_derivatives(pt.p);
            let tangent = (n * tau_g).normalize();
            let normal = pt.route_point.normalize();
            let side = normal.cross(&tangent);
            let d = g - pt.route_point;
            along = d.dot(&tangent);
            cross = d.dot(&side);
            let (lat, lon, _) = self.earth.to_geodetic(&(n.inverse() * g));
            lat_lon = Some((lat, lon));
            let rho = g - rs;
            let w_inertial = attitude.to_inertial(w);
            let v_rel = (Vector3::z() * self.earth_rate).cross(&g) - vs - w_inertial.cross(&rho);
            dv2 = v_rel.dot(&c2) * f / rho.norm() + self.camera.image_speed;
            dv3 = v_rel.dot(&c3) * f / rho.norm();
        }
        Some(Imaging {
            ground_point: hit,
            lat_lon,
            along,
            cross,
            dv2,
            dv3,
        })
    }
}

/// The linear map of sec. 3.5, `δr_p = M δx`: how the boresight's ground point moves (inertial,
/// m) for small attitude errors δψ (rad, body axes: the small-angle limit of any Krylov
/// sequence, 2-3-1 included) and orbit-knowledge errors δr_s (m, inertial), δx = (δψ, δr_s).
///
/// With the ray `g = r_s + s d` hitting the ellipsoid `q(g) = 1`, `δd = (Dᵀδψ) × d` and
/// `∇q·δg = 0` give `δs = −∇q·(δr_s + s δd)/(∇q·d)`, so
/// `M = (E − d ∇qᵀ/(∇q·d)) [−s [d]× Dᵀ, E]`. None if the ray misses the Earth.
pub fn ground_point_map(
    earth: &Ellipsoid,
    r_s: &Vector3<f64>,
    attitude: &Attitude,
    boresight_body: &Vector3<f64>,
) -> Option<nalgebra::Matrix3x6<f64>> {
    let d = attitude.to_inertial(boresight_body).normalize();
    let s = earth.ray_hit(r_s, &d)?;
    let g = r_s + d * s;
    let grad = Vector3::new(
        g.x / (earth.a * earth.a),
        g.y / (earth.a * earth.a),
        g.z / (earth.b * earth.b),
    );
    let projector = Matrix3::identity() - d * grad.transpose() / grad.dot(&d);
    let skew_d = Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0);
    let to_inertial = attitude.dcm().transpose();
    let mut m = nalgebra::Matrix3x6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(projector * (-skew_d * to_inertial * s)));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&projector);
    Some(m)
}

/// The largest rate the wheels can build against the gyroscopic torque,
/// `ω_max ≈ √(M0 / max|J_ii − J_jj|)` (sec. 3.6), rad/s.
pub fn max_rate(inertia: &Matrix3<f64>, max_torque: f64) -> f64 {
    let d = inertia.diagonal();
    let spread = (d.x - d.y)
        .abs()
        .max((d.y - d.z).abs())
        .max((d.x - d.z).abs());
    (max_torque / spread).sqrt()
}

/// The curvature limit (3.9) for routes within 30° of nadir (sin ζ ≥ √3/2):
/// `κ ≤ f 3√3 (ω_max − 2Ω_E)/(8 ρ V)`, 1/m.
pub fn curvature_limit(inertia: &Matrix3<f64>, max_torque: f64, rho: f64, camera: &Camera) -> f64 {
    camera.focal_length * 3.0 * 3f64.sqrt() * (max_rate(inertia, max_torque) - 2.0 * EARTH_RATE)
        / (8.0 * rho * camera.image_speed)
}
