//! The accuracy bounds of sec. 1.5–1.6 for the sampled loop: the command computed from the
//! state at the sample t_k = kT is held until the next one acts, with a command delay d.
//!
//! One axis of the linearised loop is then `J α̈(t) = u(t) − K x(t_k)` for
//! `t ∈ [t_k + d, t_{k+1} + d)`, with `x = (α, α̇)`, `K x = k_ω α̇ + 2k_a α` and u every torque
//! the law does not command: the disturbance, and the knowledge errors, which the law turns
//! into the held torques `2k_a δθ_k + k_ω δβ_k` (knowledge module), all bounded together by U.
//! The held command differs from the delayed continuous law's `−K x(t − d)` by the hold's
//! defect
//!
//! ```text
//! Δ(t) = K x(t − d) − K x(t_k),   τ = t − d − t_k ∈ [0, T),
//! ```
//!
//! so the sampled loop is the delayed loop of the delayed module driven by `w = u + Δ`. With φ
//! the impulse response of that loop's command, `φ = K g_x = k_ω ġ_d + 2k_a g_d` (g_x its
//! state's), `K x(t') = ∫ φ(t' − s) w(s) ds`, so with W and D the largest |w| and |Δ|
//!
//! ```text
//! |Δ(t)| ≤ W ∫ |φ(σ + τ) − φ(σ)| dσ ≤ W τ V(φ) ≤ W T V(φ),
//! ```
//!
//! V(φ) the total variation of φ: its jump k_ω/J at 0 (the impulse sets α̇ at once) plus
//! ∫|φ̇| (`DelayedNorms::command_variation`; at d = 0 from the closed form, where
//! `φ̇ = (2k_a − k_ω²/J) ġ − (2k_a k_ω/J) g`). So `D ≤ T V W` and `W ≤ U + D`: where
//! `c = T V(φ) < 1`,
//!
//! ```text
//! W ≤ U/(1 − c),
//! ```
//!
//! and the sampled loop's attitude and rate stay within ℓ0 W and ℓ1 W, ℓ0 = ∫|g_d| and
//! ℓ1 = ∫|ġ_d| (at d = 0 sec. 1.5's closed forms). Every sup is finite on a finite horizon
//! (a linear loop with bounded inputs) and each inequality there involves the inputs up to
//! that horizon alone, so the bound holds on every horizon and for all time. It is a
//! small-gain bound: sound wherever `T V < 1`, tending to the continuous bound as T → 0, and
//! conservative by about the factor itself (it counts the defect at its worst at every
//! instant). Past `T V = 1` it gives nothing; the loop may well be stable there. The tests fly
//! the sampled loop exactly (piecewise quadratic between the command's switches) under
//! bang-bang disturbances and held errors, and hold it within the bound where the continuous
//! bound is passed.

use super::{AxisLoop, Damping};

/// The sampled loop's figures for one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldNorms {
    /// ℓ0 = ∫|g_d|, rad/(N·m): the delayed continuous loop's attitude bound per unit torque.
    pub attitude_l1: f64,
    /// ℓ1 = ∫|ġ_d|, rad/s/(N·m): its rate bound per unit torque.
    pub rate_l1: f64,
    /// ∫g_d², rad²/(N·m)²/s: the delayed continuous loop's H₂ norm squared.
    pub h2_squared: f64,
    /// V(φ), 1/s: the total variation of the command's impulse response.
    pub command_variation: f64,
    /// `1/(1 − T V)`: what the hold multiplies the continuous bounds by.
    pub amplification: f64,
    /// The control period T they are for, s.
    pub period: f64,
    /// The command delay d they are for, s.
    pub delay: f64,
}

impl AxisLoop {
    /// ∫₀^∞ |φ̇| for the undelayed loop, exactly: the total variation of φ after its jump.
    /// φ is monotone between the zeros of φ̇, so the integral is the sum of |Δφ| between
    /// them, from φ(0⁺) = −k_ω/J to φ(∞) = 0. With the closed-form impulse response
    /// (`φ = −(2k_a g + k_ω ġ)`):
    /// - over- and critically damped, φ̇ is two real modes and has at most one zero;
    /// - underdamped, `φ = S e^{−ct} cos(ω_d t − ψ)`, whose extrema fall every π/ω_d with
    ///   `φ(t + π/ω_d) = −r φ(t)`, `r = e^{−cπ/ω_d}`, so past the first extremum t₁ the
    ///   variation is the geometric sum `|φ(t₁)| (1 + r)/(1 − r)`.
    ///
    /// The tests hold it equal to the trapezoid on |φ̇| (the module docs' form) and to the
    /// critical loop's `(k_ω/J)(1 + e^{−3})`, derived by hand.
    pub(super) fn undelayed_command_variation(&self) -> f64 {
        let (j, ka, kw) = (self.inertia, self.k_a, self.k_w);
        let phi = |t: f64| {
            let (g, dg) = self.impulse_response(t);
            -(2.0 * ka * g + kw * dg)
        };
        let start = -kw / j;
        let c = kw / (2.0 * j);
        // The first zero of φ̇ after 0, if any.
        let first_extremum = match self.damping() {
            Damping::Critical => {
                // φ = −(k_ω + q t) e^{−ct}/J, q = 2k_a − k_ω c: φ̇ ∝ (q − c k_ω) − c q t.
                let q = 2.0 * ka - kw * c;
                Some((q - c * kw) / (c * q))
            }
            Damping::Over => {
                // φ = −(a₁ e^{s₁t} − a₂ e^{s₂t})/(2rJ), a_i = 2k_a + k_ω s_i: φ̇ = 0 where
                // e^{(s₁−s₂)t} = s₂a₂/(s₁a₁).
                let r = self.discriminant().sqrt() / (2.0 * j);
                let (s1, s2) = (-c + r, -c - r);
                let ratio = s2 * (2.0 * ka + kw * s2) / (s1 * (2.0 * ka + kw * s1));
                Some(ratio.ln() / (s1 - s2))
            }
            Damping::Under => {
                // φ = e^{−ct}(U cos ω_d t + V sin ω_d t): φ̇ = e^{−ct}(P cos + Q sin).
                let wd = (-self.discriminant()).sqrt() / (2.0 * j);
                let (u, v) = (-kw / j, -(2.0 * ka - kw * c) / (j * wd));
                let (p, q) = (-c * u + wd * v, -c * v - wd * u);
                let mut x = (-p / q).atan().rem_euclid(core::f64::consts::PI);
                if x == 0.0 {
                    x = core::f64::consts::PI;
                }
                let t1 = x / wd;
                let r = (-c * core::f64::consts::PI / wd).exp();
                let peak = phi(t1);
                return (peak - start).abs() + peak.abs() * (1.0 + r) / (1.0 - r);
            }
        }
        .filter(|t| t.is_finite() && *t > 0.0);
        match first_extremum {
            Some(t) => (phi(t) - start).abs() + phi(t).abs(),
            None => start.abs(),
        }
    }

    /// The sampled loop's norms at control period `period` (s, ≥ 0) and command delay `delay`
    /// (s, ≥ 0); None when the delay destabilises the loop or when `T V ≥ 1` (the module's
    /// argument then bounds nothing).
    ///
    /// A delay the loop stands but whose delayed response the integration cannot resolve (one
    /// far shorter than the loop's time scales: the integration's steps are a fraction of the
    /// delay, and run out before the response settles) takes the undelayed loop as the
    /// reference instead. The module's argument holds with `Δ(t) = K x(t) − K x(t_k)`, the
    /// command acting from `t_k + d` to `t_{k+1} + d`, so `t − t_k ∈ [d, T + d)` and
    /// `|Δ| ≤ (T + d) V₀ W`: the undelayed norms (ℓ0, ℓ1, V₀) with the factor
    /// `1/(1 − (T + d) V₀)`. `h2_squared` is then the undelayed loop's, which only the
    /// continuous (T = 0) noise figure reads.
    pub fn held_norms(&self, period: f64, delay: f64) -> Option<HeldNorms> {
        if period.is_nan() || period < 0.0 {
            return None;
        }
        let undelayed = || {
            (
                self.attitude_bound(1.0),
                self.rate_bound(1.0),
                self.h2_squared(),
                self.undelayed_command_variation(),
            )
        };
        // The lag the defect spans beyond the period: the delay, where the reference loop is
        // the undelayed one.
        let ((l0, l1, h2_squared, variation), lag) = if delay == 0.0 {
            (undelayed(), 0.0)
        } else {
            match self.delayed_norms(delay) {
                Some(n) => ((n.l1, n.rate_l1, n.h2_squared, n.command_variation), 0.0),
                None if delay < self.delay_margin() => (undelayed(), delay),
                None => return None,
            }
        };
        let v = self.k_w / self.inertia + variation;
        let margin = 1.0 - (period + lag) * v;
        (margin > 0.0).then(|| HeldNorms {
            attitude_l1: l0,
            rate_l1: l1,
            h2_squared,
            command_variation: v,
            amplification: 1.0 / margin,
            period,
            delay,
        })
    }

    /// Bound on |α| (rad) of the sampled loop for |u| ≤ `m_max` (N·m); None as
    /// [`Self::held_norms`].
    pub fn held_attitude_bound(&self, m_max: f64, period: f64, delay: f64) -> Option<f64> {
        let n = self.held_norms(period, delay)?;
        Some(n.attitude_l1 * n.amplification * m_max)
    }

    /// Bound on |α̇| (rad/s) of the sampled loop for |u| ≤ `m_max` (N·m); None as
    /// [`Self::held_norms`].
    pub fn held_rate_bound(&self, m_max: f64, period: f64, delay: f64) -> Option<f64> {
        let n = self.held_norms(period, delay)?;
        Some(n.rate_l1 * n.amplification * m_max)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The sampled loop flown exactly: between the command's switches the acceleration is
    /// constant, so α is quadratic and each piece is closed form. `u` is a torque constant on
    /// each piece of length `du` (its own grid); the law samples at kT and its command acts
    /// from kT + d. Returns the largest |α| and |α̇| seen at the pieces' ends and at the
    /// interior extremum of α on each.
    pub(in crate::bounds) fn fly(
        a: &AxisLoop,
        period: f64,
        delay: f64,
        du: f64,
        u: &dyn Fn(usize) -> f64,
        t_end: f64,
    ) -> (f64, f64) {
        let (j, ka, kw) = (a.inertia, a.k_a, a.k_w);
        let (mut alpha, mut rate) = (0.0_f64, 0.0_f64);
        let (mut peak_alpha, mut peak_rate) = (0.0_f64, 0.0_f64);
        // Commands computed, waiting to act: (time it acts, torque).
        let mut pending: std::collections::VecDeque<(f64, f64)> = Default::default();
        let mut command = 0.0;
        let mut t = 0.0;
        let mut next_sample = 0.0;
        let mut piece = 0usize;
        let mut next_u = du;
        while t < t_end {
            if t >= next_sample - 1e-12 {
                pending.push_back((next_sample + delay, -(kw * rate + 2.0 * ka * alpha)));
                next_sample += period;
            }
            while let Some(&(at, c)) = pending.front() {
                if at <= t + 1e-12 {
                    command = c;
                    pending.pop_front();
                } else {
                    break;
                }
            }
            let next_switch = pending.front().map_or(f64::INFINITY, |p| p.0);
            let end = next_sample.min(next_switch).min(next_u).min(t_end);
            let h = end - t;
            let acc = (u(piece) + command) / j;
            // The extremum of α inside the piece, where α̇ crosses zero.
            if acc != 0.0 {
                let s = -rate / acc;
                if s > 0.0 && s < h {
                    peak_alpha = peak_alpha.max((alpha + rate * s + 0.5 * acc * s * s).abs());
                }
            }
            alpha += rate * h + 0.5 * acc * h * h;
            rate += acc * h;
            peak_alpha = peak_alpha.max(alpha.abs());
            peak_rate = peak_rate.max(rate.abs());
            t = end;
            if t >= next_u - 1e-12 {
                piece += 1;
                next_u += du;
            }
        }
        (peak_alpha, peak_rate)
    }

    /// The largest |α| and |α̇| of the sampled loop flown ([`fly`]) under three unit torques
    /// over two settling horizons: the reversed impulse response's sign (switching on a grid
    /// of T/8; the response at the end is then the continuous worst case), a square wave at
    /// the loop's natural period, and a random sign held over each control period.
    pub(in crate::bounds) fn flown_peaks(
        a: &AxisLoop,
        period: f64,
        delay: f64,
        rng: &mut impl rand::Rng,
    ) -> (f64, f64) {
        use rand::RngExt;
        let natural = 2.0 * core::f64::consts::PI * (a.inertia / (2.0 * a.k_a)).sqrt();
        let du = period / 8.0;
        let t_end = 2.0 * a.settling_horizon();
        let worst = |k: usize| {
            let s = t_end - (k as f64 + 0.5) * du;
            if s > 0.0 && a.impulse_response(s).0 >= 0.0 {
                1.0
            } else {
                -1.0
            }
        };
        let square = |k: usize| {
            if (((k as f64 * du) / (0.5 * natural)) as u64).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            }
        };
        let signs: Vec<f64> = (0..(t_end / period) as usize + 2)
            .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
            .collect();
        let held = |k: usize| signs[(k as f64 * du / period) as usize];
        let (mut alpha, mut rate) = (0.0_f64, 0.0_f64);
        for u in [&worst as &dyn Fn(usize) -> f64, &square, &held] {
            let (a_peak, r_peak) = fly(a, period, delay, du, u, t_end);
            alpha = alpha.max(a_peak);
            rate = rate.max(r_peak);
        }
        (alpha, rate)
    }

    fn axes() -> [AxisLoop; 2] {
        [
            // Slightly under-damped and clearly under-damped.
            AxisLoop {
                inertia: 2.0,
                k_a: 0.1,
                k_w: 1.2,
            },
            AxisLoop {
                inertia: 4.0,
                k_a: 0.1,
                k_w: 0.6,
            },
        ]
    }

    /// A delay far shorter than the loop's time scales, which the delayed integration cannot
    /// resolve (its steps are a fraction of the delay): the bound takes the undelayed loop as
    /// the reference, its norms with the factor 1/(1 − (T + d)V₀), and the sampled loop flown
    /// with that delay under the worst, square-wave and random torques stays within it.
    #[test]
    fn a_delay_too_short_to_integrate_is_bounded_on_the_undelayed_loop() {
        use rand::SeedableRng;
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        let (period, delay) = (0.1, 1e-7);
        for a in axes() {
            assert!(
                a.delayed_norms(delay).is_none() && delay < a.delay_margin(),
                "{a:?}: the premise, a delay the loop stands and the integration cannot resolve"
            );
            let undelayed = a.held_norms(period, 0.0).unwrap();
            let n = a.held_norms(period, delay).unwrap();
            assert_eq!(
                (n.attitude_l1, n.rate_l1, n.command_variation),
                (
                    undelayed.attitude_l1,
                    undelayed.rate_l1,
                    undelayed.command_variation
                )
            );
            let factor = 1.0 / (1.0 - (period + delay) * undelayed.command_variation);
            assert!((n.amplification - factor).abs() <= 1e-15 * factor, "{n:?}");
            let (alpha, rate) = flown_peaks(&a, period, delay, &mut rng);
            assert!(alpha <= n.attitude_l1 * n.amplification, "{a:?}: {alpha}");
            assert!(rate <= n.rate_l1 * n.amplification, "{a:?}: {rate}");
        }
    }

    /// As T → 0 the factor tends to 1: the sampled bound is the continuous one to first order
    /// in T, with the slope V(φ).
    #[test]
    fn a_short_hold_gives_the_continuous_bound() {
        for a in axes() {
            for d in [0.0, 0.3] {
                let n = a.held_norms(1e-6, d).unwrap();
                let slope = n.command_variation;
                assert!(
                    ((n.amplification - 1.0) / 1e-6 / slope - 1.0).abs() < 1e-3,
                    "{n:?}"
                );
                let continuous = match d {
                    0.0 => a.attitude_bound(1.0),
                    _ => a.delayed_norms(d).unwrap().l1,
                };
                assert_eq!(n.attitude_l1, continuous);
            }
        }
    }

    /// The sampled loop, flown exactly, stays within the bound under the disturbances that
    /// reach the continuous bound (bang-bang on the sign of the impulse response reversed),
    /// a square wave near the loop's natural period, and a disturbance constant per period
    /// with random signs; and at a long period the continuous bound is passed, so the hold's
    /// factor is needed.
    #[test]
    fn the_sampled_loop_stays_within_the_held_bound() {
        use rand::SeedableRng;
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut passed_continuous = false;
        for a in axes() {
            for (period, delay) in [(0.05, 0.0), (0.5, 0.0), (0.2, 0.3), (1.0, 0.5)] {
                let Some(bound) = a.held_attitude_bound(1.0, period, delay) else {
                    continue;
                };
                let rate_bound = a.held_rate_bound(1.0, period, delay).unwrap();
                let (peak, rate) = flown_peaks(&a, period, delay, &mut rng);
                assert!(
                    peak <= bound,
                    "{a:?} T {period} d {delay}: {peak} > {bound}"
                );
                assert!(
                    rate <= rate_bound,
                    "{a:?} T {period} d {delay}: {rate} > {rate_bound}"
                );
                let continuous = match delay {
                    0.0 => a.attitude_bound(1.0),
                    _ => a.delayed_norms(delay).unwrap().l1,
                };
                println!(
                    "J {} k_w {} T {period} d {delay}: flown {peak:.4}, continuous bound {continuous:.4}, sampled bound {bound:.4} (per unit torque)",
                    a.inertia, a.k_w
                );
                passed_continuous |= peak > continuous;
                // Not vacuous: the bound is the continuous bound times the factor, and the
                // reversed impulse response's sign reaches the continuous bound.
                let factor = a.held_norms(period, delay).unwrap().amplification;
                assert!(
                    peak >= 0.99 * continuous,
                    "{a:?} T {period} d {delay}: {peak}"
                );
                assert!(
                    bound <= 1.02 * factor * peak,
                    "{a:?} T {period} d {delay}: {bound} against {peak}"
                );
            }
        }
        assert!(passed_continuous, "no flight passed the continuous bound");
    }

    /// ∫|φ̇| by the trapezoid on `φ̇ = (2k_a − k_ω²/J) ġ − (2k_a k_ω/J) g` over the settling
    /// horizon: the plain form the exact variation is held to.
    fn variation_by_trapezoid(a: &AxisLoop, steps: usize) -> f64 {
        let (j, ka, kw) = (a.inertia, a.k_a, a.k_w);
        let rate = |t: f64| {
            let (g, dg) = a.impulse_response(t);
            ((2.0 * ka - kw * kw / j) * dg - 2.0 * ka * kw / j * g).abs()
        };
        let h = a.settling_horizon() / steps as f64;
        let inner: f64 = (1..steps).map(|k| rate(k as f64 * h)).sum();
        h * (0.5 * (rate(0.0) + rate(steps as f64 * h)) + inner)
    }

    /// The exact variation against the trapezoid, over-, under- and critically damped, from
    /// ζ = 0.05 to 20: the trapezoid converges on it as h² (20 times the steps shrink its
    /// error at least 40 times; h² alone would give 400, less where a zero of φ̇, a kink of
    /// |φ̇|, falls inside a cell), and at 400 000 steps over the settling horizon its relative
    /// error is within (hλ)², λ the fastest mode's rate (the trapezoid's error is h²/12 of
    /// the integrand's second derivative, which scales as λ² relative to it).
    #[test]
    fn the_exact_variation_equals_the_trapezoid() {
        let mut regimes = [0; 3];
        for j in [0.3, 2.0, 40.0] {
            for ka in [1e-3, 0.05, 2.0] {
                for zeta in [0.05, 0.3, 0.7, 0.99, 1.0, 1.01, 1.5, 4.0, 20.0] {
                    // ζ = k_ω / √(8 k_a J).
                    let a = AxisLoop {
                        inertia: j,
                        k_a: ka,
                        k_w: zeta * (8.0 * ka * j).sqrt(),
                    };
                    regimes[a.damping() as usize] += 1;
                    let exact = a.undelayed_command_variation();
                    let fine = variation_by_trapezoid(&a, 400_000);
                    let coarse = variation_by_trapezoid(&a, 20_000);
                    let (fine_error, coarse_error) =
                        ((fine / exact - 1.0).abs(), (coarse / exact - 1.0).abs());
                    // The fastest mode's rate: |s₂| overdamped, ω_n = √(2k_a/J) otherwise.
                    let fastest = match a.damping() {
                        Damping::Over => (a.k_w + a.discriminant().sqrt()) / (2.0 * j),
                        _ => (2.0 * ka / j).sqrt(),
                    };
                    let h = a.settling_horizon() / 400_000.0;
                    assert!(
                        fine_error <= (h * fastest).powi(2)
                            && fine_error <= (coarse_error / 40.0).max(1e-12),
                        "{a:?} ({:?}): {exact}; the trapezoid {fine} at 400 000 steps, {coarse} at 20 000",
                        a.damping()
                    );
                }
            }
        }
        assert!(regimes.iter().all(|&n| n > 0), "{regimes:?}");
    }

    /// At critical damping, derived by hand: with c = k_ω/(2J),
    /// φ = −(k_ω − (k_ω c/2) t) e^{−ct}/J: φ̇ vanishes once, at t = 3/c, where φ = (k_ω/2J) e^{−3}; from
    /// φ(0⁺) = −k_ω/J up to it and back to 0, ∫|φ̇| = (k_ω/J)(1 + e^{−3}).
    #[test]
    fn the_critical_loops_variation_is_its_closed_form() {
        for (j, ka) in [(2.0, 0.1), (0.5, 3.0)] {
            let a = AxisLoop {
                inertia: j,
                k_a: ka,
                k_w: (8.0 * ka * j).sqrt(),
            };
            assert_eq!(a.damping(), Damping::Critical);
            let expected = a.k_w / j * (1.0 + (-3.0_f64).exp());
            let exact = a.undelayed_command_variation();
            assert!(
                (exact / expected - 1.0).abs() < 1e-12,
                "{exact} against {expected}"
            );
        }
    }

    /// V(φ) by two routes: the delayed loop's integration at a short delay, and the closed-form
    /// impulse response of the undelayed loop; and V(φ) is at least φ's rise and fall, 2 max|φ|
    /// (φ starts at k_ω/J after its jump and ends at zero), found on the closed form.
    #[test]
    fn the_commands_variation_agrees_by_two_routes() {
        for a in axes() {
            let undelayed = a.undelayed_command_variation();
            let delayed = a.delayed_norms(1e-3).unwrap().command_variation;
            assert!(
                (delayed / undelayed - 1.0).abs() < 1e-2,
                "{a:?}: {delayed} against {undelayed}"
            );
            let phi = |t: f64| {
                let (g, dg) = a.impulse_response(t);
                a.k_w * dg + 2.0 * a.k_a * g
            };
            let h = a.settling_horizon() / 100_000.0;
            let peak = (1..100_000)
                .map(|k| phi(k as f64 * h).abs())
                .fold(0.0, f64::max);
            let v = a.k_w / a.inertia + undelayed;
            assert!(
                v >= 2.0 * peak * (1.0 - 1e-9),
                "{a:?}: {v} against the peak {peak}"
            );
        }
    }

    /// Past T V = 1 there is no bound, and a negative period is refused.
    #[test]
    fn a_hold_too_long_for_the_argument_has_no_bound() {
        let a = axes()[0];
        let b = a.held_norms(1e-3, 0.0).unwrap().command_variation;
        assert!(a.held_norms(1.01 / b, 0.0).is_none());
        assert!(a.held_norms(0.99 / b, 0.0).is_some());
        assert!(a.held_norms(-1.0, 0.0).is_none());
    }
}
