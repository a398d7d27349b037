//! Analytic reference profiles: an inertial hold, a constant-rate spin and a harmonic slew.
//! Each gives B(t), ω_ref and ω̇_ref that are exactly consistent (`Ḃ = −[ω_ref]× B`, (1.1)).

use super::ReferenceGenerator;
use crate::attitude::Attitude;
use crate::three_axis::Reference;
use nalgebra::{Unit, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// Hold a fixed inertial attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertialHold {
    /// The reference attitude relative to inertial.
    pub attitude: Attitude,
}

impl ReferenceGenerator for InertialHold {
    fn at(&self, _t: f64) -> Reference {
        Reference::inertial(self.attitude)
    }

    fn fixed(&self) -> Option<Reference> {
        Some(self.at(0.0))
    }
}

/// A reference given as it is now, such as an FMU's inputs: the same at every instant it is
/// asked for, until its owner changes it.
impl ReferenceGenerator for Reference {
    fn at(&self, _t: f64) -> Reference {
        *self
    }

    fn fixed(&self) -> Option<Reference> {
        Some(*self)
    }
}

/// Turn about a reference-fixed axis by the angle `θ(t) = rate·t + amplitude·sin(2π t / period)`,
/// starting from `initial`. ω_ref = θ̇ e and ω̇_ref = θ̈ e, reference axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisProfile {
    /// Reference attitude at t = 0.
    pub initial: Attitude,
    /// Rotation axis, unit, reference axes (equal to the axis in the initial frame).
    pub axis: Unit<Vector3<f64>>,
    /// Constant part of the rate, rad/s.
    pub rate: f64,
    /// Harmonic amplitude, rad.
    pub amplitude: f64,
    /// Harmonic period, s (ignored when the amplitude is zero).
    pub period: f64,
}

impl ReferenceGenerator for AxisProfile {
    fn at(&self, t: f64) -> Reference {
        let (angle, rate, acc) = if self.amplitude != 0.0 {
            let w = 2.0 * core::f64::consts::PI / self.period;
            let (s, c) = (w * t).sin_cos();
            (
                self.rate * t + self.amplitude * s,
                self.rate + self.amplitude * w * c,
                -self.amplitude * w * w * s,
            )
        } else {
            (self.rate * t, self.rate, 0.0)
        };
        let turn = Attitude::from_axis_angle(&self.axis, angle).unwrap_or_default();
        Reference {
            attitude: self.initial.compose(&turn),
            w: self.axis.into_inner() * rate,
            dw: self.axis.into_inner() * acc,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::skew;

    #[test]
    fn profile_is_kinematically_consistent() {
        let p = AxisProfile {
            initial: Attitude::from_scalar_first([0.8, 0.3, -0.4, 0.1]).unwrap(),
            axis: Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)),
            rate: 0.01,
            amplitude: 0.3,
            period: 200.0,
        };
        let (t, h) = (37.0, 1e-4);
        let b = |t: f64| p.at(t).attitude.dcm();
        let b_dot = (b(t + h) - b(t - h)) / (2.0 * h);
        let r = p.at(t);
        assert!((b_dot + skew(&r.w) * b(t)).abs().max() < 1e-9);
        let dw = (p.at(t + h).w - p.at(t - h).w) / (2.0 * h);
        assert!((dw - r.dw).norm() < 1e-9);
    }
}
