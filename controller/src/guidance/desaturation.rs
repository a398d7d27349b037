//! Fuel-free wheel desaturation with solar-pressure and gravity-gradient torques (chapter 4):
//! the attitude that makes the external torque drain the total momentum K toward a target K0.
//!
//! The principle (4.5)–(4.6): `dK/dt = M` (inertial), so `d|K − K0|²/dt = 2(M, K − K0)`; choose
//! the attitude minimising `(M, K − K0)` with the Sun within θ_max of the panels' mean normal
//! (4.3). Two regimes:
//!
//! - **Solar** (4.8)–(4.9), away from perigee. Sun frame z (z3 = r_s, z1 ∥ ΔK × r_s, so
//!   ΔK = (0, K2, K3) with K2 ≥ 0), panel frame y (y3 = n̂, y1 ∥ n × p, so p = (0, p2, p3)), and
//!   the Euler 3-1-3 angles (ψ, θ, φ) from z to y: `C = R3(φ) R1(θ) R3(ψ)` takes z components to
//!   y components, and the Sun angle is exactly θ. With the two-panel model (4.4)
//!   `M = p × r_s + q`, q = (q1, ·, ·) in y, to first order in θ
//!   `(M, ΔK) = f sin(φ+ψ) + θ(g sin φ − h sin ψ)`, `f = K2(q1 + p2)`, `g = K3 q1`, `h = K2 p3`
//!   (q's y2 and y3 parts are dropped, as in the seed; they are zero for its spacecraft).
//! - **Gravity** (4.13)–(4.14), within `regime_radius` of the Earth. Only the along-Sun part
//!   is dumped, by the gravity gradient `3μ/r⁵ r × J r`: minimise `(ΔK, r_s)(M_g, r_s)`.
//!   Orbit–Sun frame Z (Z3 = r_s, Z2 ∥ r_s × r_sat, so r_sat = (r1, 0, r3), r1 ≥ 0), Euler 3-1-3
//!   (Ψ, Θ, Φ) from Z to the principal axes (J = diag(A, B, C)). Derived here to first order in
//!   Θ: the objective is `F sin(α+β) + Θ(G sin α − H sin β)` with α = 2Φ + Ψ + π/2,
//!   β = Ψ + π/2 and `F = k(B−A)r1²`, `G = −k(A−B) r1 r3`, `H = −k(A+B−2C) r1 r3`,
//!   `k = 3μ(ΔK, r_s)/(2r⁵)`: the seed's coefficients, and the same problem as (4.9).
//!
//! Z turns about r_s at `ω0 = (Z2, v_sat)/|r_sat × r_s|` (derived: the azimuth rate of r_sat
//! about r_s; the digest prints it as the first component of the rate, but the rotation is
//! about Z3 = r_s, as `orbit_sun_frame_rate_is_the_azimuth_rate_about_the_sun` checks). It is
//! unbounded where r_sat ∥ r_s, so gravity dumping is skipped (the solar regime is kept)
//! while the angle between r_sat and ±r_s is under `singular_guard`.
//!
//! **High orbits** (sec. 4.8): `d(ΔK, r_s)/dt = (M, r_s) + (ΔK, ω_sun × r_s)`. With a bias λ
//! the solar regime steers toward `K0 − λ sign(ΔK, r_s) û`, û = ω_sun × r_s/|ω_sun × r_s|, so
//! the perpendicular momentum it leaves makes the Sun's own motion drain the along-Sun part.

pub mod solver;
pub mod transition;

use crate::attitude::Attitude;
use crate::solar_pressure::TwoPanelModel;
use crate::three_axis::Reference;
use core::f64::consts::FRAC_PI_2;
use nalgebra::{Matrix3, Unit, Vector3};
use solver::{Problem, Solution};
use thiserror::Error;

/// Which solution of (4.9) the planner uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Appendix A: the global minimum.
    Exact,
    /// (4.11): closed form, within √2 of the optimum.
    Approximate,
}

/// The planner's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Sun-angle limit θ_max, rad, in (0, π/2).
    pub theta_max: f64,
    /// Which solution of (4.9).
    pub method: Method,
    /// The target total momentum K0, inertial axes, N·m·s.
    pub target: Vector3<f64>,
    /// Below this distance from the Earth's centre the gravity regime is used, m.
    pub regime_radius: f64,
    /// Re-planning period, s.
    pub replan_period: f64,
    /// The high-orbit bias λ, N·m·s (0: off).
    pub high_orbit_bias: f64,
    /// Gravity dumping is skipped while r_sat is within this angle of ±r_s, rad.
    pub singular_guard: f64,
    /// Gravitational parameter, m³/s².
    pub mu: f64,
}

impl Settings {
    /// The seed's settings (sec. 4.7): 15000 km, 40000 s, exact solution, K0 = 0, guard 10°.
    pub fn seed(theta_max: f64) -> Self {
        Self {
            theta_max,
            method: Method::Exact,
            target: Vector3::zeros(),
            regime_radius: 1.5e7,
            replan_period: 40_000.0,
            high_orbit_bias: 0.0,
            singular_guard: 10f64.to_radians(),
            mu: 3.986_004_418e14,
        }
    }
}

/// What the planner knows of the spacecraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spacecraft {
    /// Principal moments (A, B, C), kg·m²: the body axes are principal.
    pub principal_inertia: Vector3<f64>,
    /// The planning model (4.4).
    pub srp: TwoPanelModel,
}

/// Why a spacecraft cannot be planned for.
#[derive(Debug, Error, PartialEq)]
pub enum SpacecraftError {
    /// The gravity regime needs principal body axes.
    #[error("the inertia must be diagonal (principal body axes) for the gravity regime; off-diagonal {0:e} kg·m²")]
    NotPrincipal(f64),
    /// The mean normal vanishes.
    #[error("the panels' mean normal is zero")]
    NoMeanNormal,
}

impl Spacecraft {
    /// A spacecraft from its inertia (body axes, must be diagonal) and planning model.
    pub fn new(inertia: &Matrix3<f64>, srp: TwoPanelModel) -> Result<Self, SpacecraftError> {
        let off = (inertia - Matrix3::from_diagonal(&inertia.diagonal()))
            .abs()
            .max();
        if off > 1e-9 * inertia.diagonal().abs().max() {
            return Err(SpacecraftError::NotPrincipal(off));
        }
        if srp.mean_normal.norm() < 1e-9 {
            return Err(SpacecraftError::NoMeanNormal);
        }
        Ok(Self {
            principal_inertia: inertia.diagonal(),
            srp,
        })
    }

    /// The unit mean normal n̂, body axes.
    pub fn mean_normal(&self) -> Vector3<f64> {
        self.srp.mean_normal.normalize()
    }

    /// Panel frame y as the columns of a matrix (body components): y3 = n̂, y1 ∥ n × p.
    fn panel_frame(&self) -> Matrix3<f64> {
        let y3 = self.mean_normal();
        let y1 = unit_perpendicular(&y3, &y3.cross(&self.srp.p));
        Matrix3::from_columns(&[y1, y3.cross(&y1), y3])
    }
}

/// The geometry at one instant, inertial axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Unit vector to the Sun.
    pub sun: Unit<Vector3<f64>>,
    /// ω_sun, rad/s: `ṙ_s = ω_sun × r_s`.
    pub sun_rate: Vector3<f64>,
    /// Spacecraft position, m.
    pub position: Vector3<f64>,
    /// Spacecraft velocity, m/s.
    pub velocity: Vector3<f64>,
}

/// The regime a plan was made in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// Solar pressure, attitude fixed inertially.
    Solar,
    /// Gravity gradient, attitude fixed in the orbit–Sun frame.
    Gravity,
}

/// One plan: the attitude to hold until the next event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// The regime.
    pub regime: Regime,
    /// The solution of (4.9) (for gravity: φ = α, ψ = β, θ = Θ).
    pub solution: Solution,
    /// True when the gravity regime was due but skipped at the orbit–Sun singularity.
    pub skipped_singular: bool,
    /// Solar: inertial → body (D) at `made_at`. Gravity: orbit–Sun frame → body (C).
    rotation: Matrix3<f64>,
    /// When the plan was made, s.
    made_at: f64,
    /// ω_sun when the plan was made, rad/s, inertial.
    sun_rate: Vector3<f64>,
}

fn unit_perpendicular(axis: &Vector3<f64>, preferred: &Vector3<f64>) -> Vector3<f64> {
    let a = axis.normalize();
    let v = preferred - a * a.dot(preferred);
    if v.norm() > 1e-12 * preferred.norm().max(1e-300) && v.norm() > 0.0 {
        return v.normalize();
    }
    let trial = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (trial - a * a.dot(&trial)).normalize()
}

/// Passive 3-1-3 rotation `R3(c) R1(b) R3(a)`: frame-to-frame component matrix.
pub fn euler_313(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let r3 = |x: f64| {
        let (s, c) = x.sin_cos();
        Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    };
    let (s, cb) = b.sin_cos();
    let r1 = Matrix3::new(1.0, 0.0, 0.0, 0.0, cb, s, 0.0, -s, cb);
    r3(c) * r1 * r3(a)
}

/// The orbit–Sun frame as rows (inertial → Z components) and its rate ω0 about Z3 = r_s,
/// rad/s; None within `guard` of the singularity r_sat ∥ ±r_s.
pub fn orbit_sun_frame(g: &Geometry, guard: f64) -> Option<(Matrix3<f64>, f64)> {
    let s = g.sun.into_inner();
    let cross = s.cross(&g.position);
    if cross.norm() <= guard.sin() * g.position.norm() {
        return None;
    }
    let z2 = cross.normalize();
    let z1 = z2.cross(&s);
    let rate = z2.dot(&g.velocity) / cross.norm();
    Some((
        Matrix3::from_rows(&[z1.transpose(), z2.transpose(), s.transpose()]),
        rate,
    ))
}

fn solve(p: &Problem, method: Method) -> Solution {
    match method {
        Method::Exact => p.solve_exact(),
        Method::Approximate => p.solve_approx(),
    }
}

impl Plan {
    /// The effective target: K0, shifted by the high-orbit bias.
    pub fn effective_target(settings: &Settings, k: &Vector3<f64>, g: &Geometry) -> Vector3<f64> {
        let dk = k - settings.target;
        let u = g.sun_rate.cross(&g.sun);
        if settings.high_orbit_bias <= 0.0 || u.norm() == 0.0 {
            return settings.target;
        }
        let along = dk.dot(&g.sun);
        if along.abs() < 1e-6 * settings.high_orbit_bias {
            return settings.target;
        }
        settings.target - u.normalize() * (settings.high_orbit_bias * along.signum())
    }

    /// The solar-regime plan (4.9) for total momentum `k` (inertial, N·m·s) at time `t`. The
    /// attitude then turns with the Sun (at ω_sun), so the Sun angle stays θ over the hold
    /// instead of drifting by |ω_sun| × the re-planning period (0.46° in 40000 s).
    pub fn solar(
        sc: &Spacecraft,
        settings: &Settings,
        t: f64,
        k: &Vector3<f64>,
        g: &Geometry,
    ) -> Self {
        let dk = k - Self::effective_target(settings, k, g);
        let s = g.sun.into_inner();
        let z1 = unit_perpendicular(&s, &dk.cross(&s));
        let z = Matrix3::from_rows(&[z1.transpose(), s.cross(&z1).transpose(), s.transpose()]);
        let k_z = z * dk;
        let y = sc.panel_frame();
        let p_y = y.transpose() * sc.srp.p;
        let q_y = y.transpose() * sc.srp.q;
        let (k2, k3) = (k_z.y, k_z.z);
        let problem = Problem {
            f: k2 * (q_y.x + p_y.y),
            g: k3 * q_y.x,
            h: k2 * p_y.z,
            theta_max: settings.theta_max,
        };
        let solution = solve(&problem, settings.method);
        let c = euler_313(solution.psi, solution.theta, solution.phi);
        Self {
            regime: Regime::Solar,
            solution,
            skipped_singular: false,
            rotation: y * c * z,
            made_at: t,
            sun_rate: g.sun_rate,
        }
    }

    /// The gravity-regime plan (4.13), or None at the orbit–Sun singularity.
    pub fn gravity(
        sc: &Spacecraft,
        settings: &Settings,
        t: f64,
        k: &Vector3<f64>,
        g: &Geometry,
    ) -> Option<Self> {
        let (z, _) = orbit_sun_frame(g, settings.singular_guard)?;
        let r_z = z * g.position;
        let (r1, r3) = (r_z.x, r_z.z);
        let r = g.position.norm();
        let dk = k - settings.target;
        let kk = 3.0 * settings.mu * dk.dot(&g.sun) / (2.0 * r.powi(5));
        let [a, b, c] = [
            sc.principal_inertia.x,
            sc.principal_inertia.y,
            sc.principal_inertia.z,
        ];
        let problem = Problem {
            f: kk * (b - a) * r1 * r1,
            g: -kk * (a - b) * r1 * r3,
            h: -kk * (a + b - 2.0 * c) * r1 * r3,
            theta_max: settings.theta_max,
        };
        let solution = solve(&problem, settings.method);
        let psi = solution.psi - FRAC_PI_2;
        let phi = 0.5 * (solution.phi - psi - FRAC_PI_2);
        Some(Self {
            regime: Regime::Gravity,
            solution,
            skipped_singular: false,
            rotation: euler_313(psi, solution.theta, phi),
            made_at: t,
            sun_rate: g.sun_rate,
        })
    }

    /// The plan for the regime the geometry calls for.
    pub fn make(
        sc: &Spacecraft,
        settings: &Settings,
        t: f64,
        k: &Vector3<f64>,
        g: &Geometry,
    ) -> Self {
        if g.position.norm() < settings.regime_radius {
            if let Some(plan) = Self::gravity(sc, settings, t, k, g) {
                return plan;
            }
            let mut plan = Self::solar(sc, settings, t, k, g);
            plan.skipped_singular = true;
            return plan;
        }
        Self::solar(sc, settings, t, k, g)
    }

    /// D (inertial → body) and ω_ref (reference axes, rad/s) at time t for the geometry then;
    /// None in the gravity regime at the singularity (the caller holds the last reference).
    pub fn attitude(&self, t: f64, g: &Geometry) -> Option<(Matrix3<f64>, Vector3<f64>)> {
        match self.regime {
            Regime::Solar => {
                let turn = nalgebra::Rotation3::new(self.sun_rate * (t - self.made_at));
                let d = self.rotation * turn.matrix().transpose();
                Some((d, d * self.sun_rate))
            }
            Regime::Gravity => {
                let (z, rate) = orbit_sun_frame(g, 1e-6)?;
                Some((
                    self.rotation * z,
                    self.rotation * Vector3::new(0.0, 0.0, rate),
                ))
            }
        }
    }

    /// The tracking reference at t, with ω̇_ref by central differences of the geometry.
    pub fn reference(&self, t: f64, geometry: &dyn Fn(f64) -> Geometry) -> Option<Reference> {
        let (d, w) = self.attitude(t, &geometry(t))?;
        let dw = match self.regime {
            Regime::Solar => Vector3::zeros(),
            Regime::Gravity => {
                let step = 1.0;
                match (
                    self.attitude(t + step, &geometry(t + step)),
                    self.attitude(t - step, &geometry(t - step)),
                ) {
                    (Some((_, a)), Some((_, b))) => (a - b) / (2.0 * step),
                    _ => Vector3::zeros(),
                }
            }
        };
        Some(Reference {
            attitude: Attitude::from_dcm(&d),
            w,
            dw,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solar_pressure::{exact_torque, Panel, SOLAR_FLUX, SPEED_OF_LIGHT};

    fn pressure() -> f64 {
        SOLAR_FLUX / SPEED_OF_LIGHT
    }

    fn panels() -> [Panel; 2] {
        [
            Panel::new(
                1.5,
                Vector3::new(0.0, 0.75, 0.15),
                Vector3::new(0.075, 0.075, 0.996),
                0.1,
                0.5,
            )
            .unwrap(),
            Panel::new(
                1.5,
                Vector3::new(0.0, -0.85, 0.15),
                Vector3::new(-0.075, -0.075, 0.996),
                0.1,
                0.5,
            )
            .unwrap(),
        ]
    }

    fn spacecraft() -> Spacecraft {
        let srp = TwoPanelModel::new(&panels(), pressure()).unwrap();
        Spacecraft::new(
            &Matrix3::from_diagonal(&Vector3::new(150.0, 120.0, 200.0)),
            srp,
        )
        .unwrap()
    }

    fn random_unit(u: &mut impl FnMut() -> f64) -> Vector3<f64> {
        loop {
            let v = Vector3::new(2.0 * u() - 1.0, 2.0 * u() - 1.0, 2.0 * u() - 1.0);
            if v.norm() > 0.1 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }

    fn rng() -> impl FnMut() -> f64 {
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn geometry(sun: Vector3<f64>, position: Vector3<f64>, velocity: Vector3<f64>) -> Geometry {
        Geometry {
            sun: Unit::new_normalize(sun),
            sun_rate: Vector3::new(0.0, -0.3978, 0.9175) * 1.99e-7,
            position,
            velocity,
        }
    }

    /// The solar plan puts the Sun exactly θ_max from the mean normal, and its predicted
    /// `(M, ΔK)`, plus the q terms (4.9) leaves out, is what the simplified model gives at that
    /// attitude, to first order in θ (the gap shrinks fourfold when θ_max halves). Under the exact model (4.1) the plan
    /// drains K faster than the plan for −K, in every random case.
    #[test]
    fn solar_plan_meets_the_sun_limit_and_drains_the_momentum() {
        let sc = spacecraft();
        let mut u = rng();
        for _ in 0..200 {
            let sun = random_unit(&mut u);
            let k = random_unit(&mut u) * (0.2 + 2.0 * u());
            let g = geometry(sun, Vector3::new(5e7, 0.0, 0.0), Vector3::zeros());
            let gap = |theta_max: f64| {
                let plan = Plan::solar(&sc, &Settings::seed(theta_max), 0.0, &k, &g);
                let (d, _) = plan.attitude(0.0, &g).unwrap();
                let sun_body = d * sun;
                let angle = sun_body.angle(&sc.mean_normal());
                assert!((angle - theta_max).abs() < 1e-9, "{angle} vs {theta_max}");
                let direct = sc.srp.torque(&sun_body).dot(&(d * k));
                // Under (4.1) the plan drains K more than the plan made for −K does (both feel
                // the same windmill torque about the Sun line, which no attitude can cancel).
                let exact = exact_torque(&panels(), &sun_body, pressure()).dot(&(d * k));
                let (d_opposite, _) = Plan::solar(&sc, &Settings::seed(theta_max), 0.0, &-k, &g)
                    .attitude(0.0, &g)
                    .unwrap();
                let opposite =
                    exact_torque(&panels(), &(d_opposite * sun), pressure()).dot(&(d_opposite * k));
                assert!(
                    exact < opposite && plan.solution.value <= 0.0,
                    "{exact} {opposite}"
                );
                // The parts of q (4.9) leaves out: q3 along n (a constant windmill torque about
                // the Sun line, 1.1e-7 N·m for the seed's panels, and −θK2 q3 cos ψ) and q2.
                let y = sc.panel_frame();
                let q = y.transpose() * sc.srp.q;
                let ss = plan.solution;
                let z1 = unit_perpendicular(&sun, &k.cross(&sun));
                let k2 = k.dot(&sun.cross(&z1));
                let k3 = k.dot(&sun);
                let left_out = k3 * q.z
                    + k2 * (q.y * (ss.phi + ss.psi).cos() - ss.theta * q.z * ss.psi.cos())
                    + k3 * ss.theta * q.y * ss.phi.cos();
                (direct - plan.solution.value - left_out).abs()
            };
            let (a, b) = (gap(0.1), gap(0.05));
            assert!(b < 0.3 * a || b < 1e-12 * k.norm(), "{a} {b}");
        }
    }

    /// The gravity plan's predicted `(ΔK, r_s)(M_g, r_s)` equals the directly computed one to
    /// first order in Θ, and is negative: the along-Sun momentum falls.
    #[test]
    fn gravity_plan_matches_the_gradient_torque_and_dumps_along_the_sun() {
        let sc = spacecraft();
        let mut u = rng();
        let mu = Settings::seed(0.1).mu;
        for _ in 0..200 {
            let sun = random_unit(&mut u);
            let r = random_unit(&mut u) * 9.0e6;
            if sun.cross(&r).norm() < 0.3 * r.norm() {
                continue;
            }
            let k = random_unit(&mut u) * (0.2 + 2.0 * u());
            let g = geometry(sun, r, random_unit(&mut u) * 9e3);
            let gap = |theta_max: f64| {
                let plan = Plan::gravity(&sc, &Settings::seed(theta_max), 0.0, &k, &g).unwrap();
                let (d, _) = plan.attitude(0.0, &g).unwrap();
                assert!(((d * sun).angle(&Vector3::z()) - theta_max).abs() < 1e-9);
                let rb = d * r;
                let j = Matrix3::from_diagonal(&sc.principal_inertia);
                let m_g = rb.cross(&(j * rb)) * (3.0 * mu / r.norm().powi(5));
                let direct = k.dot(&sun) * m_g.dot(&(d * sun));
                assert!(direct < 0.0 || plan.solution.value == 0.0, "{direct}");
                (direct - plan.solution.value).abs() / plan.solution.value.abs().max(1e-300)
            };
            let (a, b) = (gap(0.1), gap(0.05));
            assert!(a < 0.05 && (b < 0.3 * a || b < 1e-9), "{a} {b}");
        }
    }

    /// Ż = −[ω]× Z for Z's rate (0, 0, ω0) by finite differences along a real orbit arc.
    #[test]
    fn orbit_sun_frame_rate_is_the_azimuth_rate_about_the_sun() {
        let sun = Vector3::new(0.3, 0.8, 0.2).normalize();
        let (rp, v) = (9.0e6, 9.1e3);
        let pos = |t: f64| {
            let a = v / rp * t;
            Vector3::new(a.cos(), 0.5 * a.sin(), 0.86 * a.sin()) * rp
        };
        let vel = |t: f64| (pos(t + 1e-3) - pos(t - 1e-3)) / 2e-3;
        let g = |t: f64| geometry(sun, pos(t), vel(t));
        for t in [0.0, 300.0, 1200.0] {
            let (z, rate) = orbit_sun_frame(&g(t), 0.01).unwrap();
            let h = 0.5;
            let dz = (orbit_sun_frame(&g(t + h), 0.01).unwrap().0
                - orbit_sun_frame(&g(t - h), 0.01).unwrap().0)
                / (2.0 * h);
            let w = Vector3::new(0.0, 0.0, rate);
            let predicted = -crate::attitude::skew(&w) * z;
            assert!(
                (dz - predicted).abs().max() < 1e-6 * rate.abs(),
                "{dz} {predicted}"
            );
        }
        let on_line = geometry(sun, sun * 9e6, Vector3::x() * 9e3);
        assert!(orbit_sun_frame(&on_line, 0.1).is_none());
    }

    #[test]
    fn off_diagonal_inertia_is_refused() {
        let srp = TwoPanelModel::new(&panels(), pressure()).unwrap();
        let mut j = Matrix3::from_diagonal(&Vector3::new(150.0, 120.0, 200.0));
        j[(0, 1)] = 1.0;
        j[(1, 0)] = 1.0;
        assert!(matches!(
            Spacecraft::new(&j, srp),
            Err(SpacecraftError::NotPrincipal(_))
        ));
    }
}
