//! The MEKF's propagation over a gyro interval (module documentation of [`crate::mekf`]): the
//! estimate's turn `exp(ω̂Δt)`, the transition matrix Φ in closed form and the covariance
//! `P⁺ = ΦPΦᵀ + Q` by blocks.

use super::{Estimate, GyroNoise};
use crate::attitude::{skew, Attitude};
use nalgebra::{Matrix3, Matrix6, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The estimate flown over `dt` with the gyro reading `gyro` held: the turn `exp(ω̂ dt)` and
/// the covariance through Φ and Q (module documentation), `P⁺ = ΦPΦᵀ + Q` by blocks: with
/// `Φ₂₁ = 0` and `Φ₂₂ = I`, `P⁺₁₁ = Φ₁₁P₁₁Φ₁₁ᵀ + Φ₁₁P₁₂Φ₁₂ᵀ + Φ₁₂P₂₁Φ₁₁ᵀ + Φ₁₂P₂₂Φ₁₂ᵀ`,
/// `P⁺₁₂ = Φ₁₁P₁₂ + Φ₁₂P₂₂`, `P⁺₂₂ = P₂₂` (plus Q); the plain 6×6 product is held equal to it
/// in the tests.
pub(super) fn fly(noise: &GyroNoise, from: &Estimate, gyro: &Vector3<f64>, dt: f64) -> Estimate {
    let rate = gyro - from.bias;
    let turn = Turn::new(&rate, dt);
    let attitude = from.attitude.compose(&turn.attitude(&rate));
    let (a, b) = transition_blocks(&rate, &turn);
    let p = &from.covariance;
    let p11 = block(p, 0, 0);
    let p12 = block(p, 0, 3);
    let p22 = block(p, 3, 3);
    let x = a * p11 + b * p12.transpose();
    let y = a * p12 + b * p22;
    let (v2, u2) = (noise.arw.powi(2), noise.rrw.powi(2));
    let q11 = v2 * dt + u2 * dt.powi(3) / 3.0;
    let q12 = -u2 * dt.powi(2) / 2.0;
    let q22 = u2 * dt;
    let mut n11 = x * a.transpose() + y * b.transpose();
    n11 = (n11 + n11.transpose()) * 0.5 + Matrix3::identity() * q11;
    let n12 = y + Matrix3::identity() * q12;
    let n22 = p22 + Matrix3::identity() * q22;
    let covariance = from_blocks(&n11, &n12, &n22);
    Estimate {
        t: from.t + dt,
        attitude,
        bias: from.bias,
        covariance,
    }
}

/// The 3×3 block of `p` whose first element is at (`row`, `col`).
///
/// Copied element by element: `p.fixed_view::<3, 3>(row, col).into_owned()` builds the block
/// through an iterator, which the optimiser leaves as a call of its own, three on every gyro
/// interval and three on every update.
pub(super) fn block(p: &Matrix6<f64>, row: usize, col: usize) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| p[(row + i, col + j)])
}

/// The symmetric 6×6 covariance with blocks P₁₁, P₁₂ (and P₂₁ = P₁₂ᵀ), P₂₂.
pub(super) fn from_blocks(
    p11: &Matrix3<f64>,
    p12: &Matrix3<f64>,
    p22: &Matrix3<f64>,
) -> Matrix6<f64> {
    let mut p = Matrix6::zeros();
    p.fixed_view_mut::<3, 3>(0, 0).copy_from(p11);
    p.fixed_view_mut::<3, 3>(0, 3).copy_from(p12);
    p.fixed_view_mut::<3, 3>(3, 0).copy_from(&p12.transpose());
    p.fixed_view_mut::<3, 3>(3, 3).copy_from(p22);
    p
}

/// Φ(Δt) of the error dynamics at the constant rate `w` (module documentation), whole.
#[cfg(test)]
pub(super) fn transition(w: &Vector3<f64>, dt: f64) -> Matrix6<f64> {
    let (phi11, phi12) = transition_blocks(w, &Turn::new(w, dt));
    let mut phi = Matrix6::identity();
    phi.fixed_view_mut::<3, 3>(0, 0).copy_from(&phi11);
    phi.fixed_view_mut::<3, 3>(0, 3).copy_from(&phi12);
    phi
}

/// The turn over Δt at a constant rate ω̂, `x = |ω̂|Δt`: the sine and cosine of `x/2`, from
/// which both the estimate's turn `exp(ω̂Δt)` and Φ's coefficients come (one `sin_cos` for
/// both, and `sin x = 2 sin(x/2) cos(x/2)`, `1 − cos x = 2 sin²(x/2)`, the second without the
/// cancellation of `1 − cos x` at small angles). Below x = 1e-4 the quotients by |ω̂| are
/// taken from their series, where the closed forms lose their digits (and |ω̂| may be zero).
pub(super) struct Turn {
    /// |ω̂|, rad/s, and x = |ω̂|Δt.
    wn: f64,
    x: f64,
    dt: f64,
    /// sin(x/2) and cos(x/2) (above the series' range).
    half_sin: f64,
    half_cos: f64,
}

/// x = |ω̂|Δt below which the turn's and Φ's quotients by |ω̂| come from their series: the first
/// term left out is below 1e-20 relative there.
const SERIES_BELOW: f64 = 1e-4;

impl Turn {
    pub(super) fn new(w: &Vector3<f64>, dt: f64) -> Self {
        let wn = w.norm();
        let x = wn * dt;
        let (half_sin, half_cos) = if x < SERIES_BELOW {
            (0.0, 0.0)
        } else {
            (0.5 * x).sin_cos()
        };
        Self {
            wn,
            x,
            dt,
            half_sin,
            half_cos,
        }
    }

    fn is_small(&self) -> bool {
        self.x < SERIES_BELOW
    }

    /// `exp(ω̂Δt)`: the quaternion `(cos(x/2), ω̂ sin(x/2)/|ω̂|)`, which
    /// [`Attitude::from_rotation_vector`] of `ω̂Δt` is to rounding (held equal in the tests).
    pub(super) fn attitude(&self, w: &Vector3<f64>) -> Attitude {
        let x2 = self.x * self.x;
        let (cos, sin_over_w) = if self.is_small() {
            (1.0 - x2 / 8.0, 0.5 * self.dt * (1.0 - x2 / 24.0))
        } else {
            (self.half_cos, self.half_sin / self.wn)
        };
        let v = w * sin_over_w;
        Attitude::from_unit_vector4(&nalgebra::Vector4::new(cos, v.x, v.y, v.z))
    }

    /// `sin(x)/|ω̂|`, `(1 − cos x)/|ω̂|²`, `(x − sin x)/|ω̂|³`.
    fn coefficients(&self) -> (f64, f64, f64) {
        let (x, dt) = (self.x, self.dt);
        if self.is_small() {
            (
                dt * (1.0 - x * x / 6.0),
                dt * dt * (0.5 - x * x / 24.0),
                dt.powi(3) * (1.0 / 6.0 - x * x / 120.0),
            )
        } else {
            let inv = 1.0 / self.wn;
            let sin = 2.0 * self.half_sin * self.half_cos;
            let one_minus_cos = 2.0 * self.half_sin * self.half_sin;
            (
                sin * inv,
                one_minus_cos * inv * inv,
                (x - sin) * inv.powi(3),
            )
        }
    }
}

/// The blocks Φ₁₁ and Φ₁₂ of Φ(Δt) at the constant rate `w` (Φ₂₁ = 0, Φ₂₂ = I), with the
/// turn's coefficients.
fn transition_blocks(w: &Vector3<f64>, turn: &Turn) -> (Matrix3<f64>, Matrix3<f64>) {
    let big_w = skew(w);
    let w2 = big_w * big_w;
    let (a, b, c) = turn.coefficients();
    let i = Matrix3::identity();
    let phi11 = i - big_w * a + w2 * b;
    let phi12 = -i * turn.dt + big_w * b - w2 * c;
    (phi11, phi12)
}
