//! Reference attitude for a push-broom camera imaging a ground route (chapter 3).
//!
//! Frames and matrices, as in the seed: Greenwich (Earth-fixed) axes; N takes Greenwich to
//! inertial components (a turn by `λ0 + Ω_E t` about Z); the reference frame OSK has rows
//! e1, e2, e3 (inertial components), so B (inertial → OSK) is the matrix with those rows; the
//! camera frame coincides with OSK on the reference, and G takes camera to body, so the body's
//! reference matrix is `D_ref = G B`.
//!
//! With the route point `r_p(p)` (Greenwich), `τ = dr_p/dp`, the satellite at `r_s`, `V_s`:
//!
//! ```text
//! ρ = N r_p − r_s,  e1 = ρ/|ρ|,  e3 = e1 × Nτ/|e1 × Nτ|,  e2 = e3 × e1        (3.4)
//! ṗ = ρ V / (f (Nτ, e2))                                                       (route ODE)
//! ω1 = (ė2, e3),  ω2 = −(ė1, e3),  ω3 = (ė1, e2)                                (kinematics)
//! ```
//!
//! The derivatives ė_i are computed in closed form from ρ̇ = Ṅ r_p + N τ ṗ − V_s and
//! `d(Nτ)/dt = Ṅτ + N ∂τ/∂p ṗ`, with τ and ∂τ/∂p exact from [`Jet`]s of the route. The
//! image-motion conditions (3.2) then hold on the reference (tested to 1e-9), and ω agrees
//! with (3.3). ω̇_ref is the central difference of ω along the reference (a feed-forward term;
//! its truncation error is O(δ²) with δ = 1 ms).

use crate::attitude::Attitude;
use crate::guidance::ReferenceGenerator;
use crate::jet::Jet;
use crate::three_axis::Reference;
use nalgebra::{Matrix3, Rotation3, Vector3};
use thiserror::Error;

/// Earth's rotation rate Ω_E, rad/s.
pub const EARTH_RATE: f64 = 7.292_115_855_3e-5;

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

/// A ground route: geocentric latitude and longitude (rad) as functions of the parameter p,
/// written over [`Jet`]s so that r_p is differentiated exactly.
pub trait Route: Send + Sync {
    /// (φ(p), λ(p)).
    fn lat_lon(&self, p: Jet) -> (Jet, Jet);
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

impl Route for SeedRoute {
    fn lat_lon(&self, p: Jet) -> (Jet, Jet) {
        let lat = (p * -self.k) + std::f64::consts::FRAC_PI_2;
        let lon = (p * self.l).sin() * self.alpha / (p * self.k).sin();
        (lat, lon)
    }
}

/// A route through waypoints (geocentric latitude, longitude), interpolated by Gaussian radial
/// basis functions plus a linear term in the cumulative arc length p (rad): infinitely smooth,
/// so r_p is three times differentiable as the method needs, and exact at every waypoint.
/// The width is twice the mean spacing (the smallest that keeps the curvature of a
/// well-sampled route: measured on route (3.10)). Refused: fewer than 4 points, a repeated point, spacing that
/// varies more than 10× between neighbours (the interpolant would oscillate), or a system too
/// ill-conditioned to solve.
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointRoute {
    knots: Vec<f64>,
    width: f64,
    lat: (Vec<f64>, f64, f64),
    lon: (Vec<f64>, f64, f64),
    /// The last knot (the route's length in arc, rad).
    pub length: f64,
}

impl WaypointRoute {
    /// Interpolate `(lat, lon)` waypoints (rad), in order.
    pub fn new(points: &[(f64, f64)]) -> Result<Self, String> {
        if points.len() < 4 {
            return Err(format!(
                "{} waypoints: a route needs at least 4",
                points.len()
            ));
        }
        let unit =
            |(la, lo): (f64, f64)| Vector3::new(la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin());
        let mut knots = vec![0.0];
        let mut lons = vec![points[0].1];
        for i in 1..points.len() {
            let d = unit(points[i - 1])
                .cross(&unit(points[i]))
                .norm()
                .atan2(unit(points[i - 1]).dot(&unit(points[i])));
            if d < 1e-9 {
                return Err(format!("waypoints {} and {} coincide", i - 1, i));
            }
            knots.push(knots[i - 1] + d);
            // Unwrap the longitude across ±180°.
            let mut lo = points[i].1;
            while lo - lons[i - 1] > std::f64::consts::PI {
                lo -= std::f64::consts::TAU;
            }
            while lo - lons[i - 1] < -std::f64::consts::PI {
                lo += std::f64::consts::TAU;
            }
            lons.push(lo);
        }
        for i in 1..knots.len() - 1 {
            let (a, b) = (knots[i] - knots[i - 1], knots[i + 1] - knots[i]);
            if a / b > 10.0 || b / a > 10.0 {
                return Err(format!(
                    "the spacing changes {:.1}× at waypoint {i}: resample the route more evenly (the interpolant would oscillate, not smooth enough)",
                    (a / b).max(b / a)
                ));
            }
        }
        let n = knots.len();
        let length = knots[n - 1];
        let width = 2.0 * length / (n - 1) as f64;
        // [Φ P; Pᵀ 0] [c; a] = [f; 0] with P = [1, p].
        let mut m = nalgebra::DMatrix::zeros(n + 2, n + 2);
        for i in 0..n {
            for k in 0..n {
                let d = (knots[i] - knots[k]) / width;
                m[(i, k)] = (-0.5 * d * d).exp();
            }
            m[(i, n)] = 1.0;
            m[(i, n + 1)] = knots[i];
            m[(n, i)] = 1.0;
            m[(n + 1, i)] = knots[i];
        }
        let lu = m.lu();
        let solve = |values: &[f64]| -> Result<(Vec<f64>, f64, f64), String> {
            let mut rhs = nalgebra::DVector::zeros(n + 2);
            for i in 0..n {
                rhs[i] = values[i];
            }
            let x = lu
                .solve(&rhs)
                .ok_or("the waypoint interpolation is singular")?;
            if !x.iter().all(|v| v.is_finite()) {
                return Err("the waypoint interpolation is ill-conditioned".into());
            }
            Ok((x.rows(0, n).iter().copied().collect(), x[n], x[n + 1]))
        };
        let lats: Vec<f64> = points.iter().map(|p| p.0).collect();
        Ok(Self {
            lat: solve(&lats)?,
            lon: solve(&lons)?,
            knots,
            width,
            length,
        })
    }

    /// Where a pass should start: the fifth waypoint (or the first for short routes), since an
    /// interpolant bends most near its ends.
    pub fn start(&self) -> f64 {
        self.knots[if self.knots.len() >= 12 { 4 } else { 0 }]
    }

    fn eval(&self, coef: &(Vec<f64>, f64, f64), p: Jet) -> Jet {
        let mut f = Jet::constant(coef.1) + p * coef.2;
        for (c, k) in coef.0.iter().zip(&self.knots) {
            let d = (p + (-k)) * (1.0 / self.width);
            f = f + (d * d * -0.5).exp() * *c;
        }
        f
    }
}

impl Route for WaypointRoute {
    fn lat_lon(&self, p: Jet) -> (Jet, Jet) {
        (self.eval(&self.lat, p), self.eval(&self.lon, p))
    }
}

/// Waypoints `(lat, lon)` (rad) from GeoJSON text: a LineString geometry, or a Feature or the
/// first Feature of a FeatureCollection holding one; coordinates `[lon, lat(, alt)]` in degrees.
pub fn geojson_waypoints(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not JSON: line {}: {e}", e.line()))?;
    let geometry = match v["type"].as_str() {
        Some("FeatureCollection") => v["features"][0]["geometry"].clone(),
        Some("Feature") => v["geometry"].clone(),
        _ => v.clone(),
    };
    match geometry["type"].as_str() {
        Some("LineString") => {}
        Some(other) => return Err(format!("the geometry is a {other}, not a LineString")),
        None => return Err("no GeoJSON geometry found (expected a LineString)".into()),
    }
    let coords = geometry["coordinates"]
        .as_array()
        .ok_or("the LineString has no coordinates")?;
    coords
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let lon = c[0]
                .as_f64()
                .ok_or(format!("coordinate {i}: longitude is not a number"))?;
            let lat = c[1]
                .as_f64()
                .ok_or(format!("coordinate {i}: latitude is not a number"))?;
            if !(-90.0..=90.0).contains(&lat) || !lon.is_finite() {
                return Err(format!(
                    "coordinate {i}: [{lon}, {lat}] is not a longitude and latitude in degrees"
                ));
            }
            Ok((lat.to_radians(), lon.to_radians()))
        })
        .collect()
}

/// The push-broom camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Focal length f, m.
    pub focal_length: f64,
    /// Required image speed V on the focal plane, m/s.
    pub image_speed: f64,
    /// G: camera to body.
    pub to_body: Matrix3<f64>,
    /// Largest off-nadir angle allowed, rad.
    pub max_off_nadir: f64,
}

/// Why a route cannot be imaged, with where it happens.
#[derive(Debug, Error, PartialEq)]
pub enum RouteError {
    /// A bad camera or orbit number.
    #[error("{field} = {value} {why}")]
    Input {
        /// Field.
        field: &'static str,
        /// Value.
        value: f64,
        /// Why.
        why: &'static str,
    },
    /// The line of sight meets the Earth before the route point (or misses it).
    #[error("at t = {t} s, p = {p}: the route point is not visible from the satellite (the line of sight meets the Earth {short_by:.0} m short of it)")]
    NotVisible {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// How far short, m.
        short_by: f64,
    },
    /// The off-nadir angle is over its limit.
    #[error(
        "at t = {t} s, p = {p}: off-nadir angle {angle_deg:.2}° exceeds the limit {limit_deg:.2}°"
    )]
    OffNadir {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// deg.
        angle_deg: f64,
        /// deg.
        limit_deg: f64,
    },
    /// (Nτ, e2) → 0: the route runs across the image-motion direction, ṗ is unbounded.
    #[error("at t = {t} s, p = {p}: (Nτ, e2)/|Nτ| = {value:.2e}: the route turns across the image motion")]
    Degenerate {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// The normalised projection.
        value: f64,
    },
    /// sin ζ → 0: the route runs along the line of sight.
    #[error("at t = {t} s, p = {p}: sin ζ = {value:.2e}: the route runs along the line of sight")]
    AlongSight {
        /// Time, s.
        t: f64,
        /// Route parameter.
        p: f64,
        /// sin ζ.
        value: f64,
    },
}

/// The satellite's inertial position (m) and velocity (m/s) at time t.
pub type Ephemeris = dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>) + Send + Sync;

/// Everything at one instant of the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoutePoint {
    /// Time, s.
    pub t: f64,
    /// Route parameter.
    pub p: f64,
    /// ṗ, 1/s.
    pub p_dot: f64,
    /// B: rows e1, e2, e3 (inertial components).
    pub b: Matrix3<f64>,
    /// ω of the OSK frame, OSK components, rad/s.
    pub w: Vector3<f64>,
    /// ρ, inertial, m.
    pub rho: Vector3<f64>,
    /// N r_p, the route point, inertial, m.
    pub route_point: Vector3<f64>,
    /// r_p in Greenwich axes, m.
    pub route_point_greenwich: Vector3<f64>,
    /// The route's curvature |Nτ × N∂τ/∂p|/|Nτ|³, 1/m.
    pub curvature: f64,
    /// Off-nadir angle, rad.
    pub off_nadir: f64,
    /// sin ζ, ζ the angle between e1 and Nτ.
    pub sin_zeta: f64,
}

/// The reference for imaging a route: the route, the Earth, the camera, the orbit and the
/// route parameter p(t) integrated over the pass.
pub struct RouteReference {
    route: Box<dyn Route>,
    earth: Ellipsoid,
    camera: Camera,
    ephemeris: Box<Ephemeris>,
    /// λ0 of N, rad.
    pub greenwich0: f64,
    /// Ω_E, rad/s.
    pub earth_rate: f64,
    /// (t, p) every `step` seconds.
    samples: Vec<(f64, f64)>,
    step: f64,
}

/// Sub-step of the route ODE, s.
const ODE_STEP: f64 = 0.05;

impl RouteReference {
    /// Integrate the route ODE from p0 at t0 over `duration`, checking feasibility all along.
    #[allow(clippy::too_many_arguments)]
    pub fn synthesise(
        route: Box<dyn Route>,
        earth: Ellipsoid,
        camera: Camera,
        ephemeris: Box<Ephemeris>,
        greenwich0: f64,
        t0: f64,
        p0: f64,
        duration: f64,
    ) -> Result<Self, RouteError> {
        for (field, value) in [
            ("camera.focal_length", camera.focal_length),
            ("camera.image_speed", camera.image_speed),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(RouteError::Input {
                    field,
                    value,
                    why: "must be positive",
                });
            }
        }
        let (r0, _) = ephemeris(t0);
        if !earth.is_outside(&r0) {
            return Err(RouteError::Input {
                field: "orbit radius",
                value: r0.norm(),
                why: "is not above the ellipsoid",
            });
        }
        let mut me = Self {
            route,
            earth,
            camera,
            ephemeris,
            greenwich0,
            earth_rate: EARTH_RATE,
            samples: vec![(t0, p0)],
            step: ODE_STEP,
        };
        let n = (duration / ODE_STEP).ceil() as usize;
        let (mut t, mut p) = (t0, p0);
        me.check(&me.point(t, p)?)?;
        for _ in 0..n {
            p = me.rk4(t, p, ODE_STEP)?;
            t += ODE_STEP;
            me.check(&me.point(t, p)?)?;
            me.samples.push((t, p));
        }
        Ok(me)
    }

    fn p_dot(&self, t: f64, p: f64) -> Result<f64, RouteError> {
        Ok(self.point(t, p)?.p_dot)
    }

    fn rk4(&self, t: f64, p: f64, h: f64) -> Result<f64, RouteError> {
        let k1 = self.p_dot(t, p)?;
        let k2 = self.p_dot(t + h / 2.0, p + k1 * h / 2.0)?;
        let k3 = self.p_dot(t + h / 2.0, p + k2 * h / 2.0)?;
        let k4 = self.p_dot(t + h, p + k3 * h)?;
        Ok(p + (k1 + 2.0 * (k2 + k3) + k4) * h / 6.0)
    }

    /// N at time t.
    pub fn n(&self, t: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.greenwich0 + self.earth_rate * t)
    }

    /// The route point and its p-derivatives (Greenwich): (r_p, τ, ∂τ/∂p).
    pub fn route_derivatives(&self, p: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (lat, lon) = self.route.lat_lon(Jet::variable(p));
        let r = self.earth.surface(lat, lon);
        let v = |k: usize| Vector3::new(r[0].d(k), r[1].d(k), r[2].d(k));
        (v(0), v(1), v(2))
    }

    /// The frame, rates and figures at (t, p) (p need not be on the integrated path).
    pub fn point(&self, t: f64, p: f64) -> Result<RoutePoint, RouteError> {
        let n = self.n(t);
        let z = Vector3::z() * self.earth_rate;
        let (rp_g, tau_g, dtau_g) = self.route_derivatives(p);
        let (rs, vs) = (self.ephemeris)(t);
        let rp = n * rp_g;
        let ntau = n * tau_g;
        let rho = rp - rs;
        let rho_n = rho.norm();
        let e1 = rho / rho_n;
        let u = e1.cross(&ntau);
        let sin_zeta = u.norm() / ntau.norm();
        if sin_zeta < 1e-6 {
            return Err(RouteError::AlongSight {
                t,
                p,
                value: sin_zeta,
            });
        }
        let e3 = u / u.norm();
        let e2 = e3.cross(&e1);
        let proj = ntau.dot(&e2);
        if proj.abs() / ntau.norm() < 1e-6 {
            return Err(RouteError::Degenerate {
                t,
                p,
                value: proj / ntau.norm(),
            });
        }
        let f = self.camera.focal_length;
        let v = self.camera.image_speed;
        let p_dot = rho_n * v / (f * proj);
        // Time derivatives along the reference.
        let rho_dot = z.cross(&rp) + ntau * p_dot - vs;
        let e1_dot = (rho_dot - e1 * e1.dot(&rho_dot)) / rho_n;
        let ntau_dot = z.cross(&ntau) + n * dtau_g * p_dot;
        let u_dot = e1_dot.cross(&ntau) + e1.cross(&ntau_dot);
        let e3_dot = (u_dot - e3 * e3.dot(&u_dot)) / u.norm();
        let e2_dot = e3_dot.cross(&e1) + e3.cross(&e1_dot);
        let w = Vector3::new(e2_dot.dot(&e3), -e1_dot.dot(&e3), e1_dot.dot(&e2));
        let b = Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]);
        let curvature = ntau.cross(&(n * dtau_g)).norm() / ntau.norm().powi(3);
        let off_nadir = (-rs).normalize().dot(&e1).clamp(-1.0, 1.0).acos();
        Ok(RoutePoint {
            t,
            p,
            p_dot,
            b,
            w,
            rho,
            route_point: rp,
            route_point_greenwich: rp_g,
            curvature,
            off_nadir,
            sin_zeta,
        })
    }

    fn check(&self, pt: &RoutePoint) -> Result<(), RouteError> {
        let (rs, _) = (self.ephemeris)(pt.t);
        let rho_n = pt.rho.norm();
        let hit = self.earth.ray_hit(&rs, &(pt.rho / rho_n));
        match hit {
            Some(s) if s < rho_n * (1.0 - 1e-9) - 1.0 => {
                return Err(RouteError::NotVisible {
                    t: pt.t,
                    p: pt.p,
                    short_by: rho_n - s,
                })
            }
            None => {
                return Err(RouteError::NotVisible {
                    t: pt.t,
                    p: pt.p,
                    short_by: f64::NAN,
                })
            }
            _ => {}
        }
        if pt.off_nadir > self.camera.max_off_nadir {
            return Err(RouteError::OffNadir {
                t: pt.t,
                p: pt.p,
                angle_deg: pt.off_nadir.to_degrees(),
                limit_deg: self.camera.max_off_nadir.to_degrees(),
            });
        }
        Ok(())
    }

    /// p at time t: one RK4 step from the nearest earlier sample.
    pub fn p_at(&self, t: f64) -> f64 {
        let (t0, _) = self.samples[0];
        let k = (((t - t0) / self.step).floor().max(0.0) as usize).min(self.samples.len() - 1);
        let (tk, pk) = self.samples[k];
        if t == tk {
            return pk;
        }
        self.rk4(tk, pk, t - tk).unwrap_or(pk)
    }

    /// The reference point at time t (None where the route is infeasible).
    pub fn at_time(&self, t: f64) -> Option<RoutePoint> {
        self.point(t, self.p_at(t)).ok()
    }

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

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The ellipsoid.
    pub fn earth(&self) -> &Ellipsoid {
        &self.earth
    }
}

/// The columns a route adds to `timeseries.csv` (ARCHITECTURE.md, chapter 3).
/// `lat_deg, lon_deg` are the boresight's ground point (geocentric, Greenwich), `route_*` the
/// route point the reference aims at, `sub_*` the satellite's sub-point.
pub const ROUTE_COLUMNS: [&str; 12] = [
    "lat_deg",
    "lon_deg",
    "dev_along_m",
    "dev_cross_m",
    "dv2",
    "dv3",
    "curvature",
    "off_nadir_deg",
    "route_lat_deg",
    "route_lon_deg",
    "sub_lat_deg",
    "sub_lon_deg",
];

/// Geocentric latitude and longitude (deg) of a Greenwich vector.
fn lat_lon_deg(g: &Vector3<f64>) -> (f64, f64) {
    (
        g.z.atan2((g.x * g.x + g.y * g.y).sqrt()).to_degrees(),
        g.y.atan2(g.x).to_degrees(),
    )
}

/// Where the camera actually looks, and how the image moves, for an actual attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imaging {
    /// The boresight's ground point, inertial, m (None when it misses the Earth).
    pub ground_point: Option<Vector3<f64>>,
    /// Its geocentric latitude and longitude, rad.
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
            let gg = n.inverse() * g;
            lat_lon = Some((
                gg.z.atan2((gg.x * gg.x + gg.y * gg.y).sqrt()),
                gg.y.atan2(gg.x),
            ));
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

impl ReferenceGenerator for RouteReference {
    fn columns(&self) -> Vec<String> {
        ROUTE_COLUMNS.iter().map(|c| c.to_string()).collect()
    }

    fn record(&self, t: f64, attitude: &Attitude, w: &Vector3<f64>, out: &mut Vec<f64>) {
        let pt = self.at_time(t);
        match (self.imaging(t, attitude, w), pt) {
            (Some(im), Some(pt)) => {
                let (lat, lon) = im.lat_lon.unwrap_or((f64::NAN, f64::NAN));
                let (route_lat, route_lon) = lat_lon_deg(&pt.route_point_greenwich);
                let (rs, _) = (self.ephemeris)(t);
                let (sub_lat, sub_lon) = lat_lon_deg(&(self.n(t).inverse() * rs));
                out.extend_from_slice(&[
                    lat.to_degrees(),
                    lon.to_degrees(),
                    im.along,
                    im.cross,
                    im.dv2,
                    im.dv3,
                    pt.curvature,
                    pt.off_nadir.to_degrees(),
                    route_lat,
                    route_lon,
                    sub_lat,
                    sub_lon,
                ]);
            }
            _ => out.extend_from_slice(&[f64::NAN; 12]),
        }
    }

    /// `D_ref = G B`; ω_ref and ω̇_ref in the body's reference axes (G times the OSK ones).
    fn at(&self, t: f64) -> Reference {
        let Some(pt) = self.at_time(t) else {
            let (_, p) = *self.samples.last().expect("at least one sample");
            let pt = self.point(t, p).ok();
            return pt.map_or(Reference::inertial(Attitude::identity()), |pt| Reference {
                attitude: Attitude::from_dcm(&(self.camera.to_body * pt.b)),
                w: self.camera.to_body * pt.w,
                dw: Vector3::zeros(),
            });
        };
        let d = 1e-3;
        let dw = match (self.at_time(t + d), self.at_time(t - d)) {
            (Some(a), Some(b)) => (a.w - b.w) / (2.0 * d),
            _ => Vector3::zeros(),
        };
        let g = self.camera.to_body;
        Reference {
            attitude: Attitude::from_dcm(&(g * pt.b)),
            w: g * pt.w,
            dw: g * dw,
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// δr_p = M δx against finite differences of the full ray–ellipsoid geometry, and the
    /// near-nadir approximation |δr_p| ≈ ρ|δψ| against M, with its error stated.
    #[test]
    fn ground_point_map_matches_the_nonlinear_geometry() {
        let earth = Ellipsoid::krasovsky();
        let r_s = Vector3::new(1.2e6, -0.8e6, 6.8e6);
        let ground = |att: &Attitude, rs: &Vector3<f64>| {
            let d = att.to_inertial(&Vector3::x());
            rs + d * earth.ray_hit(rs, &d).unwrap()
        };
        for (k, off_nadir_deg) in [0.5f64, 10.0, 30.0].iter().enumerate() {
            // Point body x (the boresight) off nadir by the given angle.
            let nadir = -r_s.normalize();
            let tilt =
                Rotation3::from_axis_angle(&Vector3::y_axis(), off_nadir_deg.to_radians()) * nadir;
            let att = Attitude::from_axis_angle(
                &Vector3::x().cross(&tilt),
                Vector3::x().dot(&tilt).acos(),
            )
            .unwrap();
            assert!((att.to_inertial(&Vector3::x()) - tilt).norm() < 1e-12);
            let m = ground_point_map(&earth, &r_s, &att, &Vector3::x()).unwrap();
            let g0 = ground(&att, &r_s);
            let h = 1e-6;
            for j in 0..6 {
                let fd = if j < 3 {
                    let small = Attitude::from_axis_angle(&Vector3::ith(j, 1.0), h).unwrap();
                    let small_m = Attitude::from_axis_angle(&Vector3::ith(j, 1.0), -h).unwrap();
                    (ground(&att.compose(&small), &r_s) - ground(&att.compose(&small_m), &r_s))
                        / (2.0 * h)
                } else {
                    // 1 m steps: the map is near-linear, and metre steps keep round-off small.
                    let e = Vector3::ith(j - 3, 1.0);
                    (ground(&att, &(r_s + e)) - ground(&att, &(r_s - e))) / 2.0
                };
                let col = m.column(j).into_owned();
                let scale = if j < 3 { 1e3 } else { 1.0 };
                assert!(
                    (fd - col).norm() <= 1e-6 * col.norm().max(scale),
                    "case {k}, column {j}: {fd:?} vs {col:?}"
                );
            }
            // Near nadir |δr_p| ≈ ρ|δψ| for δψ across the line of sight.
            let rho = (g0 - r_s).norm();
            let dpsi = Vector3::new(0.0, 1e-4, 0.0);
            let exact = (m.fixed_view::<3, 3>(0, 0) * dpsi).norm();
            let approx = rho * dpsi.norm();
            let rel = (approx / exact - 1.0).abs();
            println!("off nadir {off_nadir_deg}°: |δr_p| = {exact:.3} m, ρ|δψ| = {approx:.3} m, error {:.1}%", 100.0 * rel);
            if *off_nadir_deg < 1.0 {
                assert!(rel < 1e-3, "{rel}");
            }
        }
    }

    /// The δV map against finite differences of the full image-motion geometry, off the
    /// reference (a small attitude and rate error) where it matters.
    #[test]
    fn image_motion_map_matches_the_nonlinear_geometry() {
        let r = seed_pass(1000.0);
        for t in [20.0, 150.0, 280.0] {
            let reference = r.at(t);
            let att = reference
                .attitude
                .compose(&Attitude::from_axis_angle(&Vector3::new(1.0, -2.0, 0.5), 1e-3).unwrap());
            let w = reference.w + Vector3::new(1e-5, -2e-5, 3e-5);
            let m = r.image_motion_map(t, &att, &w).unwrap();
            let dv = |a: &Attitude, w: &Vector3<f64>| {
                let im = r.imaging(t, a, w).unwrap();
                (im.dv2, im.dv3)
            };
            for j in 0..6 {
                let (p, q) = if j < 3 {
                    let h = 1e-6;
                    let a = dv(
                        &att.compose(&Attitude::from_axis_angle(&Vector3::ith(j, 1.0), h).unwrap()),
                        &w,
                    );
                    let b = dv(
                        &att.compose(
                            &Attitude::from_axis_angle(&Vector3::ith(j, 1.0), -h).unwrap(),
                        ),
                        &w,
                    );
                    ((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h))
                } else {
                    let h = 1e-7;
                    let a = dv(&att, &(w + Vector3::ith(j - 3, h)));
                    let b = dv(&att, &(w - Vector3::ith(j - 3, h)));
                    ((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h))
                };
                let scale = m.column(j).norm().max(1e-3);
                assert!(
                    (p - m[(0, j)]).abs() < 1e-5 * scale && (q - m[(1, j)]).abs() < 1e-5 * scale,
                    "t {t}, column {j}: ({p}, {q}) vs ({}, {})",
                    m[(0, j)],
                    m[(1, j)]
                );
            }
            // The rate part is f times the rate error across the line of sight: |δV| ≈ f|δω|.
            assert!(
                (m.fixed_view::<2, 3>(0, 3).norm() / (6.0 * 2f64.sqrt()) - 1.0).abs() < 0.05,
                "{}",
                m.fixed_view::<2, 3>(0, 3)
            );
        }
    }

    /// The near-nadir estimates of sec. 3.5 against the exact linear map on the reference,
    /// over the part of the pass within 10° of nadir:
    /// `|δV2| ≈ f|δψ|(|ω⁰| + |Ω_E|) + f|δω|`, `|δV3| ≈ f|δψ|(|ω⁰| + |Ω_E|) + f|δω| + V|δψ|`.
    /// Per term, as the worst-case gain over error directions: the rate gain of each row is f
    /// (exact on the reference, where δω × ρ·c f/ρ = f (δω × e1)·c); the attitude gain of δV2 is
    /// 0.90–1.00 of its estimate and that of δV3 is 0.76–0.78 of it (the estimate adds terms that point along different δψ directions,
    /// so it overstates δV3 by about a quarter). These windows are the approximation's error.
    #[test]
    fn near_nadir_image_motion_estimates_match_the_exact_map_within_stated_error() {
        let r = seed_pass(1000.0);
        let cam = camera();
        let (f, v) = (cam.focal_length, cam.image_speed);
        let mut worst_rate: f64 = 0.0;
        let (mut v2, mut v3) = ((f64::MAX, 0.0f64), (f64::MAX, 0.0f64));
        let mut samples = 0;
        for k in 0..300 {
            let t = 0.5 + k as f64;
            let pt = r.at_time(t).unwrap();
            if pt.off_nadir > 10f64.to_radians() {
                continue;
            }
            samples += 1;
            let reference = r.at(t);
            let m = r
                .image_motion_map(t, &reference.attitude, &reference.w)
                .unwrap();
            let attitude_term = f * (pt.w.norm() + EARTH_RATE);
            let gain = |row: usize, from: usize| m.fixed_view::<1, 3>(row, from).norm();
            for row in 0..2 {
                worst_rate = worst_rate.max((gain(row, 3) / f - 1.0).abs());
            }
            let (r2, r3) = (gain(0, 0) / attitude_term, gain(1, 0) / (attitude_term + v));
            v2 = (v2.0.min(r2), v2.1.max(r2));
            v3 = (v3.0.min(r3), v3.1.max(r3));
        }
        println!(
            "near nadir ({samples} s within 10°): rate gain = f to {:.2} %; exact/estimate δV2 {:.3}–{:.3}, δV3 {:.3}–{:.3}",
            100.0 * worst_rate, v2.0, v2.1, v3.0, v3.1
        );
        assert!(samples > 50, "{samples}");
        assert!(worst_rate < 1e-6, "{worst_rate}");
        assert!(v2.0 > 0.88 && v2.1 < 1.02, "{v2:?}");
        assert!(v3.0 > 0.74 && v3.1 < 0.81, "{v3:?}");
    }

    /// Errata 4: with the sec. 3.7 spacecraft (M0 = 1e-3 N·m) and ρ ≈ 620 km, (3.9) gives
    /// ω_max ≈ 0.071 rad/s and κ ≲ 9e-6 1/m, not the 1e-6 the text states.
    #[test]
    fn curvature_limit_of_the_worked_example_is_errata_4s() {
        let j = Matrix3::new(0.7, 0.002, 0.005, 0.002, 0.579, 0.009, 0.005, 0.009, 0.5);
        let w = max_rate(&j, 1e-3);
        assert!((w - 0.0707).abs() < 1e-3, "{w}");
        let k = curvature_limit(&j, 1e-3, 620e3, &camera());
        println!("sec. 3.7 curvature limit (3.9): {k:.3e} 1/m");
        assert!((k / 9e-6 - 1.0).abs() < 0.1, "{k:e}");
    }

    /// A circular polar orbit of radius r (m): node at `raan`, argument of latitude u0 at t = 0.
    fn polar_orbit(r: f64, raan: f64, u0: f64) -> Box<Ephemeris> {
        let mu = 3.986_004_418e14;
        let n = (mu / (r * r * r)).sqrt();
        Box::new(move |t: f64| {
            let u = u0 + n * t;
            let plane = Rotation3::from_axis_angle(&Vector3::z_axis(), raan)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
            (
                plane * Vector3::new(u.cos(), u.sin(), 0.0) * r,
                plane * Vector3::new(-u.sin(), u.cos(), 0.0) * (r * n),
            )
        })
    }

    fn camera() -> Camera {
        Camera {
            focal_length: 6.0,
            image_speed: 0.05,
            to_body: Matrix3::identity(),
            max_off_nadir: 60f64.to_radians(),
        }
    }

    /// Sec. 3.7: route (3.10) with α = 0.05, k = 100 and the given l, from p0 = 0.003 (72.8°N),
    /// imaged from a 7000 km polar orbit passing over it, for 300 s.
    fn seed_pass(l: f64) -> RouteReference {
        let lat0 = FRAC_PI_2 - 100.0 * 0.003;
        RouteReference::synthesise(
            Box::new(SeedRoute {
                alpha: 0.05,
                l,
                k: 100.0,
            }),
            Ellipsoid::krasovsky(),
            camera(),
            polar_orbit(7.0e6, PI, PI - lat0 - 0.01),
            0.0,
            0.0,
            0.003,
            300.0,
        )
        .unwrap()
    }

    #[test]
    fn reference_frame_is_orthonormal_and_kinematically_consistent() {
        let r = seed_pass(1000.0);
        let d = 1e-3;
        let mut worst: f64 = 0.0;
        for k in 0..60 {
            let t = 2.0 + 4.9 * k as f64;
            let pt = r.at_time(t).unwrap();
            assert!((pt.b * pt.b.transpose() - Matrix3::identity()).norm() < 1e-13);
            assert!((pt.b.determinant() - 1.0).abs() < 1e-13);
            let (a, b) = (r.at_time(t + d).unwrap(), r.at_time(t - d).unwrap());
            let b_dot = (a.b - b.b) / (2.0 * d);
            let w = pt.w;
            let skew = Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
            worst = worst.max((b_dot + skew * pt.b).amax());
        }
        assert!(worst < 1e-9, "Ḃ + [ω]×B = {worst:e}");
    }

    /// The image-motion conditions (3.2) hold on the reference, and ω2, ω3 equal (3.3).
    #[test]
    fn image_motion_conditions_hold_on_the_reference() {
        let r = seed_pass(1000.0);
        for k in 0..30 {
            let pt = r.at_time(1.0 + 9.9 * k as f64).unwrap();
            let (a, b) = r.image_motion_residuals(&pt);
            assert!(a.abs() < 1e-9 * 7.5e3, "(V_rel, e3) = {a:e} m/s");
            assert!(
                b.abs() < 1e-9 * r.camera().image_speed,
                "(V_rel, e2) f/ρ + V = {b:e}"
            );
            let (_, vs) = (r.ephemeris)(pt.t);
            let ve = Vector3::z().cross(&pt.route_point) * r.earth_rate - vs;
            let rho = pt.rho.norm();
            let w2 = -ve.dot(&pt.b.row(2).transpose()) / rho;
            let w3 = ve.dot(&pt.b.row(1).transpose()) / rho + 0.05 / 6.0;
            assert!(
                (pt.w.y - w2).abs() < 1e-9 * pt.w.norm(),
                "{} vs {w2}",
                pt.w.y
            );
            assert!(
                (pt.w.z - w3).abs() < 1e-9 * pt.w.norm(),
                "{} vs {w3}",
                pt.w.z
            );
        }
    }

    /// Errata 4: route (3.10) peaks near 8e-7 1/m with l = 1000 and near 7e-6 1/m with l = 3000.
    #[test]
    fn route_curvature_peaks_as_errata_4_states() {
        for (l, expected) in [(1000.0, 8e-7), (3000.0, 7e-6)] {
            let r = seed_pass(l);
            let peak = (0..3000)
                .filter_map(|k| r.at_time(0.1 * k as f64))
                .map(|p| p.curvature)
                .fold(0.0, f64::max);
            println!("l = {l}: peak curvature {peak:.3e} 1/m");
            assert!((peak / expected - 1.0).abs() < 0.25, "l = {l}: {peak:e}");
        }
    }

    /// A GeoJSON LineString through points of route (3.10) gives a route through the same
    /// waypoints whose reference also meets (3.2), and bad GeoJSON is refused clearly.
    #[test]
    fn geojson_waypoint_route_interpolates_and_is_refused_when_bad() {
        let seed = SeedRoute {
            alpha: 0.05,
            l: 1000.0,
            k: 100.0,
        };
        let coords: Vec<String> = (0..40)
            .map(|i| {
                let (la, lo) = seed.lat_lon(Jet::constant(0.003 + 0.0001 * i as f64));
                format!("[{}, {}]", lo.value().to_degrees(), la.value().to_degrees())
            })
            .collect();
        let text = format!(
            r#"{{"type": "Feature", "properties": {{}}, "geometry": {{"type": "LineString", "coordinates": [{}]}}}}"#,
            coords.join(",")
        );
        let points = geojson_waypoints(&text).unwrap();
        let route = WaypointRoute::new(&points).unwrap();
        for (i, (la, lo)) in points.iter().enumerate() {
            let (a, b) = route.lat_lon(Jet::constant(route.knots[i]));
            assert!((a.value() - la).abs() < 1e-9 && (b.value() - lo).abs() < 1e-9);
        }
        let lat0 = FRAC_PI_2 - 0.3;
        let r = RouteReference::synthesise(
            Box::new(route),
            Ellipsoid::krasovsky(),
            camera(),
            polar_orbit(7.0e6, PI, PI - lat0 - 0.01),
            0.0,
            0.0,
            0.0,
            100.0,
        )
        .unwrap();
        for k in 0..10 {
            let pt = r.at_time(5.0 + 9.0 * k as f64).unwrap();
            let (a, b) = r.image_motion_residuals(&pt);
            assert!(a.abs() < 1e-9 * 7.5e3 && b.abs() < 1e-9 * 0.05, "{a} {b}");
        }
        assert!(geojson_waypoints(
            r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1],[0,0]]]}"#
        )
        .unwrap_err()
        .contains("Polygon, not a LineString"));
        assert!(geojson_waypoints("{nope").unwrap_err().contains("not JSON"));
        assert!(
            geojson_waypoints(r#"{"type": "LineString", "coordinates": [[0, 95]]}"#)
                .unwrap_err()
                .contains("coordinate 0")
        );
        let few = [(0.1, 0.1), (0.2, 0.1), (0.3, 0.1)];
        assert!(WaypointRoute::new(&few).unwrap_err().contains("at least 4"));
        let dup = [(0.1, 0.1), (0.2, 0.1), (0.2, 0.1), (0.3, 0.1)];
        assert!(WaypointRoute::new(&dup).unwrap_err().contains("coincide"));
        let uneven = [(0.1, 0.1), (0.2, 0.1), (0.201, 0.1), (0.3, 0.1)];
        assert!(WaypointRoute::new(&uneven)
            .unwrap_err()
            .contains("not smooth enough"));
    }

    #[test]
    fn bad_passes_are_refused_with_where() {
        let lat0 = FRAC_PI_2 - 0.3;
        let make = |cam: Camera, radius: f64, raan: f64| {
            RouteReference::synthesise(
                Box::new(SeedRoute {
                    alpha: 0.05,
                    l: 1000.0,
                    k: 100.0,
                }),
                Ellipsoid::krasovsky(),
                cam,
                polar_orbit(radius, raan, PI - lat0 - 0.01),
                0.0,
                0.0,
                0.003,
                300.0,
            )
        };
        let mut cam = camera();
        cam.focal_length = 0.0;
        assert!(matches!(
            make(cam, 7.0e6, PI),
            Err(RouteError::Input {
                field: "camera.focal_length",
                ..
            })
        ));
        let mut cam = camera();
        cam.image_speed = -1.0;
        assert!(matches!(
            make(cam, 7.0e6, PI),
            Err(RouteError::Input {
                field: "camera.image_speed",
                ..
            })
        ));
        assert!(matches!(
            make(camera(), 6.3e6, PI),
            Err(RouteError::Input {
                field: "orbit radius",
                ..
            })
        ));
        // The satellite on the far side of the Earth: the route is not visible.
        assert!(matches!(
            make(camera(), 7.0e6, 0.0),
            Err(RouteError::NotVisible { .. })
        ));
        // A tight off-nadir limit is broken as the satellite passes the route.
        let mut cam = camera();
        cam.max_off_nadir = 5f64.to_radians();
        let e = make(cam, 7.0e6, PI).err().unwrap();
        assert!(matches!(e, RouteError::OffNadir { .. }), "{e}");
        assert!(e.to_string().contains("t = "), "{e}");
    }
}
