//! A condition of the keep-out certificate that fails ([`super::certify`]'s module docs derive
//! each), with its figures, and the message a refusal gives: what binds and what would help.

/// One condition of the certificate that fails, with its figures.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// The law can ask for more torque than the wheels give in every direction.
    Torque {
        /// The bound on |Ḣ| over S, N·m.
        demand: f64,
        /// τ_a, N·m.
        available: f64,
        /// Where the bound peaks: a zone's ring, or None outside every ring.
        zone: Option<String>,
    },
    /// The wheels can reach their momentum limit.
    Momentum {
        /// The bound on |H| over S, N·m·s.
        demand: f64,
        /// H_a, N·m·s.
        available: f64,
    },
    /// The control period is too long for a ring.
    Hold {
        /// The zone.
        zone: String,
        /// The largest turn inside its ring between a sample and the end of its command,
        /// ω_i (T + d), rad.
        turn: f64,
        /// Half the ring's width, rad.
        allowed: f64,
        /// The longest period the ring's stiffness allows at the delay, 2k_ω/κ − 2d, s.
        stiffness_period: f64,
        /// The longest period that meets both rules at the delay, s (zero or less: the delay
        /// alone is too long for the ring).
        period_max: f64,
        /// The command delay the rules were applied at, s.
        delay: f64,
    },
    /// Even the wheels' largest torque cannot stop the approach before the zone.
    Stopping {
        /// The zone.
        zone: String,
        /// The least angle needed to stop the approach, rad.
        need: f64,
        /// The clearance at the start, rad.
        clearance: f64,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Torque {
                demand,
                available,
                zone,
            } => {
                let place = match zone {
                    Some(z) => format!("in the ring of `{z}`"),
                    None => "outside the rings".into(),
                };
                write!(
                    f,
                    "torque: the law can ask for {demand:.3e} N·m ({place}), the wheels give {available:.3e} N·m in every direction; use stronger wheels, a smaller k_r, or start with more clearance"
                )
            }
            Failure::Momentum { demand, available } => write!(
                f,
                "momentum: the wheels may have to hold {demand:.3e} N·m·s, they hold {available:.3e} N·m·s in every direction; use wheels with more momentum or start slower"
            ),
            Failure::Hold {
                zone,
                turn,
                allowed,
                stiffness_period,
                period_max,
                delay,
            } => {
                let per = if *delay > 0.0 {
                    format!(" from a sample to its command's end at the {delay:.3e} s delay")
                } else {
                    " per period".into()
                };
                let need = if *period_max > 0.0 {
                    format!("a control period of at most {period_max:.3e} s")
                } else {
                    format!("a command delay shorter than {delay:.3e} s, whatever the period")
                };
                let stiffness = if *delay > 0.0 {
                    format!(
                        "its stiffness allows the period plus twice the delay up to {:.3e} s",
                        stiffness_period + 2.0 * delay
                    )
                } else {
                    format!("its stiffness allows {stiffness_period:.3e} s")
                };
                write!(
                    f,
                    "hold: the ring of `{zone}` needs {need} (n can turn {:.3}°{per} there, against half its width, {:.3}°; {stiffness}); use a shorter period{} or start with more clearance",
                    turn.to_degrees(),
                    allowed.to_degrees(),
                    if *delay > 0.0 { " or delay" } else { "" }
                )
            }
            Failure::Stopping {
                zone,
                need,
                clearance,
            } => write!(
                f,
                "stopping: the start approaches `{zone}` and needs at least {:.2}° to stop with the wheels' largest torque, but is {:.2}° from it; start slower or farther away",
                need.to_degrees(),
                clearance.to_degrees()
            ),
        }
    }
}
