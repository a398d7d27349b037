//! Why the bound and design tools refuse an argument ([`ArgError`]), and how the command line
//! spells each refusal.

use lyra_controller::bounds;
use lyra_controller::figure::Figure;
use lyra_controller::guidance::desaturation::solver::ProblemError;
use thiserror::Error;

/// Why an argument was refused. Arguments are named as Python spells them (`k_w`);
/// [`ArgError::cli_message`] spells them as the command line does (`--k-w`).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ArgError {
    /// A number that must be finite and positive.
    #[error(
        "{arg} = {value} must be finite and positive",
        value = Figure::of(.value),
    )]
    NotPositive {
        /// The argument.
        arg: &'static str,
        /// Its value.
        value: f64,
    },
    /// A figure whose magnitude is outside [`super::FIGURE_RANGE`].
    #[error(
        "{arg} = {value:e} is outside 1e-100 to 1e100 in magnitude, where the bounds' closed forms stay within f64"
    )]
    OutOfRange {
        /// The argument.
        arg: &'static str,
        /// Its value.
        value: f64,
    },
    /// Other than three principal moments.
    #[error("inertia takes three principal moments A,B,C; got {0:?}")]
    InertiaCount(Vec<f64>),
    /// Other than one disturbance bound for every axis or one for each.
    #[error(
        "m_max takes one bound for every axis, or three, one for each principal axis; got {0:?}"
    )]
    DisturbanceCount(Vec<f64>),
    /// Moments that are no body's.
    #[error("inertia: {0}")]
    Inertia(#[from] lyra_controller::inertia::InertiaError),
    /// The law's attitude gain given in the other law's form.
    #[error("the {law} law takes {takes} (and not {not})")]
    GainForm {
        /// The law.
        law: &'static str,
        /// The gain it takes.
        takes: &'static str,
        /// The gain given instead.
        not: &'static str,
    },
    /// A gain the law needs, not given.
    #[error("the {law} law needs {gain}")]
    MissingGain {
        /// The law.
        law: &'static str,
        /// The gain.
        gain: &'static str,
    },
    /// A control period the sampled loop's bound does not reach (the held module of
    /// `lyra_controller::bounds`).
    #[error(
        "period_s = {period} s is not below {longest} s, the longest control period the hold's bound allows at delay_s = {delay} s (1/V of the command's impulse response, on the binding axis)",
        period = Figure::of(.period),
        delay = Figure::of(.delay),
        longest = Figure::of(.longest),
    )]
    HoldTooLong {
        /// The period asked for, s.
        period: f64,
        /// The command delay, s.
        delay: f64,
        /// The longest the bound allows, s.
        longest: f64,
    },
    /// A command delay the linearised loop cannot stand, or one so close to its margin that
    /// the response does not settle within the bound's integration.
    #[error(
        "delay_s = {delay} s destabilises the linearised loop J α̈ + k_ω α̇(t − d) + 2k_a α(t − d) = M about an axis: no bound (its delay margin is {margin} s; or, that close to it, too lightly damped to settle within the bound's integration)",
        delay = Figure::of(.delay),
        margin = Figure::of(.margin),
    )]
    UnstableDelay {
        /// The delay, s.
        delay: f64,
        /// The least delay margin over the axes, s ([`bounds::AxisLoop::delay_margin`]).
        margin: f64,
    },
    /// The sampled loop's response to a gyro reading has not settled (a loop the hold leaves
    /// all but unstable).
    #[error(
        "the loop sampled at period_s = {period} s with delay_s = {delay} s has not settled from a gyro reading's error within twice its settling horizon: no noise figure",
        period = Figure::of(.period),
        delay = Figure::of(.delay),
    )]
    NoiseUnsettled {
        /// The period, s.
        period: f64,
        /// The delay, s.
        delay: f64,
    },
    /// A design on an estimate, or with a delay, without the control period it is for.
    #[error("{what} needs period_s: it is for the loop sampled at that period")]
    NeedsPeriod {
        /// What was given without it.
        what: &'static str,
    },
    /// The continuous design refused its arguments.
    #[error(transparent)]
    Design(#[from] bounds::DesignError),
    /// No gains certify the sampled loop at this period and delay.
    #[error(transparent)]
    HeldDesign(#[from] bounds::HeldDesignError),
    /// An argument that must be finite and zero or more.
    #[error(
        "{arg} = {value} must be finite and zero or more",
        value = Figure::of(.value),
    )]
    Negative {
        /// The argument's name.
        arg: &'static str,
        value: f64,
    },
    /// The desaturation problem (4.9) refused its coefficients or its θ_max, given in degrees.
    #[error("{}", desat_message(source, *theta_max_deg))]
    Desaturation {
        /// θ_max as given, degrees.
        theta_max_deg: f64,
        source: ProblemError,
    },
}

/// (4.9)'s refusal with θ_max in the degrees it was given in.
fn desat_message(e: &ProblemError, theta_max_deg: f64) -> String {
    match e {
        ProblemError::ThetaMax(_) => format!("theta_max_deg = {theta_max_deg} must be in (0, 90)"),
        ProblemError::NotFinite { .. } => e.to_string(),
    }
}

/// `k_w` as a command-line option: `--k-w`.
fn option(arg: &str) -> String {
    format!("--{}", arg.replace('_', "-"))
}

impl ArgError {
    /// The message with the arguments spelled as the command line's options.
    pub fn cli_message(&self) -> String {
        match self {
            ArgError::NotPositive { arg, value } => {
                format!("{} = {} must be finite and positive", option(arg), Figure(*value))
            }
            ArgError::OutOfRange { arg, .. } => self.to_string().replacen(arg, &option(arg), 1),
            ArgError::InertiaCount(v) => {
                format!("--inertia takes three principal moments A,B,C; got {v:?}")
            }
            ArgError::DisturbanceCount(v) => format!(
                "--m-max takes one bound for every axis, or three, one for each principal axis; got {v:?}"
            ),
            ArgError::Inertia(e) => format!("--inertia: {e}"),
            ArgError::GainForm { law, takes, not } => format!(
                "the {law} law takes {} (and not {})",
                option(takes),
                option(not)
            ),
            ArgError::MissingGain { law, gain } => format!("the {law} law needs {}", option(gain)),
            ArgError::HoldTooLong { .. }
            | ArgError::UnstableDelay { .. }
            | ArgError::NoiseUnsettled { .. }
            | ArgError::NeedsPeriod { .. }
            | ArgError::Design(_)
            | ArgError::HeldDesign(_) => [
                "period_s",
                "delay_s",
                "attitude_rad",
                "rate_rad_s",
                "knowledge_deg",
                "bias_deg_h",
                "arw_deg_rt_h",
                "gyro_hz",
            ]
            .iter()
            .fold(self.to_string(), |m, arg| m.replace(arg, &option(arg))),
            ArgError::Negative { arg, value } => {
                format!("{} = {} must be finite and zero or more", option(arg), Figure(*value))
            }
            ArgError::Desaturation {
                theta_max_deg,
                source,
            } => match source {
                ProblemError::ThetaMax(_) => format!(
                    "{} = {theta_max_deg} must be in (0, 90)",
                    option("theta_max_deg")
                ),
                ProblemError::NotFinite { field, value } => {
                    format!("{} = {value} must be finite", option(field))
                }
            },
        }
    }
}
