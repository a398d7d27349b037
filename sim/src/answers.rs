//! The design tools' answers as JSON: accuracy bounds (sec. 1.5–1.6), the smallest gains for
//! a requirement, and both solutions of (4.9). `lyra bounds`, `lyra design` and
//! `lyra desat solve` print them; Python's `lyra.bounds`, `lyra.design` and
//! `lyra.desat_solve` return them as dicts. The numbers come from `lyra_controller`; this
//! module checks the arguments and names the fields.

use crate::scenario::validate_inertia;
use lyra_controller::bounds::{self, AxisKnowledge, AxisLoop, Damping};
use lyra_controller::{ThreeAxisLaw, Unwinding};
use nalgebra::Matrix3;

mod error;
pub use error::ArgError;

/// Which law's gains are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// The DCM law (1.5): k_a and k_w.
    Dcm,
    /// The quaternion law (1.6): k_q, equivalent to k_a = k_q / 4, and k_w.
    Quaternion,
    /// The MRP law `M = −K σ − P ω_rel`: K, equivalent to k_a = K / 8 (for small errors
    /// `σ = q/(1 + q0) ≈ δα/4`, so `K σ ≈ (K/4) δα = 2 k_a δα`), and P, which is k_w.
    Mrp,
}

impl Law {
    fn name(self) -> &'static str {
        match self {
            Law::Dcm => "dcm",
            Law::Quaternion => "quaternion",
            Law::Mrp => "mrp",
        }
    }
}

/// The gains given to [`bounds`], by the names the laws give them; each law takes two.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gains {
    /// The DCM law's k_a, N·m.
    pub k_a: Option<f64>,
    /// The quaternion law's k_q, N·m.
    pub k_q: Option<f64>,
    /// The MRP law's K, N·m.
    pub k: Option<f64>,
    /// The DCM and quaternion laws' k_ω, N·m·s.
    pub k_w: Option<f64>,
    /// The MRP law's P, N·m·s.
    pub p: Option<f64>,
}

/// The magnitudes a figure given to [`bounds`] or [`design`] may have (zero aside, where zero
/// is allowed). The closed forms multiply a few figures together (k_ω², 8k_aJ, M/(2k_a) times a
/// coth of their ratios, the hold's V times the period), and within this range every product
/// stays inside f64 with room; past it they overflow, and an answer showed a NaN bound as
/// null (k_a = 1e308) or called k_ω = 1e308 critically damped. Every physical figure of an
/// attitude loop in SI units lies well inside.
pub const FIGURE_RANGE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// `value`, finite and zero or of a magnitude in [`FIGURE_RANGE`].
fn check_range(arg: &'static str, value: f64) -> Result<f64, ArgError> {
    if value == 0.0 || FIGURE_RANGE.contains(&value.abs()) {
        Ok(value)
    } else {
        Err(ArgError::OutOfRange { arg, value })
    }
}

fn check_inertia(inertia: &[f64]) -> Result<[f64; 3], ArgError> {
    if inertia.len() != 3 {
        return Err(ArgError::InertiaCount(inertia.to_vec()));
    }
    let j = [inertia[0], inertia[1], inertia[2]];
    validate_inertia(&Matrix3::from_diagonal(&j.into()))?;
    for moment in j {
        check_range("inertia", moment)?;
    }
    Ok(j)
}

/// Each principal axis's disturbance bound, N·m: one bound for all three (finite and positive),
/// or one for each (finite and zero or more, the largest positive).
fn check_m_max(m_max: &[f64]) -> Result<[f64; 3], ArgError> {
    match *m_max {
        [m] => Ok([check_positive("m_max", m)?; 3]),
        [x, y, z] => {
            for value in [x, y, z] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ArgError::Negative {
                        arg: "m_max",
                        value,
                    });
                }
                check_range("m_max", value)?;
            }
            check_positive("m_max", x.max(y).max(z))?;
            Ok([x, y, z])
        }
        _ => Err(ArgError::DisturbanceCount(m_max.to_vec())),
    }
}

fn check_positive(arg: &'static str, value: f64) -> Result<f64, ArgError> {
    if value.is_finite() && value > 0.0 {
        check_range(arg, value)
    } else {
        Err(ArgError::NotPositive { arg, value })
    }
}

/// What the controller's knowledge is off by, for [`bounds`]: each a bound on every axis (3σ
/// from the estimator, as `summary.json`'s `knowledge.pointing.knowledge` gives them), in the
/// units users write.
#[derive(Clone, Copy, Debug, Default)]
pub struct KnowledgeArgs {
    /// The attitude knowledge error, deg.
    pub attitude_deg: Option<f64>,
    /// The bias estimate's error, deg/h.
    pub bias_deg_h: Option<f64>,
    /// The gyro's angle random walk, deg/√h.
    pub arw_deg_rt_h: Option<f64>,
    /// The gyro's reading rate, Hz, for the sampled loop's noise term (None: one reading a
    /// control sample).
    pub gyro_hz: Option<f64>,
}

impl KnowledgeArgs {
    fn given(&self) -> bool {
        self.attitude_deg.is_some() || self.bias_deg_h.is_some() || self.arw_deg_rt_h.is_some()
    }

    fn axis(&self) -> Result<AxisKnowledge, ArgError> {
        let at_least_zero = |arg: &'static str, v: Option<f64>| match v {
            None => Ok(0.0),
            Some(v) if v.is_finite() && v >= 0.0 => check_range(arg, v),
            Some(value) => Err(ArgError::Negative { arg, value }),
        };
        let deg = std::f64::consts::PI / 180.0;
        Ok(AxisKnowledge {
            attitude: at_least_zero("knowledge_deg", self.attitude_deg)? * deg,
            bias: at_least_zero("bias_deg_h", self.bias_deg_h)? * deg / 3600.0,
            arw: at_least_zero("arw_deg_rt_h", self.arw_deg_rt_h)? * deg / 60.0,
            gyro_period: match self.gyro_hz {
                None => 0.0,
                Some(hz) => 1.0 / check_positive("gyro_hz", hz)?,
            },
        })
    }
}

/// The sampled loop [`bounds`] also answers for: the control period (zero-order hold) and the
/// command delay, s.
#[derive(Clone, Copy, Debug, Default)]
pub struct HoldArgs {
    /// The control period, s; None: no sampled bounds.
    pub period_s: Option<f64>,
    /// The command delay, s (0 when not given).
    pub delay_s: Option<f64>,
}

/// The accuracy bounds under a disturbance bounded by `m_max` (sec. 1.5–1.6: one bound for
/// every axis, or one for each, N·m), per axis of the principal inertias, with each axis
/// loop's damping. Each law's attitude gain enters as its
/// DCM equivalent k_a (k_q / 4 for the quaternion law, K / 8 for the MRP law), and its rate
/// gain as k_ω (P for the MRP law). With `knowledge`, `pointing_rad` adds the knowledge errors
/// propagated through each axis's loop (`lyra_controller::bounds` knowledge module). With
/// `hold.period_s`, `held_attitude_rad`, `held_rate_rad_s` (and `held_pointing_rad`) are the
/// bounds of the loop sampled at that period with the command delay `hold.delay_s`, and
/// `hold_factor` what the hold multiplies the delayed continuous loop's bounds by (the held
/// module); a period too long for that bound, or a delay the loop cannot stand, is refused
/// naming the limit.
pub fn bounds(
    inertia: &[f64],
    law: Law,
    gains: Gains,
    m_max: &[f64],
    knowledge: KnowledgeArgs,
    hold: HoldArgs,
) -> Result<serde_json::Value, ArgError> {
    let j = check_inertia(inertia)?;
    // The law's two gains.
    let (attitude, rate) = match law {
        Law::Dcm => (("k_a", gains.k_a), ("k_w", gains.k_w)),
        Law::Quaternion => (("k_q", gains.k_q), ("k_w", gains.k_w)),
        Law::Mrp => (("k", gains.k), ("p", gains.p)),
    };
    let given = [
        ("k_a", gains.k_a),
        ("k_q", gains.k_q),
        ("k", gains.k),
        ("k_w", gains.k_w),
        ("p", gains.p),
    ];
    if let Some((not, _)) = given
        .iter()
        .find(|(name, v)| v.is_some() && *name != attitude.0 && *name != rate.0)
    {
        return Err(ArgError::GainForm {
            law: law.name(),
            takes: if [("k_w"), ("p")].contains(not) {
                rate.0
            } else {
                attitude.0
            },
            not,
        });
    }
    let needed = |(gain, v): (&'static str, Option<f64>)| {
        v.ok_or(ArgError::MissingGain {
            law: law.name(),
            gain,
        })
        .and_then(|v| check_positive(gain, v))
    };
    let (attitude, rate) = (needed(attitude)?, needed(rate)?);
    // What each stands for in the DCM loop.
    let (k_a, k_w) = bounds::dcm_gains(&match law {
        Law::Dcm => ThreeAxisLaw::Dcm {
            k_a: attitude,
            k_w: rate,
        },
        Law::Quaternion => ThreeAxisLaw::Quaternion {
            k_q: attitude,
            k_w: rate,
            unwinding: Unwinding::PositiveScalar,
        },
        Law::Mrp => ThreeAxisLaw::Mrp {
            k: attitude,
            p: rate,
        },
    });
    let m_max = check_m_max(m_max)?;
    let b = bounds::bounds(j, k_a, k_w, m_max);
    let damping: Vec<&str> = j
        .iter()
        .map(|&inertia| AxisLoop { inertia, k_a, k_w }.damping().name())
        .collect();
    let mut answer = serde_json::json!({
        "law": law.name(),
        "k_a_equivalent": k_a,
        "attitude_rad": b.attitude_rad,
        "rate_rad_s": b.rate_rad_s,
        "damping": damping,
    });
    if knowledge.given() {
        let known = knowledge.axis()?;
        let pointing: Vec<f64> = j
            .iter()
            .zip(m_max)
            .map(|(&inertia, m)| AxisLoop { inertia, k_a, k_w }.pointing_bound(m, &known))
            .collect();
        answer["pointing_rad"] = pointing.into();
    }
    if hold.period_s.is_none() && (hold.delay_s.is_some() || knowledge.gyro_hz.is_some()) {
        return Err(ArgError::NeedsPeriod {
            what: "delay_s or gyro_hz",
        });
    }
    if let Some(period) = hold.period_s {
        let period = check_positive("period_s", period)?;
        let delay = check_delay(hold.delay_s)?;
        let axes: Vec<AxisLoop> = j
            .iter()
            .map(|&inertia| AxisLoop { inertia, k_a, k_w })
            .collect();
        let mut held = Vec::new();
        for axis in &axes {
            match axis.held_norms(period, delay) {
                Some(n) => held.push(n),
                None => {
                    // The period binds where the axis has the hold's V at all. Where it has
                    // not, the delay binds if it is past a margin, or if the undelayed loop
                    // has V; otherwise the period still does, V being unbounded with no delay
                    // at all (an axis with next to no damping, whose ∫|φ̇| diverges): then no
                    // period is short enough.
                    let margin = axes
                        .iter()
                        .map(AxisLoop::delay_margin)
                        .fold(f64::INFINITY, f64::min);
                    let delay_binds = axis.held_norms(0.0, delay).is_none()
                        && (delay >= margin
                            || margin.is_nan()
                            || (delay > 0.0 && axis.held_norms(0.0, 0.0).is_some()));
                    return Err(if delay_binds {
                        ArgError::UnstableDelay { delay, margin }
                    } else {
                        ArgError::HoldTooLong {
                            period,
                            delay,
                            longest: axes
                                .iter()
                                .map(|a| {
                                    a.held_norms(0.0, delay)
                                        .map_or(0.0, |n| 1.0 / n.command_variation)
                                })
                                .fold(f64::INFINITY, f64::min),
                        }
                    });
                }
            }
        }
        let per_axis = |f: &dyn Fn(&lyra_controller::bounds::HeldNorms, f64) -> f64| -> Vec<f64> {
            held.iter().zip(m_max).map(|(n, m)| f(n, m)).collect()
        };
        answer["period_s"] = period.into();
        answer["delay_s"] = delay.into();
        answer["hold_factor"] = per_axis(&|n, _| n.amplification).into();
        answer["held_attitude_rad"] = per_axis(&|n, m| n.attitude_l1 * n.amplification * m).into();
        answer["held_rate_rad_s"] = per_axis(&|n, m| n.rate_l1 * n.amplification * m).into();
        if knowledge.given() {
            let known = knowledge.axis()?;
            let pointing: Vec<f64> = axes
                .iter()
                .zip(&held)
                .zip(m_max)
                .map(|((axis, n), m)| {
                    axis.held_pointing_bound(n, m, &known)
                        .map(|(pointing, _)| pointing)
                        .ok_or(ArgError::NoiseUnsettled { period, delay })
                })
                .collect::<Result<_, _>>()?;
            answer["held_pointing_rad"] = pointing.into();
        }
    }
    Ok(answer)
}

/// The smallest gains that keep the attitude within `attitude_rad` and the rate within
/// `rate_rad_s` per axis under a disturbance bounded by `m_max` (one bound for every axis, or
/// one for each, N·m: each axis is held to its own): `k_a`, `k_q`, `k_w` and the
/// continuous loop's bounds at them (`attitude_rad`, `rate_rad_s`). With `hold.period_s` (and
/// `delay_s`) the gains are those whose sampled-loop bounds meet the requirement
/// (`lyra_controller::bounds::held_design`: from critical damping up first, under-damped where
/// those find nothing), which the answer adds as `held_attitude_rad`, `held_rate_rad_s`,
/// `hold_factor` and each axis's `damping`; a period or delay at which no gains certify is
/// refused naming the limit. With `knowledge` too, `attitude_rad` is required of the true
/// error, `held_pointing_rad`: the law acts on the estimate, and the knowledge errors and the
/// gyro noise add to the error.
pub fn design(
    inertia: &[f64],
    m_max: &[f64],
    attitude_rad: f64,
    rate_rad_s: f64,
    knowledge: KnowledgeArgs,
    hold: HoldArgs,
) -> Result<serde_json::Value, ArgError> {
    let j = check_inertia(inertia)?;
    let m_max = check_m_max(m_max)?;
    let attitude_rad = check_positive("attitude_rad", attitude_rad)?;
    let rate_rad_s = check_positive("rate_rad_s", rate_rad_s)?;
    let Some(period) = hold.period_s else {
        if knowledge.given() || hold.delay_s.is_some() {
            return Err(ArgError::NeedsPeriod {
                what: "designing on an estimate (knowledge_deg, bias_deg_h, arw_deg_rt_h, gyro_hz) or with delay_s",
            });
        }
        let d = bounds::design(j, m_max, attitude_rad, rate_rad_s)?;
        return Ok(serde_json::json!({
            "k_a": d.k_a,
            "k_q": d.k_q,
            "k_w": d.k_w,
            "attitude_rad": d.bounds.attitude_rad,
            "rate_rad_s": d.bounds.rate_rad_s,
        }));
    };
    let period = check_positive("period_s", period)?;
    let delay = check_delay(hold.delay_s)?;
    let known = knowledge.axis()?;
    let d = bounds::held_design(
        j,
        m_max,
        attitude_rad,
        rate_rad_s,
        period,
        delay,
        &[known; 3],
    )?;
    let mut answer = serde_json::json!({
        "k_a": d.k_a,
        "k_q": d.k_q,
        "k_w": d.k_w,
        "attitude_rad": d.continuous.attitude_rad,
        "rate_rad_s": d.continuous.rate_rad_s,
        "period_s": period,
        "delay_s": delay,
        "held_attitude_rad": d.held.attitude_rad,
        "held_rate_rad_s": d.held.rate_rad_s,
        "hold_factor": d.hold_factor,
        "damping": d.damping.map(Damping::name),
    });
    if knowledge.given() {
        answer["held_pointing_rad"] = d.pointing_rad.into();
    }
    Ok(answer)
}

/// A command delay: 0 when not given, else finite and zero or more.
fn check_delay(delay_s: Option<f64>) -> Result<f64, ArgError> {
    match delay_s {
        None => Ok(0.0),
        // Any finite delay, outside the figures' range too: one past the loop's margin is
        // refused by it at once, and one too short to integrate is bounded on the undelayed
        // loop (`AxisLoop::held_norms`).
        Some(d) if d.is_finite() && d >= 0.0 => Ok(d),
        Some(value) => Err(ArgError::Negative {
            arg: "delay_s",
            value,
        }),
    }
}

/// Both solutions of (4.9), minimising f sin(φ+ψ) + θ(g sin φ − h sin ψ) over |θ| ≤ θ_max:
/// exact (Appendix A) and approximate (4.11); angles in radians. `theta_max_deg` in (0, 90).
pub fn desat_solve(
    f: f64,
    g: f64,
    h: f64,
    theta_max_deg: f64,
) -> Result<serde_json::Value, ArgError> {
    use lyra_controller::guidance::desaturation::solver::{Problem, Solution};
    let p = Problem::new(f, g, h, theta_max_deg.to_radians()).map_err(|source| {
        ArgError::Desaturation {
            theta_max_deg,
            source,
        }
    })?;
    let json = |s: Solution| serde_json::json!({"phi": s.phi, "psi": s.psi, "theta": s.theta, "value": s.value});
    Ok(serde_json::json!({"exact": json(p.solve_exact()), "approx": json(p.solve_approx())}))
}

#[cfg(test)]
mod tests;
