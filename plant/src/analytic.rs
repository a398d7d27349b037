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

use crate::env::torque::TorqueModel;
use crate::integrate::{rk4_step, DormandPrince, StepStats};
use crate::{Plant, PlantError, WheelCommand};
use lyra_controller::attitude::quaternion_rate;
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
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    axes: Vec<Vector3<f64>>,
    axial_inertia: Vec<f64>,
    wheel_momenta: Vec<f64>,
    x: StateVector,
    t: f64,
    integrator: Integrator,
    steps: u64,
}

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

/// The right-hand side of (1.2), (1.7) for a given Ḣ and external torque.
#[inline]
pub fn derivatives(
    inertia: &Matrix3<f64>,
    inertia_inv: &Matrix3<f64>,
    x: &StateVector,
    hdot: &Vector3<f64>,
    m_ext: &Vector3<f64>,
) -> StateVector {
    let q = Vector4::new(x[0], x[1], x[2], x[3]);
    let w = Vector3::new(x[4], x[5], x[6]);
    let h = Vector3::new(x[7], x[8], x[9]);
    let dq = quaternion_rate(&q, &w);
    let dw = inertia_inv * (m_ext - hdot - w.cross(&(inertia * w + h)));
    StateVector::from_column_slice(&[
        dq[0], dq[1], dq[2], dq[3], dw.x, dw.y, dw.z, hdot.x, hdot.y, hdot.z,
    ])
}

/// State components smaller than this are set to zero after each step.
///
/// A converging loop drives its errors toward zero exponentially; below about 1e-154 their
/// products fall into subnormal numbers, which x86 processors handle many times slower (a 10×
/// longer run of peer_basilisk slowed by 50% over its middle third). Keeping every state
/// component either zero or ≥ 1e-150 keeps every product of two of them normal, and changes
/// nothing measurable: 1e-150 is 134 orders of magnitude below rounding of an O(1) state.
pub const FLUSH_BELOW: f64 = 1e-150;

fn flush(values: &mut [f64]) {
    for v in values {
        if v.abs() < FLUSH_BELOW {
            *v = 0.0;
        }
    }
}

/// Flush subnormal-bound components to zero and renormalise the quaternion: what every step
/// of this plant's state ends with (the desaturation loop's too).
pub fn normalise_and_flush(x: &mut StateVector) {
    flush(x.as_mut_slice());
    let inv = 1.0 / (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
    for k in 0..4 {
        x[k] *= inv;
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
        let inertia_inv = inertia
            .try_inverse()
            .ok_or(PlantError::Singular("inertia"))?;
        if axes.len() != wheel_momenta.len() || axes.len() != axial_inertia.len() {
            return Err(PlantError::Mismatch {
                what: "wheel axes, axial inertias and momenta",
            });
        }
        let h: Vector3<f64> = axes.iter().zip(&wheel_momenta).map(|(a, h)| a * *h).sum();
        Ok(Self {
            inertia,
            inertia_inv,
            axes,
            axial_inertia,
            wheel_momenta,
            x: pack(&attitude, &w, &h),
            t: 0.0,
            integrator,
            steps: 0,
        })
    }

    /// J, kg·m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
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
        let h: Vector3<f64> = self
            .axes
            .iter()
            .zip(&self.wheel_momenta)
            .map(|(a, h)| a * *h)
            .sum();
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
        s.attitude.to_inertial(&(self.inertia * s.w + s.h))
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
        let d = derivatives(&self.inertia, &self.inertia_inv, &self.x, hdot, m_ext);
        Vector3::new(d[4], d[5], d[6])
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
        let (j, j_inv, hdot) = (self.inertia, self.inertia_inv, cmd.hdot);
        let torque_free = env.is_zero();
        let mut f = |t: f64, x: &StateVector| {
            let m = if torque_free {
                Vector3::zeros()
            } else {
                let s = unpack(x);
                env.torque(t, &s.attitude, &s.w)
            };
            derivatives(&j, &j_inv, x, &hdot, &m)
        };
        let t0 = self.t;
        match &mut self.integrator {
            Integrator::Rk4 { dt: h } => {
                // `as` truncation, not round(): the latter is a libm call on baseline x86-64.
                let n = (dt / *h + 0.5) as u64;
                if n < 1 || ((n as f64 * *h) - dt).abs() > 1e-9 * dt {
                    return Err(PlantError::StepMismatch {
                        period: dt,
                        step: *h,
                    });
                }
                let h = dt / n as f64;
                let mut x = self.x;
                for k in 0..n {
                    x = rk4_step(&mut f, t0 + k as f64 * h, &x, h);
                    normalise_and_flush(&mut x);
                }
                self.x = x;
                self.steps += n;
            }
            Integrator::Adaptive(dp) => {
                let before = dp.stats.accepted;
                let mut x = dp
                    .integrate(&mut f, t0, &self.x, t0 + dt)
                    .map_err(PlantError::Integration)?;
                normalise_and_flush(&mut x);
                self.x = x;
                self.steps += dp.stats.accepted - before;
            }
        }
        if !self.x.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite { t: t0 + dt });
        }
        for (h, r) in self.wheel_momenta.iter_mut().zip(cmd.wheel_rates) {
            *h += r * dt;
        }
        flush(&mut self.wheel_momenta);
        self.sync_body_momentum();
        self.t = t0 + dt;
        Ok(())
    }

    fn integration_steps(&self) -> u64 {
        self.steps
    }
}
