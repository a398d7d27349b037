//! Gains chosen to certify: `k_r`, `k_ω` and the escape torque's |M_add| picked by the
//! planner, the fastest the certificate passes for the given wheels, period, command delay and
//! zones.
//!
//! # The rules
//!
//! - **k_r**, the law's stiffness, is the largest that certifies. Every term of the certificate
//!   grows with k_r: the position torque `p ∝ k_r`, the rate bound `ω(x)` through V(0) and the
//!   heights, the ring stiffness `κ_i ∝ k_r`, so a larger k_r is faster (near the target the
//!   loop is `J θ̈ + k_ω θ̇ + k_r θ = 0`) and harder to certify. The search walks k_r down a
//!   log grid from τ_a (the torque the wheels give in every direction: `|p|` alone reaches
//!   `k_r` when n is 90° from n_ref, so no larger k_r can pass) to the least k_r whose natural
//!   period `2π√(λ_max/k_r)` is the slew's duration (a slower law cannot finish it), then
//!   bisects between the first grid point that passes and the one above it.
//! - **k_ω**, the damping, is critical for the largest principal inertia about the target,
//!   `k_ω = 2√(k_r λ_max)` (the worked example's 0.2 with k_r = 0.002, J up to 4 kg·m², is
//!   1.12 times it), or at each k_r of the grid twice and four times that when critical does
//!   not pass: more damping lengthens the period a ring's stiffness allows (`T + 2d ≤ 2k_ω/κ`
//!   with the command delay d), so a delay is met by damping. With
//!   k_r given and k_ω "auto", damping ratios from 1 up to 4 and down to 0.5 are tried,
//!   critical first.
//! - **|M_add|**, the escape torque, keeps the worked example's proportion to k_r
//!   (5e-3 N·m for k_r = 0.002, [`ESCAPE_PER_K_R`]); with k_r given, it is halved until the
//!   certificate passes, down to a tenth of that.
//!
//! When no gain passes, the conditions that fail at the most permissive gains tried (the least
//! k_r, whose demands are least) are the binding limits, named by
//! [`BindingLimit`]: a gain the planner chose is never what the user is told to change.

use super::{plan, Failure, PlanError, SlewPlan, SlewSpec};

/// Damping ratios tried at each k_r of the grid when both k_r and k_ω are "auto".
const GRID_DAMPING: [f64; 3] = [1.0, 2.0, 4.0];
/// Grid points per decade.
const PER_DECADE: usize = 4;
/// Bisection steps between the grid points that bracket the largest passing k_r: the chosen
/// k_r is within 10^(1/4)^(2^-12) − 1 ≈ 1.4e-4 of the largest (relative).
const BISECTIONS: usize = 12;
/// The worked example's |M_add| per unit k_r (5e-3 N·m at k_r = 0.002 N·m).
pub const ESCAPE_PER_K_R: f64 = 2.5;
/// Damping ratios tried, in order, when k_ω is "auto" and k_r is given.
const DAMPING_RATIOS: [f64; 6] = [1.0, 1.5, 2.0, 4.0, 0.7, 0.5];

/// A gain as the user sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gain {
    /// This value.
    Given(f64),
    /// The planner picks it.
    Auto,
}

impl Gain {
    fn is_auto(self) -> bool {
        self == Gain::Auto
    }
}

/// Which gains the planner picks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRequest {
    /// k_r, N·m.
    pub k_r: Gain,
    /// k_ω, N·m·s.
    pub k_w: Gain,
    /// |M_add|, N·m, with the escape radius (rad); None: no escape torque.
    pub escape: Option<(Gain, f64)>,
}

/// The gains a plan flies with, and which of them the planner chose.
#[derive(Clone, Debug, PartialEq)]
pub struct ChosenGains {
    /// k_r, N·m.
    pub k_r: f64,
    /// k_ω, N·m·s.
    pub k_w: f64,
    /// |M_add|, N·m (None: no escape torque).
    pub escape_torque: Option<f64>,
    /// The names of the gains the planner chose (`k_r`, `k_w`, `escape_torque`).
    pub auto: Vec<&'static str>,
    /// Plans tried.
    pub plans_tried: usize,
}

/// What stops every gain of the law from certifying.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingLimit {
    /// The wheels' torque.
    Torque,
    /// The wheels' momentum.
    Momentum,
    /// The control period.
    Period,
    /// The start's clearance from a zone it approaches.
    Clearance,
}

impl BindingLimit {
    /// Its name in messages.
    pub fn name(self) -> &'static str {
        match self {
            BindingLimit::Torque => "torque",
            BindingLimit::Momentum => "momentum",
            BindingLimit::Period => "period",
            BindingLimit::Clearance => "clearance",
        }
    }

    fn of(f: &Failure) -> Self {
        match f {
            Failure::Torque { .. } => BindingLimit::Torque,
            Failure::Momentum { .. } => BindingLimit::Momentum,
            Failure::Hold { .. } => BindingLimit::Period,
            Failure::Stopping { .. } => BindingLimit::Clearance,
        }
    }
}

/// Why no gains were chosen.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GainError {
    /// The slew cannot be planned at all (its geometry), whatever the gains.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// No gain of the law passes the certificate.
    #[error("binding limit: {}: {}", .limit.name(), limit_figures(.failure))]
    Binding {
        /// The first limit that binds.
        limit: BindingLimit,
        /// Its condition at the most permissive gains tried.
        failure: Failure,
        /// Every condition failing there.
        failures: Vec<Failure>,
        /// The most permissive gains tried.
        at: Box<ChosenGains>,
    },
}

/// A failing condition's figures, without advice on the gains the planner chose.
fn limit_figures(f: &Failure) -> String {
    match f {
        Failure::Torque {
            demand,
            available,
            zone,
        } => format!(
            "even at the least gains the law asks for {demand:.3e} N·m{}, the wheels give {available:.3e} N·m in every direction; use stronger wheels or start slower",
            zone.as_ref()
                .map_or(String::new(), |z| format!(" in the ring of `{z}`"))
        ),
        Failure::Momentum { demand, available } => format!(
            "even at the least gains the wheels may have to hold {demand:.3e} N·m·s, they hold {available:.3e} N·m·s in every direction; use wheels with more momentum or start slower"
        ),
        Failure::Hold {
            zone,
            period_max,
            delay,
            ..
        } if *period_max <= 0.0 => format!(
            "even at the least gains the ring of `{zone}` cannot be held with a command delay of {delay:.3e} s, whatever the period; use a shorter delay or start slower"
        ),
        Failure::Hold {
            zone, period_max, delay, ..
        } => format!(
            "even at the least gains the ring of `{zone}` needs a control period of at most {period_max:.3e} s{}; use a shorter period or start slower",
            if *delay > 0.0 { format!(" at the {delay:.3e} s delay") } else { String::new() }
        ),
        Failure::Stopping {
            zone,
            need,
            clearance,
        } => format!(
            "the start approaches `{zone}` and needs at least {:.2}° to stop with the wheels' largest torque, but is {:.2}° from it; start slower or farther away",
            need.to_degrees(),
            clearance.to_degrees()
        ),
    }
}

/// The plan's certificate holds (a plan without actuation has none, and passes).
fn certifies(p: &SlewPlan) -> bool {
    p.report.certificate.as_ref().is_none_or(|c| c.holds())
}

/// Plan `spec` with the gains `request` sets, choosing those it leaves to the planner (see the
/// module docs). `spec`'s own k_r, k_ω and escape are replaced by the request's.
pub fn plan_with_gains(
    spec: &SlewSpec,
    request: &GainRequest,
) -> Result<(SlewPlan, ChosenGains), GainError> {
    let lambda_max = spec.inertia.symmetric_eigenvalues().max();
    let mut tried = 0;
    let mut attempt = |k_r: f64, k_w: f64, escape: Option<f64>| {
        tried += 1;
        let trial = SlewSpec {
            k_r,
            k_w,
            escape: escape.zip(request.escape.map(|(_, radius)| radius)),
            ..spec.clone()
        };
        plan(&trial).map(|p| (p, (k_r, k_w, escape)))
    };
    let escape_for = |k_r: f64| match request.escape {
        None => None,
        Some((Gain::Given(m), _)) => Some(m),
        Some((Gain::Auto, _)) => Some(ESCAPE_PER_K_R * k_r),
    };
    let critical = |k_r: f64| 2.0 * (k_r * lambda_max).sqrt();
    let mut auto = Vec::new();
    for (name, on) in [
        ("k_r", request.k_r.is_auto()),
        ("k_w", request.k_w.is_auto()),
        (
            "escape_torque",
            matches!(request.escape, Some((Gain::Auto, _))),
        ),
    ] {
        if on {
            auto.push(name);
        }
    }

    // The candidates, most demanding first; the first that certifies is taken.
    let chosen = match request.k_r {
        Gain::Auto => {
            let ratios: &[f64] = match request.k_w {
                Gain::Given(_) => &[1.0],
                Gain::Auto => &GRID_DAMPING,
            };
            let k_w_for = |k_r: f64, ratio: f64| match request.k_w {
                Gain::Given(k_w) => k_w,
                Gain::Auto => ratio * critical(k_r),
            };
            let top = spec
                .actuation
                .map_or(1.0, |a| a.torque)
                .max(f64::MIN_POSITIVE);
            let slowest = 2.0 * core::f64::consts::PI / spec.duration.max(f64::MIN_POSITIVE);
            let floor = (lambda_max * slowest * slowest).min(top);
            let steps = ((top / floor).log10() * PER_DECADE as f64).ceil() as usize;
            let at = |i: usize| (top * 10f64.powf(-(i as f64) / PER_DECADE as f64)).max(floor);
            let mut least = None;
            let mut found = None;
            'grid: for i in 0..=steps {
                let k_r = at(i);
                for &ratio in ratios {
                    let p = attempt(k_r, k_w_for(k_r, ratio), escape_for(k_r))?;
                    if certifies(&p.0) {
                        found = Some((i, ratio, p));
                        break 'grid;
                    }
                    least = Some(p);
                }
            }
            match found {
                None => return Err(binding(least, &auto, tried)),
                Some((0, _, p)) => p,
                Some((i, ratio, mut best)) => {
                    // The largest passing k_r at this damping lies in [at(i), at(i − 1)).
                    let (mut lo, mut hi) = (at(i).ln(), at(i - 1).ln());
                    for _ in 0..BISECTIONS {
                        let mid = 0.5 * (lo + hi);
                        let k_r = mid.exp();
                        let p = attempt(k_r, k_w_for(k_r, ratio), escape_for(k_r))?;
                        if certifies(&p.0) {
                            (lo, best) = (mid, p);
                        } else {
                            hi = mid;
                        }
                    }
                    best
                }
            }
        }
        Gain::Given(k_r) => {
            let k_ws: Vec<f64> = match request.k_w {
                Gain::Given(k_w) => vec![k_w],
                Gain::Auto => DAMPING_RATIOS.iter().map(|z| z * critical(k_r)).collect(),
            };
            let escapes: Vec<Option<f64>> = match request.escape {
                Some((Gain::Auto, _)) => (0..4)
                    .map(|i| Some(ESCAPE_PER_K_R * k_r / 2f64.powi(i)))
                    .chain([Some(0.1 * ESCAPE_PER_K_R * k_r)])
                    .collect(),
                _ => vec![escape_for(k_r)],
            };
            let mut last = None;
            let mut found = None;
            'search: for &k_w in &k_ws {
                for &m in &escapes {
                    let p = attempt(k_r, k_w, m)?;
                    if certifies(&p.0) {
                        found = Some(p);
                        break 'search;
                    }
                    last = Some(p);
                }
            }
            match found {
                Some(p) => p,
                None if auto.is_empty() => {
                    // Nothing was the planner's to choose: the plan as given, uncertified.
                    let p = last.ok_or(GainError::Plan(PlanError::NoPath))?;
                    return Ok(with_gains(p, auto, tried));
                }
                None => return Err(binding(last, &auto, tried)),
            }
        }
    };
    Ok(with_gains(chosen, auto, tried))
}

/// A trial's gains: (k_r, k_ω, |M_add|).
type Trial = (f64, f64, Option<f64>);

fn gains_of(
    (k_r, k_w, escape_torque): Trial,
    auto: Vec<&'static str>,
    plans_tried: usize,
) -> ChosenGains {
    ChosenGains {
        k_r,
        k_w,
        escape_torque,
        auto,
        plans_tried,
    }
}

fn with_gains(
    (plan, gains): (SlewPlan, Trial),
    auto: Vec<&'static str>,
    plans_tried: usize,
) -> (SlewPlan, ChosenGains) {
    (plan, gains_of(gains, auto, plans_tried))
}

/// The binding limits of the most permissive plan tried.
fn binding(least: Option<(SlewPlan, Trial)>, auto: &[&'static str], tried: usize) -> GainError {
    let Some((plan, gains)) = least else {
        return GainError::Plan(PlanError::NoPath);
    };
    let failures = plan
        .report
        .certificate
        .map(|c| c.failures)
        .unwrap_or_default();
    // The gain-independent limit first: no gain changes a start's clearance.
    let first = failures
        .iter()
        .find(|f| matches!(f, Failure::Stopping { .. }))
        .or(failures.first())
        .cloned();
    let Some(failure) = first else {
        return GainError::Plan(PlanError::NoPath);
    };
    let at = Box::new(gains_of(gains, auto.to_vec(), tried));
    GainError::Binding {
        limit: BindingLimit::of(&failure),
        failure,
        failures,
        at,
    }
}
