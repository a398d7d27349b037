//! The rigid body's Euler equation (1.7) solved for ω̇, in a plain full-matrix form and a
//! componentwise form for principal axes, held equal by a test.

use super::StateVector;
use crate::PlantError;
use lyra_controller::attitude::quaternion_rate;
use nalgebra::{Matrix3, Vector3, Vector4};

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
    pub(super) inertia: Matrix3<f64>,
    pub(super) form: InertiaForm,
}

#[derive(Clone, Debug)]
pub(super) enum InertiaForm {
    Principal(PrincipalAxes),
    Full(FullInertia),
}

/// One form of the Euler equation (1.7) solved for ω̇, given the net torque `M_ext − Ḣ` (N·m,
/// body axes). The fixed-step loop is compiled once per form, so the choice is made once per
/// hold and not in every stage.
pub(super) trait EulerEquation: Sized {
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
pub(super) struct PrincipalAxes {
    gyro: Vector3<f64>,
    inv: Vector3<f64>,
}

impl EulerEquation for PrincipalAxes {
    fn scaled(&self, s: f64) -> Self {
        Self {
            gyro: self.gyro * s,
            inv: self.inv * s,
        }
    }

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
pub(super) struct FullInertia {
    pub(super) inertia: Matrix3<f64>,
    pub(super) inverse: Matrix3<f64>,
}

impl EulerEquation for FullInertia {
    fn scaled(&self, s: f64) -> Self {
        Self {
            inertia: self.inertia,
            inverse: self.inverse * s,
        }
    }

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

    /// The right-hand side of (1.2), (1.7) on the ODE state for a given Ḣ and external torque.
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
