//! Attitude conventions for all of lyra. Every other module uses these and no other.
//!
//! # Frames
//! - **Inertial** (the seed's ISK): Earth centre, Y1 to the J2000 vernal equinox, Y3 normal to
//!   the equator.
//! - **Body** (SSK): axes fixed in the spacecraft. The inertia tensor `J` is given in them.
//! - **Reference** (OSK): the frame the body must follow; `B(t)` maps inertial components to
//!   reference components, `r_ref = B r_in`, and `Ḃ = −[ω_ref]× B` (1.1), `ω_ref` in reference axes.
//!
//! # Quaternions
//! Scalar first, `Λ = (q0, q1, q2, q3)`, Hamilton product
//! `(l0,l)∘(n0,n) = (l0 n0 − (l,n), l0 n + n0 l + l×n)`.
//!
//! An [`Attitude`] is the quaternion Λ of the **body relative to inertial**. Its kinematics are
//! `Λ̇ = ½ Λ∘ω` (1.2) with ω the body rate in body axes. It is the seed's `D`: [`Attitude::dcm`]
//! returns the matrix that takes inertial components to body components, `r_body = D r_in`, with
//! `Ḋ = −[ω]× D`.
//!
//! nalgebra's [`UnitQuaternion`] is an *active* rotation. Λ read as a nalgebra quaternion
//! rotates body-frame vectors into the inertial frame: `r_in = Λ r_body Λ̃`. Hence
//! `D = R(Λ)ᵀ`, where `R` is nalgebra's rotation matrix, and
//! `D = (2q0²−1)E − 2q0[q]× + 2qqᵀ` (tested below).
//!
//! The relative attitude of the body with respect to the reference is `Q = Λ_ref̃ ∘ Λ`, whose
//! matrix is `A = D Bᵀ` (reference components to body components), see [`Attitude::relative_to`].
//!
//! # Units and signs
//! SI throughout: rad, rad/s, N·m, N·m·s, kg·m². Angles in user files carry a `_deg` suffix and are
//! converted once, on reading. Torques are on the body; wheel momentum `H` is the wheels' momentum
//! relative to the body, in body axes.

use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3, Vector4};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// A unit vector perpendicular to `n` (non-zero), the same one every time: `n × x`, or
/// `n × y` when n lies near x.
pub fn perpendicular(n: &Vector3<f64>) -> Vector3<f64> {
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    n.cross(&seed).normalize()
}

/// The squared half-angle tangent below which [`Attitude::small_turn_vector`] and
/// [`Attitude::small_turn_angle`] take the series: r < 1e-2.
const SERIES_TANGENT2: f64 = 1e-4;

/// `atan(r)/r` from `r²` (r < 1e-2), by its series to the r⁶ term.
#[inline]
fn atan_over_tangent(r2: f64) -> f64 {
    1.0 - r2 * (1.0 / 3.0 - r2 * (0.2 - r2 / 7.0))
}

/// The cross-product matrix `[a]×`, so that `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Attitude of the body relative to the inertial frame: the unit quaternion Λ, scalar first.
///
/// See the module documentation for the conventions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attitude {
    quat: UnitQuaternion<f64>,
}

impl Default for Attitude {
    fn default() -> Self {
        Self::identity()
    }
}

impl Attitude {
    /// Body axes aligned with inertial axes.
    #[inline]
    pub fn identity() -> Self {
        Self {
            quat: UnitQuaternion::identity(),
        }
    }

    /// From scalar-first components `[q0, q1, q2, q3]`. The quaternion is normalised; `None` if its
    /// norm is zero or not finite.
    #[inline]
    pub fn from_scalar_first(q: [f64; 4]) -> Option<Self> {
        let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
        let n2 = raw.norm_squared();
        if !n2.is_finite() || n2 < 1e-24 {
            return None;
        }
        // An exactly unit input (the identity, a stored state) is kept bit for bit.
        let unit = if n2 == 1.0 {
            raw
        } else {
            raw * (1.0 / n2.sqrt())
        };
        Some(Self {
            quat: UnitQuaternion::new_unchecked(unit),
        })
    }

    /// An attitude saved as [`Attitude::scalar_first`] (a snapshot, an FMU state), taken back
    /// bit for bit: a quaternion within 1e-9 of unit norm is kept as it is, where
    /// [`Attitude::from_scalar_first`] would renormalise it and move its last digits, and a
    /// restored run would part from the one it was saved from. None for any other.
    pub fn from_saved(q: [f64; 4]) -> Option<Self> {
        let n2: f64 = q.iter().map(|x| x * x).sum();
        ((n2 - 1.0).abs() < 1e-9).then(|| Self::from_unit_vector4(&Vector4::from(q)))
    }

    /// From a unit quaternion already known to be normalised (hot path of the plant).
    #[inline]
    pub fn from_unit_vector4(q: &Vector4<f64>) -> Self {
        Self {
            quat: UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
        }
    }

    /// The body turned by `angle` (rad) about `axis` (inertial = body axes at identity).
    /// `None` for a zero axis.
    pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Option<Self> {
        let axis = Unit::try_new(*axis, 1e-12)?;
        Some(Self {
            quat: UnitQuaternion::from_axis_angle(&axis, angle),
        })
    }

    /// The exponential map: the attitude turned from the identity by the rotation vector `v`
    /// (axis × angle, rad), `(cos(|v|/2), sin(|v|/2) v/|v|)`; the identity for v = 0. With
    /// `Λ∘exp(v)` the turn is about body axes, since `Λ̇ = ½Λ∘ω` takes ω in body axes.
    #[inline]
    pub fn from_rotation_vector(v: &Vector3<f64>) -> Self {
        Self {
            quat: UnitQuaternion::from_scaled_axis(*v),
        }
    }

    /// The logarithmic map, inverse of [`Attitude::from_rotation_vector`]: the rotation vector
    /// (axis × angle, angle in [0, π]) of the q0 ≥ 0 representative.
    #[inline]
    pub fn rotation_vector(&self) -> Vector3<f64> {
        self.positive_scalar().quat.scaled_axis()
    }

    /// From the seed's `D` (inertial to body components). The matrix must be a rotation.
    pub fn from_dcm(d: &Matrix3<f64>) -> Self {
        let r = Rotation3::from_matrix_unchecked(d.transpose());
        Self {
            quat: UnitQuaternion::from_rotation_matrix(&r),
        }
    }

    /// From modified Rodrigues parameters `σ = q/(1+q0)`.
    pub fn from_mrp(sigma: &Vector3<f64>) -> Self {
        let s2 = sigma.norm_squared();
        let q0 = (1.0 - s2) / (1.0 + s2);
        let q = sigma * (2.0 / (1.0 + s2));
        Self {
            quat: UnitQuaternion::new_unchecked(Quaternion::new(q0, q.x, q.y, q.z)),
        }
    }

    /// Scalar-first components `[q0, q1, q2, q3]`.
    #[inline]
    pub fn scalar_first(&self) -> [f64; 4] {
        let q = self.quat.quaternion();
        [q.w, q.i, q.j, q.k]
    }

    /// Scalar-first components as a vector (the plant's state layout).
    #[inline]
    pub fn as_vector4(&self) -> Vector4<f64> {
        let q = self.quat.quaternion();
        Vector4::new(q.w, q.i, q.j, q.k)
    }

    /// The scalar part q0.
    #[inline]
    pub fn q0(&self) -> f64 {
        self.quat.quaternion().w
    }

    /// The vector part q.
    #[inline]
    pub fn vector(&self) -> Vector3<f64> {
        self.quat.quaternion().imag()
    }

    /// The same quaternion as nalgebra's active rotation (body → inertial).
    #[inline]
    pub fn as_unit_quaternion(&self) -> &UnitQuaternion<f64> {
        &self.quat
    }

    /// The seed's `D`: inertial components to body components.
    #[inline]
    pub fn dcm(&self) -> Matrix3<f64> {
        self.quat.to_rotation_matrix().into_inner().transpose()
    }

    /// Inertial components of a vector → body components (`D v`).
    #[inline]
    pub fn to_body(&self, v_inertial: &Vector3<f64>) -> Vector3<f64> {
        self.quat.inverse_transform_vector(v_inertial)
    }

    /// Body components of a vector → inertial components (`Dᵀ v`).
    #[inline]
    pub fn to_inertial(&self, v_body: &Vector3<f64>) -> Vector3<f64> {
        self.quat.transform_vector(v_body)
    }

    /// The attitude of `self` relative to `reference`: `Q = Λ_ref̃ ∘ Λ`, whose matrix is
    /// `A = D Bᵀ` (reference components to body components).
    #[inline]
    pub fn relative_to(&self, reference: &Attitude) -> Attitude {
        Attitude {
            quat: reference.quat.inverse() * self.quat,
        }
    }

    /// Composition `self ∘ other`: if `other` is the attitude of frame C relative to the body,
    /// the result is C relative to inertial.
    #[inline]
    pub fn compose(&self, other: &Attitude) -> Attitude {
        Attitude {
            quat: self.quat * other.quat,
        }
    }

    /// The representative with q0 ≥ 0 (the same attitude).
    #[inline]
    pub fn positive_scalar(&self) -> Attitude {
        if self.q0() < 0.0 {
            Attitude {
                quat: UnitQuaternion::new_unchecked(-self.quat.into_inner()),
            }
        } else {
            *self
        }
    }

    /// [`Attitude::rotation_vector`] as the estimator and the sensors take it, at every gyro
    /// interval, tracker sample and estimation error: the same vector to rounding (held equal
    /// in the tests), without libm's atan2 for the small turns those are. With `c = |q0|`,
    /// `s = |q|` and `r = s/c = tan(θ/2)`, the vector is `q · (2/c) · atan(r)/r`; below
    /// r = 1e-2 (a turn of 1.1°) `atan(r)/r` comes from its series `1 − r²/3 + r⁴/5 − r⁶/7`, whose
    /// first term left out, r⁸/9, is below 1.2e-17 relative: a tenth of the rounding of the
    /// result. Larger turns take the plain form.
    #[inline]
    pub fn small_turn_vector(&self) -> Vector3<f64> {
        match self.small_turn() {
            Some((c, _, ratio)) => self.vector() * (2.0_f64.copysign(self.q0()) / c * ratio),
            None => self.rotation_vector(),
        }
    }

    /// [`Attitude::angle`] by the series of [`Attitude::small_turn_vector`] for small turns:
    /// `2 (s/c) atan(r)/r`.
    #[inline]
    pub fn small_turn_angle(&self) -> f64 {
        match self.small_turn() {
            Some((c, s2, ratio)) => 2.0 * s2.sqrt() / c * ratio,
            None => self.angle(),
        }
    }

    /// For a turn in the series' range (r < 1e-2): `(c, s², atan(r)/r)`.
    #[inline]
    fn small_turn(&self) -> Option<(f64, f64, f64)> {
        let (c, s2) = (self.q0().abs(), self.vector().norm_squared());
        (s2 < SERIES_TANGENT2 * c * c).then(|| (c, s2, atan_over_tangent(s2 / (c * c))))
    }

    /// Principal rotation angle in [0, π] rad: `2 acos|q0|`, computed through atan2 so that small
    /// angles keep full precision.
    #[inline]
    pub fn angle(&self) -> f64 {
        let q = self.quat.quaternion();
        2.0 * q.imag().norm().atan2(q.w.abs())
    }

    /// Modified Rodrigues parameters `σ = q/(1+q0)` of the q0 ≥ 0 representative, so |σ| ≤ 1
    /// (the "shadow set" switch is built in). At q0 = ±0, the 180° error where both
    /// representatives give |σ| = 1, the sign bit of q0 decides.
    #[inline]
    pub fn mrp(&self) -> Vector3<f64> {
        self.scaled_mrp(1.0)
    }

    /// `k σ` ([`Attitude::mrp`]), formed as `q · (±k)/(1 + |q0|)`: the shadow-set sign and the
    /// factor enter the one division's numerator, so that nothing but the product with q
    /// follows the division (the MRP law's critical path in the closed loop, BENCHMARKS.md).
    #[inline]
    pub fn scaled_mrp(&self, k: f64) -> Vector3<f64> {
        let q0 = self.q0();
        self.vector() * (k.copysign(q0) / (1.0 + q0.abs()))
    }
}

/// Quaternion kinematics `Λ̇ = ½ Λ∘ω` (1.2) in scalar-first components, ω in body axes (rad/s).
#[inline]
pub fn quaternion_rate(q: &Vector4<f64>, w: &Vector3<f64>) -> Vector4<f64> {
    0.5 * times_pure(q, w)
}

/// `Λ∘v`, the product with the pure quaternion (0, v), scalar first. `quaternion_rate(q, w)`
/// is `times_pure(q, ½ω)` bit for bit (halving is exact); an integrator that scales ω by its
/// step first keeps the scaling off the product's dependency chain.
#[inline]
pub fn times_pure(q: &Vector4<f64>, v: &Vector3<f64>) -> Vector4<f64> {
    let (q0, q1, q2, q3) = (q[0], q[1], q[2], q[3]);
    Vector4::new(
        -q1 * v.x - q2 * v.y - q3 * v.z,
        q0 * v.x + q2 * v.z - q3 * v.y,
        q0 * v.y + q3 * v.x - q1 * v.z,
        q0 * v.z + q1 * v.y - q2 * v.x,
    )
}

/// The relation the seed gives for the matrix of a quaternion,
/// `A = (2q0²−1)E − 2q0[q]× + 2qqᵀ`, written out independently of nalgebra; used to test
/// [`Attitude::dcm`].
pub fn dcm_from_components(q0: f64, q: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * (2.0 * q0 * q0 - 1.0) - skew(q) * (2.0 * q0) + q * q.transpose() * 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arb_attitude() -> impl Strategy<Value = Attitude> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter_map("non-zero quaternion", |(a, b, c, d)| {
                Attitude::from_scalar_first([a, b, c, d])
            })
    }

    proptest! {
        /// exp and log invert each other, and Λ∘exp(v) is Λ after a turn about the body axis
        /// v: the body vector along v keeps its inertial direction, and the relative attitude
        /// Λ̃∘(Λ∘exp(v)) has angle |v|. Checked against the quaternion kinematics Λ̇ = ½Λ∘ω
        /// integrated by RK4 at a constant body rate ω = v (one second).
        #[test]
        fn the_rotation_vector_maps_are_the_body_turn(
            a in arb_attitude(),
            v in prop::array::uniform3(-1.5f64..1.5),
        ) {
            let v = Vector3::from(v);
            let turned = a.compose(&Attitude::from_rotation_vector(&v));
            let back = Attitude::from_rotation_vector(&turned.relative_to(&a).rotation_vector());
            prop_assert!(back.relative_to(&Attitude::from_rotation_vector(&v)).angle() < 1e-12);
            prop_assert!((turned.relative_to(&a).angle() - v.norm()).abs() < 1e-12);
            let mut q = a.as_vector4();
            let n = 1000;
            let h = 1.0 / n as f64;
            for _ in 0..n {
                let k1 = quaternion_rate(&q, &v);
                let k2 = quaternion_rate(&(q + k1 * (h / 2.0)), &v);
                let k3 = quaternion_rate(&(q + k2 * (h / 2.0)), &v);
                let k4 = quaternion_rate(&(q + k3 * h), &v);
                q += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
            }
            let integrated = Attitude::from_unit_vector4(&q.normalize());
            prop_assert!(integrated.relative_to(&turned).angle() < 1e-10);
        }

        /// The three-axis law skips the product for an identity reference; this is why that
        /// changes nothing.
        #[test]
        fn relative_to_identity_is_the_attitude_itself(a in arb_attitude()) {
            prop_assert_eq!(a.relative_to(&Attitude::identity()), a);
        }
    }

    proptest! {
        #[test]
        fn dcm_matches_seed_relation(att in arb_attitude()) {
            let d = att.dcm();
            let seed = dcm_from_components(att.q0(), &att.vector());
            prop_assert!((d - seed).abs().max() < 1e-14);
        }

        #[test]
        fn dcm_round_trip(att in arb_attitude()) {
            let back = Attitude::from_dcm(&att.dcm());
            // Same attitude up to the sign of the quaternion.
            prop_assert!(back.relative_to(&att).angle() < 1e-7);
        }

        #[test]
        fn mrp_round_trip_and_shadow_set(att in arb_attitude()) {
            let s = att.mrp();
            prop_assert!(s.norm() <= 1.0 + 1e-12);
            prop_assert!(Attitude::from_mrp(&s).relative_to(&att).angle() < 1e-7);
        }

        #[test]
        fn relative_attitude_matrix_is_d_times_b_transpose(a in arb_attitude(), b in arb_attitude()) {
            let rel = a.relative_to(&b);
            let expected = a.dcm() * b.dcm().transpose();
            prop_assert!((rel.dcm() - expected).abs().max() < 1e-13);
        }

        #[test]
        fn to_body_is_d(att in arb_attitude(), x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0) {
            let v = Vector3::new(x, y, z);
            prop_assert!((att.to_body(&v) - att.dcm() * v).norm() < 1e-14);
            prop_assert!((att.to_inertial(&att.to_body(&v)) - v).norm() < 1e-14);
        }
    }

    /// Λ̇ = ½Λ∘ω must give Ḋ = −[ω]×D (1.2): check by a finite difference of D along the
    /// quaternion rate.
    #[test]
    fn quaternion_rate_gives_dcm_kinematics() {
        let att = Attitude::from_scalar_first([0.3, -0.5, 0.7, 0.2]).unwrap();
        let w = Vector3::new(0.3, -0.2, 0.5);
        let q = att.as_vector4();
        let h = 1e-6;
        let qp = Attitude::from_scalar_first((q + quaternion_rate(&q, &w) * h).into()).unwrap();
        let qm = Attitude::from_scalar_first((q - quaternion_rate(&q, &w) * h).into()).unwrap();
        let d_dot = (qp.dcm() - qm.dcm()) / (2.0 * h);
        let expected = -skew(&w) * att.dcm();
        assert!(
            (d_dot - expected).abs().max() < 1e-8,
            "{d_dot} vs {expected}"
        );
    }

    /// The body turned +90° about inertial z: the inertial x axis then reads (0, −1, 0) in body
    /// components (passive reading of an active turn).
    #[test]
    fn sign_convention_of_a_positive_turn() {
        let att = Attitude::from_axis_angle(&Vector3::z(), core::f64::consts::FRAC_PI_2).unwrap();
        let x_in_body = att.to_body(&Vector3::x());
        assert!((x_in_body - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        let [q0, _, _, q3] = att.scalar_first();
        assert!((q0 - q3).abs() < 1e-15 && q0 > 0.0);
    }

    /// The estimator's log map is the plain one to rounding: in the series' range, either side
    /// of its edge (a half-angle tangent of 1e-2, a turn of 0.02 rad), at large turns and for
    /// the negative-scalar representative.
    #[test]
    fn the_small_turn_forms_are_the_plain_ones() {
        let axes = [
            Vector3::new(0.3, -0.8, 0.52),
            Vector3::x(),
            Vector3::new(-1.0, 1e-3, 2.0),
        ];
        let angles = [
            0.0, 1e-14, 3e-9, 4.8e-6, 1e-3, 0.019, 0.01999, 0.02001, 0.021, 0.5, 3.1,
        ];
        for axis in axes {
            for angle in angles {
                let turn = Attitude::from_rotation_vector(&(axis.normalize() * angle));
                let negated = Attitude::from_unit_vector4(&-turn.as_vector4());
                for a in [turn, negated] {
                    let (fast, plain) = (a.small_turn_vector(), a.rotation_vector());
                    let gap = (fast - plain).norm();
                    assert!(
                        gap <= 1e-15 * plain.norm(),
                        "{angle}: {fast:?} against {plain:?}"
                    );
                    let (fast, plain) = (a.small_turn_angle(), a.angle());
                    assert!(
                        (fast - plain).abs() <= 1e-15 * plain,
                        "{angle}: {fast} against {plain}"
                    );
                }
            }
        }
    }

    #[test]
    fn small_angle_keeps_precision() {
        let att = Attitude::from_axis_angle(&Vector3::x(), 1e-10).unwrap();
        assert!((att.angle() - 1e-10).abs() < 1e-24);
        let big = Attitude::from_axis_angle(&Vector3::y(), 3.0).unwrap();
        assert!((big.angle() - 3.0).abs() < 1e-14);
    }

    #[test]
    fn rejects_zero_or_nan_quaternion() {
        assert!(Attitude::from_scalar_first([0.0; 4]).is_none());
        assert!(Attitude::from_scalar_first([f64::NAN, 0.0, 0.0, 1.0]).is_none());
        assert!(Attitude::from_axis_angle(&Vector3::zeros(), 1.0).is_none());
    }

    /// A saved attitude comes back with the same bits, where renormalising would move them:
    /// an attitude composed from two turns has a norm off 1 in its last digit, and
    /// from_scalar_first changes some component of it; from_saved keeps them all. A
    /// quaternion far from unit norm, zero or NaN is refused.
    #[test]
    fn a_saved_attitude_comes_back_bit_for_bit() {
        let mut moved = 0;
        for k in 0..200 {
            let a = Attitude::from_axis_angle(
                &Vector3::new(1.0, 0.3 * k as f64, -0.7),
                0.01 * k as f64 + 0.1,
            )
            .unwrap();
            let b = Attitude::from_rotation_vector(&Vector3::new(0.2, -0.1 * k as f64, 0.05));
            let q = a.compose(&b).scalar_first();
            assert_eq!(Attitude::from_saved(q).unwrap().scalar_first(), q);
            if Attitude::from_scalar_first(q).unwrap().scalar_first() != q {
                moved += 1;
            }
        }
        // The case the method exists for does occur.
        assert!(moved > 0);
        assert!(Attitude::from_saved([2.0, 0.0, 0.0, 0.0]).is_none());
        assert!(Attitude::from_saved([0.0; 4]).is_none());
        assert!(Attitude::from_saved([f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }
}
