//! The controller's sample step: guidance, the law and the wheel realisation together.
//!
//! Every front end takes its control samples here: the simulation loop (zero-order hold), the
//! desaturation loop (evaluated inside the right-hand side: control without a hold) and the
//! controller FMU (whose reference and modelled torque are its inputs).
//!
//! A reference the caller holds (an FMU's inputs) is a [`Reference`], which is its own
//! generator.
//!
//! - three-axis tracking: the DCM law (1.5), the quaternion law (1.6) or the MRP law;
//! - keep-out slews: the single-axis law of sec. 2.4 with errata 1's sign (2.6);
//! - both realised through the wheels by (1.8), `Ḣ = −M_ctrl − ω×H`, within the limits.

use crate::guidance::ReferenceGenerator;
use crate::keepout::{KeepOutLaw, KeepOutOutput};
use crate::three_axis::{BodyState, LawTorque, Reference, ThreeAxisLaw};
use crate::wheels::{Realisation, WheelArray};
use nalgebra::{Matrix3, Vector3};

/// What the controller steers by.
#[derive(Clone, Copy)]
pub enum Guidance<'a> {
    /// A chapter-1 law tracking a three-axis reference.
    Track {
        /// The law.
        law: &'a ThreeAxisLaw,
        /// The reference B(t), ω_ref(t), ω̇_ref(t).
        reference: &'a dyn ReferenceGenerator,
        /// The reference, when it never changes (taken once, not at every sample).
        fixed: Option<Reference>,
    },
    /// A chapter-2 keep-out slew of one body axis.
    KeepOut(&'a KeepOutLaw),
}

impl<'a> Guidance<'a> {
    /// Tracking `reference` with `law`.
    pub fn track(law: &'a ThreeAxisLaw, reference: &'a dyn ReferenceGenerator) -> Self {
        Guidance::Track {
            law,
            reference,
            fixed: reference.fixed(),
        }
    }
}

/// The law's output at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawSample {
    /// A three-axis law's torque and error.
    Track(LawTorque),
    /// The keep-out law's torque, V and axis.
    KeepOut(KeepOutOutput),
}

impl LawSample {
    /// The commanded control torque, body axes, N·m.
    #[inline(always)]
    pub fn m_ctrl(&self) -> &Vector3<f64> {
        match self {
            LawSample::Track(t) => &t.m_ctrl,
            LawSample::KeepOut(k) => &k.m_ctrl,
        }
    }
}

/// The controller: guidance, law, the controller's model of J, the wheels and the hold.
#[derive(Clone, Copy)]
pub struct ControllerStep<'a> {
    /// Guidance and law.
    pub guidance: Guidance<'a>,
    /// The controller's model of J, kg·m².
    pub inertia: &'a Matrix3<f64>,
    /// The wheels and their limits.
    pub wheels: &'a WheelArray,
    /// The hold the momentum limit plans for (the control period), s.
    pub hold: f64,
}

impl ControllerStep<'_> {
    /// One sample at time `t` (s): the law's torque from the guidance, and its realisation.
    ///
    /// - `wheel_momenta`: each wheel's h_i, N·m·s; `wheel_rates` receives the per-wheel ḣ_i;
    /// - `m_known`: the modelled external torque the law cancels, body axes, N·m.
    #[inline(always)]
    pub fn sample(
        &self,
        t: f64,
        state: &BodyState,
        wheel_momenta: &[f64],
        m_known: &Vector3<f64>,
        wheel_rates: &mut [f64],
    ) -> (LawSample, Realisation) {
        let law = match &self.guidance {
            Guidance::Track {
                law,
                reference,
                fixed,
            } => {
                let reference = match fixed {
                    Some(r) => *r,
                    None => reference.at(t),
                };
                LawSample::Track(law.torque(state, &reference, self.inertia, m_known))
            }
            Guidance::KeepOut(law) => LawSample::KeepOut(law.evaluate(
                t,
                &state.attitude,
                &state.w,
                self.inertia,
                m_known,
            )),
        };
        let real = self.realise(law.m_ctrl(), state, wheel_momenta, wheel_rates);
        (law, real)
    }

    /// (1.8) within the limits, over one hold.
    #[inline(always)]
    fn realise(
        &self,
        m_ctrl: &Vector3<f64>,
        state: &BodyState,
        wheel_momenta: &[f64],
        wheel_rates: &mut [f64],
    ) -> Realisation {
        self.wheels.realise(
            m_ctrl,
            &state.w,
            &state.h,
            wheel_momenta,
            self.hold,
            wheel_rates,
        )
    }
}
