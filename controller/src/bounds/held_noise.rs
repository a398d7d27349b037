//! The gyro noise's share of the pointing error in the loop as flown: sampled every T, the
//! command held and acting a delay d after its sample, the rate the law sees the last gyro
//! reading's.
//!
//! The knowledge module's 3σ, `3 σ_v k_ω (∫g²)^½`, is the continuous loop's under white rate
//! noise of density σ_v². The flown loop sees something else: a gyro sampled every Δt reports
//! the mean rate over its interval, whose angle random walk leaves a rate error of variance
//! σ_v²/Δt, independent from reading to reading; and the law at t_k takes the last reading,
//! ν_{j(k)}, j(k) = ⌊t_k/Δt⌋. One axis is linear (the held module's loop), so with h(τ) the
//! attitude at τ after a unit rate error in the sample at 0 alone (h = 0 before d),
//!
//! ```text
//! α(t) = Σ_k h(t − t_k) ν_{j(k)},   Var α(t) = σ_v²/Δt · Σ_j ( Σ_{k: j(k) = j} h(t − t_k) )²,
//! ```
//!
//! the readings being independent. A gyro at least as fast as the controller gives each
//! sample its own reading, and the sum is `σ_v²/Δt Σ_m h(mT + s)²` (s = t − t_K in [0, T)): as
//! T = Δt → 0 that is σ_v² ∫ h², the continuous figure (h → k_ω g_d), and a gyro n times
//! faster than the controller gives √n times its 3σ, because the law samples its noise without
//! averaging it. A slower gyro holds one reading over several samples, and the inner sums add
//! those samples' responses. h is flown exactly: between the command's switches α is
//! quadratic. The figure is 3 times the largest standard deviation over the steady cycle,
//! taken at [`SUBSTEPS`] points per control period.

use super::AxisLoop;

/// Points per control period at which h is taken and the variance is evaluated, at most.
pub const SUBSTEPS: usize = 32;

/// Points of h kept at most (32 MB): a period so short against the loop's settling that its
/// response would need more takes fewer points a period, down to one; shorter still, the
/// short-period limit ([`AxisLoop::held_noise_3sigma`]).
const MAX_POINTS: usize = 1 << 22;

/// Control periods the steady cycle is searched over, at least (more for a slow gyro: four
/// of its periods).
const CYCLE: usize = 4;

/// How flat h's ratio from period to period must stay, relative, at every substep, and for
/// how many periods at least, for the response to count as one decaying mode whose sum's
/// rest is geometric ([`AxisLoop::one_reading_a_sample_variance`]).
const TAIL_FLATNESS: f64 = 1e-11;
const TAIL_PERIODS: usize = 8;

/// How the response is sampled: `span` control periods followed (past them it has decayed),
/// `cycle` more searched for the steady cycle's largest variance, `substeps` points a period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct NoiseGrid {
    pub span: usize,
    pub cycle: usize,
    pub substeps: usize,
}

impl AxisLoop {
    /// The grid for this loop at `period`, `delay` and `gyro_period` (s); None when it would
    /// pass [`MAX_POINTS`] at one point a period.
    pub(super) fn noise_grid(
        &self,
        period: f64,
        delay: f64,
        gyro_period: f64,
    ) -> Option<NoiseGrid> {
        let horizon = 2.0 * self.settling_horizon() + delay;
        let periods = (horizon / period).ceil();
        let readings = (gyro_period / period).ceil();
        if !(periods.is_finite() && readings.is_finite())
            || periods + 4.0 * readings > MAX_POINTS as f64
        {
            return None;
        }
        let span = periods as usize + 1;
        let cycle = CYCLE.max(CYCLE * readings as usize);
        Some(NoiseGrid {
            span,
            cycle,
            substeps: (MAX_POINTS / (span + cycle)).clamp(1, SUBSTEPS),
        })
    }

    /// h at `i T / grid.substeps`, i from 0, over `samples` control periods: the attitude after
    /// a unit rate error (rad/s) in the law's sample at 0 alone, rad per rad/s.
    pub(super) fn rate_error_response(
        &self,
        period: f64,
        delay: f64,
        samples: usize,
        substeps: usize,
    ) -> Vec<f64> {
        self.rate_error_response_until(period, delay, samples, substeps, |_| false)
    }

    /// [`Self::rate_error_response`], stopped after the first whole period at which `done`,
    /// given the points so far, says so (the last point is then that period's end).
    fn rate_error_response_until(
        &self,
        period: f64,
        delay: f64,
        samples: usize,
        substeps: usize,
        mut done: impl FnMut(&[f64]) -> bool,
    ) -> Vec<f64> {
        let (j, ka, kw) = (self.inertia, self.k_a, self.k_w);
        let h = period / substeps as f64;
        // Commands by sample; the one from sample k acts on [kT + d, (k+1)T + d).
        let mut commands: Vec<f64> = Vec::with_capacity(samples + 1);
        let (mut alpha, mut rate) = (0.0_f64, 0.0_f64);
        let mut out = Vec::with_capacity(samples * substeps + 1);
        // Advance (α, α̇) exactly from t to `end` under the commands acting there.
        let advance = |t: f64, end: f64, commands: &[f64], alpha: &mut f64, rate: &mut f64| {
            let mut t = t;
            while t < end {
                let acting = (t - delay) / period;
                let (torque, switch) = if acting < 0.0 {
                    (0.0, delay)
                } else {
                    let k = (acting + 1e-9).floor() as usize;
                    (
                        commands.get(k).copied().unwrap_or(0.0),
                        (k + 1) as f64 * period + delay,
                    )
                };
                let stop = if switch > t + 1e-12 * period {
                    end.min(switch)
                } else {
                    end
                };
                let dt = stop - t;
                let acc = torque / j;
                *alpha += *rate * dt + 0.5 * acc * dt * dt;
                *rate += acc * dt;
                t = stop;
            }
        };
        for k in 0..samples {
            let t_k = k as f64 * period;
            let error = if k == 0 { 1.0 } else { 0.0 };
            commands.push(-(2.0 * ka * alpha + kw * (rate + error)));
            for i in 0..substeps {
                out.push(alpha);
                let t = t_k + i as f64 * h;
                advance(t, t + h, &commands, &mut alpha, &mut rate);
            }
            if done(&out) {
                break;
            }
        }
        out.push(alpha);
        out
    }

    /// With one reading a sample (a gyro at least as fast as the controller) the variance at
    /// `t_K + s` is `Σ_m h(mT + s)²`, whatever K. Once h is one decaying mode of the sampled
    /// loop, `h((m+1)T + s) = r h(mT + s)` at every s with one r, |r| < 1 (its ratio flat to
    /// [`TAIL_FLATNESS`] at every substep for [`TAIL_PERIODS`] periods and a delay), the sum's
    /// rest is geometric: `Σ_{m ≥ M} h(mT + s)² = h(MT + s)²/(1 − r²)`. Flown only until then:
    /// the slow loops of loose requirements settle over far more periods than that. None
    /// where h never settles so within the grid (an under-damped loop's dominant modes turn).
    fn one_reading_a_sample_variance(
        &self,
        period: f64,
        delay: f64,
        grid: NoiseGrid,
    ) -> Option<Vec<f64>> {
        let substeps = grid.substeps;
        let periods = TAIL_PERIODS.max((delay / period).ceil() as usize + 2);
        let (mut flat, mut ratio) = (0usize, f64::NAN);
        let settled = |out: &[f64], flat: &mut usize, ratio: &mut f64| {
            let m = out.len() / substeps;
            if m < 2 {
                return false;
            }
            let (now, before) = (&out[(m - 1) * substeps..], &out[(m - 2) * substeps..]);
            let r = now[0] / before[0];
            let one_mode = r.abs() < 1.0
                && (0..substeps).all(|s| {
                    before[s] != 0.0 && (now[s] / before[s] - r).abs() <= TAIL_FLATNESS * r.abs()
                })
                && (r - *ratio).abs() <= TAIL_FLATNESS * r.abs();
            *ratio = r;
            *flat = if one_mode { *flat + 1 } else { 0 };
            *flat >= periods
        };
        let samples = grid.span + grid.cycle;
        let response = self.rate_error_response_until(period, delay, samples, substeps, |out| {
            settled(out, &mut flat, &mut ratio)
        });
        if flat < periods {
            return None;
        }
        // The last whole period is M; the point after it closes the response.
        let last = response.len() / substeps - 1;
        let per_substep: Vec<f64> = (0..substeps)
            .map(|s| {
                let head: f64 = (0..last).map(|m| response[m * substeps + s].powi(2)).sum();
                head + response[last * substeps + s].powi(2) / (1.0 - ratio * ratio)
            })
            .collect();
        Some(
            (0..grid.cycle)
                .flat_map(|_| per_substep.iter().copied())
                .collect(),
        )
    }

    /// 3σ of the attitude error (rad) from a gyro of angle random walk `arw` (rad/√s) read
    /// every `gyro_period` (s, > 0), in the loop sampled every `period` (s, > 0) with the
    /// command delay `delay` (s, ≥ 0): the module's sum at its steady cycle. A period too
    /// short for [`MAX_POINTS`] takes the sum's short-period limit: the delayed continuous
    /// loop's figure, times √(T/Δt) for a gyro faster than the controller (each sample's
    /// reading carries σ_v²/Δt, held over T: a density σ_v² T/Δt). None when the response has
    /// not decayed to 1e-9 of its peak within the horizon (a loop the hold leaves unstable, or
    /// all but).
    pub fn held_noise_3sigma(
        &self,
        arw: f64,
        period: f64,
        delay: f64,
        gyro_period: f64,
    ) -> Option<f64> {
        if arw == 0.0 {
            return Some(0.0);
        }
        let Some(grid) = self.noise_grid(period, delay, gyro_period) else {
            let h2 = match delay {
                0.0 => self.h2_squared(),
                d => self.delayed_norms(d)?.h2_squared,
            };
            let unaveraged = (period / gyro_period).max(1.0).sqrt();
            return Some(3.0 * arw * self.k_w * h2.sqrt() * unaveraged);
        };
        let cycle = self.held_noise_cycle(period, delay, gyro_period, grid)?;
        let largest = cycle.iter().fold(0.0_f64, |m, v| m.max(*v));
        Some(3.0 * arw / gyro_period.sqrt() * largest.sqrt())
    }

    /// Var α / (σ_v²/Δt) over the steady cycle, at `t_K + s T/grid.substeps` for K over the
    /// cycle's samples and s over the substeps, in that order (module docs); None as
    /// [`Self::held_noise_3sigma`].
    pub(super) fn held_noise_cycle(
        &self,
        period: f64,
        delay: f64,
        gyro_period: f64,
        grid: NoiseGrid,
    ) -> Option<Vec<f64>> {
        // One reading a sample (the tolerance as the readings' own below): the geometric
        // tail where the response comes to one mode.
        if gyro_period <= period * (1.0 + 1e-9) {
            if let Some(variances) = self.one_reading_a_sample_variance(period, delay, grid) {
                return Some(variances);
            }
        }
        self.grouped_variance(period, delay, gyro_period, grid)
    }

    /// [`Self::held_noise_cycle`] by the module's double sum over the whole grid, each
    /// reading's samples grouped.
    fn grouped_variance(
        &self,
        period: f64,
        delay: f64,
        gyro_period: f64,
        grid: NoiseGrid,
    ) -> Option<Vec<f64>> {
        let NoiseGrid {
            span,
            cycle,
            substeps,
        } = grid;
        let response = self.rate_error_response(period, delay, span + cycle, substeps);
        let peak = response.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tail = response[span * substeps..]
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        if !(peak.is_finite() && tail <= 1e-9 * peak) {
            return None;
        }
        // Prefix sums over the lag m at each substep s: `sums[m·substeps + s]` is
        // Σ_{m' < m} h(m'T + s), so a reading's samples k ∈ [a, b], lags last − b ..= last − a,
        // add up in one difference.
        let mut sums = vec![0.0; (span + 1) * substeps];
        for m in 0..span {
            for s in 0..substeps {
                sums[(m + 1) * substeps + s] = sums[m * substeps + s] + response[m * substeps + s];
            }
        }
        // The reading sample k takes (the tolerance keeps a sample on a reading's own instant
        // with that reading), and the first sample of each reading's run.
        let reading = |k: usize| ((k as f64 * period) / gyro_period + 1e-9).floor() as i64;
        let starts: Vec<usize> = (0..span + cycle)
            .filter(|&k| k == 0 || reading(k) != reading(k - 1))
            .collect();
        let mut variances = Vec::with_capacity(cycle * substeps);
        for last in span..span + cycle {
            let oldest = last + 1 - span;
            for s in 0..substeps {
                let lag_sum =
                    |from: usize, to: usize| sums[to * substeps + s] - sums[from * substeps + s];
                // Σ_j (Σ_{k ∈ j} h(t − t_k))² with t = t_last + s T/substeps, over the samples
                // whose response has not decayed, newest reading first.
                let mut total = 0.0;
                let mut end = last + 1;
                for &start in starts.iter().rev().skip_while(|&&k| k > last) {
                    let a = start.max(oldest);
                    let group = lag_sum(last + 1 - end, last + 1 - a);
                    total += group * group;
                    if a == oldest {
                        break;
                    }
                    end = a;
                }
                variances.push(total);
            }
        }
        Some(variances)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The sampled loop flown with rate errors `noise(j)` in gyro reading j (the law at t_k
    /// takes reading ⌊t_k/Δt⌋): a queue of commands, each acting from its sample plus the
    /// delay until the next one does, flown exactly piece by piece to `t_end`; α there.
    fn fly_noisy(
        a: &AxisLoop,
        period: f64,
        delay: f64,
        gyro_period: f64,
        noise: &dyn Fn(usize) -> f64,
        t_end: f64,
    ) -> f64 {
        let (mut alpha, mut rate, mut acting) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut pending = std::collections::VecDeque::new();
        let (mut t, mut k) = (0.0_f64, 0usize);
        while t < t_end {
            let t_k = k as f64 * period;
            if t >= t_k - 1e-12 {
                let seen = rate + noise((t_k / gyro_period + 1e-9).floor() as usize);
                pending.push_back((t_k + delay, -(2.0 * a.k_a * alpha + a.k_w * seen)));
                k += 1;
            }
            while let Some(&(at, c)) = pending.front() {
                if at > t + 1e-12 {
                    break;
                }
                acting = c;
                pending.pop_front();
            }
            let next = pending.front().map_or(f64::INFINITY, |p| p.0);
            let end = (k as f64 * period).min(next).min(t_end);
            let (dt, acc) = (end - t, acting / a.inertia);
            alpha += rate * dt + 0.5 * acc * dt * dt;
            rate += acc * dt;
            t = end;
        }
        alpha
    }

    fn axes() -> [AxisLoop; 2] {
        [
            AxisLoop {
                inertia: 4.0,
                k_a: 0.1,
                k_w: 0.6,
            }, // under-damped
            AxisLoop {
                inertia: 2.0,
                k_a: 0.1,
                k_w: 1.4,
            }, // over-damped
        ]
    }

    /// With one reading per sample and a short period the figure is the continuous loop's,
    /// `3 σ_v k_ω (∫g_d²)^½` (the delayed module's ∫g_d², at d = 0 the closed form 1/(4k_ω k_a));
    /// a gyro eight times faster than the controller gives √8 times it, since the law samples
    /// the noise without averaging it.
    #[test]
    fn a_short_period_gives_the_continuous_figure_and_a_faster_gyro_more() {
        let arw = 1e-5;
        for a in axes() {
            for delay in [0.0, 0.1] {
                let h2 = match delay {
                    0.0 => a.h2_squared(),
                    d => a.delayed_norms(d).unwrap().h2_squared,
                };
                let continuous = 3.0 * arw * a.k_w * h2.sqrt();
                let period = 1e-2;
                let same = a.held_noise_3sigma(arw, period, delay, period).unwrap();
                assert!(
                    (same / continuous - 1.0).abs() < 0.01,
                    "{a:?} d {delay}: {same} vs {continuous}"
                );
                let faster = a
                    .held_noise_3sigma(arw, period, delay, period / 8.0)
                    .unwrap();
                println!(
                    "J {} d {delay}: continuous {continuous:.4e}, a reading a sample {same:.4e}, eight {faster:.4e}",
                    a.inertia
                );
                assert!(
                    (faster / (8f64.sqrt() * continuous) - 1.0).abs() < 0.01,
                    "{a:?} d {delay}: {faster} vs √8 × {continuous}"
                );
            }
        }
    }

    /// The variance against the sampled loop flown with random readings, 3000 seeds, at the
    /// steady cycle's first sample and its middle: a gyro 2.5 times faster than the controller
    /// and one 2.4 times slower (a reading held over two or three samples), with a delay. The
    /// readings are uniform with unit variance (the sum needs only independence and the
    /// variance); the standard deviation of 3000 draws is off by about 1.3 % (1σ), so 6 %.
    #[test]
    fn the_variance_is_the_flown_loops() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(11);
        let (period, delay) = (0.5, 0.2);
        for a in axes() {
            for gyro_period in [0.2, 1.2] {
                let grid = a.noise_grid(period, delay, gyro_period).unwrap();
                assert_eq!(grid.substeps, SUBSTEPS);
                let cycle = a
                    .held_noise_cycle(period, delay, gyro_period, grid)
                    .unwrap();
                let span = grid.span;
                for (offset, s) in [(0usize, 0usize), (1, SUBSTEPS / 2)] {
                    let t_end =
                        (span + offset) as f64 * period + s as f64 * period / SUBSTEPS as f64;
                    let readings = (t_end / gyro_period) as usize + 2;
                    let runs = 3000;
                    let mut sum2 = 0.0;
                    for _ in 0..runs {
                        let draws: Vec<f64> = (0..readings)
                            .map(|_| 3f64.sqrt() * (2.0 * rng.random::<f64>() - 1.0))
                            .collect();
                        let alpha = fly_noisy(&a, period, delay, gyro_period, &|j| draws[j], t_end);
                        sum2 += alpha * alpha;
                    }
                    let flown = (sum2 / runs as f64).sqrt();
                    let predicted = cycle[offset * SUBSTEPS + s].sqrt();
                    println!(
                        "J {} Δt {gyro_period} at +{offset}T +{s}/{SUBSTEPS}: flown {flown:.4e}, predicted {predicted:.4e}",
                        a.inertia
                    );
                    assert!(
                        (flown / predicted - 1.0).abs() < 0.06,
                        "{a:?} Δt {gyro_period} at +{offset}T +{s}: flown {flown}, predicted {predicted}"
                    );
                }
            }
        }
    }

    /// The prefix sums give the module's double sum as written, Σ_j (Σ_{k ∈ j} h(t − t_k))²,
    /// term by term, for a faster and a slower gyro.
    #[test]
    fn the_prefix_sums_are_the_plain_sum() {
        let (period, delay) = (0.5, 0.2);
        for a in axes() {
            for gyro_period in [0.2, 1.2] {
                let grid = a.noise_grid(period, delay, gyro_period).unwrap();
                let cycle = a
                    .held_noise_cycle(period, delay, gyro_period, grid)
                    .unwrap();
                let h = a.rate_error_response(period, delay, grid.span + grid.cycle, grid.substeps);
                let reading = |k: usize| ((k as f64 * period) / gyro_period + 1e-9).floor() as i64;
                for (i, last) in (grid.span..grid.span + grid.cycle).enumerate() {
                    for s in 0..grid.substeps {
                        let mut by_reading = std::collections::BTreeMap::<i64, f64>::new();
                        for k in last + 1 - grid.span..=last {
                            *by_reading.entry(reading(k)).or_default() +=
                                h[(last - k) * grid.substeps + s];
                        }
                        let plain: f64 = by_reading.values().map(|g| g * g).sum();
                        let fast = cycle[i * grid.substeps + s];
                        assert!((fast - plain).abs() <= 1e-12 * plain, "{fast} vs {plain}");
                    }
                }
            }
        }
    }

    /// Over-damped loops (ζ from 1.5 to 10, the slow ones' responses settling over thousands
    /// of periods) with one reading a sample: the geometric tail is taken (their responses
    /// come to one mode) and gives the full double sum over the grid to 1e-9, at every point
    /// of the cycle.
    #[test]
    fn the_geometric_tail_is_the_whole_sum() {
        for (zeta, delay, gyro_period) in [(1.5, 0.0, 0.5), (3.0, 0.2, 0.2), (10.0, 0.1, 0.5)] {
            let (j, ka) = (2.0, 0.01);
            let a = AxisLoop {
                inertia: j,
                k_a: ka,
                k_w: zeta * (8.0 * ka * j).sqrt(),
            };
            let period = 0.5;
            let grid = a.noise_grid(period, delay, gyro_period).unwrap();
            let tail = a
                .one_reading_a_sample_variance(period, delay, grid)
                .expect("one mode");
            let whole = a
                .grouped_variance(period, delay, gyro_period, grid)
                .unwrap();
            assert_eq!(tail.len(), whole.len());
            for (t, w) in tail.iter().zip(&whole) {
                assert!((t / w - 1.0).abs() < 1e-9, "ζ {zeta}: {t} against {w}");
            }
            println!("ζ {zeta}: span {} periods", grid.span);
        }
    }

    /// Where the response would pass [`MAX_POINTS`] even at one point a period, the figure is
    /// the short-period limit, which the grid at one point a period just above that period
    /// agrees with (0.5 %), for one reading a sample and for a gyro four times faster.
    #[test]
    fn a_period_too_short_for_the_grid_takes_the_limit() {
        let a = axes()[0];
        let arw = 1e-5;
        let horizon = 2.0 * a.settling_horizon();
        let coarsest = horizon / MAX_POINTS as f64;
        let (gridded, limit) = (1.2 * coarsest, 0.8 * coarsest);
        assert_eq!(a.noise_grid(gridded, 0.0, gridded).unwrap().substeps, 1);
        assert!(a.noise_grid(limit, 0.0, limit).is_none());
        for readings in [1.0, 4.0] {
            let on_grid = a
                .held_noise_3sigma(arw, gridded, 0.0, gridded / readings)
                .unwrap();
            let from_limit = a
                .held_noise_3sigma(arw, limit, 0.0, limit / readings)
                .unwrap();
            let expected = 3.0 * arw * a.k_w * a.h2_squared().sqrt() * readings.sqrt();
            assert!((from_limit / expected - 1.0).abs() < 1e-12);
            assert!(
                (on_grid / from_limit - 1.0).abs() < 5e-3,
                "{on_grid} vs {from_limit}"
            );
        }
    }
}
