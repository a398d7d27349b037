//! A rate-integrating gyro: each sample is the mean body rate over the interval since the
//! previous one, with scale factor, bias and noise. Discrete model of the continuous one the
//! MEKF assumes (`lyra_controller::mekf`: `ω̃ = ω + β + η_v`, `β̇ = η_u`), over a sample
//! interval Δt (Farrenkopf's; Markley and Crassidis 2014, sec. 6.2.4):
//!
//! ```text
//! β_{k+1} = β_k + σ_u √Δt N_u,
//! ω̃_{k+1} = (I + S) ω̄ + (β_k + β_{k+1})/2 + √(σ_v²/Δt + σ_u² Δt/12) N_v,
//! ```
//!
//! with N_u, N_v standard normal per axis, S the diagonal scale-factor errors, and ω̄ the
//! constant body rate that carries the true attitude from the previous sample to this one (the
//! rotation vector of `Λ_k⁻¹∘Λ_{k+1}` over Δt: the mean rate up to coning, a term second order
//! in the rate's change). The bias mean and the extra `σ_u²Δt/12` make the interval's angle
//! error exactly that of the continuous model, so the Allan deviation is `σ(τ)² = σ_v²/τ +
//! σ_u² τ/3` (tested).

use super::{at_least, SensorError};
use lyra_controller::Attitude;
use nalgebra::Vector3;
use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use rand_distr::StandardNormal;

/// A gyro as a datasheet gives it, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroSpec {
    /// Samples per second.
    pub rate_hz: f64,
    /// Angle random walk σ_v, rad/√s.
    pub arw: f64,
    /// Rate random walk σ_u, rad/s/√s.
    pub rrw: f64,
    /// The bias at the start, rad/s, body axes.
    pub bias: Vector3<f64>,
    /// Scale-factor errors per axis (dimensionless: 100 ppm is 1e-4).
    pub scale_factor: Vector3<f64>,
}

/// One gyro with its noise stream and its bias's walk.
#[derive(Clone, Debug)]
pub struct Gyro {
    spec: GyroSpec,
    bias: Vector3<f64>,
    rng: Xoshiro256PlusPlus,
}

impl Gyro {
    /// A gyro of `spec` drawing its noise from `rng` (see [`super::stream`]).
    pub fn new(spec: GyroSpec, rng: Xoshiro256PlusPlus) -> Result<Self, SensorError> {
        at_least("gyro.rate_hz", spec.rate_hz, f64::MIN_POSITIVE)?;
        at_least("gyro.arw", spec.arw, 0.0)?;
        at_least("gyro.rrw", spec.rrw, 0.0)?;
        for (field, v) in [
            ("gyro.bias", spec.bias),
            ("gyro.scale_factor", spec.scale_factor),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(SensorError {
                    tracker: None,
                    field,
                    value: format!("{:?}", v.as_slice()),
                    why: "must be three finite numbers",
                });
            }
        }
        Ok(Self {
            bias: spec.bias,
            spec,
            rng,
        })
    }

    /// Seconds between samples.
    pub fn period(&self) -> f64 {
        1.0 / self.spec.rate_hz
    }

    /// The specification.
    pub fn spec(&self) -> &GyroSpec {
        &self.spec
    }

    /// The true bias now (after the last sample), rad/s.
    pub fn bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// Its noise stream as it stands.
    pub fn stream(&self) -> &Xoshiro256PlusPlus {
        &self.rng
    }

    /// Carry on with the true bias `bias` and the noise stream `rng` (a saved state's).
    pub fn restore(&mut self, bias: Vector3<f64>, rng: Xoshiro256PlusPlus) {
        self.bias = bias;
        self.rng = rng;
    }

    fn normal3(&mut self) -> Vector3<f64> {
        Vector3::new(
            self.rng.sample(StandardNormal),
            self.rng.sample(StandardNormal),
            self.rng.sample(StandardNormal),
        )
    }

    /// A reading of the body rate `w` at the start, before there is an interval to integrate
    /// over: the rate through the scale factor, the bias, and one sample's angle random walk.
    pub fn instantaneous(&mut self, w: &Vector3<f64>) -> Vector3<f64> {
        let sigma = self.spec.arw * self.spec.rate_hz.sqrt();
        w + self.spec.scale_factor.component_mul(w) + self.bias + self.normal3() * sigma
    }

    /// The sample over `dt` seconds in which the true attitude went from `from` to `to`.
    pub fn sample(&mut self, from: &Attitude, to: &Attitude, dt: f64) -> Vector3<f64> {
        let mean_rate = to.relative_to(from).small_turn_vector() / dt;
        let (v, u) = (self.spec.arw, self.spec.rrw);
        let walk = self.normal3() * (u * dt.sqrt());
        let before = self.bias;
        self.bias += walk;
        let noise = self.normal3() * (v * v / dt + u * u * dt / 12.0).sqrt();
        mean_rate
            + self.spec.scale_factor.component_mul(&mean_rate)
            + (before + self.bias) * 0.5
            + noise
    }
}
