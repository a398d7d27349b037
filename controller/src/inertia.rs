//! Physical admissibility of an inertia tensor.

use nalgebra::Matrix3;

/// Validate an inertia tensor: symmetric, positive-definite, triangle inequality on the
/// principal moments.
pub fn validate(j: &Matrix3<f64>) -> Result<(), String> {
    let scale = j.abs().max();
    if (j - j.transpose()).abs().max() > 1e-12 * scale {
        return Err(format!("{j} is not symmetric"));
    }
    let eig = j.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if eig.min() <= 0.0 {
        return Err(format!(
            "principal moments ({a}, {b}, {c}) are not all positive: not positive-definite"
        ));
    }
    let tol = 1e-12 * (a + b + c);
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(format!(
            "principal moments ({a}, {b}, {c}) break the triangle inequality (each must be at most the sum of the other two)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn admissible_and_inadmissible_tensors() {
        assert!(validate(&Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))).is_ok());
        // A thin rod: C = A + B is the limit, still admissible.
        assert!(validate(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.0))).is_ok());
        assert!(
            validate(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)))
                .unwrap_err()
                .contains("triangle")
        );
        assert!(
            validate(&Matrix3::new(2.0, 2.5, 0.0, 2.5, 3.0, 0.0, 0.0, 0.0, 4.0))
                .unwrap_err()
                .contains("positive-definite")
        );
        assert!(
            validate(&Matrix3::new(2.0, 0.1, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 4.0))
                .unwrap_err()
                .contains("symmetric")
        );
    }
}
