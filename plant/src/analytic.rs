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
use crate::integrate::{DormandPrince, StepStats};
use crate::{Plant, PlantError, StepObserver, WheelCommand};
use lyra_controller::attitude::{quaternion_rate, times_pure};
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
}

/// A control period cut into whole RK4 steps.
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
        // `as` truncation, not round(): the latter is a libm call on baseline x86-64.
        let steps = (period / step + 0.5) as u64;
        if steps < 1 || ((steps as f64 * step) - period).abs() > 1e-9 * period {
            return Err(PlantError::StepMismatch { period, step });
        }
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

/// Pack a body state into the ODE layout.
pub fn pack(attitude: &Attitude, w: &Vector3<f64>, h: &Vector3<f64>) -> StateVector {
    let q = attitude.as_vector4();
    StateVector::from_column_slice(&[q[0], q[1], q[2], q[3], w.x, w.y, w.z, h.x, h.y, h.z])
}

/// Unpack the ODE layout (the quaternion is taken as unit).
#[inline]
pub fn unpack(x: &StateVector) -> BodyState {
    BodyState {
        attitude: Attitude::from_unit_vector4(&Vector4::new(x[0], x[1], x[2], x[3])),
        w: Vector3::new(x[4], x[5], x[6]),
        h: Vector3::new(x[7], x[8], x[9]),
    }
}

/// The rigid body's Euler equation (1.7), `J ω̇ = M_ext − Ḣ − ω × (Jω + H)`, solved for ω̇.
///
/// A diagonal J (principal body axes, the common case and the peer scenario's) is solved
/// componentwise, `ω̇_x = ((J_y − J_z) ω_y ω_z + M_x − Ḣ_x − (ω_y H_z − ω_z H_y)) / J_x` and
/// cyclically: the same equation in about half the arithmetic and with a shorter chain of
/// dependent operations, evaluated four times per RK4 step on the closed loop's critical path
/// (BENCHMARKS.md). Any other J goes through the full matrices. The two forms agree to rounding
/// (tested).
#[derive(Clone, Debug)]
pub struct RigidBody {
    inertia: Matrix3<f64>,
    form: InertiaForm,
}

#[derive(Clone, Debug)]
enum InertiaForm {
    Principal(PrincipalAxes),
    Full(FullInertia),
}

/// One form of the Euler equation (1.7) solved for ω̇, given the net torque `M_ext − Ḣ` (N·m,
/// body axes). The fixed-step loop is compiled once per form, so the choice is made once per
/// hold and not in every stage.
trait EulerEquation: Sized {
    /// The same equation giving `s·ω̇`: the scaling folded into its constants.
    fn scaled(&self, s: f64) -> Self;

    fn angular_acceleration(
        &self,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        net_torque: &Vector3<f64>,
    ) -> Vector3<f64>;
}

/// A diagonal J: `gyro = ((J_y − J_z)/J_x, (J_z − J_x)/J_y, (J_x − J_y)/J_z)`, `inv = 1/J_i`.
#[derive(Clone, Copy, Debug)]
struct PrincipalAxes {
    gyro: Vector3<f64>,
    inv: Vector3<f64>,
}

impl EulerEquation for PrincipalAxes {
    #[inline(always)]
    fn scaled(&self, s: f64) -> Self {
        Self {
            gyro: self.gyro * s,
            inv: self.inv * s,
        }
    }

    #[inline(always)]
    fn angular_acceleration(
        &self,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        net_torque: &Vector3<f64>,
    ) -> Vector3<f64> {
        // ω̇_x = g_x ω_y ω_z + (n_x − ω_y H_z + ω_z H_y)/J_x, grouped so that ω_y multiplies
        // last: the products with H and n do not wait for ω, and ω's own chain through a stage
        // is a multiply, a subtraction, a multiply and an addition.
        let (g, i) = (&self.gyro, &self.inv);
        Vector3::new(
            w.y * (g.x * w.z - i.x * h.z) + (w.z * (i.x * h.y) + i.x * net_torque.x),
            w.z * (g.y * w.x - i.y * h.x) + (w.x * (i.y * h.z) + i.y * net_torque.y),
            w.x * (g.z * w.y - i.z * h.y) + (w.y * (i.z * h.x) + i.z * net_torque.z),
        )
    }
}

/// Any J, through the full matrix and its inverse.
#[derive(Clone, Copy, Debug)]
struct FullInertia {
    inertia: Matrix3<f64>,
    inverse: Matrix3<f64>,
}

impl EulerEquation for FullInertia {
    #[inline(always)]
    fn scaled(&self, s: f64) -> Self {
        Self {
            inertia: self.inertia,
            inverse: self.inverse * s,
        }
    }

    #[inline(always)]
    fn angular_acceleration(
        &self,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        net_torque: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.inverse * (net_torque - w.cross(&(self.inertia * w + h)))
    }
}

impl RigidBody {
    /// The body of inertia J (body axes, kg·m², locked wheels included). Only invertibility is
    /// checked here; physical validity is the scenario's.
    pub fn new(inertia: Matrix3<f64>) -> Result<Self, PlantError> {
        let inverse = inertia
            .try_inverse()
            .ok_or(PlantError::Singular("inertia"))?;
        let off_diagonal = (0..3)
            .flat_map(|r| (0..3).filter(move |c| *c != r).map(move |c| (r, c)))
            .any(|(r, c)| inertia[(r, c)] != 0.0);
        let form = if off_diagonal {
            InertiaForm::Full(FullInertia { inertia, inverse })
        } else {
            let d = inertia.diagonal();
            InertiaForm::Principal(PrincipalAxes {
                gyro: Vector3::new((d.y - d.z) / d.x, (d.z - d.x) / d.y, (d.x - d.y) / d.z),
                inv: d.map(|j| 1.0 / j),
            })
        };
        Ok(Self { inertia, form })
    }

    /// J, kg·m².
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// ω̇ (rad/s²) at body rate `w` (rad/s) and wheel momentum `h` (N·m·s) for the wheel torque
    /// Ḣ `hdot` and the external torque `m_ext` (N·m), body axes.
    #[inline(always)]
    pub fn angular_acceleration(
        &self,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        hdot: &Vector3<f64>,
        m_ext: &Vector3<f64>,
    ) -> Vector3<f64> {
        let net = m_ext - hdot;
        match &self.form {
            InertiaForm::Principal(e) => e.angular_acceleration(w, h, &net),
            InertiaForm::Full(e) => e.angular_acceleration(w, h, &net),
        }
    }

    /// One fixed-step hold (see [`rk4_hold`]) in this body's form from `x`: the new (Λ, ω),
    /// flushed; H is left to the caller.
    #[inline(always)]
    fn fixed_hold(
        &self,
        env: &dyn TorqueModel,
        t0: f64,
        x: &StateVector,
        hdot: Vector3<f64>,
        split: StepSplit,
    ) -> (Vector4<f64>, Vector3<f64>) {
        match &self.form {
            InertiaForm::Principal(e) => fixed_hold_in(e, env, t0, x, hdot, split),
            InertiaForm::Full(e) => fixed_hold_cold(e, env, t0, x, hdot, split),
        }
    }

    /// The right-hand side of (1.2), (1.7) on the ODE state for a given Ḣ and external torque.
    #[inline(always)]
    pub fn derivatives(
        &self,
        x: &StateVector,
        hdot: &Vector3<f64>,
        m_ext: &Vector3<f64>,
    ) -> StateVector {
        let q = Vector4::new(x[0], x[1], x[2], x[3]);
        let w = Vector3::new(x[4], x[5], x[6]);
        let h = Vector3::new(x[7], x[8], x[9]);
        let dq = quaternion_rate(&q, &w);
        let dw = self.angular_acceleration(&w, &h, hdot, m_ext);
        StateVector::from_column_slice(&[
            dq[0], dq[1], dq[2], dq[3], dw.x, dw.y, dw.z, hdot.x, hdot.y, hdot.z,
        ])
    }
}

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
#[inline(always)]
fn flushed(v: f64) -> f64 {
    if v.abs() < FLUSH_BELOW {
        0.0
    } else {
        v
    }
}

fn flush(values: &mut [f64]) {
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
#[inline(always)]
fn inverse_norm(n2: f64) -> f64 {
    let delta = n2 - 1.0;
    if delta.abs() < 1e-8 {
        1.0 - 0.5 * delta
    } else {
        1.0 / n2.sqrt()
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
        })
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
    #[inline]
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

/// The net torque `M_ext − Ḣ` (N·m, body axes) at a stage of a hold.
trait HoldTorque {
    fn net(
        &self,
        t: f64,
        q: &Vector4<f64>,
        w: &Vector3<f64>,
        neg_hdot: &Vector3<f64>,
    ) -> Vector3<f64>;
}

/// No external torque: the net torque is −Ḣ, with no arithmetic per stage.
struct TorqueFree;

impl HoldTorque for TorqueFree {
    #[inline(always)]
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
struct Environment<'a>(&'a dyn TorqueModel);

impl HoldTorque for Environment<'_> {
    #[inline(always)]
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
#[inline(always)]
fn rk4_hold<E: EulerEquation, T: HoldTorque>(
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
#[inline(always)]
fn body_momentum(axes: &[Vector3<f64>], wheel_momenta: &[f64]) -> Vector3<f64> {
    axes.iter().zip(wheel_momenta).map(|(a, h)| a * *h).sum()
}

// The forms the closed loop's common case does not take (an external torque, a non-diagonal J)
// stay out of line, so that the diagonal torque-free hold is small enough to inline.

#[inline(never)]
fn rk4_hold_cold<E: EulerEquation, T: HoldTorque>(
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
fn fixed_hold_cold<E: EulerEquation>(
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
#[inline(always)]
fn fixed_hold_in<E: EulerEquation>(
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

/// [`RigidBody::fixed_hold`] one step at a time, reporting the state after each step but the
/// last: the same step times `t0 + k h` and the same H at each step's start as the hold in
/// one piece.
fn observed_fixed_hold(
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
        (q, w) = body.fixed_hold(env, t0 + k as f64 * split.h, &xk, hdot, one);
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
fn adaptive_hold(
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

impl Plant for AnalyticPlant {
    fn time(&self) -> f64 {
        self.t
    }

    #[inline(always)]
    fn body_state(&self) -> BodyState {
        unpack(&self.x)
    }

    #[inline]
    fn wheel_momenta(&self) -> &[f64] {
        &self.wheel_momenta
    }

    #[inline(always)]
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
}

impl AnalyticPlant {
    /// One hold of `dt` seconds. With `on_step`, the state after every integration step but
    /// the last (which the caller reports) goes to it; the steps are then taken one at a
    /// time, on the same times and with the same arithmetic as the hold in one piece.
    #[inline(always)]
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
                    _ => body.fixed_hold(env, t0, &self.x, hdot, split),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::torque::{ConstantTorque, NoTorque};
    use proptest::prelude::*;

    fn diagonal_j() -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.5))
    }

    /// Three wheels along the body axes (I_a = 0.05 kg·m²) on the diagonal J, RK4 at `dt`.
    fn three_wheel_plant(
        attitude: Attitude,
        w: Vector3<f64>,
        momenta: [f64; 3],
        dt: f64,
    ) -> AnalyticPlant {
        AnalyticPlant::new(
            diagonal_j(),
            attitude,
            w,
            vec![Vector3::x(), Vector3::y(), Vector3::z()],
            vec![0.05; 3],
            momenta.to_vec(),
            Integrator::Rk4 { dt },
        )
        .unwrap()
    }

    /// The same diagonal J forced through the full-matrix form.
    fn full_form(j: Matrix3<f64>) -> RigidBody {
        RigidBody {
            inertia: j,
            form: InertiaForm::Full(FullInertia {
                inertia: j,
                inverse: j.try_inverse().unwrap(),
            }),
        }
    }

    #[test]
    fn diagonal_inertia_takes_the_principal_form_and_any_other_the_full_one() {
        assert!(matches!(
            RigidBody::new(diagonal_j()).unwrap().form,
            InertiaForm::Principal(_)
        ));
        let mut j = diagonal_j();
        j[(0, 2)] = 0.1;
        j[(2, 0)] = 0.1;
        assert!(matches!(
            RigidBody::new(j).unwrap().form,
            InertiaForm::Full(_)
        ));
        assert!(RigidBody::new(Matrix3::zeros()).is_err());
    }

    proptest! {
        #[test]
        fn principal_form_agrees_with_full_matrix_form(
            w in prop::array::uniform3(-2.0f64..2.0),
            h in prop::array::uniform3(-5.0f64..5.0),
            hdot in prop::array::uniform3(-0.5f64..0.5),
            m in prop::array::uniform3(-0.1f64..0.1),
            d in prop::array::uniform3(0.5f64..20.0),
        ) {
            let j = Matrix3::from_diagonal(&Vector3::from(d));
            let (w, h, hdot, m) =
                (Vector3::from(w), Vector3::from(h), Vector3::from(hdot), Vector3::from(m));
            let fast = RigidBody::new(j).unwrap().angular_acceleration(&w, &h, &hdot, &m);
            let full = full_form(j).angular_acceleration(&w, &h, &hdot, &m);
            // Both round a handful of products of terms up to |J||ω|² + |ω||H| + |Ḣ| + |M|.
            let scale = (d[0].max(d[1]).max(d[2]) * w.norm_squared() + w.norm() * h.norm()
                + hdot.norm() + m.norm()) / d[0].min(d[1]).min(d[2]);
            prop_assert!((fast - full).norm() <= 1e-14 * scale.max(1e-300), "{fast} vs {full}");
        }
    }

    /// A tumbling body with spinning, accelerating wheels under a torque: the plant's fast form
    /// and the full-matrix form stay together over a long fixed-step run.
    #[test]
    fn diagonal_inertia_fast_path_matches_full_matrix_path_over_a_run() {
        let make = || {
            three_wheel_plant(
                Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
                Vector3::new(0.05, -0.3, 0.12),
                [0.6, -0.4, 0.9],
                0.05,
            )
        };
        let mut fast = make();
        let mut full = make();
        full.body = full_form(diagonal_j());
        let rates = [1e-3, -2e-3, 5e-4];
        let cmd = WheelCommand {
            hdot: Vector3::from(rates),
            wheel_rates: &rates,
        };
        let env = ConstantTorque(Vector3::new(1e-4, 0.0, -2e-4));
        for k in 0..10_000 {
            let torque: &dyn TorqueModel = if k % 2 == 0 { &env } else { &NoTorque };
            fast.advance(0.1, &cmd, torque).unwrap();
            full.advance(0.1, &cmd, torque).unwrap();
        }
        let start = make();
        let moved = (fast.state_vector() - start.state_vector()).norm();
        let gap = (fast.state_vector() - full.state_vector()).norm();
        eprintln!("over 1000 s the state moved {moved:.3}; the two forms are {gap:e} apart");
        assert!(
            moved > 1.0,
            "the run must exercise the dynamics (moved {moved})"
        );
        assert!(
            gap < 1e-11,
            "the two forms drifted {gap:e} apart over 1000 s"
        );
    }

    /// The hot hold against the generic RK4 on the full 10-component right-hand side: the same
    /// method, so the same numbers to rounding, for both forms of J, with and without torque,
    /// and with several steps per hold.
    #[test]
    fn rk4_hold_is_the_generic_rk4_on_the_full_state() {
        let mut general = diagonal_j();
        general[(0, 1)] = 0.2;
        general[(1, 0)] = 0.2;
        let torque = ConstantTorque(Vector3::new(3e-3, -1e-3, 2e-3));
        let envs: [&dyn TorqueModel; 2] = [&NoTorque, &torque];
        for j in [diagonal_j(), general] {
            for env in envs {
                let body = RigidBody::new(j).unwrap();
                let hdot = Vector3::new(2e-3, -1e-3, 4e-4);
                let x0 = pack(
                    &Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
                    &Vector3::new(0.05, -0.3, 0.12),
                    &Vector3::new(0.6, -0.4, 0.9),
                );
                let split = StepSplit::new(0.4, 0.1).unwrap();
                let (q, w) = body.fixed_hold(env, 5.0, &x0, hdot, split);
                let fast =
                    StateVector::from([q[0], q[1], q[2], q[3], w.x, w.y, w.z, 0.0, 0.0, 0.0]);
                let mut f = |t: f64, x: &StateVector| {
                    let s = unpack(x);
                    body.derivatives(x, &hdot, &env.torque(t, &s.attitude, &s.w))
                };
                let mut slow = x0;
                for k in 0..4 {
                    slow = crate::integrate::rk4_step(&mut f, 5.0 + k as f64 * 0.1, &slow, 0.1);
                    normalise_and_flush(&mut slow);
                }
                let gap = (fast.fixed_rows::<7>(0) - slow.fixed_rows::<7>(0)).norm();
                assert!(gap < 1e-15, "hold and generic RK4 differ by {gap:e}");
                let moved = (slow - x0).fixed_rows::<7>(0).norm();
                assert!(moved > 1e-3, "the hold must move the state ({moved:e})");
            }
        }
    }

    #[test]
    fn non_finite_command_is_refused_before_anything_is_stored() {
        let mut p = three_wheel_plant(
            Attitude::from_axis_angle(&Vector3::z(), 0.3).unwrap(),
            Vector3::new(0.01, -0.02, 0.03),
            [0.1, 0.0, -0.1],
            0.1,
        );
        let (x, momenta) = (*p.state_vector(), p.wheel_momenta().to_vec());
        let rates = [0.0; 3];
        let cmd = WheelCommand {
            hdot: Vector3::new(f64::NAN, 0.0, 0.0),
            wheel_rates: &rates,
        };
        assert!(matches!(
            p.advance(0.1, &cmd, &NoTorque),
            Err(PlantError::NonFinite { .. })
        ));
        assert_eq!(*p.state_vector(), x);
        assert_eq!(p.wheel_momenta(), &momenta[..]);
        assert_eq!(p.time(), 0.0);
    }

    #[test]
    fn newton_normalisation_is_as_good_as_the_square_root() {
        for k in -1000..=1000 {
            let n2 = 1.0 + k as f64 * 1e-11;
            let exact = 1.0 / n2.sqrt();
            let newton = inverse_norm(n2);
            assert!(
                (newton - exact).abs() <= f64::EPSILON * exact,
                "{n2}: {newton} vs {exact}"
            );
        }
        // Far from unit the square root is taken.
        assert_eq!(inverse_norm(4.0), 0.5);
        let mut x = StateVector::from_column_slice(&[
            0.5,
            0.5,
            0.5,
            0.5 + 1e-9,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]);
        normalise_and_flush(&mut x);
        let norm = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
        assert!((norm - 1.0).abs() <= 2.0 * f64::EPSILON, "|q| = {norm}");
    }

    #[test]
    fn step_split_is_reused_only_for_the_same_period() {
        let mut p = three_wheel_plant(
            Attitude::identity(),
            Vector3::new(0.01, 0.02, -0.01),
            [0.0; 3],
            0.1,
        );
        let cmd = WheelCommand {
            hdot: Vector3::zeros(),
            wheel_rates: &[0.0; 3],
        };
        p.advance(0.1, &cmd, &NoTorque).unwrap();
        p.advance(0.5, &cmd, &NoTorque).unwrap();
        assert_eq!(p.integration_steps(), 6);
        assert!(matches!(
            p.advance(0.25, &cmd, &NoTorque),
            Err(PlantError::StepMismatch { .. })
        ));
        p.advance(0.1, &cmd, &NoTorque).unwrap();
        assert_eq!(p.integration_steps(), 7);
        assert!((p.time() - 0.7).abs() < 1e-12);
    }

    #[test]
    fn a_command_for_the_wrong_number_of_wheels_is_refused() {
        let mut p = three_wheel_plant(Attitude::identity(), Vector3::zeros(), [0.0; 3], 0.1);
        let cmd = WheelCommand {
            hdot: Vector3::zeros(),
            wheel_rates: &[0.0; 2],
        };
        assert!(matches!(
            p.advance(0.1, &cmd, &NoTorque),
            Err(PlantError::Mismatch { .. })
        ));
        assert_eq!(p.time(), 0.0);
    }
}
