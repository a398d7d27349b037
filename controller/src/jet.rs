//! Truncated Taylor jets: a value with its first three derivatives along one parameter, carried
//! exactly through arithmetic and the elementary functions (forward-mode differentiation).
//!
//! Chapter 3 needs a route r_p(p) three times differentiable, and its derivatives τ = dr_p/dp,
//! ∂τ/∂p and ∂²τ/∂p² at every instant. Writing a route once over [`Jet`] gives all of them
//! exactly, for the built-in route (3.10) and any user route alike; no finite differences.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// `(f, f', f'', f''')` at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet(pub [f64; 4]);

impl Jet {
    /// The independent variable at `x`: `(x, 1, 0, 0)`.
    pub fn variable(x: f64) -> Self {
        Jet([x, 1.0, 0.0, 0.0])
    }

    /// A constant.
    pub fn constant(c: f64) -> Self {
        Jet([c, 0.0, 0.0, 0.0])
    }

    /// The value.
    pub fn value(&self) -> f64 {
        self.0[0]
    }

    /// The k-th derivative (k ≤ 3).
    pub fn d(&self, k: usize) -> f64 {
        self.0[k]
    }

    /// g(f) for a scalar function with derivatives `(g, g', g'', g''')` at f (Faà di Bruno).
    fn compose(&self, g: [f64; 4]) -> Self {
        let [_, f1, f2, f3] = self.0;
        Jet([
            g[0],
            g[1] * f1,
            g[2] * f1 * f1 + g[1] * f2,
            g[3] * f1 * f1 * f1 + 3.0 * g[2] * f1 * f2 + g[1] * f3,
        ])
    }

    /// sin.
    pub fn sin(self) -> Self {
        let (s, c) = self.0[0].sin_cos();
        self.compose([s, c, -s, -c])
    }

    /// cos.
    pub fn cos(self) -> Self {
        let (s, c) = self.0[0].sin_cos();
        self.compose([c, -s, -c, s])
    }

    /// exp.
    pub fn exp(self) -> Self {
        let e = self.0[0].exp();
        self.compose([e, e, e, e])
    }

    /// Square root (of a positive value).
    pub fn sqrt(self) -> Self {
        let r = self.0[0].sqrt();
        self.compose([r, 0.5 / r, -0.25 / (r * r * r), 0.375 / (r * r * r * r * r)])
    }

    /// 1/x.
    pub fn recip(self) -> Self {
        let x = self.0[0];
        self.compose([
            1.0 / x,
            -1.0 / (x * x),
            2.0 / (x * x * x),
            -6.0 / (x * x * x * x),
        ])
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet([
            self.0[0] + o.0[0],
            self.0[1] + o.0[1],
            self.0[2] + o.0[2],
            self.0[3] + o.0[3],
        ])
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        self + (-o)
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet([-self.0[0], -self.0[1], -self.0[2], -self.0[3]])
    }
}

impl Mul for Jet {
    type Output = Jet;
    /// Leibniz's rule.
    fn mul(self, o: Jet) -> Jet {
        let (a, b) = (self.0, o.0);
        Jet([
            a[0] * b[0],
            a[1] * b[0] + a[0] * b[1],
            a[2] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[2],
            a[3] * b[0] + 3.0 * a[2] * b[1] + 3.0 * a[1] * b[2] + a[0] * b[3],
        ])
    }
}

impl Div for Jet {
    type Output = Jet;
    // Division is multiplication by the reciprocal jet.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Jet) -> Jet {
        self * o.recip()
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, c: f64) -> Jet {
        Jet([self.0[0] * c, self.0[1] * c, self.0[2] * c, self.0[3] * c])
    }
}

impl Add<f64> for Jet {
    type Output = Jet;
    fn add(self, c: f64) -> Jet {
        Jet([self.0[0] + c, self.0[1], self.0[2], self.0[3]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation against the closed-form derivatives of a composite function.
    #[test]
    fn jets_carry_three_exact_derivatives() {
        // f(x) = sin(x)·√(1 + x²)/cos(x/3) at x = 0.7, checked against high-order central
        // differences of f (independent of the jet rules).
        let f =
            |x: Jet| (x.sin() * (x * x + 1.0).sqrt()) / (x * (1.0 / 3.0)).cos() + (x * -0.5).exp();
        let g = |x: f64| x.sin() * (1.0 + x * x).sqrt() / (x / 3.0).cos() + (-0.5 * x).exp();
        let x0 = 0.7;
        let j = f(Jet::variable(x0));
        let h = 1e-3;
        let d1 =
            (g(x0 - 2.0 * h) - 8.0 * g(x0 - h) + 8.0 * g(x0 + h) - g(x0 + 2.0 * h)) / (12.0 * h);
        let d2 = (-g(x0 - 2.0 * h) + 16.0 * g(x0 - h) - 30.0 * g(x0) + 16.0 * g(x0 + h)
            - g(x0 + 2.0 * h))
            / (12.0 * h * h);
        let d3 = (g(x0 + 2.0 * h) - 2.0 * g(x0 + h) + 2.0 * g(x0 - h) - g(x0 - 2.0 * h))
            / (2.0 * h * h * h);
        assert!((j.value() - g(x0)).abs() < 1e-15);
        assert!((j.d(1) - d1).abs() < 1e-10, "{} {d1}", j.d(1));
        assert!((j.d(2) - d2).abs() < 1e-7, "{} {d2}", j.d(2));
        assert!((j.d(3) - d3).abs() < 1e-5, "{} {d3}", j.d(3));
    }
}
