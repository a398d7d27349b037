//! Realisation of a control torque by reaction wheels, (1.7)–(1.8).
//!
//! With H the wheels' momentum relative to the body (body axes), the plant is
//! `J ω̇ + ω×Jω = M_ext − Ḣ − ω×H` (1.7), so commanding `Ḣ = −M_ctrl − ω×H` (1.8) makes the body see
//! exactly `M_ctrl`. This module turns that Ḣ into per-wheel commands ḣ_i (N·m, the rate of each
//! wheel's relative axial momentum h_i = I_a Ω_i), honouring, in this order:
//!
//! 1. the body torque limit `|Ḣ| ≤ M0`, by scaling the vector (its direction is kept);
//! 2. the minimum-norm distribution over N ≥ 3 wheels, `ḣ = Aᵀ(AAᵀ)⁻¹ Ḣ` (A = [a_1 … a_N]);
//! 3. the per-wheel torque limit, again by scaling the whole command;
//! 4. the per-wheel momentum limit |h_i| ≤ H_max: a wheel is never commanded past it within the
//!    hold, `h_i + ḣ_i T ∈ [−H_max, H_max]`, because ḣ is held constant over the control period T;
//! 5. the minimum realisable torque, per wheel, as a dead band or a quantum (rounded toward zero);
//! 6. `|Ḣ| ≤ M0` once more on the realised vector, which steps 4–5 can change on non-orthogonal
//!    arrays (the limit takes precedence over the quantum).
//!
//! Each limit that changed the command is flagged in [`Realisation`], so a run can count them.

use crate::eigen::symmetric_eigenvalues;
use crate::figure::Figure;
use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use thiserror::Error;

/// How the smallest realisable wheel torque acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MinimumTorque {
    /// Every torque is realisable.
    None,
    /// |ḣ_i| below the value (N·m) is realised as zero.
    DeadBand(f64),
    /// ḣ_i is realised in whole multiples of the value (N·m), rounded toward zero.
    Quantum(f64),
}

/// One reaction wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Spin axis, unit vector in body axes.
    pub axis: Vector3<f64>,
    /// Axial moment of inertia I_a, kg·m².
    pub axial_inertia: f64,
    /// Largest |ḣ_i|, N·m (`f64::INFINITY` for none).
    pub max_torque: f64,
    /// Largest |h_i|, N·m·s (`f64::INFINITY` for none).
    pub max_momentum: f64,
}

/// Why a wheel array cannot be built.
#[derive(Debug, Error, PartialEq)]
pub enum WheelError {
    #[error("wheel {index}: axis {axis:?} has zero length")]
    ZeroAxis { index: usize, axis: [f64; 3] },
    #[error(
        "wheel {index}: {field} = {value} must be finite and positive",
        value = Figure::of(.value),
    )]
    BadLimit {
        index: usize,
        field: &'static str,
        value: f64,
    },
    #[error("the {count} wheel axes do not span 3-D (smallest singular value {sigma_min:.3e})")]
    NotSpanning { count: usize, sigma_min: f64 },
    #[error(
        "{field} = {value} must be positive",
        value = Figure::of(.value),
    )]
    BadArrayLimit { field: &'static str, value: f64 },
    #[error("{count} wheels: an array holds at most {MAX_WHEELS}")]
    TooMany { count: usize },
}

/// The most wheels an array holds: the array is a fixed-size value, so that the realisation
/// needs no allocation.
pub const MAX_WHEELS: usize = 8;

/// A set of N ≥ 3 wheels with its limits and its minimum-norm distribution matrix.
#[derive(Clone, Debug)]
pub struct WheelArray {
    wheels: ArrayVec<Wheel, MAX_WHEELS>,
    /// Rows of Aᵀ(AAᵀ)⁻¹, one per wheel.
    distribution: ArrayVec<Vector3<f64>, MAX_WHEELS>,
    /// 1 / max_torque per wheel (0 for unlimited wheels).
    inverse_torque_limits: ArrayVec<f64, MAX_WHEELS>,
    /// M0, the bound on |Ḣ|, N·m.
    body_torque_limit: f64,
    minimum: MinimumTorque,
}

/// Which limits acted on one command.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    /// |Ḣ| was scaled down to M0, or a wheel's torque limit scaled the command.
    pub torque: bool,
    /// At least one wheel was held at its momentum limit.
    pub momentum: bool,
}

/// The realised command for one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Realisation {
    /// Ḣ actually realised, body axes, N·m (= Σ ḣ_i a_i).
    pub hdot: Vector3<f64>,
    /// Which limits acted.
    pub saturation: Saturation,
}

impl WheelArray {
    /// Build an array. Axes are normalised here.
    ///
    /// - `body_torque_limit`: M0 in N·m (`f64::INFINITY` for none);
    /// - `minimum`: the smallest realisable torque per wheel.
    pub fn new(
        wheels: &[Wheel],
        body_torque_limit: f64,
        minimum: MinimumTorque,
    ) -> Result<Self, WheelError> {
        if body_torque_limit.is_nan() || body_torque_limit <= 0.0 {
            return Err(WheelError::BadArrayLimit {
                field: "max_torque",
                value: body_torque_limit,
            });
        }
        match minimum {
            MinimumTorque::DeadBand(v) | MinimumTorque::Quantum(v)
                if !(v.is_finite() && v > 0.0) =>
            {
                return Err(WheelError::BadArrayLimit {
                    field: "min_torque",
                    value: v,
                });
            }
            _ => {}
        }
        if wheels.len() > MAX_WHEELS {
            return Err(WheelError::TooMany {
                count: wheels.len(),
            });
        }
        let mut normalised = ArrayVec::<Wheel, MAX_WHEELS>::new();
        for (index, w) in wheels.iter().enumerate() {
            let n = w.axis.norm();
            if !n.is_finite() || n < 1e-9 {
                return Err(WheelError::ZeroAxis {
                    index,
                    axis: w.axis.into(),
                });
            }
            for (field, value) in [
                ("axial_inertia", w.axial_inertia),
                ("max_torque", w.max_torque),
                ("max_momentum", w.max_momentum),
            ] {
                let finite_required = field == "axial_inertia";
                if value.is_nan() || value <= 0.0 || (finite_required && value.is_infinite()) {
                    return Err(WheelError::BadLimit {
                        index,
                        field,
                        value,
                    });
                }
            }
            // At most MAX_WHEELS wheels (checked above): `try_push` cannot fail.
            let _ = normalised.try_push(Wheel {
                axis: w.axis / n,
                ..*w
            });
        }
        let aat: Matrix3<f64> = normalised.iter().map(|w| w.axis * w.axis.transpose()).sum();
        let sigma_min = symmetric_eigenvalues(&aat)[0].max(0.0).sqrt();
        if normalised.len() < 3 || sigma_min < 1e-6 {
            return Err(WheelError::NotSpanning {
                count: normalised.len(),
                sigma_min,
            });
        }
        let aat_inv = aat.try_inverse().ok_or(WheelError::NotSpanning {
            count: normalised.len(),
            sigma_min,
        })?;
        // One entry per wheel, in arrays as large as `normalised`'s: `try_push` cannot fail (and,
        // unlike `collect`, leaves no panic in the flight build).
        let mut distribution = ArrayVec::new();
        let mut inverse_torque_limits = ArrayVec::new();
        for w in &normalised {
            let _ = distribution.try_push(aat_inv * w.axis);
            let _ = inverse_torque_limits.try_push(1.0 / w.max_torque);
        }
        Ok(Self {
            wheels: normalised,
            distribution,
            inverse_torque_limits,
            body_torque_limit,
            minimum,
        })
    }

    /// Three wheels along the body axes with common limits.
    pub fn orthogonal(
        axial_inertia: f64,
        max_torque: f64,
        max_momentum: f64,
        minimum: MinimumTorque,
    ) -> Result<Self, WheelError> {
        let wheels = [Vector3::x(), Vector3::y(), Vector3::z()].map(|axis| Wheel {
            axis,
            axial_inertia,
            max_torque,
            max_momentum,
        });
        Self::new(&wheels, max_torque, minimum)
    }

    /// The wheels, axes normalised.
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels
    }

    /// Number of wheels.
    pub fn len(&self) -> usize {
        self.wheels.len()
    }

    /// Always false: an array has at least three wheels.
    pub fn is_empty(&self) -> bool {
        self.wheels.is_empty()
    }

    /// M0, N·m.
    pub fn body_torque_limit(&self) -> f64 {
        self.body_torque_limit
    }

    /// The smallest realisable wheel torque.
    pub fn minimum(&self) -> MinimumTorque {
        self.minimum
    }

    /// The body torque |Ḣ| the array realises in every direction without scaling, N·m: the
    /// radius of the largest ball in the set of realisable Ḣ.
    ///
    /// The minimum-norm split gives wheel i `ḣ_i = r_i·Ḣ` (r_i a row of Aᵀ(AAᵀ)⁻¹), and
    /// `max_{|Ḣ| = τ} |r_i·Ḣ| = τ|r_i|`, so every direction is realised up to
    /// `min(M0, min_i τ_i/|r_i|)`. The dead band or quantum is not counted (it only rounds small
    /// torques).
    pub fn guaranteed_torque(&self) -> f64 {
        self.distribution
            .iter()
            .zip(&self.wheels)
            .map(|(r, w)| w.max_torque / r.norm())
            .fold(self.body_torque_limit, f64::min)
    }

    /// The largest body torque |Ḣ| the array can give in any direction, N·m:
    /// `|Σ ḣ_i a_i| ≤ Σ τ_i` (unit axes), and at most M0.
    pub fn peak_torque(&self) -> f64 {
        self.wheels
            .iter()
            .map(|w| w.max_torque)
            .sum::<f64>()
            .min(self.body_torque_limit)
    }

    /// The body momentum |H| the wheels hold in every direction, N·m·s, starting from the
    /// per-wheel momenta `wheel_momenta`.
    ///
    /// Commands follow the minimum-norm split, so each wheel keeps the part of its start momentum
    /// the split does not explain, `ν_i = h_i0 − r_i·H0` (zero for three wheels), and holds
    /// `h_i = ν_i + r_i·H`. Every H with `|H| ≤ min_i (H_max,i − |ν_i|)/|r_i|` then stays
    /// within every wheel's limit (0 when a wheel starts past it).
    pub fn guaranteed_momentum(&self, wheel_momenta: &[f64]) -> f64 {
        let h0 = self.body_momentum(wheel_momenta);
        self.distribution
            .iter()
            .zip(&self.wheels)
            .zip(wheel_momenta)
            .map(|((r, w), h_i)| ((w.max_momentum - (h_i - r.dot(&h0)).abs()) / r.norm()).max(0.0))
            .fold(f64::INFINITY, f64::min)
    }

    /// Body momentum `H = Σ h_i a_i` of per-wheel momenta, N·m·s.
    #[inline]
    pub fn body_momentum(&self, wheel_momenta: &[f64]) -> Vector3<f64> {
        self.wheels
            .iter()
            .zip(wheel_momenta)
            .map(|(w, h)| w.axis * *h)
            .sum()
    }

    /// Realise `M_ctrl` through (1.8) for one hold of `hold` seconds.
    ///
    /// - `w`, `h`: body rate (rad/s) and wheel momentum (N·m·s), body axes;
    /// - `wheel_momenta`: each wheel's h_i now, N·m·s;
    /// - `wheel_rates`: filled with the per-wheel commands ḣ_i, N·m.
    #[inline(always)]
    pub fn realise(
        &self,
        m_ctrl: &Vector3<f64>,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        wheel_momenta: &[f64],
        hold: f64,
        wheel_rates: &mut [f64],
    ) -> Realisation {
        let n = self
            .wheels
            .len()
            .min(wheel_rates.len())
            .min(wheel_momenta.len());
        // The same passes either way; with the usual three wheels their length is a constant,
        // which lets the compiler unroll them (this runs every control sample).
        if n == 3 {
            self.realise_over(3, m_ctrl, w, h, wheel_momenta, hold, wheel_rates)
        } else {
            self.realise_over(n, m_ctrl, w, h, wheel_momenta, hold, wheel_rates)
        }
    }

    /// [`WheelArray::realise`] over the first `n` wheels.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn realise_over(
        &self,
        n: usize,
        m_ctrl: &Vector3<f64>,
        w: &Vector3<f64>,
        h: &Vector3<f64>,
        wheel_momenta: &[f64],
        hold: f64,
        wheel_rates: &mut [f64],
    ) -> Realisation {
        let mut saturation = Saturation::default();
        let limit2 = self.body_torque_limit * self.body_torque_limit;
        let mut hdot = -m_ctrl - w.cross(h);
        // Squared norms: the square root is paid only when a limit acts.
        let norm2 = hdot.norm_squared();
        if norm2 > limit2 {
            hdot *= self.body_torque_limit / norm2.sqrt();
            saturation.torque = true;
        }
        // Two passes over the wheels (this runs every control sample): the minimum-norm split
        // (rows of (AAᵀ)⁻¹A) with its worst torque use, then the limits and the realised Ḣ.
        // `n` is within every slice's length (`realise`): `get` never falls back, and leaves the
        // flight build no panic path.
        let rates = wheel_rates.get_mut(..n).unwrap_or(&mut []);
        let rows = self.distribution.get(..n).unwrap_or(&[]);
        let inverse_limits = self.inverse_torque_limits.get(..n).unwrap_or(&[]);
        let mut worst: f64 = 0.0;
        for ((rate, row), inv) in rates.iter_mut().zip(rows).zip(inverse_limits) {
            *rate = row.dot(&hdot);
            // `if`, not f64::max (which spends instructions on NaN): a NaN use is skipped either way.
            let use_of_limit = rate.abs() * inv;
            if use_of_limit > worst {
                worst = use_of_limit;
            }
        }
        // Scaled only when a limit acts: a multiply by 1 would sit on every sample's critical
        // path.
        if worst > 1.0 {
            saturation.torque = true;
            let scale = 1.0 / worst;
            rates.iter_mut().for_each(|r| *r *= scale);
        }
        let mut realised = Vector3::zeros();
        for ((rate, wheel), h_i) in rates
            .iter_mut()
            .zip(self.wheels.get(..n).unwrap_or(&[]))
            .zip(wheel_momenta.get(..n).unwrap_or(&[]))
        {
            if wheel.max_momentum.is_finite() {
                // The momentum the hold would add against the room left either way: the rate
                // limits themselves, a division each, are formed only when one acts.
                let (room_up, room_down) = (wheel.max_momentum - h_i, -wheel.max_momentum - h_i);
                let added = *rate * hold;
                if added > room_up {
                    *rate = (room_up / hold).max(0.0_f64.min(*rate));
                    saturation.momentum = true;
                } else if added < room_down {
                    *rate = (room_down / hold).min(0.0_f64.max(*rate));
                    saturation.momentum = true;
                }
            }
            match self.minimum {
                MinimumTorque::None => {}
                MinimumTorque::DeadBand(m) => {
                    if rate.abs() < m {
                        *rate = 0.0;
                    }
                }
                MinimumTorque::Quantum(m) => *rate = (*rate / m).trunc() * m,
            }
            realised += wheel.axis * *rate;
        }
        let norm2 = realised.norm_squared();
        if norm2 > limit2 {
            let s = self.body_torque_limit / norm2.sqrt();
            rates.iter_mut().for_each(|r| *r *= s);
            realised *= s;
            saturation.torque = true;
        }
        Realisation {
            hdot: realised,
            saturation,
        }
    }
}

#[cfg(test)]
mod tests;
