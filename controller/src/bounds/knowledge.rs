//! The pointing bound of sec. 1.5–1.6 when the law acts on an estimate instead of the truth.
//!
//! Let α be one axis's true attitude error (small), and let the controller see α̂ = α − δθ and
//! a rate error α̂̇ = α̇ + ε, where δθ is the attitude knowledge error about that axis and ε
//! the rate knowledge error (ω̂ − ω = −δβ − η_v: the bias estimate's error and the gyro's
//! white noise, of spectral density σ_v²). The law's torque −2k_a α̂ − k_ω α̂̇ then gives
//!
//! ```text
//! J α̈ + k_ω α̇ + 2 k_a α = M_dist + 2 k_a δθ + k_ω δβ + k_ω η_v,
//! ```
//!
//! the loop of [`super::AxisLoop`] driven by the disturbance and by the knowledge errors as
//! torques. With g its impulse response (attitude), α = g * (all of them), so by the triangle
//! inequality
//!
//! - the bounded inputs give at most ∫|g| (M_max + 2k_a |δθ|_max + k_ω |δβ|_max): the
//!   attitude bound of [`super::AxisLoop::attitude_bound`] at that combined torque (for a
//!   non-oscillating axis ∫|g| = 1/(2k_a), so the attitude knowledge error passes to the
//!   pointing error with gain exactly 1);
//! - the white noise gives a zero-mean error of variance k_ω² σ_v² ∫g² dt, and for
//!   J s² + k_ω s + 2k_a, ∫₀^∞ g² dt = 1/(4 k_ω k_a) (the H₂ norm of a second-order loop), so
//!   its 3σ is 3σ_v √(k_ω/(4 k_a)).
//!
//! The pointing bound is their sum. |δθ|_max and |δβ|_max are the caller's bounds on the
//! knowledge errors about the axis (from the estimator: 3σ of its covariance in steady state,
//! `lyra_sim::knowledge_bound::derived_bound`), so the bound holds with the confidence those do, and
//! the noise term is a 3σ figure, not a hard bound. The loop as flown is sampled and delayed:
//! [`AxisLoop::sampled_pointing_bound`] takes the same sum with the delayed module's norms and
//! the held module's factor on the bounded terms, and the noise's 3σ of the loop that samples
//! the gyro's last reading (the held_noise module: √n times the continuous figure for a gyro
//! n times faster than the controller).

use super::{AxisLoop, HeldNorms};

/// What the controller's knowledge of one axis is off by.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisKnowledge {
    /// Bound on the attitude knowledge error |δθ|, rad.
    pub attitude: f64,
    /// Bound on the rate knowledge error the bias estimate leaves, |δβ|, rad/s.
    pub bias: f64,
    /// The gyro's angle random walk σ_v, rad/√s.
    pub arw: f64,
    /// The interval between the gyro's readings, s, for the sampled loop's noise term (the
    /// held_noise module); 0: one reading a control sample.
    pub gyro_period: f64,
}

impl AxisLoop {
    /// The bound on the true |α| (rad) under |M_dist| ≤ `m_max` (N·m) when the law acts on
    /// knowledge off by `knowledge` (see the module's derivation).
    pub fn pointing_bound(&self, m_max: f64, knowledge: &AxisKnowledge) -> f64 {
        let torque = m_max + 2.0 * self.k_a * knowledge.attitude + self.k_w * knowledge.bias;
        self.attitude_bound(torque) + 3.0 * knowledge.arw * (self.k_w / (4.0 * self.k_a)).sqrt()
    }

    /// [`Self::pointing_bound`] and its control part (the attitude bound at `m_max` alone) for
    /// the loop users run: sampled every `period` (s, ≥ 0) with the command held, and acting
    /// `delay` (s, ≥ 0) after its sample. The bounded inputs take the sampled loop's attitude
    /// bound ([`Self::held_norms`]: the delayed loop's ∫|g_d| times the hold's factor); the
    /// gyro noise's 3σ is the sampled loop's, the law taking the last reading at each sample
    /// ([`Self::held_noise_3sigma`]; at T = 0 the delayed continuous loop's, from its ∫g_d²).
    /// None when the delay destabilises the loop or the period is too long for the hold's
    /// bound.
    pub fn sampled_pointing_bound(
        &self,
        m_max: f64,
        knowledge: &AxisKnowledge,
        period: f64,
        delay: f64,
    ) -> Option<(f64, f64)> {
        self.held_pointing_bound(&self.held_norms(period, delay)?, m_max, knowledge)
    }

    /// [`Self::sampled_pointing_bound`] from the sampled loop's norms `held`.
    pub fn held_pointing_bound(
        &self,
        held: &HeldNorms,
        m_max: f64,
        knowledge: &AxisKnowledge,
    ) -> Option<(f64, f64)> {
        let torque = m_max + 2.0 * self.k_a * knowledge.attitude + self.k_w * knowledge.bias;
        let per_torque = held.attitude_l1 * held.amplification;
        let noise = if held.period > 0.0 {
            let gyro_period = match knowledge.gyro_period {
                p if p > 0.0 => p,
                _ => held.period,
            };
            self.held_noise_3sigma(knowledge.arw, held.period, held.delay, gyro_period)?
        } else {
            3.0 * knowledge.arw * self.k_w * held.h2_squared.sqrt()
        };
        Some((per_torque * torque + noise, per_torque * m_max))
    }

    /// ∫₀^∞ g(t)² dt, rad²/(N·m)²/s: the H₂ norm squared of the loop from torque to attitude.
    pub fn h2_squared(&self) -> f64 {
        1.0 / (4.0 * self.k_w * self.k_a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes() -> [AxisLoop; 3] {
        [
            AxisLoop {
                inertia: 2.0,
                k_a: 0.1,
                k_w: 1.2,
            }, // over-damped
            AxisLoop {
                inertia: 4.0,
                k_a: 0.1,
                k_w: 1.2,
            }, // under-damped
            AxisLoop {
                inertia: 1.8,
                k_a: 0.1,
                k_w: 1.2,
            }, // critical: 1.44 = 8·0.1·1.8
        ]
    }

    /// The H₂ norm against the impulse response integrated numerically (Simpson, to the
    /// response's settling horizon).
    #[test]
    fn the_h2_norm_is_the_integral_of_the_squared_impulse_response() {
        for a in axes() {
            let horizon = a.settling_horizon();
            let n = 200_000;
            let h = horizon / n as f64;
            let f = |k: usize| a.impulse_response(k as f64 * h).0.powi(2);
            let mut sum = f(0) + f(n);
            for k in 1..n {
                sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k);
            }
            let numeric = sum * h / 3.0;
            assert!(
                (numeric / a.h2_squared() - 1.0).abs() < 1e-6,
                "{a:?}: {numeric}"
            );
        }
    }

    /// Without knowledge error the pointing bound is the control bound; an attitude error alone
    /// passes with the loop's ∫|g| 2k_a (1 on a non-oscillating axis, more with overshoot).
    #[test]
    fn the_pointing_bound_adds_the_knowledge_terms() {
        for a in axes() {
            let m = 5e-4;
            assert_eq!(
                a.pointing_bound(m, &AxisKnowledge::default()),
                a.attitude_bound(m)
            );
            let attitude_only = AxisKnowledge {
                attitude: 1e-3,
                ..Default::default()
            };
            let passed = a.pointing_bound(0.0, &attitude_only) / 1e-3;
            if a.damping() != super::super::Damping::Under {
                assert!((passed - 1.0).abs() < 1e-12, "{passed}");
            } else {
                assert!(passed > 1.0, "{passed}");
            }
            let noise = AxisKnowledge {
                arw: 1e-5,
                ..Default::default()
            };
            let three_sigma = 3.0 * 1e-5 * a.k_w * a.h2_squared().sqrt();
            assert!((a.pointing_bound(0.0, &noise) - three_sigma).abs() < 1e-18);
        }
    }
}
