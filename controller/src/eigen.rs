//! Eigenvalues of symmetric 3×3 matrices in closed form: the trigonometric solution of the
//! characteristic cubic (O. K. Smith, "Eigenvalues of a symmetric 3 × 3 matrix", CACM 4(4),
//! 1961). With `q = tr M / 3`, `p² = ‖M − qI‖²_F / 6` and `B = (M − qI)/p`, the eigenvalues
//! are `q + 2p cos(φ + 2πk/3)`, k = 0, 1, 2, for `φ = acos(det B / 2)/3 ∈ [0, π/3]`.
//!
//! The wheel array's spanning test and the inertia check use it. nalgebra's iterative solver
//! gives the same (a test holds them equal) but carries panic paths into the flight build,
//! which builds both at init.

use nalgebra::Matrix3;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The eigenvalues of the symmetric `m`, smallest first. Not finite for a non-finite `m`.
pub fn symmetric_eigenvalues(m: &Matrix3<f64>) -> [f64; 3] {
    let q = m.trace() / 3.0;
    let shifted = m - Matrix3::identity() * q;
    let p = (shifted.norm_squared() / 6.0).sqrt();
    if p == 0.0 || p.is_nan() {
        // A multiple of the identity (or NaN throughout).
        return [q, q, q];
    }
    let half_det = (shifted / p).determinant() / 2.0;
    let phi = half_det.clamp(-1.0, 1.0).acos() / 3.0;
    let third = 2.0 * core::f64::consts::FRAC_PI_3;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + third).cos();
    // The trace gives the middle one without a third cosine.
    [smallest, 3.0 * q - largest - smallest, largest]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn closed_form_equals_the_iterative_solver() {
        // Gram matrices of three to five random axes (the wheel arrays' AAᵀ), near-singular
        // ones included, and multiples of the identity.
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for case in 0..2000 {
            let count = 3 + case % 3;
            let flat = case % 7 == 0;
            let m: Matrix3<f64> = (0..count)
                .map(|_| {
                    let a = Vector3::new(next(), next(), if flat { 1e-5 * next() } else { next() });
                    a * a.transpose()
                })
                .sum();
            let mut expected: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
            expected.sort_by(f64::total_cmp);
            let got = symmetric_eigenvalues(&m);
            for (g, e) in got.iter().zip(&expected) {
                assert!(
                    (g - e).abs() <= 1e-12 * m.norm(),
                    "case {case}: {got:?} against {expected:?}"
                );
            }
        }
        assert_eq!(
            symmetric_eigenvalues(&(Matrix3::identity() * 2.5)),
            [2.5; 3]
        );
    }
}
