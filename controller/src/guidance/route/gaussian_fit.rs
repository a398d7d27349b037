//! The waypoint route's interpolant: Gaussian radial basis functions of width w on the knots
//! p_k plus a linear trend,
//!
//! ```text
//! f(p) = Σ c_k exp(−½((p − p_k)/w)²) + a₀ + a₁ p,   with Σ c_k = Σ c_k p_k = 0,
//! ```
//!
//! fitted to the values f_i at the knots: the system `[Φ P; Pᵀ 0] [c; a] = [f; 0]`,
//! `Φ_ik = exp(−½((p_i − p_k)/w)²)`, `P = [1, p]`.
//!
//! A kernel term is exactly zero in f64 once its distance passes [`REACH`] widths (its
//! exponent is below −745, where exp underflows to 0), so on the sorted knots Φ is banded: row
//! i reaches only the knots within REACH widths of p_i. The fit solves Φ, which is symmetric
//! positive definite, by its factors L D Lᵀ kept within that envelope (no fill falls outside
//! it; without square roots, so that rounding in a badly conditioned Φ stops it only where a
//! pivot is exactly zero, as it would stop an LU), and the trend by its 2×2 Schur complement
//! `Pᵀ Φ⁻¹ P`: O(n b²) time and O(n b) memory
//! for b knots within reach of one, where a dense LU of the bordered system takes O(n³) and
//! O(n²) (10⁵ waypoints asked for 80 GB). [`Fit::value`] sums the knots within reach alone:
//! every term it leaves out is exactly zero, so it equals the sum over all knots bit for bit.
//! The tests hold the fit equal to the dense LU.

use crate::jet::Jet;

/// Widths past which a kernel term is exactly zero: exp(−½ · 39²) = exp(−760.5) underflows.
pub(super) const REACH: f64 = 39.0;

/// The interpolation system is singular or too ill-conditioned to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct IllConditioned;

/// Φ = L D Lᵀ: L unit lower triangular, row i held from column `first[i]` to the diagonal,
/// whose place holds D's entry.
pub(super) struct Factor {
    first: Vec<usize>,
    /// Where row i starts in `entries`.
    start: Vec<usize>,
    entries: Vec<f64>,
}

impl Factor {
    /// Factor Φ for `knots` (sorted, increasing) and `width`.
    pub(super) fn new(knots: &[f64], width: f64) -> Result<Self, IllConditioned> {
        let n = knots.len();
        let first: Vec<usize> = knots
            .iter()
            .map(|&p| knots.partition_point(|&k| k < p - REACH * width))
            .collect();
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for i in 0..n {
            start.push(start[i] + i + 1 - first[i]);
        }
        let entries = vec![0.0; start[n]];
        let mut l = Factor {
            first,
            start,
            entries,
        };
        for i in 0..n {
            for j in l.first[i]..=i {
                let d = (knots[i] - knots[j]) / width;
                let from = l.first[i].max(l.first[j]);
                let dot: f64 = (from..j)
                    .map(|k| l.at(i, k) * l.at(k, k) * l.at(j, k))
                    .sum();
                let s = (-0.5 * d * d).exp() - dot;
                let v = if j == i {
                    if !(s.is_finite() && s != 0.0) {
                        return Err(IllConditioned);
                    }
                    s
                } else {
                    s / l.at(j, j)
                };
                let at = l.start[i] + j - l.first[i];
                l.entries[at] = v;
            }
        }
        Ok(l)
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.entries[self.start[i] + j - self.first[i]]
    }

    /// Φ⁻¹ b.
    pub(super) fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let mut x = b.to_vec();
        for i in 0..n {
            let dot: f64 = (self.first[i]..i).map(|k| self.at(i, k) * x[k]).sum();
            x[i] -= dot;
        }
        for (i, xi) in x.iter_mut().enumerate() {
            *xi /= self.at(i, i);
        }
        for i in (0..n).rev() {
            for k in self.first[i]..i {
                x[k] -= self.at(i, k) * x[i];
            }
        }
        x
    }
}

/// One fitted function: the kernel coefficients c and the trend a₀ + a₁ p.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Fit {
    pub(super) kernel: Vec<f64>,
    pub(super) a0: f64,
    pub(super) a1: f64,
}

/// The fits of each of `values` (one value per knot each) on `knots` and `width`.
pub(super) fn fit<const N: usize>(
    knots: &[f64],
    width: f64,
    values: [&[f64]; N],
) -> Result<[Fit; N], IllConditioned> {
    let phi = Factor::new(knots, width)?;
    let ones = vec![1.0; knots.len()];
    let (u, v) = (phi.solve(&ones), phi.solve(knots));
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    // S = Pᵀ Φ⁻¹ P, symmetric: 1ᵀv = pᵀu.
    let (s00, s01, s11) = (dot(&ones, &u), dot(&ones, &v), dot(knots, &v));
    let det = s00 * s11 - s01 * s01;
    if !(det.is_finite() && det != 0.0) {
        return Err(IllConditioned);
    }
    let one = |f: &[f64]| -> Result<Fit, IllConditioned> {
        let z = phi.solve(f);
        let (r0, r1) = (dot(&ones, &z), dot(knots, &z));
        let a0 = (s11 * r0 - s01 * r1) / det;
        let a1 = (s00 * r1 - s01 * r0) / det;
        let kernel: Vec<f64> = (0..f.len()).map(|k| z[k] - u[k] * a0 - v[k] * a1).collect();
        if !(a0.is_finite() && a1.is_finite() && kernel.iter().all(|c| c.is_finite())) {
            return Err(IllConditioned);
        }
        Ok(Fit { kernel, a0, a1 })
    };
    let mut fits = Vec::with_capacity(N);
    for f in values {
        fits.push(one(f)?);
    }
    fits.try_into().map_err(|_| IllConditioned)
}

impl Fit {
    /// f(p) on `knots` and `width`: the trend and the kernel terms within [`REACH`] of p, in
    /// the knots' order.
    pub(super) fn value(&self, knots: &[f64], width: f64, p: Jet) -> Jet {
        let at = p.value();
        let lo = knots.partition_point(|&k| k < at - REACH * width);
        let hi = knots.partition_point(|&k| k <= at + REACH * width);
        let mut f = Jet::constant(self.a0) + p * self.a1;
        for (c, k) in self.kernel[lo..hi].iter().zip(&knots[lo..hi]) {
            let d = (p + (-k)) * (1.0 / width);
            f = f + (d * d * -0.5).exp() * *c;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The plain form: the bordered system, dense, by nalgebra's LU.
    fn dense(knots: &[f64], width: f64, f: &[f64]) -> Fit {
        let n = knots.len();
        let mut m = nalgebra::DMatrix::zeros(n + 2, n + 2);
        for i in 0..n {
            for k in 0..n {
                let d = (knots[i] - knots[k]) / width;
                m[(i, k)] = (-0.5 * d * d).exp();
            }
            m[(i, n)] = 1.0;
            m[(i, n + 1)] = knots[i];
            m[(n, i)] = 1.0;
            m[(n + 1, i)] = knots[i];
        }
        let mut rhs = nalgebra::DVector::zeros(n + 2);
        for i in 0..n {
            rhs[i] = f[i];
        }
        let x = m.lu().solve(&rhs).unwrap();
        Fit {
            kernel: x.rows(0, n).iter().copied().collect(),
            a0: x[n],
            a1: x[n + 1],
        }
    }

    /// The sum over every knot, as the dense form evaluates it.
    fn full_value(fit: &Fit, knots: &[f64], width: f64, p: Jet) -> Jet {
        let mut f = Jet::constant(fit.a0) + p * fit.a1;
        for (c, k) in fit.kernel.iter().zip(knots) {
            let d = (p + (-k)) * (1.0 / width);
            f = f + (d * d * -0.5).exp() * *c;
        }
        f
    }

    /// Increasing knots: the spacing 1e-3 jittered by ±`jitter` relative, and drifting by
    /// up to a factor `drift` either way; the width twice the mean spacing, as the route's.
    fn knots(n: usize, jitter: f64, drift: f64, rng: &mut impl RngExt) -> (Vec<f64>, f64) {
        let mut k = vec![0.0];
        let mut trend: f64 = 1e-3;
        for _ in 1..n {
            trend = (trend * rng.random_range(1.0 / 1.1..1.1)).clamp(1e-3 / drift, 1e-3 * drift);
            k.push(k.last().unwrap() + trend * rng.random_range(1.0 - jitter..1.0 + jitter));
        }
        let width = 2.0 * k[n - 1] / (n - 1) as f64;
        (k, width)
    }

    #[test]
    fn past_the_reach_a_kernel_term_is_exactly_zero() {
        assert_eq!((-0.5 * REACH * REACH).exp(), 0.0);
        let p = Jet::variable(0.3);
        let d = (p + (-0.3 - REACH * 1.0001)) * 1.0;
        let term = (d * d * -0.5).exp();
        assert!(term.0.iter().all(|x| *x == 0.0), "{term:?}");
    }

    /// Each fit's largest miss of the data at the knots, over the data's range.
    fn miss(c: &Fit, knots: &[f64], width: f64, f: &[f64], range: f64) -> f64 {
        knots
            .iter()
            .zip(f)
            .map(|(&p, &v)| (full_value(c, knots, width, Jet::constant(p)).value() - v).abs())
            .fold(0.0, f64::max)
            / range
    }

    fn data(knots: &[f64], rng: &mut impl RngExt) -> (Vec<f64>, f64) {
        let f: Vec<f64> = knots
            .iter()
            .map(|p| (40.0 * p).sin() + 3.0 * p + rng.random_range(-1e-3..1e-3))
            .collect();
        let range =
            f.iter().cloned().fold(f64::MIN, f64::max) - f.iter().cloned().fold(f64::MAX, f64::min);
        (f, range)
    }

    /// The banded fit against the dense LU on routes of 12 to 1000 evenly sampled knots (the
    /// longer ones banded: their rows reach about 80 knots): both reproduce the data at the
    /// knots to 1e-9 of its range, the two interpolants agree between the knots to 1e-8 of it
    /// (the system's condition number, about 2e8 at a width of two spacings, times f64's
    /// precision), and the windowed sum equals the full sum bit for bit.
    #[test]
    fn the_banded_fit_equals_the_dense_solve() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        for n in [12, 64, 200, 400, 1000] {
            let (knots, width) = knots(n, 0.1, 1.0, &mut rng);
            let (f, range) = data(&knots, &mut rng);
            let [banded] = fit(&knots, width, [&f[..]]).unwrap();
            let reference = dense(&knots, width, &f);
            for c in [&banded, &reference] {
                let m = miss(c, &knots, width, &f, range);
                assert!(m < 1e-9, "n {n}: misses the data by {m:e} of its range");
            }
            let mut apart: f64 = 0.0;
            for s in 0..1000 {
                let p = Jet::variable(knots[n - 1] * s as f64 / 999.0);
                let windowed = banded.value(&knots, width, p);
                let full = full_value(&banded, &knots, width, p);
                assert_eq!(windowed.0.map(f64::to_bits), full.0.map(f64::to_bits));
                let other = full_value(&reference, &knots, width, p).value();
                apart = apart.max((windowed.value() - other).abs() / range);
            }
            assert!(apart < 1e-8, "n {n}: {apart:e} of the range apart");
        }
    }

    /// Where the spacing drifts (by up to 2× from the mean, so the width spans up to four
    /// local spacings and Φ is far worse conditioned), the banded fit is solved wherever the
    /// dense one is, and misses the data at the knots by no more than ten times as much.
    #[test]
    fn on_drifting_knots_the_banded_fit_is_no_worse_than_the_dense_one() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(4);
        for n in [64, 200, 400] {
            let (knots, width) = knots(n, 0.1, 2.0, &mut rng);
            let (f, range) = data(&knots, &mut rng);
            let [banded] = fit(&knots, width, [&f[..]]).unwrap();
            let reference = dense(&knots, width, &f);
            let (b, d) = (
                miss(&banded, &knots, width, &f, range),
                miss(&reference, &knots, width, &f, range),
            );
            assert!(
                b <= 10.0 * d + 1e-12,
                "n {n}: banded misses {b:e}, dense {d:e}"
            );
        }
    }
}
