//! The certificate: whether the no-entry guarantee survives the loop users run, with wheels
//! that saturate and a zero-order hold, from this start.
//!
//! The continuous law gives `V̇ = −k_ω|ω|² ≤ 0` (module docs of `keepout`), so it never leaves
//! the sublevel set `S = {V ≤ V(0)}`, and n never reaches a zone, where `V ≥ V_in > V(0)`. The
//! sampled loop realises that law only where the wheels can give what it asks, and only as
//! closely as the hold follows it. The certificate checks both over S; the height margin
//! `V_in − V(0) = ε V(0)` is the room the hold's defect may use.
//!
//! **Rate.** On S, `½λ_min|ω|² ≤ ½(ω, Jω) = V − k_r P(x) ≤ V(0) − k_r P(x)`, so with n at the
//! inertial direction x, `|ω| ≤ ω(x) = √(2(V(0) − k_r P(x))/λ_min)`.
//!
//! **1. Torque.** The wheels must give `Ḣ = −M_ctrl − ω×H` (1.8). The law cancels the modelled
//! torques, so the total momentum `K = Jω + H` keeps its length |K0|, and with M_ctrl of the
//! module docs the gyroscopic terms cancel:
//! `Ḣ = k_ω ω + p(x) − M_add − ω × K`, `p = k_r (1 + F)(b × n) + k_r g Σ f_i' u_i`, so
//!
//! `|Ḣ| ≤ T(x) = |p(x)| + (k_ω + |K0|) ω(x) + M_add,max`.
//!
//! The condition is `max_S T ≤ τ_a`, the torque the wheels realise in every direction
//! ([`crate::WheelArray::guaranteed_torque`]); when it holds, every sample's torque is the
//! law's. In ring i, `P ≥ g (1 + f_i(λ))`, which bounds ω(x), and:
//! - for a fixed cone, n at angle ρ = α + λw from its axis h and θ from n_ref (d = ∠(n_ref, h),
//!   `|d − ρ| ≤ θ ≤ min(d + ρ, 2π − d − ρ)`), the pull `t1 = k_r (1 + f) sin θ` toward n_ref and
//!   the push `t2 = k_r g |f'|/w` away from h meet at the angle φ of the spherical law of
//!   cosines, `cos d = cos θ cos ρ + sin θ sin ρ cos φ`, so `|p|² = t1² + t2² − 2 t1 t2 cos φ`,
//!   maximised over (λ, θ) on a grid;
//! - for an ellipse or a moving zone, `|p| ≤ t1 + k_r g |f'| m/w` (`|u| ≤ m/w`, m = 2 for an
//!   ellipse), with g over the range its influence cap allows;
//! - zones whose influence caps meet add each other's peak terms (`F ≤ f_i + Σ H_j`), summed.
//!
//! Outside every ring `T = k_r sin θ + (k_ω + |K0|) ω + M_add,max`, maximised over θ.
//!
//! **Delay.** With a command delay d (`[controller] delay_s`) the command computed from the
//! sample at t_k acts from `t_k + d` until the next one arrives, at `t_{k+1} + d`: the command
//! acting at any time was computed from a state between d and `T + d` old (T the period),
//! `T/2 + d` on average. Conditions 2–4 below take that age; with d = 0 they are the
//! zero-order hold's.
//!
//! **2. Momentum.** `|H| = |K − Jω| ≤ |K0| + λ_max ω_max`, and a command, until the next one
//! acts, adds at most `τ_a (T + d)`: the condition is `|K0| + λ_max ω_max + τ_a (T + d) ≤ H_a`
//! ([`crate::WheelArray::guaranteed_momentum`]), so no wheel reaches its momentum limit.
//!
//! **3. Hold.** The wheels hold the torque of a state up to `T + d` old. Two effects bound T in
//! ring i, where the law's torque changes fastest:
//! - *turn*: `P ≥ g_lo,i` there, so n turns at most `ω_i (T + d)` between a sample and the end
//!   of its command, `ω_i = √(2(V(0) − k_r g_lo,i)/λ_min)`; the rule `ω_i (T + d) ≤ w_i/2`
//!   samples every crossing of the ring at least twice and acts on the first sample inside it
//!   before n is through;
//! - *stiffness*: across the ring the position torque changes at most at
//!   `κ_i = k_r (ĝ_i 6H_i m_i/w_i² + 1.5 H_i m_i/w_i + 1 + H_i)` N·m/rad (|f''| ≤ 6H, |f'| ≤ 1.5H,
//!   ĝ_i the largest g the ring reaches on S). Linearised, a stiffness `κ` acting on the
//!   position an average age τ old, `κ x(t − τ) ≈ κ x − κ τ ẋ`, takes `κ τ` from the damping
//!   k_ω; the oscillation's energy cannot grow while `κ τ ≤ k_ω`, whatever J. With τ = T/2 + d:
//!   `T + 2d ≤ 2 k_ω/κ_i` (at d = 0, one held period multiplies the energy by
//!   `1 + ½(κ/J)T²` while the damping removes the fraction `k_ω T/J`: the same rule).
//!
//! The longest period the rules allow is `min(w_i/(2ω_i) − d, 2k_ω/κ_i − 2d)` over the rings.
//! These are sampling rules, not proofs; the monitors check every integration step.
//!
//! **4. Stopping** (a necessary condition, for cones). n approaches cone i at the rate
//! `ψ0 = ((ω0,in × n0), h)/sin∠(n0, h)`. While it brakes, `|n̈| ≤ |ω̇| + |ω|²` and
//! `|ω̇| ≤ (τ_peak + |ω||K0| + ½(λ_max − λ_min)|ω|²)/λ_min`, with τ_peak the largest torque the
//! wheels give in any direction; the angle to the cone bends the path by at most
//! `|ω|² |cot∠|`. No command acts before the first arrives, at d, so n first closes `ψ0 d`;
//! to first order in the braking time (|ω| ≤ |ω0|), cancelling ψ0 then takes at least
//! `ψ0²/(2 a_max)`. When `ψ0 d + ψ0²/(2 a_max)` exceeds the clearance, no law can stop n in
//! time.

use super::geometry::influences_meet;
use super::Context;
use super::Failure;
use crate::keepout::saddle::tangent_basis;
use crate::keepout::screen::ScreenedRegion;
use crate::keepout::zone::{angle_between, cubic, Region};
use crate::keepout::KeepOutLaw;
use core::f64::consts::PI;
use nalgebra::Vector3;

/// Grid points per coordinate in the torque maximisation.
const GRID: usize = 64;

/// What the wheels and the sampling give the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation {
    /// The body torque the wheels realise in every direction, N·m.
    pub torque: f64,
    /// The largest body torque they give in any direction, N·m.
    pub peak_torque: f64,
    /// The body momentum they hold in every direction from the start, N·m·s.
    pub momentum: f64,
    /// The wheels' body momentum at the start, body axes, N·m·s.
    pub h0: Vector3<f64>,
    /// The zero-order hold's period, s.
    pub period: f64,
    /// The command delay, s (module docs): the command computed from a sample acts from this
    /// long after it until the next one arrives.
    pub delay: f64,
}

/// The certificate's figures and verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// V(0), the level of the set S the bounds hold on, J.
    pub level: f64,
    /// The bound on |Ḣ| over S, N·m.
    pub torque_demand: f64,
    /// τ_a, N·m.
    pub torque_available: f64,
    /// The bound on |H| over S, N·m·s.
    pub momentum_demand: f64,
    /// H_a, N·m·s.
    pub momentum_available: f64,
    /// The longest control period the hold rule allows at the actuation's delay, s.
    pub period_max: f64,
    /// The command delay the conditions were applied at, s.
    pub delay: f64,
    /// The conditions that fail; empty when the guarantee holds.
    pub failures: Vec<Failure>,
}

impl Certificate {
    /// True when every condition holds.
    pub fn holds(&self) -> bool {
        self.failures.is_empty()
    }
}

/// One ring's place relative to n_ref over the run: the range of g = 1 − cos θ over its
/// influence cap, and the scale of its gradient.
struct Ring {
    g_lo: f64,
    g_hi: f64,
    /// ∠(n_ref, centre) at a few times spanning its range over the run.
    d_range: Vec<f64>,
    /// m_i/w_i, rad⁻¹.
    gradient_scale: f64,
}

fn ring(cx: &Context, region_at: impl Fn(f64) -> Region) -> Ring {
    let (mut g_lo, mut g_hi) = (f64::INFINITY, 0.0_f64);
    let (mut d_lo, mut d_hi) = (PI, 0.0_f64);
    for &t in &cx.samples {
        let (centre, _, influence) = region_at(t).bounding_caps();
        let d = angle_between(&cx.target, &centre);
        (d_lo, d_hi) = (d_lo.min(d), d_hi.max(d));
        g_lo = g_lo.min(1.0 - (d - influence).max(0.0).cos());
        g_hi = g_hi.max(1.0 - (d + influence).min(PI).cos());
    }
    let steps = if d_hi - d_lo > 1e-9 { 8 } else { 0 };
    let d_range = (0..=steps)
        .map(|k| d_lo + (d_hi - d_lo) * k as f64 / steps.max(1) as f64)
        .collect();
    let region = region_at(0.0);
    let directions = if matches!(region, Region::Cone { .. }) {
        1.0
    } else {
        2.0
    };
    Ring {
        g_lo,
        g_hi,
        d_range,
        gradient_scale: directions / region.width(),
    }
}

/// Certify the planned law for the actuation (module docs).
///
/// `escape_points` are where M_add can act (the saddles and the antipode, at t = 0): where the
/// law is evaluated point by point, M_add,max is added only within the escape radius of one.
pub(super) fn certify(
    cx: &Context,
    law: &KeepOutLaw,
    v0: f64,
    act: &Actuation,
    escape_points: &[Vector3<f64>],
) -> Certificate {
    let spec = cx.spec;
    let k_r = spec.k_r;
    let eigen = spec.inertia.symmetric_eigenvalues();
    let (l_min, l_max) = (eigen.min(), eigen.max());
    let level = v0;
    let rate = |potential: f64| (2.0 * (level - k_r * potential).max(0.0) / l_min).sqrt();
    let k0 = (spec.inertia * spec.w0 + act.h0).norm();
    let m_add = spec.escape.map_or(0.0, |(m, _)| m);
    let escape_radius = spec.escape.map_or(0.0, |(_, d)| d);
    // Within the escape radius, by its cosine (the radius is below π).
    let cos_escape = escape_radius.cos();
    let near = |x: &Vector3<f64>| {
        escape_radius > 0.0 && escape_points.iter().any(|s| x.dot(s) > cos_escape)
    };
    let screens: Vec<ScreenedRegion> = law
        .zones
        .iter()
        .map(|z| ScreenedRegion::new(z.region_at(0.0)))
        .collect();
    let rate_gain = spec.k_w + k0;
    // The rate-dependent part of T at potential P.
    let rate_term = |potential: f64| rate_gain * rate(potential);
    let mut failures = Vec::new();

    let rings: Vec<Ring> = law
        .zones
        .iter()
        .map(|z| ring(cx, |t| z.region_at(t)))
        .collect();
    // Zones whose influence caps can meet add their peak terms to each other's.
    let meet = |i: usize, j: usize| {
        let (a, b) = (&law.zones[i], &law.zones[j]);
        cx.samples
            .iter()
            .any(|&t| influences_meet(&a.region_at(t), &b.region_at(t)))
    };

    // Outside every ring: P = g, F = 0.
    let mut demand = 0.0_f64;
    let mut peak_zone = None;
    let theta_max = if level / k_r >= 2.0 {
        PI
    } else {
        (1.0 - level / k_r).acos()
    };
    for k in 0..=GRID {
        let theta = theta_max * k as f64 / GRID as f64;
        let g = 1.0 - theta.cos();
        demand = demand.max(k_r * theta.sin() + rate_term(g) + m_add);
    }
    // In each ring, over λ and the angle from n_ref.
    for (i, (z, r)) in law.zones.iter().zip(&rings).enumerate() {
        let (mut extra_f, mut extra_gradient) = (0.0, 0.0);
        for (j, (zj, rj)) in law.zones.iter().zip(&rings).enumerate() {
            if j != i && meet(i, j) {
                extra_f += zj.height;
                extra_gradient += 1.5 * zj.height * rj.gradient_scale;
            }
        }
        let alone = extra_f == 0.0;
        for a in 0..=GRID {
            let lambda = a as f64 / GRID as f64;
            let (f, df) = cubic(z.height, lambda);
            let push_per_g = k_r * (df.abs() * r.gradient_scale + extra_gradient);
            let peak = match (z.motion, z.region) {
                // A cone alone: the exact geometry, over the range of d the run sweeps.
                (_, Region::Cone { alpha, .. }) if alone => r
                    .d_range
                    .iter()
                    .map(|&d| {
                        let rho = alpha + lambda * z.region.width();
                        fixed_cone_peak(k_r, level, (d, rho), f, push_per_g, &rate_term)
                    })
                    .fold(0.0, f64::max),
                // A fixed ellipse, or a fixed zone that meets others: the law itself, at points
                // of the ring.
                // The ring's own f(λ), a hair lower for rounding, bounds F from below there.
                (None, region) => ring_points(&region, lambda)
                    .filter_map(|x| {
                        let floor = f * (1.0 - 1e-9);
                        let t = position_peak(law, &screens, &x, floor, level, &rate_term)?;
                        let escape = if near(&x) { m_add } else { 0.0 };
                        Some(t + escape - m_add)
                    })
                    .fold(0.0, f64::max),
                _ => ring_peak(k_r, level, r, (f, extra_f), push_per_g, &rate_term),
            };
            if peak + m_add > demand {
                demand = peak + m_add;
                peak_zone = Some(z.name.to_string());
            }
        }
    }
    if demand > act.torque {
        failures.push(Failure::Torque {
            demand,
            available: act.torque,
            zone: peak_zone,
        });
    }

    let w_max = rate(0.0);
    // The age of the oldest state a command acts on (module docs, "Delay").
    let age = act.period + act.delay;
    let momentum_demand = k0 + l_max * w_max + act.torque * age;
    if momentum_demand > act.momentum {
        failures.push(Failure::Momentum {
            demand: momentum_demand,
            available: act.momentum,
        });
    }

    let mut period_max = f64::INFINITY;
    for (z, r) in law.zones.iter().zip(&rings) {
        let w_ring = rate(r.g_lo);
        let (h, width) = (z.height, z.region.width());
        let allowed = 0.5 * width;
        let turn_period = if w_ring > 0.0 {
            allowed / w_ring - act.delay
        } else {
            f64::INFINITY
        };
        let g_reach = r.g_hi.min(level / k_r);
        let m = r.gradient_scale * width;
        let stiffness =
            k_r * (g_reach * 6.0 * h * m / (width * width) + 1.5 * h * m / width + 1.0 + h);
        let stiffness_period = 2.0 * spec.k_w / stiffness - 2.0 * act.delay;
        let zone_period = turn_period.min(stiffness_period);
        period_max = period_max.min(zone_period);
        if act.period > zone_period {
            failures.push(Failure::Hold {
                zone: z.name.to_string(),
                turn: w_ring * age,
                allowed,
                stiffness_period,
                period_max: zone_period,
                delay: act.delay,
            });
        }
    }

    if let Some(f) = stopping(cx, law, act, k0, l_min, l_max) {
        failures.push(f);
    }
    Certificate {
        level,
        torque_demand: demand,
        torque_available: act.torque,
        momentum_demand,
        momentum_available: act.momentum,
        period_max,
        delay: act.delay,
        failures,
    }
}

/// The largest `|p| + rate term` in a fixed cone's ring at angle ρ from its axis, over θ
/// (module docs): `d` is ∠(n_ref, h), `f` the cubic there, `push_per_g` the push over g.
fn fixed_cone_peak(
    k_r: f64,
    level: f64,
    (d, rho): (f64, f64),
    f: f64,
    push_per_g: f64,
    rate_term: &impl Fn(f64) -> f64,
) -> f64 {
    let (lo, hi) = ((d - rho).abs(), (d + rho).min(2.0 * PI - d - rho));
    let (cos_d, (sin_rho, cos_rho)) = (d.cos(), rho.sin_cos());
    // θ rises through [lo, hi] ⊂ [0, π], and g with it: past the first point above the level,
    // every point is above it.
    (0..=GRID)
        .map(|b| lo + (hi - lo) * b as f64 / GRID as f64)
        .map_while(|theta| {
            let (sin_theta, cos_theta) = theta.sin_cos();
            let g = 1.0 - cos_theta;
            if k_r * g * (1.0 + f) > level {
                return None;
            }
            let (pull, push) = (k_r * (1.0 + f) * sin_theta, push_per_g * g);
            let sines = sin_theta * sin_rho;
            let cos_phi = if sines > 1e-12 {
                ((cos_d - cos_theta * cos_rho) / sines).clamp(-1.0, 1.0)
            } else {
                -1.0
            };
            let p = (pull * pull + push * push - 2.0 * pull * push * cos_phi)
                .max(0.0)
                .sqrt();
            Some(p + rate_term(g * (1.0 + f)))
        })
        .fold(0.0, f64::max)
}

/// The same bound for any ring, from the range of g its cap allows and the sum of the pull
/// and the push: `f` is (this zone's cubic, the peaks of the zones it meets).
fn ring_peak(
    k_r: f64,
    level: f64,
    r: &Ring,
    (f, extra_f): (f64, f64),
    push_per_g: f64,
    rate_term: &impl Fn(f64) -> f64,
) -> f64 {
    let g_top = r.g_hi.min(level / (k_r * (1.0 + f)));
    if g_top < r.g_lo {
        return 0.0;
    }
    (0..=GRID)
        .map(|b| r.g_lo + (g_top - r.g_lo) * b as f64 / GRID as f64)
        .map(|g| {
            let sin = (g * (2.0 - g)).max(0.0).sqrt();
            k_r * (1.0 + f + extra_f) * sin + push_per_g * g + rate_term(g * (1.0 + f))
        })
        .fold(0.0, f64::max)
}

/// (cos ψ, sin ψ) at ψ = πk/GRID, k < 2 GRID: the azimuths of a cone's ring points, made once.
fn around_axis() -> &'static [(f64, f64)] {
    static TABLE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..2 * GRID)
            .map(|k| {
                let psi = PI * k as f64 / GRID as f64;
                (psi.cos(), psi.sin())
            })
            .collect()
    })
}

/// Points of a region's ring at λ, inertial: on a cone's circle at ρ = α + λw, or on an
/// ellipse's confocal curve θ1 + θ2 = A + λ(B − A), both sides of the focal arc.
fn ring_points(region: &Region, lambda: f64) -> impl Iterator<Item = Vector3<f64>> {
    let points: Vec<Vector3<f64>> = match *region {
        Region::Cone { axis, alpha, beta } => {
            let rho = alpha + lambda * (beta - alpha);
            let (e1, e2) = tangent_basis(&axis);
            let (sin_rho, cos_rho) = rho.sin_cos();
            around_axis()
                .iter()
                .map(|&(cos, sin)| axis.into_inner() * cos_rho + (e1 * cos + e2 * sin) * sin_rho)
                .collect()
        }
        Region::Ellipse {
            focus1,
            focus2,
            size,
            influence,
        } => {
            let sum = size + lambda * (influence - size);
            let c = angle_between(&focus1, &focus2);
            let normal = focus1.cross(&focus2).normalize();
            let (sin_c, cos_c) = c.sin_cos();
            let sin2 = sin_c * sin_c;
            (0..=GRID)
                .flat_map(|k| {
                    // θ1 runs over [(S − c)/2, (S + c)/2], where the two circles meet.
                    let theta1 = 0.5 * (sum - c) + c * k as f64 / GRID as f64;
                    let (cos1, cos2) = (theta1.cos(), (sum - theta1).cos());
                    let a = (cos1 - cos_c * cos2) / sin2;
                    let b = (cos2 - cos_c * cos1) / sin2;
                    let in_plane = focus1.into_inner() * a + focus2.into_inner() * b;
                    let out = (1.0 - in_plane.norm_squared()).max(0.0).sqrt();
                    [in_plane + normal * out, in_plane - normal * out]
                })
                .collect()
        }
    };
    points.into_iter()
}

/// `|p(x)| + rate term` from the law itself at the inertial direction x at t = 0 (every zone's
/// term, `screens` their regions at t = 0), or None when x lies above the level. `f_floor` is a
/// lower bound of F at x that the caller knows (0 when it knows none).
fn position_peak(
    law: &KeepOutLaw,
    screens: &[ScreenedRegion],
    x: &Vector3<f64>,
    f_floor: f64,
    level: f64,
    rate_term: &impl Fn(f64) -> f64,
) -> Option<f64> {
    let target = law.target.into_inner();
    let g = 1.0 - x.dot(&target);
    // P ≥ g (1 + f_floor): a point above the level on that alone needs no zone terms.
    if law.k_r * g * (1.0 + f_floor) > level {
        return None;
    }
    let (mut f_sum, mut gradient) = (0.0, Vector3::zeros());
    // Zones that surely do not reach x add nothing: f = f' = 0 there.
    for (z, _) in law
        .zones
        .iter()
        .zip(screens)
        .filter(|(_, s)| s.may_influence(x))
    {
        // In inertial axes: the body axis is x, and D is the identity.
        let term = z.term(x, 0.0, |v| *v);
        f_sum += term.f;
        gradient += term.u * term.df;
    }
    let potential = g * (1.0 + f_sum);
    if law.k_r * potential > level {
        return None;
    }
    let p = (target.cross(x) * (1.0 + f_sum) + gradient * g) * law.k_r;
    Some(p.norm() + rate_term(potential))
}

/// Condition 4 for the fixed and moving cones at t = 0 (module docs).
fn stopping(
    cx: &Context,
    law: &KeepOutLaw,
    act: &Actuation,
    k0: f64,
    l_min: f64,
    l_max: f64,
) -> Option<Failure> {
    let w_in = cx.spec.start.to_inertial(&cx.spec.w0);
    let w = w_in.norm();
    let n_dot = w_in.cross(&cx.n0);
    law.zones.iter().find_map(|z| {
        let Region::Cone { axis, alpha, .. } = z.region_at(0.0) else {
            return None;
        };
        let angle = angle_between(&cx.n0, &axis);
        let approach = n_dot.dot(&axis) / angle.sin();
        if approach <= 0.0 {
            return None;
        }
        let a_max = (act.peak_torque + w * k0 + 0.5 * (l_max - l_min) * w * w) / l_min
            + w * w * (1.0 + (angle.cos() / angle.sin()).abs());
        let need = approach * act.delay + approach * approach / (2.0 * a_max);
        let clearance = angle - alpha;
        (need >= clearance).then(|| Failure::Stopping {
            zone: z.name.to_string(),
            need,
            clearance,
        })
    })
}
