//! Physical admissibility of an inertia tensor.

use crate::eigen::symmetric_eigenvalues;
use crate::figure::Figure;
use nalgebra::Matrix3;
use thiserror::Error;

/// Why a tensor is not a rigid body's inertia.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InertiaError {
    /// A NaN or infinite entry.
    #[error("{0} has a non-finite entry")]
    NonFinite(Matrix3<f64>),
    /// J ≠ Jᵀ (beyond 1e-12 of its largest entry).
    #[error("{0} is not symmetric")]
    NotSymmetric(Matrix3<f64>),
    /// A principal moment ≤ 0.
    #[error(
        "principal moments ({v0}, {v1}, {v2}) are not all positive: not positive-definite",
        v0 = Figure::of(.0),
        v1 = Figure::of(.1),
        v2 = Figure::of(.2),
    )]
    NotPositiveDefinite(f64, f64, f64),
    /// A principal moment larger than the sum of the other two (no mass distribution has it).
    #[error(
        "principal moments ({v0}, {v1}, {v2}) break the triangle inequality (each must be at most the sum of the other two)",
        v0 = Figure::of(.0),
        v1 = Figure::of(.1),
        v2 = Figure::of(.2),
    )]
    Triangle(f64, f64, f64),
}

/// Validate an inertia tensor: finite, symmetric, positive-definite, triangle inequality on
/// the principal moments. Every front end (scenario files, the FMUs, the C API, the Rapier
/// scene) checks J here and nowhere else.
pub fn validate(j: &Matrix3<f64>) -> Result<(), InertiaError> {
    if !j.iter().all(|x| x.is_finite()) {
        return Err(InertiaError::NonFinite(*j));
    }
    let scale = j.abs().max();
    if (j - j.transpose()).abs().max() > 1e-12 * scale {
        return Err(InertiaError::NotSymmetric(*j));
    }
    // The moments of J scaled to its largest entry, then scaled back: the closed form squares
    // and cubes its entries, which would leave f64 for moments past about 1e100.
    let [a, b, c] = match scale > 0.0 {
        true => symmetric_eigenvalues(&(j / scale)).map(|v| v * scale),
        false => [0.0; 3],
    };
    if a <= 0.0 {
        return Err(InertiaError::NotPositiveDefinite(a, b, c));
    }
    let tol = 1e-12 * (a + b + c);
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(InertiaError::Triangle(a, b, c));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// Moments at the ends of f64 are checked as at 1 kg·m²: scaled, the closed form's
    /// squares and cubes stay finite, and a refusal names the moments themselves.
    #[test]
    fn moments_of_any_magnitude_are_checked_and_named() {
        for scale in [1e-300, 1e300] {
            let diag = |a: f64, b: f64, c: f64| Matrix3::from_diagonal(&Vector3::new(a, b, c));
            assert!(validate(&diag(2.0 * scale, 3.0 * scale, 4.0 * scale)).is_ok());
            let Err(InertiaError::NotPositiveDefinite(a, b, c)) =
                validate(&diag(2.0 * scale, 3.0 * scale, -scale))
            else {
                panic!("at {scale:e}: not refused as not positive-definite")
            };
            // The closed form's rounding, relative to the largest moment.
            for (got, moment) in [(a, -1.0), (b, 2.0), (c, 3.0)] {
                assert!((got / scale - moment).abs() < 1e-14, "{got:e} at {scale:e}");
            }
        }
        assert_eq!(
            validate(&Matrix3::zeros()),
            Err(InertiaError::NotPositiveDefinite(0.0, 0.0, 0.0))
        );
    }

    #[test]
    fn admissible_and_inadmissible_tensors() {
        assert!(validate(&Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))).is_ok());
        // A thin rod: C = A + B is the limit, still admissible.
        assert!(validate(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.0))).is_ok());
        assert!(
            validate(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)))
                .unwrap_err()
                .to_string()
                .contains("triangle")
        );
        assert!(
            validate(&Matrix3::new(2.0, 2.5, 0.0, 2.5, 3.0, 0.0, 0.0, 0.0, 4.0))
                .unwrap_err()
                .to_string()
                .contains("positive-definite")
        );
        assert!(
            validate(&Matrix3::new(2.0, 0.1, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 4.0))
                .unwrap_err()
                .to_string()
                .contains("symmetric")
        );
    }
}
