//! The reference (3.4) for imaging a route, with the route ODE integrated over the pass and
//! the frame's rates in closed form.

use super::{Camera, Ellipsoid, Route, RouteError, EARTH_RATE, ROUTE_COLUMNS};
use crate::attitude::Attitude;
use crate::guidance::ReferenceGenerator;
use crate::jet::Jet;
use crate::three_axis::Reference;
use nalgebra::{Matrix3, Rotation3, Vector3};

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
    pub(super) route: Box<dyn Route>,
    pub(super) earth: Ellipsoid,
    pub(super) camera: Camera,
    pub(super) ephemeris: Box<Ephemeris>,
    /// λ0 of N, rad.
    pub greenwich0: f64,
    /// Ω_E, rad/s.
    pub earth_rate: f64,
    /// (t, p) every `step` seconds.
    pub(super) samples: Vec<(f64, f64)>,
    pub(super) step: f64,
    /// When the pass reaches the route's end (its last waypoint), if within the duration, s.
    pub ends_at: Option<f64>,
}

/// Sub-step of the route ODE, s.
pub(super) const ODE_STEP: f64 = 0.05;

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
            ends_at: None,
        };
        let n = (duration / ODE_STEP).ceil() as usize;
        let end = me.route.end();
        let (mut t, mut p) = (t0, p0);
        me.check(&me.point(t, p)?)?;
        for _ in 0..n {
            let before = p;
            p = me.rk4(t, p, ODE_STEP)?;
            if let Some(end) = end.filter(|end| p >= *end) {
                // The pass ends at the last waypoint: the crossing by linear interpolation
                // over the step (ṗ is smooth), and nothing past it is checked or flown. The
                // step's end is kept so that p(t) stays defined up to the crossing.
                me.ends_at = Some(t + ODE_STEP * (end - before) / (p - before));
                me.samples.push((t + ODE_STEP, p));
                break;
            }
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
        let r = self.route.point(Jet::variable(p), &self.earth);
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

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The ellipsoid.
    pub fn earth(&self) -> &Ellipsoid {
        &self.earth
    }
}

impl ReferenceGenerator for RouteReference {
    fn ends_at(&self) -> Option<(f64, &'static str)> {
        self.ends_at
            .map(|t| (t, "the pass reached the route's last waypoint"))
    }

    fn columns(&self) -> Vec<String> {
        ROUTE_COLUMNS.iter().map(|c| c.to_string()).collect()
    }

    fn record(&self, t: f64, state: &crate::BodyState, out: &mut Vec<f64>) {
        let pt = self.at_time(t);
        match (self.imaging(t, &state.attitude, &state.w), pt) {
            (Some(im), Some(pt)) => {
                let (lat, lon) = im.lat_lon.unwrap_or((f64::NAN, f64::NAN));
                let geodetic_deg = |g: &Vector3<f64>| {
                    let (lat, lon, _) = self.earth.to_geodetic(g);
                    (lat.to_degrees(), lon.to_degrees())
                };
                let (route_lat, route_lon) = geodetic_deg(&pt.route_point_greenwich);
                let (rs, _) = (self.ephemeris)(t);
                // The sub-satellite point: the foot of the ellipsoid normal through the
                // satellite, whose geodetic latitude and longitude are the satellite's.
                let (sub_lat, sub_lon) = geodetic_deg(&(self.n(t).inverse() * rs));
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
