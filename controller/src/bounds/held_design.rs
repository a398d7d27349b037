//! The inverse problem of sec. 1.5–1.6 for the loop as flown: the smallest gains whose
//! sampled-loop bounds (the held module) meet an accuracy requirement when the command is held
//! over a control period T and acts a delay d after its sample.
//!
//! [`super::design`] solves it for the continuous loop, whose bounds the sampled loop can pass:
//! its gains put the attitude bound exactly on the requirement, and the hold's defect adds to
//! the error (held module). Here every candidate is judged by the held bounds,
//! `ℓ0 M/(1 − T V(φ))` and `ℓ1 M/(1 − T V(φ))` on every axis, which grow with the gains through
//! V(φ) while ℓ0 falls as 1/(2k_a): raising the gains first buys accuracy, then loses it to the
//! hold. The family searched first is the continuous design's: k_a from `M/(2δα)` up (no loop
//! meets the requirement below it, since ℓ0 ≥ |∫g_d| = 1/(2k_a) and the factor is at least 1),
//! and for each k_a the rate gains from `√(8 k_a J_max)` up (no axis oscillates without the
//! delay). Where that family finds nothing (the period too long for its least gains, no pair
//! meeting the requirement, or a delay past its margins), the same search runs on the wider
//! family whose rate gains
//! start at [`DAMPING_FLOOR`] of that: less rate gain makes the hold's factor smaller (V's jump
//! is k_ω/J) at the cost of a ringing ∫|g|, and the bounds hold for any damping. The damped
//! family is tried first so that a requirement it meets is met without ringing; the design
//! returns each axis's damping.
//!
//! - k_a is the first point of a geometric scan of ratio [`SCAN_RATIO`] at which some k_ω of
//!   its own scan meets both requirements, then bisected against the scan point below it to
//!   [`TOLERANCE`] relative: a crossing of feasibility, which is the least k_a unless
//!   feasibility comes and goes within one scan ratio.
//! - k_ω is the least on its scan at that k_a, bisected likewise.
//! - A scan ends at its first point where the hold's factor does not exist (`T V ≥ 1` on some
//!   axis; for k_a, at its first rate gain), since V grows with the gains (its jump k_ω/J
//!   alone reaches 1/T); or where the attitude bound fails and has grown since the last
//!   point: raising the gains further only adds to the hold's factor. Under a delay, a rate
//!   scan passes over its points below critical damping where the figures do not exist: the
//!   delay margin rises with k_ω to a peak, so a loop too lightly damped to stand the delay
//!   may be followed by one that does. When nothing on the scans certifies, the refusal names
//!   the period and the delay, and the best bounds found.
//! - The delay alone is refused where it is past the widest margin of the family's rate gains
//!   at the least k_a (every larger k_a stands less), or where no point of the scans has
//!   figures, the delay stood only by loops too near their margin for the bound.
//!
//!
//! On an estimate (the knowledge module) the attitude requirement is the pointing bound's, the
//! true error: the knowledge errors enter as the held torques `2k_a δθ + k_ω δβ` beside M, and
//! the gyro noise's 3σ (the held_noise module) adds to them. The attitude knowledge error
//! passes to the pointing at least whole (`ℓ0 2k_a δθ ≥ δθ`), so k_a starts from
//! `M/(2(δα − δθ))`, and a requirement within δθ is refused. The rate requirement is then on
//! the bounded inputs' part of the rate error: the gyro's white noise has no bounded rate.
//!
//! The returned gains carry the held bounds they reach, evaluated at them: the certificate is
//! those numbers, whatever the search's minimality.

use super::{bounds, AxisKnowledge, AxisLoop, Bounds, DesignError};
use crate::figure::Figure;

/// Ratio between successive gains of a scan.
pub const SCAN_RATIO: f64 = 1.1;

/// Relative width to which a scan's crossing is bisected.
pub const TOLERANCE: f64 = 1e-4;

/// Scan points at most per gain (a factor 1.1^200 ≈ 2e8 above the first).
const MAX_SCAN: usize = 200;

/// The least damping ratio of the wider family, on the largest inertia's axis (every other
/// axis is damped more): its rate gains start at this fraction of `√(8 k_a J_max)`. A lightly
/// damped loop's ∫|g| grows as the damping falls, while its hold factor shrinks with k_ω, so
/// where the family from critical damping up finds no gains some under-damped pair may. Summed
/// over the half-periods of `e^{−ζω_n t} sin ω_d t`, the continuous loop's
/// `∫|g| = coth(πζ/(2√(1 − ζ²)))/(2k_a)`: 3.2 times the damped loop's 1/(2k_a) at ζ = 0.2, and
/// 6.4 times at 0.1, so the search ends at a fifth of critical (the designs found sit near
/// ζ ≈ 0.35).
pub const DAMPING_FLOOR: f64 = 0.2;

/// Gains found by [`held_design`], with the sampled loop's bounds at them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldDesign {
    /// DCM attitude gain, N·m.
    pub k_a: f64,
    /// The equivalent quaternion gain `k_q = 4 k_a`, N·m.
    pub k_q: f64,
    /// Rate gain, N·m·s.
    pub k_w: f64,
    /// The continuous loop's bounds at these gains, each axis under its own disturbance bound.
    pub continuous: Bounds,
    /// The sampled loop's bounds at these gains (held module) under the bounded inputs (M,
    /// and on an estimate the knowledge errors as torques); the rate's meets the requirement.
    pub held: Bounds,
    /// The true attitude error's bound: `held.attitude_rad` plus the gyro noise's 3σ (equal to
    /// it on the true state); it meets the attitude requirement.
    pub pointing_rad: [f64; 3],
    /// Each axis's hold factor `1/(1 − T V(φ))`.
    pub hold_factor: [f64; 3],
    /// Each axis loop's damping at these gains: under-damped only where no gains from
    /// critical damping up certify ([`DAMPING_FLOOR`]).
    pub damping: [super::Damping; 3],
}

/// What the search judges a pair of gains by: the sampled loop's worst pointing and rate
/// bounds over the axes, with each axis's figures.
#[derive(Clone, Copy, Debug)]
struct Worst {
    attitude: f64,
    rate: f64,
    axes: [AxisFigures; 3],
}

/// One axis's sampled-loop figures at a pair of gains.
#[derive(Clone, Copy, Debug)]
struct AxisFigures {
    held_attitude: f64,
    held_rate: f64,
    pointing: f64,
    factor: f64,
}

/// What a rate-gain scan that met nothing saw: its first point's attitude bound (None: the
/// hold's factor does not exist there) and the (attitude, rate) bounds nearest the requirement.
#[derive(Clone, Copy, Debug)]
struct Unmet {
    first: Option<f64>,
    best: Option<(f64, f64)>,
}

/// The problem: inertias, each axis's disturbance bound and knowledge, requirements, period
/// and delay.
struct Problem {
    inertia: [f64; 3],
    m_max: [f64; 3],
    attitude: f64,
    rate: f64,
    period: f64,
    delay: f64,
    knowledge: [AxisKnowledge; 3],
    /// The family's least rate gain as a fraction of `√(8 k_a J_max)`: 1 for critical damping
    /// on the largest inertia, [`DAMPING_FLOOR`] for the wider family.
    floor: f64,
}

impl Problem {
    /// The figures at (k_a, k_ω); None where the hold's factor, or the noise's settling, does
    /// not exist on some axis.
    fn worst(&self, k_a: f64, k_w: f64) -> Option<Worst> {
        let axis = |i: usize| {
            let (k, m_max) = (&self.knowledge[i], self.m_max[i]);
            let torque = m_max + 2.0 * k_a * k.attitude + k_w * k.bias;
            let axis = AxisLoop {
                inertia: self.inertia[i],
                k_a,
                k_w,
            };
            let n = axis.held_norms(self.period, self.delay)?;
            let (pointing, _) = axis.held_pointing_bound(&n, m_max, k)?;
            Some(AxisFigures {
                held_attitude: n.attitude_l1 * n.amplification * torque,
                held_rate: n.rate_l1 * n.amplification * torque,
                pointing,
                factor: n.amplification,
            })
        };
        let axes = [axis(0)?, axis(1)?, axis(2)?];
        Some(Worst {
            attitude: axes.iter().map(|a| a.pointing).fold(0.0, f64::max),
            rate: axes.iter().map(|a| a.held_rate).fold(0.0, f64::max),
            axes,
        })
    }

    fn meets(&self, w: &Worst) -> bool {
        w.attitude <= self.attitude && w.rate <= self.rate
    }

    /// How far (attitude, rate) bounds are from the requirement: their larger ratio to it (1
    /// or less meets it).
    fn shortfall(&self, (attitude, rate): (f64, f64)) -> f64 {
        (attitude / self.attitude).max(rate / self.rate)
    }

    /// `seen` if it is nearer the requirement than `best`.
    fn nearer(&self, best: Option<(f64, f64)>, seen: (f64, f64)) -> Option<(f64, f64)> {
        match best {
            Some(b) if self.shortfall(b) <= self.shortfall(seen) => Some(b),
            _ => Some(seen),
        }
    }

    /// The rate gain of critical damping on the largest inertia at `k_a`: `√(8 k_a J_max)`.
    fn critical_rate_gain(&self, k_a: f64) -> f64 {
        let j_max = self.inertia.iter().cloned().fold(0.0, f64::max);
        (8.0 * k_a * j_max).sqrt()
    }

    /// The family's least rate gain at `k_a`: `floor √(8 k_a J_max)`.
    fn first_rate_gain(&self, k_a: f64) -> f64 {
        self.floor * self.critical_rate_gain(k_a)
    }

    /// The least delay margin over the axes at (k_a, k_ω), s.
    fn delay_margin(&self, k_a: f64, k_w: f64) -> f64 {
        self.inertia
            .map(|inertia| AxisLoop { inertia, k_a, k_w }.delay_margin())
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }

    /// The rate gain of the family at `k_a` whose loop stands the longest delay, and that
    /// least margin over the axes (s).
    ///
    /// An axis's margin is `f(ζ)/ω_n` with `ω_n = √(2k_a/J)` and `ζ = k_ω/(2√(2k_a J))`
    /// (the delayed module's closed form, in those variables), and f rises to its one peak
    /// near ζ = 0.64 and falls past it (a test holds it on a grid). So each axis's margin is
    /// unimodal in k_ω, the least of them over the axes is too (each is quasi-concave, and
    /// so is their minimum), and it falls past critical damping on the largest inertia,
    /// where every axis is past its peak: the widest margin lies between the family's least
    /// rate gain and critical, found there by golden-section search on ln k_ω to
    /// [`TOLERANCE`]. At each ζ the margin falls as `1/ω_n ∝ k_a^{−1/2}`, so a larger k_a
    /// stands less.
    fn widest_margin(&self, k_a: f64) -> (f64, f64) {
        let critical = self.critical_rate_gain(k_a);
        let margin_at = |ln_k_w: f64| self.delay_margin(k_a, ln_k_w.exp());
        let (mut lo, mut hi) = (self.first_rate_gain(k_a).ln(), critical.ln());
        if lo >= hi {
            return (self.first_rate_gain(k_a), margin_at(lo));
        }
        let golden = 0.5 * (5.0_f64.sqrt() - 1.0);
        let (mut a, mut b) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
        let (mut at_a, mut at_b) = (margin_at(a), margin_at(b));
        while hi - lo > TOLERANCE {
            if at_a < at_b {
                (lo, a, at_a) = (a, b, at_b);
                b = lo + golden * (hi - lo);
                at_b = margin_at(b);
            } else {
                (hi, b, at_b) = (b, a, at_a);
                a = hi - golden * (hi - lo);
                at_a = margin_at(a);
            }
        }
        let best = if at_a >= at_b { a } else { b };
        (best.exp(), margin_at(best))
    }

    /// The least rate gain ≥ [`Self::first_rate_gain`] on its scan (bisected) that meets both
    /// requirements at `k_a`, with its figures; else what the scan saw.
    ///
    /// Under a delay, the scan's points below critical damping where the figures do not exist
    /// are passed over until the first where they do: the delay margin rises with k_ω up to
    /// its peak ([`Self::widest_margin`]), so an under-damped loop too lightly damped to stand
    /// the delay may be followed by one that does.
    fn rate_gain(&self, k_a: f64) -> Result<(f64, Worst), Unmet> {
        let mut unmet = Unmet {
            first: None,
            best: None,
        };
        let critical = self.critical_rate_gain(k_a);
        let mut below: Option<(f64, Worst)> = None;
        // The scan's last point, which did not meet (its figures may not exist).
        let mut lower: Option<f64> = None;
        let mut k_w = self.first_rate_gain(k_a);
        for _ in 0..MAX_SCAN {
            let Some(w) = self.worst(k_a, k_w) else {
                if self.delay > 0.0 && below.is_none() && k_w < critical {
                    lower = Some(k_w);
                    k_w *= SCAN_RATIO;
                    continue;
                }
                break;
            };
            if self.meets(&w) {
                return Ok(match lower {
                    None => (k_w, w),
                    Some(lo) => self.bisect(lo, (k_w, w), |k| self.worst(k_a, k)),
                });
            }
            if below.is_some_and(|(_, b)| w.attitude > self.attitude && w.attitude >= b.attitude) {
                // The attitude bound fails and grows with k_ω: past here it only grows.
                break;
            }
            unmet.first.get_or_insert(w.attitude);
            unmet.best = self.nearer(unmet.best, (w.attitude, w.rate));
            below = Some((k_w, w));
            lower = Some(k_w);
            k_w *= SCAN_RATIO;
        }
        Err(unmet)
    }

    /// Bisect between `lo` (fails) and `hi` (meets, with its figures) to [`TOLERANCE`]; the
    /// upper end, which meets, is returned.
    fn bisect(
        &self,
        mut lo: f64,
        mut hi: (f64, Worst),
        at: impl Fn(f64) -> Option<Worst>,
    ) -> (f64, Worst) {
        while hi.0 - lo > TOLERANCE * hi.0 {
            let mid = 0.5 * (lo + hi.0);
            match at(mid) {
                Some(w) if self.meets(&w) => hi = (mid, w),
                _ => lo = mid,
            }
        }
        hi
    }
}

/// Why no held design was returned.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum HeldDesignError {
    /// An argument is out of its domain.
    #[error(transparent)]
    Argument(#[from] DesignError),
    /// The delay is negative or not finite.
    #[error(
        "delay_s = {v0} must be finite and zero or more",
        v0 = Figure::of(.0),
    )]
    Delay(f64),
    /// The delay destabilises, or all but destabilises, every loop of the family that could
    /// meet the requirement: it is past the widest margin of any rate gain at the least k_a
    /// (a larger k_a stands less), or so near it that no loop of the scans has a bound.
    #[error(
        "delay_s = {delay_s} s destabilises, or all but destabilises, every loop that could \
         meet |attitude| <= {attitude_rad} rad: at the least gain that could (k_a = {k_a} N.m) \
         the longest delay any rate gain from {damping_floor} of critical damping (on the \
         largest inertia) up stands is {margin_s} s (at k_w = {k_w} N.m.s), a loop that near \
         its margin rings too long for the hold's bound, and larger gains stand less; a \
         shorter delay or a looser requirement certifies",
        delay_s = Figure::of(.delay_s),
        attitude_rad = Figure::of(.attitude_rad),
        damping_floor = Figure::of(.damping_floor),
        k_a = Figure::of(.k_a),
        k_w = Figure::of(.k_w),
        margin_s = Figure::of(.margin_s),
    )]
    UnstableDelay {
        delay_s: f64,
        attitude_rad: f64,
        /// The least rate gain searched, as a fraction of critical damping on the largest
        /// inertia.
        damping_floor: f64,
        k_a: f64,
        /// The rate gain with the widest margin at `k_a`, N.m.s.
        k_w: f64,
        /// The least delay margin over the axes at those gains, s.
        margin_s: f64,
    },
    /// The period is too long for the hold's bound at the least gains that could meet the
    /// requirement.
    #[error(
        "period_s = {period_s} s is too long to certify |attitude| <= {attitude_rad} rad: at the \
         least gains that could meet it (k_a = {k_a} N.m, k_w = {k_w} N.m.s) the hold's bound \
         needs T V < 1, a period under {longest_period_s} s, and larger gains need a shorter one",
        period_s = Figure::of(.period_s),
        attitude_rad = Figure::of(.attitude_rad),
        k_a = Figure::of(.k_a),
        k_w = Figure::of(.k_w),
        longest_period_s = Figure::of(.longest_period_s),
    )]
    HoldTooLong {
        period_s: f64,
        attitude_rad: f64,
        k_a: f64,
        k_w: f64,
        longest_period_s: f64,
    },
    /// The attitude knowledge error alone passes the requirement to the pointing.
    #[error(
        "|attitude| <= {attitude_rad} rad cannot be certified on knowledge off by up to \
         {knowledge_rad} rad: the attitude knowledge error passes to the pointing at least whole; \
         a better estimate or a looser requirement certifies",
        attitude_rad = Figure::of(.attitude_rad),
        knowledge_rad = Figure::of(.knowledge_rad),
    )]
    KnowledgeExceeds {
        attitude_rad: f64,
        knowledge_rad: f64,
    },
    /// No gains of the family certify at this period and delay.
    #[error(
        "no gains with k_w from {damping_floor} of critical damping (on the largest inertia) up \
         certify |attitude| <= {attitude_rad} rad and |rate| <= {rate_rad_s} rad/s with the \
         command held over period_s = {period_s} s (delay_s = {delay_s} s): the hold's \
         factor 1/(1 - T V) grows with the gains (and under a delay so does the response's \
         ringing, the delay nearing the margin), and the best sampled-loop bounds found are \
         {best_attitude_rad} rad and {best_rate_rad_s} rad/s; a shorter period, a shorter delay \
         or a looser requirement certifies",
        damping_floor = Figure::of(.damping_floor),
        attitude_rad = Figure::of(.attitude_rad),
        rate_rad_s = Figure::of(.rate_rad_s),
        period_s = Figure::of(.period_s),
        delay_s = Figure::of(.delay_s),
        best_attitude_rad = Figure::of(.best_attitude_rad),
        best_rate_rad_s = Figure::of(.best_rate_rad_s),
    )]
    HoldLimits {
        /// The least rate gain searched, as a fraction of critical damping on the largest
        /// inertia.
        damping_floor: f64,
        attitude_rad: f64,
        rate_rad_s: f64,
        period_s: f64,
        delay_s: f64,
        best_attitude_rad: f64,
        best_rate_rad_s: f64,
    },
}

/// The smallest gains (module docs) whose sampled-loop bounds meet `|δα_i| ≤ attitude_rad`
/// and `|δω_i| ≤ rate_rad_s` on every axis i under `|M_dist,i| ≤ m_max[i]`, with the command
/// held over `period` (s, > 0) and acting `delay` (s, ≥ 0) after its sample, and the law
/// acting on knowledge off by `knowledge[i]` about axis i (all zero: the true state).
///
/// Each axis is judged by its own figures: the gains are one pair for all three, so an axis
/// with a smaller disturbance or better knowledge than the worst one's is held to its own,
/// not the worst's, and the axis that binds is the one whose bound is largest at the gains.
/// The least k_a any axis allows is `max_i M_i/(2(δα − δθ_i))` (its pointing is at least
/// `M_i/(2k_a) + δθ_i`). A bound of zero on an axis is allowed; the largest must be positive.
pub fn held_design(
    inertia: [f64; 3],
    m_max: [f64; 3],
    attitude_rad: f64,
    rate_rad_s: f64,
    period: f64,
    delay: f64,
    knowledge: &[AxisKnowledge; 3],
) -> Result<HeldDesign, HeldDesignError> {
    super::check_requirement(inertia, m_max, attitude_rad, rate_rad_s)?;
    super::check_positive(&[("period_s", period)])?;
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(HeldDesignError::Delay(delay));
    }
    let problem = Problem {
        inertia,
        m_max,
        attitude: attitude_rad,
        rate: rate_rad_s,
        period,
        delay,
        knowledge: *knowledge,
        floor: 1.0,
    };
    let worst_knowledge = knowledge.iter().map(|k| k.attitude).fold(0.0, f64::max);
    if attitude_rad <= worst_knowledge {
        return Err(HeldDesignError::KnowledgeExceeds {
            attitude_rad,
            knowledge_rad: worst_knowledge,
        });
    }
    // The damped family first; where the hold or the delay leaves it nothing, the wider one,
    // whose under-damped loops stand longer delays (the margin peaks near ζ = 0.64) and
    // ring less under the hold's factor.
    match search(&problem) {
        Err(
            HeldDesignError::HoldTooLong { .. }
            | HeldDesignError::HoldLimits { .. }
            | HeldDesignError::UnstableDelay { .. },
        ) => search(&Problem {
            floor: DAMPING_FLOOR,
            ..problem
        }),
        found => found,
    }
}

/// The least gains of `problem`'s family (its rate gains from `floor` of critical damping on
/// the largest inertia up), as [`held_design`] describes.
fn search(problem: &Problem) -> Result<HeldDesign, HeldDesignError> {
    let Problem {
        inertia,
        m_max,
        attitude: attitude_rad,
        rate: rate_rad_s,
        period,
        delay,
        ref knowledge,
        floor,
    } = *problem;
    let first = (0..3)
        .map(|i| m_max[i] / (2.0 * (attitude_rad - knowledge[i].attitude)))
        .fold(0.0, f64::max);
    // A delay past the widest margin of the family's gains at the least k_a is past every
    // larger k_a's too (widest_margin).
    let (widest_k_w, widest) = problem.widest_margin(first);
    let delay_binds = || HeldDesignError::UnstableDelay {
        delay_s: delay,
        attitude_rad,
        damping_floor: floor,
        k_a: first,
        k_w: widest_k_w,
        margin_s: widest,
    };
    if delay >= widest {
        return Err(delay_binds());
    }
    // The scans' first point: its V (at T = 0, where the factor exists wherever the delay is
    // stood) tells the longest period any gains of the family can be certified at, V growing
    // with the gains. Where the delay is not stood there, the scans find where it is.
    let first_k_w = problem.first_rate_gain(first);
    let variation = inertia
        .map(|inertia| {
            AxisLoop {
                inertia,
                k_a: first,
                k_w: first_k_w,
            }
            .held_norms(0.0, delay)
            .map(|n| n.command_variation)
        })
        .into_iter()
        .try_fold(0.0, |v: f64, n| n.map(|n| v.max(n)));
    if let Some(variation) = variation.filter(|v| period * v >= 1.0) {
        return Err(HeldDesignError::HoldTooLong {
            period_s: period,
            attitude_rad,
            k_a: first,
            k_w: first_k_w,
            longest_period_s: 1.0 / variation,
        });
    }
    let mut best: Option<(f64, f64)> = None;
    let mut previous: Option<f64> = None;
    let mut below = None;
    let mut k_a = first;
    for _ in 0..MAX_SCAN {
        match problem.rate_gain(k_a) {
            Ok(found) => {
                let (k_a, (k_w, w)) = match below {
                    None => (k_a, found),
                    Some(lo) => {
                        // Bisect k_a on "some k_ω meets", carrying the k_ω found.
                        let (mut lo, mut hi) = (lo, (k_a, found));
                        while hi.0 - lo > TOLERANCE * hi.0 {
                            let mid = 0.5 * (lo + hi.0);
                            match problem.rate_gain(mid) {
                                Ok(f) => hi = (mid, f),
                                Err(_) => lo = mid,
                            }
                        }
                        hi
                    }
                };
                return Ok(HeldDesign {
                    k_a,
                    k_q: 4.0 * k_a,
                    k_w,
                    damping: inertia.map(|inertia| AxisLoop { inertia, k_a, k_w }.damping()),
                    continuous: bounds(inertia, k_a, k_w, m_max),
                    held: Bounds {
                        attitude_rad: w.axes.map(|a| a.held_attitude),
                        rate_rad_s: w.axes.map(|a| a.held_rate),
                    },
                    pointing_rad: w.axes.map(|a| a.pointing),
                    hold_factor: w.axes.map(|a| a.factor),
                });
            }
            Err(unmet) => {
                let Some(first) = unmet.first else {
                    // The hold's factor is gone at this k_a's first rate gain: at every
                    // larger k_a too.
                    break;
                };
                if let Some(best_seen) = unmet.best {
                    best = problem.nearer(best, best_seen);
                }
                if previous.is_some_and(|p: f64| first > attitude_rad && first >= p) {
                    // The attitude bound fails and grows with k_a: past here it only grows.
                    break;
                }
                previous = Some(first);
            }
        }
        below = Some(k_a);
        k_a *= SCAN_RATIO;
    }
    if best.is_none() && delay > 0.0 {
        // No scan point had figures: the delay is stood only by loops so near their margin
        // that the bound cannot be taken (the period's own limit was ruled out above, at the
        // first point, or the delay rules out that point itself).
        return Err(delay_binds());
    }
    Err(HeldDesignError::HoldLimits {
        damping_floor: floor,
        attitude_rad,
        rate_rad_s,
        period_s: period,
        delay_s: delay,
        best_attitude_rad: best.map_or(f64::INFINITY, |b| b.0),
        best_rate_rad_s: best.map_or(f64::INFINITY, |b| b.1),
    })
}

#[cfg(test)]
mod tests;
