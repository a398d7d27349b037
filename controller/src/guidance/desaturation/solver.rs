//! The solar-regime problem (4.9) and its solutions: exact (Appendix A) and approximate (4.11).
//!
//! Minimise `F(φ, ψ, θ) = f sin(φ+ψ) + θ(g sin φ − h sin ψ)` over ψ, φ and |θ| ≤ θ_max.
//!
//! F is linear in θ, so the optimum lies on |θ| = θ_max, and `F(φ, ψ, −θ) = F(φ+π, ψ+π, θ)`,
//! so θ = θ_max suffices. For a fixed ψ the φ-part is `A sin φ + B cos φ` with
//! `A = f cos ψ + θg`, `B = f sin ψ`, whose minimum `−√(A² + B²)` is at `φ = −π/2 − atan2(B, A)`.
//! That leaves one variable:
//!
//! ```text
//! G(ψ) = −√(f² + 2fθg cos ψ + θ²g²) − θh sin ψ.
//! ```
//!
//! The stationary points of F satisfy `g cos φ = −h cos ψ` and `f cos(φ+ψ) = θh cos ψ`;
//! eliminating φ (the x⁴ terms cancel) leaves, with x = cos ψ, the cubic (A.5) multiplied
//! through by `−2h²θ g f` so that no coefficient divides by a parameter that may vanish:
//!
//! ```text
//! P(x) = −2θh²gf x³ − (g²f² + h²f² + θ²h²g²) x² + g²f² = 0.
//! ```
//!
//! P(0) ≥ 0 and P(1) + P(−1) ≤ 0, so a root with |x| ≤ 1 always exists (A.5's claim). Each root
//! gives ψ = ±arccos x; with φ chosen optimally per ψ this covers the 4 (φ, ψ) candidates per
//! root of Appendix A. The degenerate rows of table A.1 (f, g or h zero, and the corner
//! `|f| = θ|g|` where √ is not smooth) put the optimum at ψ ∈ {0, ±π/2, π}, which are always
//! added as candidates. Every candidate is polished by Newton's method on G′ (kept only if G
//! falls), and the global minimum is taken.

use crate::figure::Figure;
use core::f64::consts::{FRAC_PI_2, PI};
use thiserror::Error;

/// The coefficients of (4.9) and the Sun-angle limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// f, the coefficient of sin(φ+ψ) (N·m·N·m·s for the solar regime).
    pub f: f64,
    /// g, the coefficient of θ sin φ.
    pub g: f64,
    /// h, the coefficient of −θ sin ψ.
    pub h: f64,
    /// θ_max, rad, in (0, π/2).
    pub theta_max: f64,
}

/// A solution: Euler 3-1-3 angles (ψ, θ, φ), rad, and the objective there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// φ, rad, in (−π, π].
    pub phi: f64,
    /// ψ, rad, in (−π, π].
    pub psi: f64,
    /// θ, rad.
    pub theta: f64,
    /// `f sin(φ+ψ) + θ(g sin φ − h sin ψ)` at these angles.
    pub value: f64,
}

/// A refused problem.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ProblemError {
    /// A coefficient is NaN or infinite.
    #[error(
        "{field} = {value} must be finite",
        value = Figure::of(.value),
    )]
    NotFinite {
        /// Which coefficient.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// θ_max outside (0, π/2).
    #[error(
        "theta_max = {v0} rad ({deg}°) must be in (0°, 90°)",
        deg = .0.to_degrees(),
        v0 = Figure::of(.0),
    )]
    ThetaMax(f64),
}

/// The objective of (4.9).
pub fn objective(f: f64, g: f64, h: f64, phi: f64, psi: f64, theta: f64) -> f64 {
    f * (phi + psi).sin() + theta * (g * phi.sin() - h * psi.sin())
}

fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

impl Problem {
    /// A checked problem.
    pub fn new(f: f64, g: f64, h: f64, theta_max: f64) -> Result<Self, ProblemError> {
        for (field, value) in [("f", f), ("g", g), ("h", h)] {
            if !value.is_finite() {
                return Err(ProblemError::NotFinite { field, value });
            }
        }
        if !(theta_max > 0.0 && theta_max < FRAC_PI_2) {
            return Err(ProblemError::ThetaMax(theta_max));
        }
        Ok(Self { f, g, h, theta_max })
    }

    /// The objective at (φ, ψ, θ).
    pub fn value(&self, phi: f64, psi: f64, theta: f64) -> f64 {
        objective(self.f, self.g, self.h, phi, psi, theta)
    }

    fn best_phi(&self, psi: f64) -> f64 {
        let theta = self.theta_max;
        let a = self.f * psi.cos() + theta * self.g;
        let b = self.f * psi.sin();
        if a == 0.0 && b == 0.0 {
            0.0
        } else {
            -FRAC_PI_2 - b.atan2(a)
        }
    }

    /// G(ψ) and its first two derivatives.
    fn reduced(&self, psi: f64) -> (f64, f64, f64) {
        let (f, g, h, t) = (self.f, self.g, self.h, self.theta_max);
        let (s, c) = psi.sin_cos();
        let q = (f * f + 2.0 * f * t * g * c + t * t * g * g).max(0.0);
        let r = q.sqrt();
        let value = -r - t * h * s;
        if r < 1e-300 {
            return (value, 0.0, 0.0);
        }
        // d√q/dψ = −fθg s / r; d²√q/dψ² = −fθg c / r − (fθg s)² / r³.
        let k = f * t * g;
        let d1 = k * s / r - t * h * c;
        let d2 = k * c / r + (k * s).powi(2) / (r * r * r) + t * h * s;
        (value, d1, d2)
    }

    /// The real roots of P(x) in [−1, 1], by bisection on its monotone pieces (exact to
    /// rounding whatever the conditioning of the coefficients).
    fn cubic_roots(&self) -> Vec<f64> {
        let (f, g, h, t) = (self.f, self.g, self.h, self.theta_max);
        let c3 = -2.0 * t * h * h * g * f;
        let c2 = -(g * g * f * f + h * h * f * f + t * t * h * h * g * g);
        let c0 = g * g * f * f;
        let p = |x: f64| (c3 * x + c2) * x * x + c0;
        let mut knots = vec![-1.0, 1.0, 0.0];
        if c3 != 0.0 {
            let x = -2.0 * c2 / (3.0 * c3);
            if x.abs() < 1.0 {
                knots.push(x);
            }
        }
        knots.sort_by(f64::total_cmp);
        let mut roots = Vec::new();
        for w in knots.windows(2) {
            let (mut lo, mut hi) = (w[0], w[1]);
            let (plo, phi) = (p(lo), p(hi));
            if plo == 0.0 {
                roots.push(lo);
            }
            if plo * phi >= 0.0 {
                continue;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (p(mid) < 0.0) == (plo < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        if p(1.0) == 0.0 {
            roots.push(1.0);
        }
        roots
    }

    /// The exact solution (Appendix A): the global minimum over every candidate.
    pub fn solve_exact(&self) -> Solution {
        let mut candidates = vec![0.0, FRAC_PI_2, PI, -FRAC_PI_2];
        for x in self.cubic_roots() {
            let psi = x.clamp(-1.0, 1.0).acos();
            candidates.push(psi);
            candidates.push(-psi);
        }
        let mut best: Option<(f64, f64)> = None;
        for psi0 in candidates {
            let mut psi = psi0;
            let (mut value, _, _) = self.reduced(psi);
            for _ in 0..8 {
                let (_, d1, d2) = self.reduced(psi);
                if d2 <= 0.0 || d1 == 0.0 {
                    break;
                }
                let next = psi - d1 / d2;
                let (v, _, _) = self.reduced(next);
                if v < value {
                    psi = next;
                    value = v;
                } else {
                    break;
                }
            }
            if best.is_none_or(|(v, _)| value < v) {
                best = Some((value, psi));
            }
        }
        let (_, psi) = best.expect("candidates are never empty");
        let phi = self.best_phi(psi);
        let (phi, psi) = (wrap(phi), wrap(psi));
        Solution {
            phi,
            psi,
            theta: self.theta_max,
            value: self.value(phi, psi, self.theta_max),
        }
    }

    /// The approximate solution (4.11)–(4.12): `ψ = −π/2 − γ0`, `θ = θ_max`,
    /// `φ = (1 − sign f)π/2 + γ0`, with `sin γ0 = −g sign f/√(g²+h²)`, `cos γ0 = −h/√(g²+h²)`
    /// (γ0 = 0 when g = h = 0; sign 0 = +1). Its value is `−|f| − θ_max√(g²+h²)`.
    pub fn solve_approx(&self) -> Solution {
        let (f, g, h) = (self.f, self.g, self.h);
        let gamma0 = if g == 0.0 && h == 0.0 {
            0.0
        } else {
            (-g * sign(f)).atan2(-h)
        };
        let psi = wrap(-FRAC_PI_2 - gamma0);
        let phi = wrap((1.0 - sign(f)) * FRAC_PI_2 + gamma0);
        Solution {
            phi,
            psi,
            theta: self.theta_max,
            value: self.value(phi, psi, self.theta_max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over a uniform (φ, ψ) grid of n × n at θ = ±θ_max, with sin tabulated so
    /// that sin(φ+ψ) is an index sum.
    fn grid_minimum(p: &Problem, n: usize) -> f64 {
        let table: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * i as f64 / n as f64).sin())
            .collect();
        let mut best = f64::MAX;
        for theta in [p.theta_max, -p.theta_max] {
            for i in 0..n {
                let gi = theta * p.g * table[i];
                for j in 0..n {
                    let v = p.f * table[(i + j) % n] + gi - theta * p.h * table[j];
                    best = best.min(v);
                }
            }
        }
        best
    }

    /// 10,000 random problems, a fifth of them degenerate (every row of table A.1: f, g, h
    /// zero alone or together, and |f| = θ|g|): the exact value is at or below a 360 × 360
    /// brute-force grid's minimum (to 1e-9 relative), the approximate value is
    /// `−|f| − θ_max√(g²+h²)`, and exact/approximate lies in [1, √2].
    #[test]
    fn exact_solution_beats_brute_force_and_approximation_is_within_sqrt2() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst_ratio: f64 = 1.0;
        let mut degenerate = 0;
        for case in 0..10_000 {
            let theta_max = (0.5 + 60.0 * uniform()).to_radians();
            let scale = 10f64.powf(-6.0 + 8.0 * uniform());
            let mut c = [0.0; 3];
            for v in &mut c {
                *v = scale * (2.0 * uniform() - 1.0);
            }
            if case % 5 == 0 {
                degenerate += 1;
                match (case / 5) % 8 {
                    0 => c[0] = 0.0,
                    1 => c[1] = 0.0,
                    2 => c[2] = 0.0,
                    3 => (c[0], c[1]) = (0.0, 0.0),
                    4 => (c[0], c[2]) = (0.0, 0.0),
                    5 => (c[1], c[2]) = (0.0, 0.0),
                    6 => c = [0.0; 3],
                    _ => c[0] = theta_max * c[1].abs() * if uniform() < 0.5 { -1.0 } else { 1.0 },
                }
            }
            let p = Problem::new(c[0], c[1], c[2], theta_max).unwrap();
            let exact = p.solve_exact();
            let approx = p.solve_approx();
            let grid = grid_minimum(&p, 360);
            let tol = 1e-9 * grid.abs().max(scale * 1e-3);
            assert!(
                exact.value <= grid + tol,
                "case {case} {p:?}: exact {exact:?} above the grid's {grid}"
            );
            assert!(
                (exact.value - p.value(exact.phi, exact.psi, exact.theta)).abs() <= 1e-15 * scale
            );
            let formula = -p.f.abs() - theta_max * p.g.hypot(p.h);
            assert!(
                (approx.value - formula).abs() <= 1e-12 * scale,
                "case {case} {p:?}: {approx:?} vs {formula}"
            );
            assert!(approx.value <= 0.0 && exact.value <= approx.value + 1e-15 * scale);
            if approx.value < 0.0 {
                let ratio = exact.value / approx.value;
                assert!(
                    (1.0 - 1e-12..=2f64.sqrt() + 1e-12).contains(&ratio),
                    "case {case}: {ratio}"
                );
                worst_ratio = worst_ratio.max(ratio);
            } else {
                assert_eq!(exact.value, 0.0);
            }
        }
        assert_eq!(degenerate, 2000);
        println!("10,000 problems: exact/approximate at most {worst_ratio:.4} (bound √2 = 1.4142)");
    }

    /// The (A.5) cubic as the digest prints it has the roots of [`Problem::cubic_roots`]'s
    /// division-free form (a check of the algebra, where f, g, h, θ are all non-zero).
    #[test]
    fn cubic_is_the_digests_a5() {
        let p = Problem::new(0.7, -1.3, 0.4, 0.2).unwrap();
        let (f, g, h, t) = (p.f, p.g, p.h, p.theta_max);
        let a5 = |x: f64| {
            x * x * x + 0.5 * x * x * (g * t / f + f / (g * t) + f * g / (h * h * t))
                - f * g / (2.0 * h * h * t)
        };
        let roots = p.cubic_roots();
        assert!(!roots.is_empty());
        for x in roots {
            assert!(a5(x).abs() < 1e-12, "{x}: {}", a5(x));
        }
    }

    #[test]
    fn bad_problems_are_refused() {
        assert!(matches!(
            Problem::new(f64::NAN, 0.0, 0.0, 0.1),
            Err(ProblemError::NotFinite { field: "f", .. })
        ));
        assert_eq!(
            Problem::new(1.0, 0.0, 0.0, 0.0),
            Err(ProblemError::ThetaMax(0.0))
        );
        assert!(Problem::new(1.0, 0.0, 0.0, FRAC_PI_2).is_err());
        assert!(Problem::new(1.0, 0.0, 0.0, -0.1).is_err());
    }
}
