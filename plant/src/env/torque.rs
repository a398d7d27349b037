//! External torques on the body, in body axes (N·m).

use super::orbit::Orbit;
use super::sun::{in_shadow, SunModel};
use lyra_controller::figure::Figure;
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

/// An external torque as a function of time and the body's state.
pub trait TorqueModel: Send + Sync {
    /// Torque in body axes, N·m, at time `t` (s) for the attitude and body rate (rad/s).
    fn torque(&self, t: f64, attitude: &Attitude, w: &Vector3<f64>) -> Vector3<f64>;

    /// True if the torque is identically zero, so integrators may skip evaluating it.
    fn is_zero(&self) -> bool {
        false
    }

    /// A bound on |M_i| about each body axis, N·m, for every t and state, when the model has
    /// one of its own (a state-dependent torque such as the gravity gradient does not): what
    /// the accuracy bounds of sec. 1.5–1.6 take as M_max.
    fn bound(&self) -> Option<Vector3<f64>> {
        None
    }
}

/// No torque.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTorque;

impl TorqueModel for NoTorque {
    fn torque(&self, _t: f64, _a: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        Vector3::zeros()
    }

    fn bound(&self) -> Option<Vector3<f64>> {
        Some(Vector3::zeros())
    }

    fn is_zero(&self) -> bool {
        true
    }
}

/// A constant torque, body axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantTorque(pub Vector3<f64>);

impl TorqueModel for ConstantTorque {
    fn torque(&self, _t: f64, _a: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        self.0
    }

    fn bound(&self) -> Option<Vector3<f64>> {
        Some(self.0.abs())
    }
}

/// `M_i(t) = amplitude_i sin(2π t / period + phase_i)`, body axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarmonicTorque {
    /// Amplitude per axis, N·m.
    pub amplitude: Vector3<f64>,
    /// Period, s.
    pub period: f64,
    /// Phase per axis, rad.
    pub phase: Vector3<f64>,
}

impl TorqueModel for HarmonicTorque {
    fn torque(&self, t: f64, _a: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        let arg = 2.0 * std::f64::consts::PI * t / self.period;
        Vector3::new(
            self.amplitude.x * (arg + self.phase.x).sin(),
            self.amplitude.y * (arg + self.phase.y).sin(),
            self.amplitude.z * (arg + self.phase.z).sin(),
        )
    }

    fn bound(&self) -> Option<Vector3<f64>> {
        Some(self.amplitude.abs())
    }
}

/// How a tabulated torque is read between its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Hold each sample until the next (piecewise constant).
    Hold,
    /// Straight lines between samples.
    Linear,
}

/// A user-supplied torque history: strictly increasing times (s) and torques (N·m, body axes).
/// Before the first sample and after the last, the end values hold.
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedTorque {
    times: Vec<f64>,
    torques: Vec<Vector3<f64>>,
    interpolation: Interpolation,
}

/// Why a torque table was refused.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum TableError {
    /// No samples, or times and torques in different numbers.
    #[error(
        "a torque table needs as many times as torques, at least one (got {times} and {torques})"
    )]
    Counts {
        /// Times given.
        times: usize,
        /// Torques given.
        torques: usize,
    },
    /// A time that does not increase.
    #[error(
        "torque table times must increase: sample {sample} (t = {t}) follows t = {previous}",
        t = Figure::of(.t),
        previous = Figure::of(.previous),
    )]
    NotIncreasing {
        /// 1-based sample number.
        sample: usize,
        /// Its time, s.
        t: f64,
        /// The time before it, s.
        previous: f64,
    },
}

impl TabulatedTorque {
    /// Build a table. `Err` names the first sample whose time does not increase.
    pub fn new(
        times: Vec<f64>,
        torques: Vec<Vector3<f64>>,
        interpolation: Interpolation,
    ) -> Result<Self, TableError> {
        if times.is_empty() || times.len() != torques.len() {
            return Err(TableError::Counts {
                times: times.len(),
                torques: torques.len(),
            });
        }
        if let Some(k) = times
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(TableError::NotIncreasing {
                sample: k + 2,
                t: times[k + 1],
                previous: times[k],
            });
        }
        Ok(Self {
            times,
            torques,
            interpolation,
        })
    }
}

impl TorqueModel for TabulatedTorque {
    fn torque(&self, t: f64, _a: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        let k = self.times.partition_point(|&s| s <= t);
        if k == 0 {
            return self.torques[0];
        }
        if k == self.times.len() {
            return self.torques[k - 1];
        }
        match self.interpolation {
            Interpolation::Hold => self.torques[k - 1],
            Interpolation::Linear => {
                let s = (t - self.times[k - 1]) / (self.times[k] - self.times[k - 1]);
                self.torques[k - 1] * (1.0 - s) + self.torques[k] * s
            }
        }
    }

    /// Held or interpolated, the torque lies between the samples.
    fn bound(&self) -> Option<Vector3<f64>> {
        Some(
            self.torques
                .iter()
                .fold(Vector3::zeros(), |b, m| b.sup(&m.abs())),
        )
    }
}

/// A torque given by a closure of time (for tests and library users).
pub struct FnTorque<F: Fn(f64) -> Vector3<f64> + Send + Sync>(pub F);

impl<F: Fn(f64) -> Vector3<f64> + Send + Sync> TorqueModel for FnTorque<F> {
    fn torque(&self, t: f64, _a: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        (self.0)(t)
    }
}

/// Aerodynamic torque in an exponential atmosphere: `ρ(h) = ρ0 exp(−(h − h0)/H)` over a
/// spherical Earth of radius R, the flow `v_rel = v − Ω_E ẑ × r` (a co-rotating atmosphere),
/// drag `F = −½ ρ C_d A |v_rel| v_rel`, and the torque `c × F` about the centre of mass with c
/// the centre of pressure (body axes). A flat-plate-free model: A is a constant projected area.
pub struct AerodynamicTorque {
    /// The orbit of the centre of mass.
    pub orbit: Box<dyn Orbit>,
    /// Density at h0, kg/m³.
    pub density0: f64,
    /// Reference altitude h0, m.
    pub altitude0: f64,
    /// Scale height H, m.
    pub scale_height: f64,
    /// Earth radius R, m.
    pub earth_radius: f64,
    /// Earth rotation rate, rad/s.
    pub earth_rate: f64,
    /// Projected area A, m².
    pub area: f64,
    /// Drag coefficient C_d.
    pub drag_coefficient: f64,
    /// Centre of pressure relative to the centre of mass, body axes, m.
    pub cp_offset: Vector3<f64>,
}

impl TorqueModel for AerodynamicTorque {
    fn torque(&self, t: f64, attitude: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        let r = self.orbit.position(t);
        let v_rel = self.orbit.velocity(t) - Vector3::z().cross(&r) * self.earth_rate;
        let h = r.norm() - self.earth_radius;
        let rho = self.density0 * (-(h - self.altitude0) / self.scale_height).exp();
        let force = v_rel * (-0.5 * rho * self.drag_coefficient * self.area * v_rel.norm());
        self.cp_offset.cross(&attitude.to_body(&force))
    }
}

/// Gravity-gradient torque `3μ/r⁵ (r × J r)`, r the position in body axes.
pub struct GravityGradient {
    /// The orbit of the centre of mass.
    pub orbit: Box<dyn Orbit>,
    /// J, body axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// Gravitational parameter, m³/s².
    pub mu: f64,
}

impl TorqueModel for GravityGradient {
    fn torque(&self, t: f64, attitude: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        let r = attitude.to_body(&self.orbit.position(t));
        let rn = r.norm();
        r.cross(&(self.inertia * r)) * (3.0 * self.mu / rn.powi(5))
    }
}

/// Solar radiation pressure (4.1) on flat panels, with the Sun from a [`SunModel`], the flux
/// scaled by 1/d² (d in AU; 1 for the uniform Sun) and, optionally, the Earth's cylindrical
/// shadow.
pub struct SolarPressureTorque {
    /// The panels, body axes.
    pub panels: Vec<lyra_controller::solar_pressure::Panel>,
    /// The Sun.
    pub sun: SunModel,
    /// The orbit (for the shadow).
    pub orbit: Box<dyn Orbit>,
    /// Whether the Earth's shadow switches the pressure off.
    pub eclipse: bool,
}

impl SolarPressureTorque {
    /// Φ0/(c d²) at time t, or 0 in shadow, N/m².
    pub fn pressure(&self, t: f64) -> f64 {
        self.pressure_and_sun(t).0
    }

    fn pressure_and_sun(&self, t: f64) -> (f64, nalgebra::Unit<Vector3<f64>>) {
        use lyra_controller::solar_pressure::{SOLAR_FLUX, SPEED_OF_LIGHT};
        let sun = self.sun.direction(t);
        if self.eclipse && in_shadow(&self.orbit.position(t), &sun) {
            return (0.0, sun);
        }
        let pressure = SOLAR_FLUX / (SPEED_OF_LIGHT * self.sun.distance_au(t).powi(2));
        (pressure, sun)
    }
}

impl TorqueModel for SolarPressureTorque {
    fn torque(&self, t: f64, attitude: &Attitude, _w: &Vector3<f64>) -> Vector3<f64> {
        let (pressure, sun) = self.pressure_and_sun(t);
        if pressure == 0.0 {
            return Vector3::zeros();
        }
        lyra_controller::solar_pressure::exact_torque(
            &self.panels,
            &attitude.to_body(&sun),
            pressure,
        )
    }
}

/// The sum of several torques. Models are shared, so the plant and the law's feed-forward can
/// hold the same one.
#[derive(Default, Clone)]
pub struct TorqueSum(pub Vec<Arc<dyn TorqueModel>>);

impl TorqueModel for TorqueSum {
    fn torque(&self, t: f64, attitude: &Attitude, w: &Vector3<f64>) -> Vector3<f64> {
        self.0
            .iter()
            .fold(Vector3::zeros(), |acc, m| acc + m.torque(t, attitude, w))
    }

    fn is_zero(&self) -> bool {
        self.0.iter().all(|m| m.is_zero())
    }

    fn bound(&self) -> Option<Vector3<f64>> {
        self.0
            .iter()
            .try_fold(Vector3::zeros(), |b, m| Some(b + m.bound()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{orbit::CircularOrbit, MU_EARTH};

    #[test]
    fn gravity_gradient_vanishes_on_principal_alignment_and_matches_small_angle_law() {
        let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
        let orbit = CircularOrbit::earth(7.0e6, 0.0);
        let n2 = orbit.mean_motion().powi(2);
        let gg = GravityGradient {
            orbit: Box::new(orbit),
            inertia: j,
            mu: MU_EARTH,
        };
        // At t = 0 the radius is inertial x. Body aligned: no torque.
        assert!(
            gg.torque(0.0, &Attitude::identity(), &Vector3::zeros())
                .norm()
                < 1e-20
        );
        // A small turn θ about z: M_z = −3n²(B − A)θ for the radius along body x (restoring).
        let theta = 1e-4;
        let m = gg.torque(
            0.0,
            &Attitude::from_axis_angle(&Vector3::z(), theta).unwrap(),
            &Vector3::zeros(),
        );
        let expected = -3.0 * n2 * (3.0 - 2.0) * theta;
        assert!(
            (m.z - expected).abs() < 1e-6 * expected.abs(),
            "{} vs {expected}",
            m.z
        );
    }

    #[test]
    fn table_interpolates_and_rejects_unordered_times() {
        let tab = TabulatedTorque::new(
            vec![0.0, 10.0],
            vec![Vector3::zeros(), Vector3::new(1.0, 2.0, 3.0)],
            Interpolation::Linear,
        )
        .unwrap();
        let a = Attitude::identity();
        assert!(
            (tab.torque(5.0, &a, &Vector3::zeros()) - Vector3::new(0.5, 1.0, 1.5)).norm() < 1e-15
        );
        assert_eq!(
            tab.torque(50.0, &a, &Vector3::zeros()),
            Vector3::new(1.0, 2.0, 3.0)
        );
        let err = TabulatedTorque::new(
            vec![0.0, 0.0],
            vec![Vector3::zeros(); 2],
            Interpolation::Hold,
        )
        .unwrap_err();
        assert!(err.to_string().contains("sample 2"), "{err}");
    }
}

#[cfg(test)]
mod aero_tests {
    use super::*;
    use crate::env::orbit::CircularOrbit;

    /// The torque is c × F with |F| = ½ρC_dA|v_rel|², F against the flow; zero with c = 0.
    #[test]
    fn aerodynamic_torque_is_the_drag_about_the_centre_of_pressure() {
        let orbit = CircularOrbit::earth(6.771e6, 0.9);
        let aero = |c: Vector3<f64>| AerodynamicTorque {
            orbit: Box::new(orbit),
            density0: 3.0e-12,
            altitude0: 400e3,
            scale_height: 60e3,
            earth_radius: 6.371e6,
            earth_rate: 7.292_115e-5,
            area: 0.3,
            drag_coefficient: 2.2,
            cp_offset: c,
        };
        let att = Attitude::from_axis_angle(&Vector3::new(0.3, 1.0, -0.2), 0.7).unwrap();
        let c = Vector3::new(0.02, -0.01, 0.05);
        let m = aero(c).torque(100.0, &att, &Vector3::zeros());
        let r = orbit.position(100.0);
        let v_rel = orbit.velocity(100.0) - Vector3::z().cross(&r) * 7.292_115e-5;
        let f_mag = 0.5 * 3.0e-12 * 2.2 * 0.3 * v_rel.norm_squared();
        let f_body = att.to_body(&(-v_rel.normalize() * f_mag));
        assert!((m - c.cross(&f_body)).norm() < 1e-12 * f_mag);
        assert!(m.dot(&c).abs() < 1e-15 && m.dot(&f_body).abs() < 1e-15);
        assert_eq!(
            aero(Vector3::zeros()).torque(100.0, &att, &Vector3::zeros()),
            Vector3::zeros()
        );
    }
}
