//! Integrators for fixed-size ODE states: classical fixed-step RK4, and the adaptive embedded
//! Dormand–Prince 5(4) pair with error control that lands exactly on a requested time.
//!
//! Landing exactly matters: control samples (zero-order-hold discontinuities in the input),
//! re-planning instants and regime switches are all ends of an [`DormandPrince::integrate`]
//! call, so no step ever straddles a discontinuity.

use nalgebra::SVector;
use thiserror::Error;

/// Why an adaptive integration stopped.
#[derive(Debug, Error, PartialEq)]
pub enum IntegrateError {
    #[error(
        "step size {h:.3e} s fell below the minimum at t = {t} s (error tolerance unreachable)"
    )]
    StepTooSmall { t: f64, h: f64 },
    #[error("more than {max} steps between t = {t0} s and t = {t1} s")]
    TooManySteps { max: u64, t0: f64, t1: f64 },
    #[error("the state became non-finite at t = {t} s")]
    NonFinite { t: f64 },
}

/// One classical Runge–Kutta step of size `h` from `(t, x)`.
#[inline]
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = f(t + h, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Counters of an adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// Adaptive Dormand–Prince 5(4) with FSAL, local extrapolation and a per-component mixed
/// absolute/relative error norm (the maximum over components).
#[derive(Clone, Debug)]
pub struct DormandPrince {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step, s.
    pub h_max: f64,
    /// Smallest step before giving up, s.
    pub h_min: f64,
    /// Step budget for one call.
    pub max_steps: u64,
    /// The step the controller proposes for the next call (carried across calls).
    h_next: Option<f64>,
    /// Totals over every call.
    pub stats: StepStats,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A21: f64 = 1.0 / 5.0;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights (also the seventh stage's coefficients: FSAL).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Fifth minus fourth order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl DormandPrince {
    /// An integrator with the given tolerances, no step limit but `h_max`.
    pub fn new(rtol: f64, atol: f64, h_max: f64) -> Self {
        Self {
            rtol,
            atol,
            h_max,
            h_min: 1e-12,
            max_steps: 10_000_000,
            h_next: None,
            stats: StepStats::default(),
        }
    }

    fn error_norm<const N: usize>(
        &self,
        err: &SVector<f64, N>,
        x0: &SVector<f64, N>,
        x1: &SVector<f64, N>,
    ) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..N {
            let scale = self.atol + self.rtol * x0[i].abs().max(x1[i].abs());
            worst = worst.max((err[i] / scale).abs());
        }
        worst
    }

    fn initial_step<const N: usize>(
        &self,
        f0: &SVector<f64, N>,
        x0: &SVector<f64, N>,
        span: f64,
    ) -> f64 {
        let zero = SVector::<f64, N>::zeros();
        let d0 = self.error_norm(x0, &zero, x0).max(1e-300);
        let d1 = self.error_norm(f0, &zero, x0).max(1e-300);
        let h = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h.min(span).min(self.h_max)
    }

    /// Integrate from `(t0, x0)` to exactly `t1 > t0`.
    pub fn integrate<const N: usize>(
        &mut self,
        f: &mut impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
    ) -> Result<SVector<f64, N>, IntegrateError> {
        let mut t = t0;
        let mut x = *x0;
        let mut k1 = f(t, &x);
        self.stats.evaluations += 1;
        let mut h = match self.h_next {
            Some(h) => h.min(self.h_max),
            None => self.initial_step(&k1, &x, t1 - t0),
        };
        let mut steps = 0u64;
        while t < t1 {
            if steps >= self.max_steps {
                return Err(IntegrateError::TooManySteps {
                    max: self.max_steps,
                    t0,
                    t1,
                });
            }
            steps += 1;
            let proposal = h;
            let last = t + h >= t1;
            let h_step = if last { t1 - t } else { h };
            let k2 = f(t + C[1] * h_step, &(x + k1 * (A21 * h_step)));
            let k3 = f(t + C[2] * h_step, &(x + (k1 * A3[0] + k2 * A3[1]) * h_step));
            let k4 = f(
                t + C[3] * h_step,
                &(x + (k1 * A4[0] + k2 * A4[1] + k3 * A4[2]) * h_step),
            );
            let k5 = f(
                t + C[4] * h_step,
                &(x + (k1 * A5[0] + k2 * A5[1] + k3 * A5[2] + k4 * A5[3]) * h_step),
            );
            let k6 = f(
                t + C[5] * h_step,
                &(x + (k1 * A6[0] + k2 * A6[1] + k3 * A6[2] + k4 * A6[3] + k5 * A6[4]) * h_step),
            );
            let x_new = x + (k1 * B[0] + k3 * B[2] + k4 * B[3] + k5 * B[4] + k6 * B[5]) * h_step;
            let k7 = f(t + h_step, &x_new);
            self.stats.evaluations += 6;
            let err =
                (k1 * E[0] + k3 * E[2] + k4 * E[3] + k5 * E[4] + k6 * E[5] + k7 * E[6]) * h_step;
            let norm = self.error_norm(&err, &x, &x_new);
            if !norm.is_finite() {
                if !x_new.iter().all(|v| v.is_finite()) && h_step <= self.h_min {
                    return Err(IntegrateError::NonFinite { t });
                }
                self.stats.rejected += 1;
                h = h_step * 0.1;
                continue;
            }
            let factor = if norm == 0.0 {
                5.0
            } else {
                (0.9 * norm.powf(-0.2)).clamp(0.2, 5.0)
            };
            if norm <= 1.0 {
                t = if last { t1 } else { t + h_step };
                x = x_new;
                k1 = k7;
                self.stats.accepted += 1;
                // A truncated final step says nothing about the natural step size.
                h = if last { proposal } else { h_step * factor }.min(self.h_max);
            } else {
                self.stats.rejected += 1;
                h = h_step * factor.min(1.0);
                if h < self.h_min {
                    return Err(IntegrateError::StepTooSmall { t, h });
                }
            }
        }
        self.h_next = Some(h);
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator x'' = −x: exact solution (cos t, −sin t).
    fn oscillator(_t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |n: usize| {
            let h = 10.0 / n as f64;
            let mut x = Vector2::new(1.0, 0.0);
            let mut f = oscillator;
            for k in 0..n {
                x = rk4_step(&mut f, k as f64 * h, &x, h);
            }
            (x - Vector2::new(10f64.cos(), -10f64.sin())).norm()
        };
        let ratio = err(200) / err(400);
        assert!((ratio - 16.0).abs() < 0.5, "error ratio {ratio}");
    }

    #[test]
    fn dopri_meets_tolerance_and_lands_exactly() {
        let mut dp = DormandPrince::new(1e-10, 1e-12, 1.0);
        let mut f = oscillator;
        let mut x = Vector2::new(1.0, 0.0);
        let mut t = 0.0;
        // Many short calls, as the runner makes them at control samples.
        for k in 1..=100 {
            let t1 = 0.1 * k as f64;
            x = dp.integrate(&mut f, t, &x, t1).unwrap();
            t = t1;
        }
        assert!((x - Vector2::new(10f64.cos(), -10f64.sin())).norm() < 1e-8);
        assert_eq!(t, 10.0);
        // Step-size memory across calls: far fewer than one rejected step per call.
        assert!(dp.stats.rejected < 10, "{:?}", dp.stats);
    }

    #[test]
    fn dopri_error_scales_with_tolerance() {
        let run = |tol: f64| {
            let mut dp = DormandPrince::new(tol, tol * 1e-2, 10.0);
            let mut f = oscillator;
            let x = dp
                .integrate(&mut f, 0.0, &Vector2::new(1.0, 0.0), 20.0)
                .unwrap();
            (
                (x - Vector2::new(20f64.cos(), -20f64.sin())).norm(),
                dp.stats.accepted,
            )
        };
        let (e1, n1) = run(1e-6);
        let (e2, n2) = run(1e-11);
        assert!(e2 < e1 * 1e-3, "{e1} {e2}");
        // Fifth order: 1e5 tighter tolerance costs about 10× the steps.
        let ratio = n2 as f64 / n1 as f64;
        assert!(ratio > 5.0 && ratio < 20.0, "step ratio {ratio}");
    }
}
