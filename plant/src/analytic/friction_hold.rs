//! The fixed-step hold with wheel friction: classical RK4 on `(Λ, ω, h_1 … h_n)`, equations
//! (1.2) and (1.7) with each wheel's momentum rate
//!
//! ```text
//! ḣ_i = ḣ_cmd,i + τ_f,i(h_i / I_a,i),      Ḣ = Σ ḣ_i a_i,   H = Σ h_i a_i
//! ```
//!
//! τ_f the bearing friction of [`crate::friction`], evaluated at every stage. Friction makes
//! ḣ_i depend on the state, so the wheels' momenta are integrated with the body instead of
//! advancing in closed form as in the frictionless hold ([`super::hold`]); the motor still
//! realises ḣ_cmd (τ_motor = ḣ_cmd + I_a aᵀω̇), and the bearing adds τ_f between wheel and bus.

use super::hold::{flushed, inverse_norm};
use super::rigid_body::RigidBody;
use super::StepSplit;
use crate::env::torque::TorqueModel;
use crate::friction::WheelFrictions;
use crate::StepObserver;
use lyra_controller::attitude::quaternion_rate;
use lyra_controller::{Attitude, BodyState};
use nalgebra::{Vector3, Vector4};

/// What the hold reads and the wheels it advances.
pub(super) struct FrictionHold<'a> {
    pub body: &'a RigidBody,
    pub env: &'a dyn TorqueModel,
    pub axes: &'a [Vector3<f64>],
    pub axial_inertia: &'a [f64],
    /// ḣ_cmd,i, N·m.
    pub rates: &'a [f64],
    pub frictions: &'a mut WheelFrictions,
    /// Five slices of n: the four stages' ḣ and a stage's h.
    pub scratch: &'a mut [f64],
    /// `env.is_zero()`, asked once per hold and not at every stage.
    pub torque_free: bool,
}

impl FrictionHold<'_> {
    /// The stage derivatives at `(t, q, w, h)`: (Λ̇, ω̇), and ḣ into `hdot`.
    fn derivatives(
        &mut self,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
        h: &[f64],
        hdot: &mut [f64],
    ) -> (Vector4<f64>, Vector3<f64>) {
        let (mut big_h, mut big_hdot) = (Vector3::zeros(), Vector3::zeros());
        // Every slice cut to the wheels' number once, so the loop checks no index.
        let n = h.len();
        let (axial_inertia, rates, axes) =
            (&self.axial_inertia[..n], &self.rates[..n], &self.axes[..n]);
        let hdot = &mut hdot[..n];
        for i in 0..n {
            let omega = h[i] / axial_inertia[i];
            hdot[i] = rates[i] + self.frictions.torque(i, omega);
            big_h += axes[i] * h[i];
            big_hdot += axes[i] * hdot[i];
        }
        let m_ext = if self.torque_free {
            Vector3::zeros()
        } else {
            self.env.torque(t, &Attitude::from_unit_vector4(q), w)
        };
        (
            quaternion_rate(q, w),
            self.body.angular_acceleration(w, &big_h, &big_hdot, &m_ext),
        )
    }

    /// `split.steps` RK4 steps from `(t0, q, w)` and the wheels' momenta `h` (advanced in
    /// place); each step ends normalised and flushed, and, with `on_step`, the state after
    /// every step but the last goes to it.
    pub fn run(
        &mut self,
        t0: f64,
        mut q: Vector4<f64>,
        mut w: Vector3<f64>,
        h: &mut [f64],
        split: StepSplit,
        mut on_step: Option<StepObserver>,
    ) -> (Vector4<f64>, Vector3<f64>) {
        let n = h.len();
        let step = split.h;
        self.frictions
            .begin_command(h.iter().zip(self.axial_inertia).map(|(h, ia)| h / ia));
        // Taken out of self for the loop, so the stages can borrow the frictions mutably.
        let scratch = std::mem::take(&mut self.scratch);
        for k in 0..split.steps {
            let t = t0 + k as f64 * step;
            let (k1, rest) = scratch.split_at_mut(n);
            let (k2, rest) = rest.split_at_mut(n);
            let (k3, rest) = rest.split_at_mut(n);
            let (k4, stage) = rest.split_at_mut(n);
            let stage = &mut stage[..n];
            let (e1, d1) = self.derivatives(t, &q, &w, h, k1);
            stage_h(stage, h, k1, 0.5 * step);
            let (e2, d2) = self.derivatives(
                t + 0.5 * step,
                &(q + e1 * (0.5 * step)),
                &(w + d1 * (0.5 * step)),
                stage,
                k2,
            );
            stage_h(stage, h, k2, 0.5 * step);
            let (e3, d3) = self.derivatives(
                t + 0.5 * step,
                &(q + e2 * (0.5 * step)),
                &(w + d2 * (0.5 * step)),
                stage,
                k3,
            );
            stage_h(stage, h, k3, step);
            let (e4, d4) =
                self.derivatives(t + step, &(q + e3 * step), &(w + d3 * step), stage, k4);
            let sixth = step / 6.0;
            q += (e1 + e2 * 2.0 + e3 * 2.0 + e4) * sixth;
            w += (d1 + d2 * 2.0 + d3 * 2.0 + d4) * sixth;
            q *= inverse_norm(q.norm_squared());
            q = q.map(flushed);
            w = w.map(flushed);
            for i in 0..n {
                h[i] = flushed(h[i] + (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * sixth);
            }
            if k + 1 < split.steps {
                if let Some(on_step) = on_step.as_mut() {
                    let big_h = h.iter().zip(self.axes).map(|(h, a)| a * *h).sum();
                    let state = BodyState {
                        attitude: Attitude::from_unit_vector4(&q),
                        w,
                        h: big_h,
                    };
                    on_step(t + step, &state);
                }
            }
        }
        self.scratch = scratch;
        self.frictions
            .note_end(h.iter().zip(self.axial_inertia).map(|(h, ia)| h / ia));
        (q, w)
    }
}

/// A stage's wheel momenta: `h + s·k`.
fn stage_h(stage: &mut [f64], h: &[f64], k: &[f64], s: f64) {
    for ((x, h), k) in stage.iter_mut().zip(h).zip(k) {
        *x = h + s * k;
    }
}
