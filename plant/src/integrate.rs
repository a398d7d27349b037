//! Integrators for fixed-size ODE states: classical fixed-step RK4, and the adaptive embedded
//! Dormand–Prince 5(4) pair with error control that lands exactly on a requested time.
//!
//! Landing exactly matters: control samples (zero-order-hold discontinuities in the input),
//! re-planning instants and regime switches are all ends of an [`DormandPrince::integrate`]
//! call, so no step ever straddles a discontinuity.

use lyra_controller::figure::Figure;
use nalgebra::SVector;
use thiserror::Error;

/// Why an adaptive integration stopped.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum IntegrateError {
    #[error(
        "step size {h:.3e} s fell below the minimum at t = {t} s (error tolerance unreachable)",
        t = Figure::of(.t),
    )]
    StepTooSmall { t: f64, h: f64 },
    #[error(
        "more than {max} steps between t = {t0} s and t = {t1} s",
        t0 = Figure::of(.t0),
        t1 = Figure::of(.t1),
    )]
    TooManySteps { max: u64, t0: f64, t1: f64 },
    #[error(
        "the state became non-finite at t = {t} s",
        t = Figure::of(.t),
    )]
    NonFinite { t: f64 },
}

/// One classical Runge–Kutta step of size `h` from `(t, x)`.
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

/// One accepted step: its ends and the derivatives there (the pair is FSAL, so both come
/// free with the step).
#[derive(Clone, Copy, Debug)]
pub struct Step<const N: usize> {
    /// Start time, s.
    pub t0: f64,
    /// State at the start.
    pub x0: SVector<f64, N>,
    /// Derivative at the start.
    pub f0: SVector<f64, N>,
    /// End time, s.
    pub t1: f64,
    /// State at the end.
    pub x1: SVector<f64, N>,
    /// Derivative at the end.
    pub f1: SVector<f64, N>,
}

impl<const N: usize> Step<N> {
    /// The state at `t` in [t0, t1] by the cubic Hermite interpolant through both ends and
    /// their derivatives (dense output). With θ = (t − t0)/h:
    /// x(θ) = (2θ³ − 3θ² + 1) x0 + (θ³ − 2θ² + θ) h f0 + (3θ² − 2θ³) x1 + (θ³ − θ²) h f1,
    /// which matches x and ẋ at both ends, so its error is O(h⁴) (third order), and which
    /// is x1 exactly at θ = 1.
    pub fn interpolate(&self, t: f64) -> SVector<f64, N> {
        let h = self.t1 - self.t0;
        if t >= self.t1 || h <= 0.0 {
            return self.x1;
        }
        let th = (t - self.t0) / h;
        let (th2, th3) = (th * th, th * th * th);
        self.x0 * (2.0 * th3 - 3.0 * th2 + 1.0)
            + self.f0 * ((th3 - 2.0 * th2 + th) * h)
            + self.x1 * (3.0 * th2 - 2.0 * th3)
            + self.f1 * ((th3 - th2) * h)
    }
}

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
        self.integrate_observed(f, t0, x0, t1, &mut |_| {})
    }

    /// [`Self::integrate`], handing every accepted step to `on_step`, in order.
    pub fn integrate_observed<const N: usize>(
        &mut self,
        f: &mut impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
        on_step: &mut impl FnMut(&Step<N>),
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
                let t_new = if last { t1 } else { t + h_step };
                on_step(&Step {
                    t0: t,
                    x0: x,
                    f0: k1,
                    t1: t_new,
                    x1: x_new,
                    f1: k7,
                });
                t = t_new;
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

    /// The dense output is third order: halving the step divides its worst error over a
    /// step by about 2⁴ = 16 (the interpolant's error term is h⁴ x⁗/384 at its worst).
    #[test]
    fn dense_output_is_third_order_and_exact_at_the_ends() {
        let worst = |h: f64| {
            let exact = |t: f64| Vector2::new(t.cos(), -t.sin());
            let step = Step {
                t0: 0.3,
                x0: exact(0.3),
                f0: oscillator(0.3, &exact(0.3)),
                t1: 0.3 + h,
                x1: exact(0.3 + h),
                f1: oscillator(0.3 + h, &exact(0.3 + h)),
            };
            assert_eq!(step.interpolate(0.3 + h), step.x1);
            assert!((step.interpolate(0.3) - step.x0).norm() < 1e-15);
            (1..100)
                .map(|i| {
                    let t = 0.3 + h * i as f64 / 100.0;
                    (step.interpolate(t) - exact(t)).norm()
                })
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (worst(0.2), worst(0.1));
        let ratio = e1 / e2;
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
        // The bound h⁴ max|x⁗| / 384 with |x⁗| ≤ 1 for the unit oscillator.
        assert!(e1 <= 0.2f64.powi(4) / 384.0 * 1.001, "{e1}");
    }

    /// The observed integration hands over every accepted step, end to end, and lands where
    /// the plain one does.
    #[test]
    fn observed_steps_tile_the_interval() {
        let mut f = oscillator;
        let x0 = Vector2::new(1.0, 0.0);
        let plain = DormandPrince::new(1e-9, 1e-12, 1.0)
            .integrate(&mut f, 0.0, &x0, 7.0)
            .unwrap();
        let mut dp = DormandPrince::new(1e-9, 1e-12, 1.0);
        let mut steps: Vec<Step<2>> = Vec::new();
        let x = dp
            .integrate_observed(&mut f, 0.0, &x0, 7.0, &mut |s| steps.push(*s))
            .unwrap();
        assert_eq!(x, plain);
        assert_eq!(steps.len() as u64, dp.stats.accepted);
        assert_eq!(steps[0].t0, 0.0);
        assert_eq!(steps.last().unwrap().t1, 7.0);
        for pair in steps.windows(2) {
            assert_eq!(pair[0].t1, pair[1].t0);
            assert_eq!(pair[0].x1, pair[1].x0);
        }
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
