//! The analytic plant: a rigid body with reaction wheels, equations (1.2) and (1.7).
//!
//! State `x = (Λ, ω, H)`: the scalar-first attitude quaternion (body relative to inertial), the
//! body rate (body axes, rad/s) and the wheels' momentum relative to the body (body axes, N·m·s):
//!
//! ```text
//! Λ̇ = ½ Λ∘ω
//! J ω̇ = M_ext − Ḣ − ω × (Jω + H)
//! Ḣ = Σ ḣ_i a_i            (held constant over a control period)
//! ```
//!
//! J is the whole spacecraft's inertia with the wheels locked. The input is each wheel's ḣ_i,
//! the rate of its relative axial momentum h_i = I_a Ω_i; the motor torque it takes is
//! `τ_i = ḣ_i + I_a a_iᵀ ω̇` (see [`AnalyticPlant::motor_torques`]).
//!
//! Because ḣ_i is constant over a period, each h_i advances exactly by ḣ_i·dt; the quaternion is
//! renormalised after every fixed step, and at the end of every adaptive interval.

mod friction_hold;
mod hold;
mod rigid_body;
#[cfg(test)]
mod tests;

pub use hold::{normalise_and_flush, FLUSH_BELOW};
pub use rigid_body::RigidBody;

use crate::env::torque::TorqueModel;
use crate::friction::WheelFrictions;
use crate::integrate::{DormandPrince, StepStats};
use crate::{Plant, PlantError, StepObserver, WheelCommand};
use friction_hold::FrictionHold;
use hold::{adaptive_hold, body_momentum, fixed_hold, flushed, observed_fixed_hold};
use lyra_controller::{Attitude, BodyState};
use nalgebra::{Matrix3, SVector, Vector3, Vector4};

/// The ODE state `(q0, q1, q2, q3, ω_x, ω_y, ω_z, H_x, H_y, H_z)`.
pub type StateVector = SVector<f64, 10>;

/// How the analytic plant integrates.
#[derive(Clone, Debug)]
pub enum Integrator {
    /// Classical RK4 with step `dt` (s); the control period must be a whole number of steps.
    Rk4 { dt: f64 },
    /// Dormand–Prince 5(4), landing exactly on every control sample.
    Adaptive(DormandPrince),
}

/// The rigid body with wheels.
#[derive(Clone, Debug)]
pub struct AnalyticPlant {
    body: RigidBody,
    axes: Vec<Vector3<f64>>,
    axial_inertia: Vec<f64>,
    wheel_momenta: Vec<f64>,
    x: StateVector,
    t: f64,
    integrator: Integrator,
    /// The fixed-step split of the last control period, reused while the period repeats.
    split: Option<StepSplit>,
    steps: u64,
    /// The wheels' bearing friction, if any wheel has it, and the friction hold's scratch.
    friction: Option<WheelFrictions>,
    friction_scratch: Vec<f64>,
}

/// A control period cut into equal RK4 steps, as few as keep each no longer than the integrator's
/// step: a whole multiple of it keeps that step exactly; any other period (a master's variable
/// communication step) takes slightly shorter ones.
#[derive(Clone, Copy, Debug)]
struct StepSplit {
    /// The period, s.
    period: f64,
    /// Steps per period.
    steps: u64,
    /// Their length, s (the period over `steps`, so they end on the sample exactly).
    h: f64,
    /// `h/2` and `h/6`, the RK4 tableau's weights, formed once: a division on every step's
    /// path otherwise.
    half: f64,
    sixth: f64,
}

impl StepSplit {
    fn new(period: f64, step: f64) -> Result<Self, PlantError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(PlantError::StepMismatch { period, step });
        }
        // The ceiling of period/step, less a relative 1e-9 so that a whole multiple is not
        // split once more by rounding; `as` truncation and a compare, not ceil(), which is a
        // libm call on baseline x86-64.
        let ratio = period / step * (1.0 - 1e-9);
        if ratio >= MAX_STEPS_PER_ADVANCE as f64 {
            return Err(PlantError::TooManySteps {
                period,
                step,
                limit: MAX_STEPS_PER_ADVANCE,
            });
        }
        let mut steps = ratio as u64;
        if (steps as f64) < ratio {
            steps += 1;
        }
        let steps = steps.max(1);
        let h = period / steps as f64;
        Ok(Self {
            period,
            steps,
            h,
            half: 0.5 * h,
            sixth: h / 6.0,
        })
    }
}

/// The most fixed steps one `advance` runs (seconds of work at a microsecond a step): a longer
/// period, or a smaller step, is refused rather than left to run for hours.
pub const MAX_STEPS_PER_ADVANCE: u64 = 10_000_000;

/// Pack a body state into the ODE layout.
pub fn pack(attitude: &Attitude, w: &Vector3<f64>, h: &Vector3<f64>) -> StateVector {
    let q = attitude.as_vector4();
    StateVector::from_column_slice(&[q[0], q[1], q[2], q[3], w.x, w.y, w.z, h.x, h.y, h.z])
}

/// Unpack the ODE layout (the quaternion is taken as unit).
pub fn unpack(x: &StateVector) -> BodyState {
    BodyState {
        attitude: Attitude::from_unit_vector4(&Vector4::new(x[0], x[1], x[2], x[3])),
        w: Vector3::new(x[4], x[5], x[6]),
        h: Vector3::new(x[7], x[8], x[9]),
    }
}

impl AnalyticPlant {
    /// A plant at t = 0.
    ///
    /// - `inertia`: J, body axes, kg·m², symmetric positive-definite (checked by the caller's
    ///   validation; here only invertibility is required);
    /// - `axes`, `axial_inertia`, `wheel_momenta`: per wheel, unit axis, I_a (kg·m²), initial h_i
    ///   (N·m·s).
    pub fn new(
        inertia: Matrix3<f64>,
        attitude: Attitude,
        w: Vector3<f64>,
        axes: Vec<Vector3<f64>>,
        axial_inertia: Vec<f64>,
        wheel_momenta: Vec<f64>,
        integrator: Integrator,
    ) -> Result<Self, PlantError> {
        let body = RigidBody::new(inertia)?;
        if axes.len() != wheel_momenta.len() || axes.len() != axial_inertia.len() {
            return Err(PlantError::Mismatch {
                what: "wheel axes, axial inertias and momenta",
            });
        }
        let h = body_momentum(&axes, &wheel_momenta);
        Ok(Self {
            body,
            axes,
            axial_inertia,
            wheel_momenta,
            x: pack(&attitude, &w, &h),
            t: 0.0,
            integrator,
            split: None,
            steps: 0,
            friction: None,
            friction_scratch: Vec::new(),
        })
    }

    /// The plant with bearing friction on its wheels (one entry per wheel): every hold then
    /// integrates the wheels' momenta with the body ([`friction_hold`]).
    pub fn with_friction(mut self, frictions: WheelFrictions) -> Result<Self, PlantError> {
        if frictions.len() != self.axes.len() {
            return Err(PlantError::Mismatch {
                what: "the wheels' frictions and the plant's wheels",
            });
        }
        if matches!(self.integrator, Integrator::Adaptive(_)) {
            return Err(PlantError::FrictionNeedsFixedStep);
        }
        self.friction_scratch = vec![0.0; 5 * frictions.len()];
        let mut frictions = frictions;
        let rates = self.wheel_momenta.iter().zip(&self.axial_inertia);
        frictions.note_end(rates.map(|(h, ia)| h / ia));
        self.friction = Some(frictions);
        Ok(self)
    }

    /// J, kg·m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        self.body.inertia()
    }

    /// The rigid body's equations.
    pub fn body(&self) -> &RigidBody {
        &self.body
    }

    /// The ODE state.
    pub fn state_vector(&self) -> &StateVector {
        &self.x
    }

    /// Overwrite the state: time (s), ODE state and per-wheel momenta (N·m·s). Used to roll a
    /// plant back to a saved state (FMI get/set FMU state); H is recomputed from the wheels.
    pub fn restore(&mut self, t: f64, x: &StateVector, wheel_momenta: &[f64]) {
        self.t = t;
        self.x = *x;
        self.wheel_momenta.copy_from_slice(wheel_momenta);
        self.sync_body_momentum();
    }

    /// Set H = Σ h_i a_i, so per-wheel and body momentum never drift apart.
    fn sync_body_momentum(&mut self) {
        let h = body_momentum(&self.axes, &self.wheel_momenta);
        self.x[7] = h.x;
        self.x[8] = h.y;
        self.x[9] = h.z;
    }

    /// Adaptive-integrator counters, if adaptive.
    pub fn adaptive_stats(&self) -> Option<StepStats> {
        match &self.integrator {
            Integrator::Adaptive(dp) => Some(dp.stats),
            Integrator::Rk4 { .. } => None,
        }
    }

    /// Total angular momentum `K = Dᵀ(Jω + H)`, inertial axes, N·m·s.
    pub fn total_momentum_inertial(&self) -> Vector3<f64> {
        let s = unpack(&self.x);
        s.attitude.to_inertial(&(self.inertia() * s.w + s.h))
    }

    /// The motor torques `τ_i = ḣ_i + I_a a_iᵀ ω̇` that realise the command, N·m, given ω̇.
    pub fn motor_torques(&self, cmd: &WheelCommand, w_dot: &Vector3<f64>, out: &mut [f64]) {
        for (((o, r), a), ia) in out
            .iter_mut()
            .zip(cmd.wheel_rates)
            .zip(&self.axes)
            .zip(&self.axial_inertia)
        {
            *o = r + ia * a.dot(w_dot);
        }
    }

    /// ω̇ at the current state for a command and external torque (rad/s²).
    pub fn angular_acceleration(&self, hdot: &Vector3<f64>, m_ext: &Vector3<f64>) -> Vector3<f64> {
        let s = unpack(&self.x);
        self.body.angular_acceleration(&s.w, &s.h, hdot, m_ext)
    }
}

impl Plant for AnalyticPlant {
    fn time(&self) -> f64 {
        self.t
    }

    fn body_state(&self) -> BodyState {
        unpack(&self.x)
    }

    fn wheel_momenta(&self) -> &[f64] {
        &self.wheel_momenta
    }

    fn advance(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
    ) -> Result<(), PlantError> {
        self.hold(dt, cmd, env, None)
    }

    fn advance_observed(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
        on_step: StepObserver,
    ) -> Result<(), PlantError> {
        self.hold(dt, cmd, env, Some(&mut *on_step))?;
        on_step(self.t, &self.body_state());
        Ok(())
    }

    fn integration_steps(&self) -> u64 {
        self.steps
    }

    fn wheel_friction(&self) -> &[f64] {
        self.friction.as_ref().map_or(&[], |f| f.last())
    }
}

impl AnalyticPlant {
    /// One hold of `dt` seconds. With `on_step`, the state after every integration step but
    /// the last (which the caller reports) goes to it; the steps are then taken one at a
    /// time, on the same times and with the same arithmetic as the hold in one piece.
    fn hold(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
        on_step: Option<StepObserver>,
    ) -> Result<(), PlantError> {
        if cmd.wheel_rates.len() != self.axes.len() {
            return Err(PlantError::Mismatch {
                what: "the command's wheel rates and the plant's wheels",
            });
        }
        let (body, hdot) = (&self.body, cmd.hdot);
        let t0 = self.t;
        if let (Some(frictions), Integrator::Rk4 { dt: step }) =
            (self.friction.as_mut(), &self.integrator)
        {
            let split = match self.split {
                Some(split) if split.period == dt => split,
                _ => *self.split.insert(StepSplit::new(dt, *step)?),
            };
            self.steps += split.steps;
            let q = self.x.fixed_rows::<4>(0).into_owned();
            let w = self.x.fixed_rows::<3>(4).into_owned();
            let (q, w) = FrictionHold {
                body,
                env,
                axes: &self.axes,
                axial_inertia: &self.axial_inertia,
                rates: cmd.wheel_rates,
                frictions,
                scratch: &mut self.friction_scratch,
                torque_free: env.is_zero(),
            }
            .run(t0, q, w, &mut self.wheel_momenta, split, on_step);
            let finite = q
                .iter()
                .chain(w.iter())
                .chain(self.wheel_momenta.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(PlantError::NonFinite { t: t0 + dt });
            }
            let h = body_momentum(&self.axes, &self.wheel_momenta);
            self.x = StateVector::from([q[0], q[1], q[2], q[3], w.x, w.y, w.z, h.x, h.y, h.z]);
            self.t = t0 + dt;
            return Ok(());
        }
        let (q, w) = match &mut self.integrator {
            Integrator::Rk4 { dt: step } => {
                // Two divisions and a conversion would otherwise sit before every step's first
                // stage; a loop's period repeats.
                let split = match self.split {
                    Some(split) if split.period == dt => split,
                    _ => *self.split.insert(StepSplit::new(dt, *step)?),
                };
                self.steps += split.steps;
                match on_step {
                    Some(on_step) if split.steps > 1 => {
                        observed_fixed_hold(body, env, t0, &self.x, hdot, split, on_step)
                    }
                    _ => fixed_hold(body, env, t0, &self.x, hdot, split),
                }
            }
            Integrator::Adaptive(dp) => {
                self.steps += adaptive_hold(body, dp, env, t0, &mut self.x, hdot, dt, on_step)?;
                (
                    self.x.fixed_rows::<4>(0).into_owned(),
                    self.x.fixed_rows::<3>(4).into_owned(),
                )
            }
        };
        // Tested while in registers and before anything is stored, without a branch per
        // component. A non-finite wheel rate shows here one step later, through H.
        let finite = q
            .iter()
            .chain(w.iter())
            .fold(true, |all, v| all & v.is_finite());
        if !finite {
            return Err(PlantError::NonFinite { t: t0 + dt });
        }
        // Each h_i advances exactly, and H is formed from them in the same pass: the sum of
        // `body_momentum`, in the same order (a second pass costs the closed loop about 2 %).
        let mut h = Vector3::zeros();
        for ((h_i, r), a) in self
            .wheel_momenta
            .iter_mut()
            .zip(cmd.wheel_rates)
            .zip(&self.axes)
        {
            *h_i = flushed(*h_i + r * dt);
            h += a * *h_i;
        }
        self.x = StateVector::from([q[0], q[1], q[2], q[3], w.x, w.y, w.z, h.x, h.y, h.z]);
        self.t = t0 + dt;
        Ok(())
    }
}
