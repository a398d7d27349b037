//! The multiplicative extended Kalman filter (MEKF) of attitude and gyro bias: Lefferts,
//! Markley and Shuster (1982); Markley and Crassidis (2014), ch. 6. Fixed-size state, no
//! allocation and no panic on any path: it is the estimator of the controller's sample step,
//! and of the flight build.
//!
//! Models, body axes, SI units:
//! - gyro: `ω̃ = ω + β + η_v`, `β̇ = η_u`, with η_v and η_u white, of spectral densities σ_v²
//!   (angle random walk, rad²/s) and σ_u² (rate random walk, rad²/s³);
//! - star tracker: `Λ_m = Λ∘exp(ν)`, `ν ~ N(0, R)` in body axes (the tracker's own noise turned
//!   through its mounting).
//!
//! The error state is `x = (δθ, δβ)`, with `Λ = Λ̂∘exp(δθ)` and `β = β̂ + δβ`. From `Λ̇ = ½Λ∘ω`
//! and `Λ̂̇ = ½Λ̂∘ω̂`, where `ω̂ = ω̃ − β̂`, the error quaternion δ obeys `δ̇ = ½(δ∘ω − ω̂∘δ)`;
//! with `δ ≈ (1, δθ/2)` its vector part gives, to first order,
//!
//! ```text
//! δθ̇ = −[ω̂×] δθ − δβ − η_v,      δβ̇ = η_u.
//! ```
//!
//! Over a gyro interval Δt with ω̂ held, the estimate turns by `exp(ω̂Δt)` (exact for a
//! constant rate), and the covariance goes through the transition matrix of that system, in
//! closed form (with `w = |ω̂|`, `s = sin wΔt`, `c = cos wΔt`, `W = [ω̂×]`):
//!
//! ```text
//! Φ₁₁ = I − W s/w + W² (1 − c)/w²,     Φ₁₂ = −IΔt + W (1 − c)/w² − W² (wΔt − s)/w³,
//! Φ₂₁ = 0,                              Φ₂₂ = I,
//! ```
//!
//! and the process noise of the interval, `Q₁₁ = (σ_v²Δt + σ_u²Δt³/3) I`,
//! `Q₁₂ = −σ_u²Δt²/2 I`, `Q₂₂ = σ_u²Δt I` (the rotation of isotropic noise by Φ₁₁ is left out,
//! a term of order σ_u² w Δt⁴). A tracker sample is a measurement of δθ (`H = [I 0]`), taken as
//! the rotation vector of `Λ̂⁻¹∘Λ_m`; the gain is applied in Joseph form,
//! `P⁺ = (I − KH) P (I − KH)ᵀ + K R Kᵀ`, and the correction is reset into the quaternion and
//! the bias, after which the error is zero again.
//!
//! A tracker sample describes the attitude `latency` before it arrives. The filter keeps the
//! last `N` gyro intervals with the estimate at each one's start: a sample is applied at its
//! own epoch (the interval holding it is re-flown to the epoch, updated, and every later
//! interval re-flown with its gyro reading), so that a late sample counts exactly as an
//! on-time one would have. Samples are taken in the order of their epochs: one describing a
//! time before the last applied sample is refused ([`MekfError::OutOfOrder`]), as is one
//! older than the kept intervals.

mod correction;
mod propagation;

use crate::attitude::Attitude;
use crate::figure::Figure;
use correction::correct;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use propagation::fly;
#[cfg(test)]
use propagation::{transition, Turn};

/// The gyro's noise, as the filter assumes it (Allan-deviation conventions: ARW `N` gives
/// σ(τ) = N/√τ, RRW `K` gives σ(τ) = K√(τ/3)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroNoise {
    /// Angle random walk σ_v, rad/√s.
    pub arw: f64,
    /// Rate random walk σ_u, rad/s/√s.
    pub rrw: f64,
}

/// What the filter knows at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Its time, s.
    pub t: f64,
    /// Λ̂, body relative to inertial.
    pub attitude: Attitude,
    /// β̂, the gyro bias, rad/s, body axes.
    pub bias: Vector3<f64>,
    /// The covariance of (δθ, δβ): rad², rad²/s, rad²/s².
    pub covariance: Matrix6<f64>,
}

impl Estimate {
    /// Every number of it is finite, and so is their sum. A non-finite number makes the sum
    /// non-finite (an infinity stays one or meets its opposite in a NaN, and a NaN stays one),
    /// so one test of the sum checks them all, at a sixth of the cost of testing each (the
    /// filter asks at every propagation and correction). Finite numbers whose sum overflows
    /// (beyond 1.8e308) are refused too: no estimate of an attitude, a bias or their
    /// covariance comes near. The covariance is summed column by column first: six
    /// independent sums instead of one chain of 36 additions, each waiting on the last.
    pub fn is_finite(&self) -> bool {
        let q = self.attitude.scalar_first();
        let sum = (self.t + (q[0] + q[1]) + (q[2] + q[3]))
            + self.bias.sum()
            + self.covariance.column_sum().sum();
        sum.is_finite()
    }

    /// The 1σ of δθ about each body axis, rad.
    pub fn attitude_sigma(&self) -> Vector3<f64> {
        let p = &self.covariance;
        Vector3::new(p[(0, 0)].sqrt(), p[(1, 1)].sqrt(), p[(2, 2)].sqrt())
    }

    /// The 1σ of δβ about each body axis, rad/s.
    pub fn bias_sigma(&self) -> Vector3<f64> {
        let p = &self.covariance;
        Vector3::new(p[(3, 3)].sqrt(), p[(4, 4)].sqrt(), p[(5, 5)].sqrt())
    }

    /// The error state (δθ, δβ) of this estimate against the truth: `δθ` the rotation
    /// vector of `Λ̂⁻¹∘Λ` (body axes), `δβ = β − β̂`.
    pub fn error_against(&self, attitude: &Attitude, bias: &Vector3<f64>) -> Vector6<f64> {
        let dtheta = attitude.relative_to(&self.attitude).small_turn_vector();
        let dbeta = bias - self.bias;
        Vector6::new(dtheta.x, dtheta.y, dtheta.z, dbeta.x, dbeta.y, dbeta.z)
    }
}

/// Why the filter refused an input; the estimate is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MekfError {
    /// An input is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// A gyro sample that does not come after the estimate.
    #[error(
        "a gyro sample at t = {t} s does not follow the estimate at {now} s",
        t = Figure::of(.t),
        now = Figure::of(.now),
    )]
    NotAfter {
        /// The sample's time.
        t: f64,
        /// The estimate's.
        now: f64,
    },
    /// A tracker sample that describes a time after the estimate.
    #[error(
        "a tracker sample of t = {epoch} s is ahead of the estimate at {now} s",
        epoch = Figure::of(.epoch),
        now = Figure::of(.now),
    )]
    Ahead {
        /// The time it describes.
        epoch: f64,
        /// The estimate's.
        now: f64,
    },
    /// A tracker sample older than the gyro intervals the filter keeps.
    #[error(
        "a tracker sample of t = {epoch} s is older than the kept history (from {oldest} s)",
        epoch = Figure::of(.epoch),
        oldest = Figure::of(.oldest),
    )]
    TooOld {
        /// The time it describes.
        epoch: f64,
        /// The oldest time the filter can re-fly from.
        oldest: f64,
    },
    /// A tracker sample describing a time before one already applied: the filter re-flies
    /// from the last correction, not before it.
    #[error(
        "a tracker sample of t = {epoch} s is older than the one applied (of {applied} s)",
        epoch = Figure::of(.epoch),
        applied = Figure::of(.applied),
    )]
    OutOfOrder {
        /// The time it describes.
        epoch: f64,
        /// The time the last applied sample described.
        applied: f64,
    },
    /// The covariance or the innovation covariance is not positive definite.
    #[error("the {what} is not positive definite")]
    NotPositive {
        /// Which matrix.
        what: &'static str,
    },
    /// A filter resumed with more kept intervals than it keeps, or with one that is not
    /// finite or of no length.
    #[error("kept interval {index} cannot be resumed: {why}")]
    Kept {
        /// Its place, oldest first.
        index: usize,
        /// What is wrong with it.
        why: &'static str,
    },
}

/// One kept gyro interval: the estimate at its start, its length and the reading over it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The estimate at the interval's start (after any correction there).
    pub before: Estimate,
    /// Its length, s.
    pub duration: f64,
    /// The gyro's mean reading over it, rad/s.
    pub gyro: Vector3<f64>,
}

/// What a tracker update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    /// The innovation's normalised square `rᵀS⁻¹r` (χ² with 3 degrees of freedom for a
    /// consistent filter).
    pub nis: f64,
    /// The gyro intervals re-flown after it (0 for an on-time sample).
    pub reflown: usize,
}

/// The filter, keeping the last `N` gyro intervals for late tracker samples.
#[derive(Clone, Debug)]
pub struct Mekf<const N: usize = 16> {
    noise: GyroNoise,
    now: Estimate,
    history: [Option<Interval>; N],
    /// Where the next interval goes in `history` (a ring).
    next: usize,
    /// The epoch of the last tracker sample applied.
    applied: f64,
}

impl<const N: usize> Mekf<N> {
    /// A filter starting from `start`, whose covariance must be positive definite.
    pub fn new(noise: GyroNoise, start: Estimate) -> Result<Self, MekfError> {
        if !(noise.arw.is_finite() && noise.rrw.is_finite()) || noise.arw < 0.0 || noise.rrw < 0.0 {
            return Err(MekfError::NotFinite {
                what: "the gyro noise",
            });
        }
        let finite = start.t.is_finite()
            && start.bias.iter().all(|b| b.is_finite())
            && start.attitude.scalar_first().iter().all(|q| q.is_finite());
        if !finite {
            return Err(MekfError::NotFinite {
                what: "the initial estimate",
            });
        }
        if start.covariance.cholesky().is_none() {
            return Err(MekfError::NotPositive {
                what: "initial covariance",
            });
        }
        Ok(Self {
            noise,
            now: start,
            history: [None; N],
            next: 0,
            applied: f64::NEG_INFINITY,
        })
    }

    /// A diagonal initial covariance: `attitude_sigma` (rad) on each axis of δθ and
    /// `bias_sigma` (rad/s) on each of δβ.
    pub fn diagonal_covariance(attitude_sigma: f64, bias_sigma: f64) -> Matrix6<f64> {
        let (a, b) = (attitude_sigma.powi(2), bias_sigma.powi(2));
        Matrix6::from_diagonal(&Vector6::new(a, a, a, b, b, b))
    }

    /// The current estimate.
    #[inline]
    pub fn estimate(&self) -> &Estimate {
        &self.now
    }

    /// The gyro noise the filter assumes.
    pub fn noise(&self) -> GyroNoise {
        self.noise
    }

    /// The kept gyro intervals, oldest first: what a late tracker sample re-flies.
    pub fn kept(&self) -> impl Iterator<Item = &Interval> + '_ {
        let slots = N.max(1);
        (0..slots).filter_map(move |k| self.history.get((self.next + k) % slots)?.as_ref())
    }

    /// The epoch of the last tracker sample applied (−∞ before the first).
    pub fn applied(&self) -> f64 {
        self.applied
    }

    /// A filter carried on from another's [`Mekf::estimate`], [`Mekf::kept`] and
    /// [`Mekf::applied`] (an FMU state): from here on it gives the same numbers as the one it
    /// was read from. Refused like [`Mekf::new`], and for more than `N` intervals or one that
    /// is not finite or of no length.
    pub fn resume(
        noise: GyroNoise,
        now: Estimate,
        kept: impl IntoIterator<Item = Interval>,
        applied: f64,
    ) -> Result<Self, MekfError> {
        let mut filter = Self::new(noise, now)?;
        if applied.is_nan() || applied == f64::INFINITY {
            return Err(MekfError::NotFinite {
                what: "the last applied epoch",
            });
        }
        filter.applied = applied;
        for (index, interval) in kept.into_iter().enumerate() {
            let Some(slot) = filter.history.get_mut(index) else {
                return Err(MekfError::Kept {
                    index,
                    why: "the filter keeps fewer intervals",
                });
            };
            let finite = interval.before.is_finite()
                && interval.duration.is_finite()
                && interval.gyro.iter().all(|g| g.is_finite());
            if !finite || interval.duration <= 0.0 {
                return Err(MekfError::Kept {
                    index,
                    why: "it is not finite or has no length",
                });
            }
            *slot = Some(interval);
            filter.next = (index + 1) % N.max(1);
        }
        Ok(filter)
    }

    /// The body rate the estimate implies for a gyro reading: `ω̂ = ω̃ − β̂`.
    #[inline]
    pub fn rate(&self, gyro: &Vector3<f64>) -> Vector3<f64> {
        gyro - self.now.bias
    }

    /// Propagate to `t` with the gyro's mean rate over the interval since the estimate.
    pub fn propagate(&mut self, t: f64, gyro: &Vector3<f64>) -> Result<(), MekfError> {
        if !(t.is_finite() && gyro.as_slice().iter().all(|g| g.is_finite())) {
            return Err(MekfError::NotFinite {
                what: "the gyro sample",
            });
        }
        if t <= self.now.t {
            return Err(MekfError::NotAfter { t, now: self.now.t });
        }
        let interval = Interval {
            before: self.now,
            duration: t - self.now.t,
            gyro: *gyro,
        };
        // A reading so large that the turn or the covariance overflows leaves the filter as it
        // was (a finite reading of any physical rate never does).
        let next = fly(&self.noise, &self.now, gyro, interval.duration);
        if !next.is_finite() {
            return Err(MekfError::NotFinite {
                what: "the estimate propagated with the gyro sample",
            });
        }
        // `next` stays below N (the ring's arithmetic): `get_mut` never misses, and leaves the
        // flight build no panic path.
        if let Some(slot) = self.history.get_mut(self.next) {
            *slot = Some(interval);
        }
        self.next = (self.next + 1) % N.max(1);
        self.now = next;
        Ok(())
    }

    /// Update with a tracker sample: the attitude `measured`, describing time `epoch` (at most
    /// the estimate's time), with noise covariance `r` in body axes (rad²).
    pub fn update(
        &mut self,
        measured: &Attitude,
        epoch: f64,
        r: &Matrix3<f64>,
    ) -> Result<Update, MekfError> {
        let finite = epoch.is_finite()
            && r.as_slice().iter().all(|v| v.is_finite())
            && measured.scalar_first().iter().all(|q| q.is_finite());
        if !finite {
            return Err(MekfError::NotFinite {
                what: "the tracker sample",
            });
        }
        let slack = 1e-9 * (1.0 + self.now.t.abs());
        if epoch > self.now.t + slack {
            return Err(MekfError::Ahead {
                epoch,
                now: self.now.t,
            });
        }
        if epoch < self.applied {
            return Err(MekfError::OutOfOrder {
                epoch,
                applied: self.applied,
            });
        }
        if epoch >= self.now.t - slack {
            let (updated, nis) = correct(&self.now, measured, r)?;
            if !updated.is_finite() {
                return Err(MekfError::NotFinite {
                    what: "the estimate corrected by the tracker sample",
                });
            }
            self.now = updated;
            self.applied = epoch;
            return Ok(Update { nis, reflown: 0 });
        }
        // The interval that holds the epoch, searched from the newest back (a late sample is
        // most often in the last one or two).
        let slots = N.max(1);
        let mut holding = None;
        let mut oldest = self.now.t;
        for back in 1..=slots {
            let at = (self.next + slots - back) % slots;
            let Some(Some(i)) = self.history.get(at) else {
                break;
            };
            oldest = i.before.t;
            if i.before.t <= epoch {
                if epoch < i.before.t + i.duration {
                    holding = Some(at);
                }
                break;
            }
        }
        let Some(first) = holding else {
            return Err(MekfError::TooOld { epoch, oldest });
        };
        let interval = self
            .history
            .get(first)
            .copied()
            .flatten()
            .ok_or(MekfError::TooOld { epoch, oldest })?;
        let start = interval.before;
        let to_epoch = epoch - start.t;
        let at_epoch = if to_epoch > 0.0 {
            fly(&self.noise, &start, &interval.gyro, to_epoch)
        } else {
            start
        };
        let (updated, nis) = correct(&at_epoch, measured, r)?;
        if !updated.is_finite() {
            return Err(MekfError::NotFinite {
                what: "the estimate corrected by the tracker sample",
            });
        }
        // The holding interval becomes its part after the epoch, starting from the corrected
        // estimate: a later sample re-flies from there, with this correction in it.
        let rest = Interval {
            before: updated,
            duration: interval.duration - to_epoch,
            gyro: interval.gyro,
        };
        if let Some(slot) = self.history.get_mut(first) {
            *slot = Some(rest);
        }
        let mut estimate = fly(&self.noise, &updated, &rest.gyro, rest.duration);
        let mut reflown = 1;
        let mut at = (first + 1) % slots;
        while at != self.next {
            if let Some(Some(i)) = self.history.get_mut(at) {
                i.before = estimate;
                estimate = fly(&self.noise, &estimate, &i.gyro, i.duration);
                reflown += 1;
            }
            at = (at + 1) % slots;
        }
        // Re-flown intervals end where the originals did, up to rounding: keep the clock's.
        estimate.t = self.now.t;
        self.now = estimate;
        self.applied = epoch;
        Ok(Update { nis, reflown })
    }
}

#[cfg(test)]
mod tests;
