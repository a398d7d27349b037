//! The MEKF's update by a tracker sample (module documentation of [`crate::mekf`]): the gain
//! and the Joseph-form covariance by blocks, and the reset of the correction into the
//! quaternion and the bias.

use super::propagation::{block, from_blocks};
use super::{Estimate, MekfError};
use crate::attitude::Attitude;
use nalgebra::Matrix3;

/// The tracker update of `at` in Joseph form, and the innovation's normalised square. With
/// `H = [I 0]` the gain is `K = [K₁; K₂] = [P₁₁; P₂₁] S⁻¹`, `S = P₁₁ + R`, and
/// `(I − KH) P (I − KH)ᵀ + K R Kᵀ` by blocks, with `G = I − K₁`:
///
/// ```text
/// P⁺₁₁ = G P₁₁ Gᵀ + K₁ R K₁ᵀ,
/// P⁺₁₂ = G P₁₂ − G P₁₁ K₂ᵀ + K₁ R K₂ᵀ,
/// P⁺₂₂ = P₂₂ − K₂ P₁₂ − (K₂ P₁₂)ᵀ + K₂ S K₂ᵀ;
/// ```
///
/// the plain 6×6 form is held equal to it in the tests.
pub(super) fn correct(
    at: &Estimate,
    measured: &Attitude,
    r: &Matrix3<f64>,
) -> Result<(Estimate, f64), MekfError> {
    let innovation = measured.relative_to(&at.attitude).small_turn_vector();
    let p = &at.covariance;
    let p11 = block(p, 0, 0);
    let p12 = block(p, 0, 3);
    let p22 = block(p, 3, 3);
    let s = p11 + r;
    let s_inv = s
        .cholesky()
        .ok_or(MekfError::NotPositive {
            what: "innovation covariance",
        })?
        .inverse();
    let k1 = p11 * s_inv;
    let k2 = p12.transpose() * s_inv;
    let g = Matrix3::identity() - k1;
    let gp11 = g * p11;
    let k1r = k1 * r;
    let k2p12 = k2 * p12;
    let mut n11 = gp11 * g.transpose() + k1r * k1.transpose();
    n11 = (n11 + n11.transpose()) * 0.5;
    let n12 = g * p12 - gp11 * k2.transpose() + k1r * k2.transpose();
    let mut n22 = p22 - k2p12 - k2p12.transpose() + k2 * s * k2.transpose();
    n22 = (n22 + n22.transpose()) * 0.5;
    let covariance = from_blocks(&n11, &n12, &n22);
    let s_inv_r = s_inv * innovation;
    let dtheta = p11 * s_inv_r;
    let dbeta = p12.transpose() * s_inv_r;
    let nis = innovation.dot(&s_inv_r);
    Ok((
        Estimate {
            t: at.t,
            attitude: at
                .attitude
                .compose(&Attitude::from_rotation_vector(&dtheta)),
            bias: at.bias + dbeta,
            covariance,
        },
        nis,
    ))
}
