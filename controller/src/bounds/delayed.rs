//! The accuracy bound of sec. 1.5–1.6 for the loop with a command delay d.
//!
//! The command computed from the state at t acts at t + d, so one axis of the linearised loop
//! is the delay differential equation
//!
//! ```text
//! J α̈(t) + k_ω α̇(t − d) + 2 k_a α(t − d) = u(t),
//! ```
//!
//! with u the disturbance (acting at once) and the knowledge errors as torques (acting through
//! the law, so d later: a shift, which changes no norm below). α = g_d * u for the loop's
//! impulse response g_d, and the derivation of the knowledge module carries over with g_d for
//! g: the bounded inputs give at most ∫|g_d| times their bound (and the rate ∫|ġ_d| times it),
//! the gyro's white noise a 3σ of 3σ_v k_ω (∫g_d²)^½. Neither integral has a closed form; both are integrated here along
//! g_d, itself integrated from the impulse (α = 0, α̇ = 1/J at 0⁺, nothing before) by
//! classical RK4 on a grid with d a whole number of steps, the delayed state at the stages'
//! half steps interpolated by cubic Hermite from the stored states and their rates. The tests
//! hold ∫g_d to the static gain 1/(2k_a) (1e-10), ∫g_d² to Parseval's integral (1e-5), both
//! norms at d = 1 ms to the closed forms (1e-3), and the delay margin where the response stops
//! decaying; a delay the loop cannot stand leaves no bound.

use super::AxisLoop;
use std::collections::VecDeque;

/// Steps per natural period of the loop at least; and per delay at least two, so that the
/// delayed state's two stored neighbours are steps already taken.
const STEPS_PER_PERIOD: f64 = 4000.0;
const STEPS_PER_DELAY: usize = 2;

/// At most this many steps (a few tenths of a second): a loop so lightly damped that it has
/// not settled by then gets no bound rather than a long wait.
const MAX_STEPS: usize = 10_000_000;

/// How flat α̇/α and α̈/α̇ must stay, relative, over [`TAIL_STEPS`] steps (and a delay) for the
/// response to count as one decaying real mode, whose tail is then summed in closed form.
const TAIL_FLATNESS: f64 = 1e-11;
const TAIL_STEPS: usize = 200;

/// The delayed loop's norms from torque to attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayedNorms {
    /// ∫₀^∞ |g_d| dt, rad/(N·m): the attitude bound per unit torque bound.
    pub l1: f64,
    /// ∫₀^∞ |ġ_d| dt, rad/s/(N·m): the rate bound per unit torque bound.
    pub rate_l1: f64,
    /// ∫₀^∞ |φ̇| dt for the command's impulse response φ = k_ω ġ_d + 2k_a g_d (after its jump
    /// of k_ω/J at 0), 1/s: the held module's defect rate less that jump.
    pub command_variation: f64,
    /// ∫₀^∞ g_d² dt, rad²/(N·m)²/s.
    pub h2_squared: f64,
    /// ∫₀^∞ g_d dt, rad/(N·m): the loop's static gain G_d(0) = 1/(2k_a) whatever the delay,
    /// which the integration is checked against.
    pub static_gain: f64,
}

/// Cubic Hermite on [0, 1] through (y0, y1) with slopes (m0, m1) per unit s.
fn hermite(s: f64, y0: f64, m0: f64, y1: f64, m1: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * m0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * m1
}

impl AxisLoop {
    /// The delay margin of this axis's loop, s: the longest command delay it stands.
    ///
    /// The open loop is `L(s) = (k_ω s + 2k_a) e^{−sd} / (J s²)`. Its gain
    /// `|L(iω)|² = (k_ω²ω² + 4k_a²)/(J²ω⁴)` falls monotonically in ω, so it crosses 1 once, at
    /// ω_c with `J²ω_c⁴ − k_ω²ω_c² − 4k_a² = 0` (a quadratic in ω_c²). Without the delay its
    /// phase there is `atan(k_ω ω_c/(2k_a)) − π`; the delay takes a further ω_c d, and by
    /// Nyquist's criterion (the double pole at 0 indented) the closed loop is stable exactly
    /// while that phase margin is left: `d < atan(k_ω ω_c/(2k_a))/ω_c`. The tests hold the
    /// integrated response to it, decaying just below and growing just above.
    ///
    /// With the rates `p = k_ω/J` and `√q`, `q = 2k_a/J`, the quadratic is
    /// `ω_c⁴ − p²ω_c² − q² = 0`, so `ω_c² = (p² + √(p⁴ + 4q²))/2`, and the margin is
    /// `atan(p ω_c/q)/ω_c`. It is evaluated with both rates divided by the larger, `s`, so that
    /// no fourth power leaves f64 for any figures the bound tools take (J² k_a² alone passes it
    /// at 1e100 of each); where p ω_c/q still overflows, its atan is π/2, the limit.
    pub fn delay_margin(&self) -> f64 {
        let p = self.k_w / self.inertia;
        let q = 2.0 * self.k_a / self.inertia;
        let s = p.max(q.sqrt());
        let (u, v) = (p / s, q.sqrt() / s);
        let wc = s * (0.5 * (u * u + (u * u).hypot(2.0 * v * v))).sqrt();
        (p * wc / q).atan() / wc
    }

    /// ∫|g_d| and ∫g_d² of this axis with a command delay `delay` (s, > 0); None at once for a
    /// delay at or past the [`delay_margin`](Self::delay_margin) (any length, without a step
    /// taken), and None when the response does not decay to 1e-13 of its peak within 200
    /// undelayed settling horizons or [`MAX_STEPS`] steps (a delay all but at the margin, or a
    /// loop too lightly damped to settle within them).
    pub fn delayed_norms(&self, delay: f64) -> Option<DelayedNorms> {
        // A NaN delay compares below nothing, and is refused with the rest.
        (delay < self.delay_margin())
            .then(|| self.integrated_delayed_norms(delay))
            .flatten()
    }

    /// [`delayed_norms`](Self::delayed_norms) by integration alone, whatever the margin: what
    /// the tests hold the margin to.
    ///
    /// An over-damped loop's response ends as its slowest root's real mode, `g_d = A e^{λt}`
    /// with λ < 0, long after its fast transient: once α̇/α and α̈/α̇ stay equal to within
    /// [`TAIL_FLATNESS`] for [`TAIL_STEPS`] steps and a delay (the other modes are then below
    /// that fraction of it), λ is their value and the rest of each integral is the mode's:
    /// `∫|g| = |g|/|λ|`, `∫|ġ| = |g|`, `∫g² = g²/(2|λ|)`, `∫g = −g/λ` and
    /// `∫|φ̇| = |k_ω λ + 2k_a| |g|` (φ̇ = (k_ω λ² + 2k_a λ) g), from the last step on. An
    /// under-damped loop's dominant modes oscillate, the ratios never settle, and it is
    /// integrated to the end as before.
    ///
    /// The stages' accelerations depend on the past alone, `α̈(t) = F(t)` with
    /// `F(t) = −(k_ω α̇(t − d) + 2k_a α(t − d))/J`, so a step of RK4 is
    /// `α ← α + hα̇ + h²(F_0 + 2F_½)/6`, `α̇ ← α̇ + h(F_0 + 4F_½ + F_1)/6`. F jumps at t = d,
    /// where the impulse's α̇(0⁺) = 1/J arrives: the step ending there takes its left value
    /// (zero), the step starting there its right one.
    fn integrated_delayed_norms(&self, delay: f64) -> Option<DelayedNorms> {
        let (j, ka, kw) = (self.inertia, self.k_a, self.k_w);
        let period = 2.0 * core::f64::consts::PI * (j / (2.0 * ka)).sqrt();
        let lag = ((delay * STEPS_PER_PERIOD / period).ceil() as usize).max(STEPS_PER_DELAY);
        let h = delay / lag as f64;
        let force = |alpha: f64, rate: f64| -(kw * rate + 2.0 * ka * alpha) / j;
        // (α, α̇, F's left and right values) at the last `lag` steps, oldest first: the
        // delayed state reads them. F's two values differ at t = d alone; the interpolation of
        // α̇ on each step takes the right value at its start and the left one at its end.
        let mut past: VecDeque<[f64; 4]> = VecDeque::with_capacity(lag + 1);
        let mut f_left = 0.0;
        let (mut alpha, mut rate) = (0.0, 1.0 / j);
        let steps =
            ((200.0 * self.settling_horizon().max(delay) / h).ceil() as usize).min(MAX_STEPS);
        let window = (period / h).ceil() as usize;
        let (mut l1, mut l2, mut l0, mut rate_l1, mut variation) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut peak, mut recent) = (0.0_f64, 0.0_f64);
        // The decay rate α̇/α of the last step, and how many steps it has stayed flat.
        let (mut last_ratio, mut flat) = (f64::NAN, 0usize);
        for k in 0..steps {
            // F at this step's start (right value), middle and end (left value).
            // Before t = d nothing acts; the step ending at d takes F's left value, zero.
            let (f0, f_mid, f1) = if k < lag {
                (0.0, 0.0, 0.0)
            } else {
                // The states at k − lag and k − lag + 1: the oldest two kept.
                let [a0, v0, _, acc0] = past[0];
                let [a1, v1, acc1, _] = past[1];
                let mid_alpha = hermite(0.5, a0, h * v0, a1, h * v1);
                let mid_rate = hermite(0.5, v0, h * acc0, v1, h * acc1);
                (force(a0, v0), force(mid_alpha, mid_rate), force(a1, v1))
            };
            past.push_back([alpha, rate, f_left, f0]);
            f_left = f1;
            if past.len() > lag {
                past.pop_front();
            }
            let next_alpha = alpha + h * rate + h * h * (f0 + 2.0 * f_mid) / 6.0;
            let next_rate = rate + h * (f0 + 4.0 * f_mid + f1) / 6.0;
            // The step's integrals by the trapezoid with its end correction,
            // ∫f ≈ h(f_0 + f_1)/2 + h²(f_0' − f_1')/12 (O(h⁵) a step, from the rates at both
            // ends), for f = α and α²; |α| is ±α on a step where α keeps its sign, and the
            // plain trapezoid of |α| on the few where it changes it.
            let trapezoid =
                |f0: f64, d0: f64, f1: f64, d1: f64| 0.5 * h * (f0 + f1) + h * h * (d0 - d1) / 12.0;
            let area = trapezoid(alpha, rate, next_alpha, next_rate);
            l0 += area;
            l1 += if alpha * next_alpha >= 0.0 {
                area.abs()
            } else {
                0.5 * h * (alpha.abs() + next_alpha.abs())
            };
            // The same for |α̇|, whose rates at the step's ends are F's values there.
            let rate_area = trapezoid(rate, f0, next_rate, f1);
            rate_l1 += if rate * next_rate >= 0.0 {
                rate_area.abs()
            } else {
                0.5 * h * (rate.abs() + next_rate.abs())
            };
            // φ̇ = k_ω α̈ + 2k_a α̇, by the plain trapezoid of its absolute value.
            variation += 0.5
                * h
                * ((kw * f0 + 2.0 * ka * rate).abs() + (kw * f1 + 2.0 * ka * next_rate).abs());
            l2 += trapezoid(
                alpha * alpha,
                2.0 * alpha * rate,
                next_alpha * next_alpha,
                2.0 * next_alpha * next_rate,
            );
            (alpha, rate) = (next_alpha, next_rate);
            if !alpha.is_finite() {
                return None;
            }
            let ratio = rate / alpha;
            let settled = |x: f64| (x - ratio).abs() <= TAIL_FLATNESS * ratio.abs();
            flat = if k > lag && ratio < 0.0 && settled(last_ratio) && settled(f1 / rate) {
                flat + 1
            } else {
                0
            };
            last_ratio = ratio;
            if flat >= TAIL_STEPS.max(lag) {
                let (lambda, g) = (ratio, alpha);
                return Some(DelayedNorms {
                    l1: l1 + g.abs() / lambda.abs(),
                    rate_l1: rate_l1 + g.abs(),
                    command_variation: variation + (kw * lambda + 2.0 * ka).abs() * g.abs(),
                    h2_squared: l2 + g * g / (2.0 * lambda.abs()),
                    static_gain: l0 - g / lambda,
                });
            }
            peak = peak.max(alpha.abs());
            recent = if k % window == 0 {
                alpha.abs()
            } else {
                recent.max(alpha.abs())
            };
            if k > 4 * window && k % window == window - 1 && recent < 1e-13 * peak {
                return Some(DelayedNorms {
                    l1,
                    rate_l1,
                    command_variation: variation,
                    h2_squared: l2,
                    static_gain: l0,
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes() -> [AxisLoop; 2] {
        [
            AxisLoop {
                inertia: 2.0,
                k_a: 0.1,
                k_w: 1.2,
            },
            AxisLoop {
                inertia: 4.0,
                k_a: 0.1,
                k_w: 1.2,
            },
        ]
    }

    /// ∫g_d² by Parseval, (1/π) ∫₀^∞ |G_d(iω)|² dω, by Simpson up to 2000 ω_n with the
    /// 1/(J²ω⁴) tail in closed form: a route through the frequency domain.
    fn h2_by_parseval(a: &AxisLoop, d: f64) -> f64 {
        let (j, ka, kw) = (a.inertia, a.k_a, a.k_w);
        let gain2 = |w: f64| {
            let (sin, cos) = (w * d).sin_cos();
            // (2k_a + i k_ω ω)(cos − i sin) − Jω²
            let re = 2.0 * ka * cos + kw * w * sin - j * w * w;
            let im = kw * w * cos - 2.0 * ka * sin;
            1.0 / (re * re + im * im)
        };
        let top = 2000.0 * (2.0 * ka / j).sqrt();
        let n = 4_000_000;
        let h = top / n as f64;
        let mut sum = gain2(0.0) + gain2(top);
        for k in 1..n {
            sum += if k % 2 == 1 { 4.0 } else { 2.0 } * gain2(k as f64 * h);
        }
        (sum * h / 3.0 + 1.0 / (3.0 * j * j * top.powi(3))) / core::f64::consts::PI
    }

    /// Against two routes that do not integrate g_d: its integral is the static gain 1/(2k_a)
    /// at any stable delay, and its H₂ norm is Parseval's; ∫|g_d| is at least |∫g_d|, and near
    /// d = 0 both norms are the undelayed loop's closed forms. (A delay need not make ∫|g_d|
    /// grow: to first order it takes k_ω d from J, which turns the slightly under-damped
    /// J = 2 axis over-damped near d = 0.33 s.)
    #[test]
    fn the_delayed_norms_match_the_static_gain_and_parseval() {
        for a in axes() {
            for d in [0.05, 0.5, 1.0] {
                let n = meets_the_independent_routes(&a, d);
                assert!(n.l1 >= n.static_gain * (1.0 - 1e-12), "{a:?} d {d}: {n:?}");
            }
            is_the_undelayed_loop_near_no_delay(&a);
        }
    }

    /// The norms at delay `d`, after checking ∫g_d against the static gain 1/(2k_a) (1e-10)
    /// and ∫g_d² against Parseval's (1e-5).
    fn meets_the_independent_routes(a: &AxisLoop, d: f64) -> DelayedNorms {
        let n = a.delayed_norms(d).expect("stable");
        let static_gain = 1.0 / (2.0 * a.k_a);
        assert!(
            (n.static_gain / static_gain - 1.0).abs() < 1e-10,
            "{a:?} d {d}: {n:?}"
        );
        let parseval = h2_by_parseval(a, d);
        assert!(
            (n.h2_squared / parseval - 1.0).abs() < 1e-5,
            "{a:?} d {d}: {} against {parseval}",
            n.h2_squared
        );
        n
    }

    /// Near d = 0 (1 ms) the delayed loop is the undelayed one: its norms are the closed
    /// forms to 1e-3; returns them.
    fn is_the_undelayed_loop_near_no_delay(a: &AxisLoop) -> DelayedNorms {
        let n = a.delayed_norms(1e-3).unwrap();
        assert!((n.l1 / a.attitude_bound(1.0) - 1.0).abs() < 1e-3, "{n:?}");
        assert!((n.h2_squared / a.h2_squared() - 1.0).abs() < 1e-3, "{n:?}");
        assert!((n.rate_l1 / a.rate_bound(1.0) - 1.0).abs() < 1e-3, "{n:?}");
        n
    }

    /// Heavily over-damped loops (ζ = 20 and 50: a fast mode of about k_ω/J = 1 /s, a slow one
    /// of 2k_a/k_ω, 1e-4 /s at ζ = 50), their tails summed in closed form. They meet the
    /// routes that do not integrate g_d: ∫g_d is the static gain 1/(2k_a) to 1e-10, ∫g_d²
    /// Parseval's to 1e-5, and at d = 1 ms the norms are the undelayed loop's closed forms to
    /// 1e-3. There (steps of d/2) the slow tail is longer than the step limit reaches: without
    /// the closed-form tail these loops have no norms.
    #[test]
    fn an_over_damped_loops_slow_tail_is_summed_in_closed_form() {
        for zeta in [20.0, 50.0] {
            let (j, ka) = (2.0, 1e-4);
            let a = AxisLoop {
                inertia: j,
                k_a: ka,
                k_w: zeta * (8.0 * ka * j).sqrt(),
            };
            for d in [0.05, 0.2] {
                meets_the_independent_routes(&a, d);
            }
            let n = is_the_undelayed_loop_near_no_delay(&a);
            let v = a.undelayed_command_variation();
            assert!(
                (n.command_variation / v - 1.0).abs() < 1e-2,
                "{n:?} against {v}"
            );
        }
    }

    /// A loop too lightly damped to settle within the step limit (k_ω = 1e-9: a decay time
    /// of 4e9 s) gets no bound, after at most `MAX_STEPS` steps instead of the 10¹⁵ its
    /// settling horizon would take.
    #[test]
    fn a_loop_that_cannot_settle_in_the_step_limit_has_no_norms() {
        let a = AxisLoop {
            inertia: 2.0,
            k_a: 0.1,
            k_w: 1e-9,
        };
        assert!(a.delayed_norms(0.01).is_none());
    }

    /// Below the loop's delay margin the response decays and there are norms; above it the
    /// loop is unstable and there are none.
    #[test]
    fn a_delay_past_the_margin_has_no_norms() {
        for a in axes() {
            let margin = a.delay_margin();
            assert!(a.delayed_norms(0.9 * margin).is_some(), "{a:?} {margin}");
            assert!(
                a.integrated_delayed_norms(0.9 * margin).is_some(),
                "{a:?} {margin}"
            );
            assert!(
                a.integrated_delayed_norms(1.1 * margin).is_none(),
                "{a:?} {margin}"
            );
            assert!(a.delayed_norms(1.1 * margin).is_none(), "{a:?} {margin}");
        }
    }

    /// A delay of any length past the margin is refused before a step is taken: the history the
    /// integration keeps is a delay's worth of steps, which at 1e9 s would be 1.6 TB.
    #[test]
    fn a_delay_of_any_length_past_the_margin_is_refused_at_once() {
        for a in axes() {
            for d in [
                1e9,
                1e300,
                f64::MAX,
                f64::INFINITY,
                f64::NAN,
                a.delay_margin(),
            ] {
                assert!(a.delayed_norms(d).is_none(), "{a:?} {d}");
            }
        }
    }
}
