//! Closed-form accuracy under an unmodelled bounded disturbance (sec. 1.5–1.6) and the inverse
//! problem: the smallest gains that meet an accuracy requirement.
//!
//! For small errors each axis of the DCM loop is `J_ii α̈ + k_ω α̇ + 2k_a α = M_dist` (the
//! quaternion law is the same with `k_a = k_q/4`). With `|M_dist| ≤ M_max`, the worst error is
//! `M_max ∫₀^∞ |g|` for the impulse response g of position (attitude bound) or of rate (rate
//! bound), reached by the bang-bang disturbance `M_max sign g(T − t)`. With
//! `D_i = k_ω² − 8 k_a J_ii` the integrals have the closed forms of the digest's table
//! (errata 3 applied: no stray factor 2 in the underdamped rate bound). The tests integrate the
//! analytic impulse response numerically to check every case.

mod delayed;
mod held;
mod held_design;
mod held_noise;
mod knowledge;

use crate::figure::Figure;
use crate::three_axis::ThreeAxisLaw;
pub use delayed::DelayedNorms;
pub use held::HeldNorms;
pub use held_design::{held_design, HeldDesign, HeldDesignError};
pub use knowledge::AxisKnowledge;
use thiserror::Error;

/// One axis of the linearised loop `J α̈ + k_ω α̇ + 2 k_a α = M`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisLoop {
    /// J_ii, kg·m².
    pub inertia: f64,
    /// DCM attitude gain k_a, N·m (k_q/4 for the quaternion law).
    pub k_a: f64,
    /// Rate gain k_ω, N·m·s.
    pub k_w: f64,
}

/// The damping regime of one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Damping {
    /// D > 0.
    Over,
    /// D = 0 (within 1e-9 of k_ω² relative).
    Critical,
    /// D < 0.
    Under,
}

impl Damping {
    /// "over", "critical" or "under", as the tools print it.
    pub fn name(self) -> &'static str {
        match self {
            Damping::Over => "over",
            Damping::Critical => "critical",
            Damping::Under => "under",
        }
    }
}

fn coth(x: f64) -> f64 {
    1.0 / x.tanh()
}

impl AxisLoop {
    /// `D = k_ω² − 8 k_a J`.
    pub fn discriminant(&self) -> f64 {
        self.k_w * self.k_w - 8.0 * self.k_a * self.inertia
    }

    /// Which row of the table applies.
    pub fn damping(&self) -> Damping {
        let d = self.discriminant();
        if d.abs() <= 1e-9 * self.k_w * self.k_w {
            Damping::Critical
        } else if d > 0.0 {
            Damping::Over
        } else {
            Damping::Under
        }
    }

    /// Bound on |δα| (rad) for |M_dist| ≤ `m_max` (N·m).
    pub fn attitude_bound(&self, m_max: f64) -> f64 {
        let base = m_max / (2.0 * self.k_a);
        match self.damping() {
            Damping::Over | Damping::Critical => base,
            Damping::Under => {
                let sq = (-self.discriminant()).sqrt();
                base * coth(core::f64::consts::PI * self.k_w / (2.0 * sq))
            }
        }
    }

    /// Bound on |δω| (rad/s) for |M_dist| ≤ `m_max` (N·m).
    pub fn rate_bound(&self, m_max: f64) -> f64 {
        let (j, ka, kw) = (self.inertia, self.k_a, self.k_w);
        match self.damping() {
            Damping::Critical => 4.0 * m_max / (core::f64::consts::E * kw),
            Damping::Over => {
                let sd = self.discriminant().sqrt();
                2.0 * m_max / (2.0 * j * ka).sqrt() * ((kw + sd) / (kw - sd)).powf(-kw / (2.0 * sd))
            }
            Damping::Under => {
                let sq = (-self.discriminant()).sqrt();
                m_max / (2.0 * j * ka).sqrt()
                    * (-kw / sq * (kw / (8.0 * ka * j).sqrt()).acos()).exp()
                    * (1.0 + coth(core::f64::consts::PI * kw / (2.0 * sq)))
            }
        }
    }

    /// Impulse response of the loop to a unit torque impulse at t = 0: `(g(t), ġ(t))`, in rad/(N·m·s)
    /// and rad/(N·m·s²).
    pub fn impulse_response(&self, t: f64) -> (f64, f64) {
        let j = self.inertia;
        let c = self.k_w / (2.0 * j);
        match self.damping() {
            Damping::Critical => {
                let e = (-c * t).exp();
                (t * e / j, (1.0 - c * t) * e / j)
            }
            Damping::Over => {
                let r = self.discriminant().sqrt() / (2.0 * j);
                let (s1, s2) = (-c + r, -c - r);
                let (e1, e2) = ((s1 * t).exp(), (s2 * t).exp());
                (
                    (e1 - e2) / (2.0 * r * j),
                    (s1 * e1 - s2 * e2) / (2.0 * r * j),
                )
            }
            Damping::Under => {
                let wd = (-self.discriminant()).sqrt() / (2.0 * j);
                let e = (-c * t).exp();
                let (s, co) = (wd * t).sin_cos();
                (e * s / (j * wd), e * (wd * co - c * s) / (j * wd))
            }
        }
    }

    /// Time by which the impulse response has decayed below 1e-12 of its scale, s.
    pub fn settling_horizon(&self) -> f64 {
        let c = self.k_w / (2.0 * self.inertia);
        let slowest = match self.damping() {
            Damping::Over => c - self.discriminant().sqrt() / (2.0 * self.inertia),
            _ => c,
        };
        28.0 / slowest
    }
}

/// A three-axis law's gains as the DCM loop's (k_a, k_ω), N·m and N·m·s: the quaternion
/// law's k_q is 4k_a, and the MRP law's K σ with σ ≈ θ/4 gives k_a = K/8 (its P is k_ω).
pub fn dcm_gains(law: &ThreeAxisLaw) -> (f64, f64) {
    match *law {
        ThreeAxisLaw::Dcm { k_a, k_w } => (k_a, k_w),
        ThreeAxisLaw::Quaternion { k_q, k_w, .. } => (k_q / 4.0, k_w),
        ThreeAxisLaw::Mrp { k, p } => (k / 8.0, p),
    }
}

/// Per-axis bounds for a diagonal inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// |δα_i| bound, rad.
    pub attitude_rad: [f64; 3],
    /// |δω_i| bound, rad/s.
    pub rate_rad_s: [f64; 3],
}

/// The bounds for principal inertias `inertia` (kg·m²), DCM gains `k_a`, `k_w` and each axis's
/// disturbance bound `m_max[i]` (N·m). For the quaternion law pass `k_a = k_q/4`.
pub fn bounds(inertia: [f64; 3], k_a: f64, k_w: f64, m_max: [f64; 3]) -> Bounds {
    let axis = |i: usize| AxisLoop {
        inertia: inertia[i],
        k_a,
        k_w,
    };
    Bounds {
        attitude_rad: core::array::from_fn(|i| axis(i).attitude_bound(m_max[i])),
        rate_rad_s: core::array::from_fn(|i| axis(i).rate_bound(m_max[i])),
    }
}

/// Gains found by [`design`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    /// DCM attitude gain, N·m.
    pub k_a: f64,
    /// The equivalent quaternion gain `k_q = 4 k_a`, N·m.
    pub k_q: f64,
    /// Rate gain, N·m·s.
    pub k_w: f64,
    /// The bounds these gains achieve.
    pub bounds: Bounds,
}

/// Why no design was returned.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum DesignError {
    #[error(
        "{field} = {value} must be finite and positive",
        value = Figure::of(.value),
    )]
    NotPositive { field: &'static str, value: f64 },
    #[error(
        "{field} = {value} must be finite and zero or more",
        value = Figure::of(.value),
    )]
    NotNonNegative { field: &'static str, value: f64 },
}

/// The first of `values` that is not finite and positive, as the error naming it.
fn check_positive(values: &[(&'static str, f64)]) -> Result<(), DesignError> {
    match values
        .iter()
        .find(|(_, value)| !(value.is_finite() && *value > 0.0))
    {
        Some(&(field, value)) => Err(DesignError::NotPositive { field, value }),
        None => Ok(()),
    }
}

/// A design's inertias and requirements, each finite and positive, and its disturbance bounds:
/// each finite and zero or more (an axis nothing disturbs has none), the largest positive.
fn check_requirement(
    inertia: [f64; 3],
    m_max: [f64; 3],
    attitude_rad: f64,
    rate_rad_s: f64,
) -> Result<(), DesignError> {
    for (field, value) in ["m_max[0]", "m_max[1]", "m_max[2]"].into_iter().zip(m_max) {
        if !(value.is_finite() && value >= 0.0) {
            return Err(DesignError::NotNonNegative { field, value });
        }
    }
    check_positive(&[
        ("inertia[0]", inertia[0]),
        ("inertia[1]", inertia[1]),
        ("inertia[2]", inertia[2]),
        ("m_max", largest(m_max)),
        ("attitude_rad", attitude_rad),
        ("rate_rad_s", rate_rad_s),
    ])
}

/// The largest of three figures.
fn largest(values: [f64; 3]) -> f64 {
    values.iter().cloned().fold(0.0, f64::max)
}

/// The smallest gains meeting `|δα_i| ≤ attitude_rad` and `|δω_i| ≤ rate_rad_s` on every axis
/// i under `|M_dist,i| ≤ m_max[i]`.
///
/// The rule: k_a is the least for which any loop can meet the attitude requirement on every
/// axis, `k_a = max_i M_i / (2 δα)` (every row of the table has `δα ≥ M_i/(2k_a)`); at that k_a the
/// attitude bound holds only with `D_i ≥ 0` on every axis, so `k_ω ≥ max √(8 k_a J_ii)`; k_ω is then
/// the least value at or above that which meets the rate requirement (the rate bound falls as
/// k_ω grows, found by bisection to 1e-12 relative). Gains are minimal in that order: k_a first.
pub fn design(
    inertia: [f64; 3],
    m_max: [f64; 3],
    attitude_rad: f64,
    rate_rad_s: f64,
) -> Result<Design, DesignError> {
    check_requirement(inertia, m_max, attitude_rad, rate_rad_s)?;
    let k_a = largest(m_max) / (2.0 * attitude_rad);
    let j_max = inertia.iter().cloned().fold(0.0, f64::max);
    let k_w_critical = (8.0 * k_a * j_max).sqrt();
    let worst_rate = |k_w: f64| {
        bounds(inertia, k_a, k_w, m_max)
            .rate_rad_s
            .iter()
            .cloned()
            .fold(0.0, f64::max)
    };
    let k_w = if worst_rate(k_w_critical) <= rate_rad_s {
        k_w_critical
    } else {
        let (mut lo, mut hi) = (k_w_critical, 2.0 * k_w_critical);
        while worst_rate(hi) > rate_rad_s {
            lo = hi;
            hi *= 2.0;
        }
        while (hi - lo) > 1e-12 * hi {
            let mid = 0.5 * (lo + hi);
            if worst_rate(mid) > rate_rad_s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    Ok(Design {
        k_a,
        k_q: 4.0 * k_a,
        k_w,
        bounds: bounds(inertia, k_a, k_w, m_max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫₀^∞ |g| and ∫₀^∞ |ġ| by composite Simpson on a fine grid.
    fn integrate_abs(axis: &AxisLoop) -> (f64, f64) {
        let horizon = axis.settling_horizon();
        let n = 400_000;
        let h = horizon / n as f64;
        let (mut ig, mut id) = (0.0, 0.0);
        for k in 0..=n {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let (g, gd) = axis.impulse_response(k as f64 * h);
            ig += w * g.abs();
            id += w * gd.abs();
        }
        (ig * h / 3.0, id * h / 3.0)
    }

    /// The closed forms equal M ∫|g| for all three damping regimes (this is how errata 3 was
    /// found: the underdamped rate bound has no factor 2).
    #[test]
    fn table_equals_integral_of_impulse_response() {
        let cases = [
            AxisLoop {
                inertia: 3.0,
                k_a: 0.1,
                k_w: 3.0,
            }, // D > 0
            AxisLoop {
                inertia: 3.0,
                k_a: 0.1,
                k_w: 2.4f64.sqrt(),
            }, // D = 0
            AxisLoop {
                inertia: 3.0,
                k_a: 0.1,
                k_w: 0.5,
            }, // D < 0
            AxisLoop {
                inertia: 2.0,
                k_a: 0.5,
                k_w: 0.2,
            }, // lightly damped
        ];
        let m = 0.01;
        for axis in cases {
            let (ig, id) = integrate_abs(&axis);
            let (att, rate) = (axis.attitude_bound(m), axis.rate_bound(m));
            assert!(
                (att - m * ig).abs() < 2e-6 * att,
                "{axis:?} ({:?}): attitude {att} vs {}",
                axis.damping(),
                m * ig
            );
            assert!(
                (rate - m * id).abs() < 2e-6 * rate,
                "{axis:?} ({:?}): rate {rate} vs {}",
                axis.damping(),
                m * id
            );
        }
    }

    #[test]
    fn bounds_are_continuous_across_critical_damping() {
        let k_c = (8.0f64 * 0.1 * 3.0).sqrt();
        let at = |k_w: f64| {
            let a = AxisLoop {
                inertia: 3.0,
                k_a: 0.1,
                k_w,
            };
            (a.attitude_bound(1.0), a.rate_bound(1.0))
        };
        let (c_att, c_rate) = at(k_c);
        for k in [k_c * (1.0 + 1e-6), k_c * (1.0 - 1e-6)] {
            let (a, r) = at(k);
            assert!((a - c_att).abs() < 1e-4 * c_att);
            assert!((r - c_rate).abs() < 1e-4 * c_rate, "{r} vs {c_rate}");
        }
    }

    #[test]
    fn design_is_minimal_and_meets_the_requirement() {
        let inertia = [2.0, 3.0, 4.0];
        let (m, att, rate) = (1e-3, 1e-3, 1e-4);
        let d = design(inertia, [m; 3], att, rate).unwrap();
        let b = d.bounds;
        for i in 0..3 {
            assert!(b.attitude_rad[i] <= att * (1.0 + 1e-12));
            assert!(b.rate_rad_s[i] <= rate * (1.0 + 1e-9));
        }
        let worse = |bb: Bounds| {
            bb.attitude_rad.iter().any(|&x| x > att * (1.0 + 1e-9))
                || bb.rate_rad_s.iter().any(|&x| x > rate * (1.0 + 1e-9))
        };
        assert!(worse(bounds(inertia, 0.99 * d.k_a, d.k_w, [m; 3])));
        assert!(worse(bounds(inertia, d.k_a, 0.99 * d.k_w, [m; 3])));
        assert_eq!(d.k_q, 4.0 * d.k_a);
    }

    /// Each axis held to its own bound: k_a is the largest axis's M_i/(2δα), at which that
    /// axis's attitude bound is the requirement exactly, and the rate gain is no more than the
    /// design that takes the largest bound on every axis.
    #[test]
    fn design_holds_each_axis_to_its_own_bound() {
        let inertia = [2.0, 3.0, 4.0];
        let (att, rate) = (1e-3, 1e-5);
        let m = [1e-4, 1e-3, 2e-4];
        let d = design(inertia, m, att, rate).unwrap();
        assert_eq!(d.k_a, 1e-3 / (2.0 * att));
        assert!((d.bounds.attitude_rad[1] - att).abs() <= 1e-12 * att);
        for (i, m_i) in m.into_iter().enumerate() {
            assert!(d.bounds.attitude_rad[i] <= att * (1.0 + 1e-12));
            assert!(d.bounds.rate_rad_s[i] <= rate * (1.0 + 1e-9));
            let alone = bounds(inertia, d.k_a, d.k_w, [m_i; 3]);
            assert_eq!(d.bounds.rate_rad_s[i], alone.rate_rad_s[i]);
        }
        let everywhere = design(inertia, [1e-3; 3], att, rate).unwrap();
        assert_eq!(everywhere.k_a, d.k_a);
        assert!(d.k_w < everywhere.k_w, "{d:?} {everywhere:?}");
    }

    #[test]
    fn design_rejects_non_positive_requirements() {
        assert_eq!(
            design([1.0, 1.0, 1.0], [1e-3; 3], 0.0, 1e-3),
            Err(DesignError::NotPositive {
                field: "attitude_rad",
                value: 0.0
            })
        );
        assert!(design([1.0, f64::NAN, 1.0], [1e-3; 3], 1e-3, 1e-3).is_err());
    }
}
