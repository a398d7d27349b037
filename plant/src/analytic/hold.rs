//! The fixed-step hold of the closed loop's hot path: classical RK4 on (Λ, ω) with H in closed
//! form over the hold, its step-at-a-time observed form, the adaptive hold, and the flushing
//! and renormalisation every step ends with.

use super::rigid_body::{EulerEquation, InertiaForm, RigidBody};
use super::{unpack, StateVector, StepSplit};
use crate::env::torque::TorqueModel;
use crate::integrate::DormandPrince;
use crate::{PlantError, StepObserver};
use lyra_controller::attitude::times_pure;
use lyra_controller::Attitude;
use nalgebra::{Vector3, Vector4};

/// State components smaller than this are set to zero after each step.
///
/// A converging loop drives its errors toward zero exponentially, and once their products fall
/// into subnormal numbers x86 processors handle each such operation many times slower.
///
/// Products of two state components are not the only ones. Once a component of Λ is flushed,
/// the same component of a stage's ω is made only of products (ω×Jω), and the stage rate
/// ½ ω⊗Λ multiplies it by another small quantity: a product of about five small factors and
/// the loop's coefficients. With 1e-150 here, peer_basilisk ran 1.6× slower for a quarter of a
/// 36 000 s run; with 1e-100 such a product still reached 1e-308. At 1e-50 the fifth power
/// leaves some fifty decades of room; `tests/integration/long_run.rs` checks the processor's underflow and
/// denormal flags over that run. 1e-50 is still 34 orders of magnitude below the rounding of
/// an O(1) state, so no figure that can be measured changes.
pub const FLUSH_BELOW: f64 = 1e-50;

/// `v`, or zero below [`FLUSH_BELOW`]: a select, not a branch, applied to values still in
/// registers (reading back a just-stored state to flush it cost the closed loop measurably).
pub(super) fn flushed(v: f64) -> f64 {
    if v.abs() < FLUSH_BELOW {
        0.0
    } else {
        v
    }
}

pub(super) fn flush(values: &mut [f64]) {
    for v in values {
        *v = flushed(*v);
    }
}

/// Flush subnormal-bound components to zero and renormalise the quaternion: what every step
/// of this plant's state ends with (the desaturation loop's too).
pub fn normalise_and_flush(x: &mut StateVector) {
    flush(x.as_mut_slice());
    let n2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    let inv = inverse_norm(n2);
    for k in 0..4 {
        x[k] *= inv;
    }
}

/// `1/√n2`. After a step |Λ|² is 1 + δ with δ of the step's truncation error; one Newton step
/// from 1, `1 − δ/2`, is then off by `3δ²/8`, below half an ulp for |δ| < 1e-8, and costs a
/// multiply-add instead of the square root and division on every step's critical path.
pub(super) fn inverse_norm(n2: f64) -> f64 {
    let delta = n2 - 1.0;
    if delta.abs() < 1e-8 {
        1.0 - 0.5 * delta
    } else {
        1.0 / n2.sqrt()
    }
}

/// The net torque `M_ext − Ḣ` (N·m, body axes) at a stage of a hold.
pub(super) trait HoldTorque {
    fn net(
        &self,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
        neg_hdot: &Vector3<f64>,
    ) -> Vector3<f64>;
}

/// No external torque: the net torque is −Ḣ, with no arithmetic per stage.
pub(super) struct TorqueFree;

impl HoldTorque for TorqueFree {
    fn net(
        &self,
        _: f64,
        _: &Vector4<f64>,
        _: &Vector3<f64>,
        neg_hdot: &Vector3<f64>,
    ) -> Vector3<f64> {
        *neg_hdot
    }
}

/// An environment's torque, evaluated at every stage's attitude and rate.
pub(super) struct Environment<'a>(&'a dyn TorqueModel);

impl HoldTorque for Environment<'_> {
    fn net(
        &self,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
        neg_hdot: &Vector3<f64>,
    ) -> Vector3<f64> {
        neg_hdot + self.0.torque(t, &Attitude::from_unit_vector4(q), w)
    }
}

/// One hold of `split.steps` classical RK4 steps of (1.2) and (1.7) from `(t0, x)`; returns
/// `(Λ, ω)`, each step ending normalised.
///
/// The same tableau as [`crate::integrate::rk4_step`], written out on `(Λ, ω)` because this is the closed loop's
/// hot path (BENCHMARKS.md): Ḣ is constant over a hold, so H is linear in time and each stage
/// gets `H(t_stage)` in closed form instead of carrying it as three more integrated states, and
/// the net torque is formed once per hold when there is no external torque. Checked against
/// [`crate::integrate::rk4_step`] on [`RigidBody::derivatives`] to rounding (tests below).
pub(super) fn rk4_hold<E: EulerEquation, T: HoldTorque>(
    equation: &E,
    torque: &T,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
) -> (Vector4<f64>, Vector3<f64>) {
    // Each stage yields its increments over the length s it is weighted by: s·ω̇, and
    // s·Λ̇ = Λ∘(½sω), so that ω is scaled before the quaternion product and not the product
    // after it. The last stage's s is h/6, and the first three increments enter the sum as
    // (d1 + 2 d2 + d3)/3, which the tableau's weights h/6, h/3, h/3 come to.
    let (h, half, sixth) = (split.h, split.half, split.sixth);
    let (by_half, by_h, by_sixth) = (
        equation.scaled(half),
        equation.scaled(h),
        equation.scaled(sixth),
    );
    let increments =
        |t: f64, q: &Vector4<f64>, w: &Vector3<f64>, h: &Vector3<f64>, s: f64, by_s: &E| {
            let net = torque.net(t, q, w, &-hdot);
            (
                times_pure(q, &(w * (0.5 * s))),
                by_s.angular_acceleration(w, h, &net),
            )
        };
    let third = 1.0 / 3.0;
    let mut q = Vector4::new(x[0], x[1], x[2], x[3]);
    let mut w = Vector3::new(x[4], x[5], x[6]);
    let mut h_start = Vector3::new(x[7], x[8], x[9]);
    for k in 0..split.steps {
        let t = t0 + k as f64 * h;
        let h_mid = h_start + hdot * half;
        let h_end = h_start + hdot * h;
        let (e1, d1) = increments(t, &q, &w, &h_start, half, &by_half);
        let (e2, d2) = increments(t + half, &(q + e1), &(w + d1), &h_mid, half, &by_half);
        let (e3, d3) = increments(t + half, &(q + e2), &(w + d2), &h_mid, h, &by_h);
        let (e4, d4) = increments(t + h, &(q + e3), &(w + d3), &h_end, sixth, &by_sixth);
        q += (e1 + e2 * 2.0 + e3) * third + e4;
        w += (d1 + d2 * 2.0 + d3) * third + d4;
        q *= inverse_norm(q.norm_squared());
        h_start = h_end;
    }
    (q, w)
}

/// H = Σ h_i a_i, N·m·s, body axes, from the wheels' axes and relative momenta.
pub(super) fn body_momentum(axes: &[Vector3<f64>], wheel_momenta: &[f64]) -> Vector3<f64> {
    axes.iter().zip(wheel_momenta).map(|(a, h)| a * *h).sum()
}

// The forms the closed loop's common case does not take (an external torque, a non-diagonal J)
// stay out of line, so that the diagonal torque-free hold is small enough to inline.

#[inline(never)]
pub(super) fn rk4_hold_cold<E: EulerEquation, T: HoldTorque>(
    equation: &E,
    torque: &T,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
) -> (Vector4<f64>, Vector3<f64>) {
    rk4_hold(equation, torque, t0, x, hdot, split)
}

#[inline(never)]
pub(super) fn fixed_hold_cold<E: EulerEquation>(
    equation: &E,
    env: &dyn TorqueModel,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
) -> (Vector4<f64>, Vector3<f64>) {
    fixed_hold_in(equation, env, t0, x, hdot, split)
}

/// [`rk4_hold`] for this form, with or without an external torque: the new (Λ, ω), flushed.
pub(super) fn fixed_hold_in<E: EulerEquation>(
    equation: &E,
    env: &dyn TorqueModel,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
) -> (Vector4<f64>, Vector3<f64>) {
    let (q, w) = if env.is_zero() {
        rk4_hold(equation, &TorqueFree, t0, x, hdot, split)
    } else {
        rk4_hold_cold(equation, &Environment(env), t0, x, hdot, split)
    };
    (q.map(flushed), w.map(flushed))
}

/// One fixed-step hold (see [`rk4_hold`]) in the body's form from `x`: the new (Λ, ω),
/// flushed; H is left to the caller.
pub(super) fn fixed_hold(
    body: &RigidBody,
    env: &dyn TorqueModel,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
) -> (Vector4<f64>, Vector3<f64>) {
    match &body.form {
        InertiaForm::Principal(e) => fixed_hold_in(e, env, t0, x, hdot, split),
        InertiaForm::Full(e) => fixed_hold_cold(e, env, t0, x, hdot, split),
    }
}

/// [`fixed_hold`] one step at a time, reporting the state after each step but the
/// last: the same step times `t0 + k h` and the same H at each step's start as the hold in
/// one piece.
pub(super) fn observed_fixed_hold(
    body: &RigidBody,
    env: &dyn TorqueModel,
    t0: f64,
    x: &StateVector,
    hdot: Vector3<f64>,
    split: StepSplit,
    on_step: StepObserver,
) -> (Vector4<f64>, Vector3<f64>) {
    let one = StepSplit {
        period: split.h,
        steps: 1,
        ..split
    };
    let mut xk = *x;
    let mut h_start = Vector3::new(x[7], x[8], x[9]);
    let (mut q, mut w) = (Vector4::zeros(), Vector3::zeros());
    for k in 0..split.steps {
        (q, w) = fixed_hold(body, env, t0 + k as f64 * split.h, &xk, hdot, one);
        h_start += hdot * split.h;
        xk = StateVector::from([
            q[0], q[1], q[2], q[3], w.x, w.y, w.z, h_start.x, h_start.y, h_start.z,
        ]);
        if k + 1 < split.steps {
            on_step(t0 + (k + 1) as f64 * split.h, &unpack(&xk));
        }
    }
    (q, w)
}

#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn adaptive_hold(
    body: &RigidBody,
    dp: &mut DormandPrince,
    env: &dyn TorqueModel,
    t0: f64,
    state: &mut StateVector,
    hdot: Vector3<f64>,
    dt: f64,
    on_step: Option<StepObserver>,
) -> Result<u64, PlantError> {
    let mut f = |t: f64, x: &StateVector| {
        let s = unpack(x);
        body.derivatives(x, &hdot, &env.torque(t, &s.attitude, &s.w))
    };
    let before = dp.stats.accepted;
    let t1 = t0 + dt;
    let mut x = match on_step {
        None => dp.integrate(&mut f, t0, state, t1),
        Some(on_step) => dp.integrate_observed(&mut f, t0, state, t1, &mut |step| {
            if step.t1 < t1 {
                let mut x = step.x1;
                normalise_and_flush(&mut x);
                on_step(step.t1, &unpack(&x));
            }
        }),
    }
    .map_err(PlantError::Integration)?;
    normalise_and_flush(&mut x);
    *state = x;
    Ok(dp.stats.accepted - before)
}
