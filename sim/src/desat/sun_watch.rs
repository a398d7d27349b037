//! The Sun watcher of a desaturation run: the Sun's angle from the panels' mean normal at
//! every control sample and integration step, and its excursions over the limit: θ_max (the
//! keep-in cone (4.3) of chapter 4's planner) plus [`crate::desat::SUN_ANGLE_TOLERANCE`], plus
//! the knowledge bound δ on estimated knowledge ([`crate::desat::Desaturation::sun_limit`]).
//!
//! A run that starts with the Sun outside the limit is steered inside first, along its first
//! turn: until the Sun is inside with that turn over, the excursion is the `start` transient
//! and not a violation. Any later excursion (or any at all, for a run that starts inside) is a
//! violation.

/// One interval with the Sun over the limit.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Transient {
    /// Start, s (the first watched instant over the limit).
    pub start_s: f64,
    /// Time over the limit, s: each watched instant counts the time it stands for.
    pub duration_s: f64,
    /// Largest Sun angle seen, rad.
    pub peak_rad: f64,
    /// What it happened in: "start" (the run began outside the limit and is being steered
    /// in), "turn" (a turn after a plan change was under way) or "tracking".
    pub during: &'static str,
}

/// The first violation of the Sun limit: an excursion after the start.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SunViolation {
    /// The first instant over the limit, s.
    pub t_s: f64,
    /// The Sun angle then, rad.
    pub angle_rad: f64,
    /// The deepest any violation went past θ_max, rad.
    pub deepest_over_theta_max_rad: f64,
}

/// The Sun's excursions over the limit.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SunFigures {
    /// The limit: θ_max plus the tolerance, rad.
    pub limit_rad: f64,
    /// Largest Sun angle from the mean normal seen, rad.
    pub max_angle_rad: f64,
    /// Largest Sun angle seen after the start (the first turn, for a start outside), rad.
    pub max_angle_after_start_rad: f64,
    /// When it was seen, s.
    pub max_angle_after_start_t_s: f64,
    /// Fraction of the run's time over the limit.
    pub over_limit_fraction: f64,
    /// Intervals over the limit.
    pub transients: usize,
    /// The longest of them, s.
    pub longest_transient_s: f64,
    /// Each of them.
    pub log: Vec<Transient>,
    /// The first violation, if any (a run with one exits with code 3).
    pub violation: Option<SunViolation>,
}

impl SunFigures {
    fn see_after_start(&mut self, t: f64, angle: f64) {
        if angle > self.max_angle_after_start_rad {
            self.max_angle_after_start_rad = angle;
            self.max_angle_after_start_t_s = t;
        }
    }
}

/// Watches the Sun angle at the instants it is shown, in time order. Each instant stands for
/// `weight` seconds of the run.
pub(crate) struct SunWatch {
    theta_max: f64,
    limit: f64,
    /// The start's steering ends at the first instant inside the limit from this one on, s
    /// (None: the run started inside).
    steer_until: Option<f64>,
    last_t: f64,
    over_s: f64,
    open: Option<usize>,
    figures: SunFigures,
}

impl SunWatch {
    /// A watcher of θ_max with the Sun over `limit` (rad) a violation. `steer_until`: for a
    /// start outside the limit, when its first turn ends (s).
    pub(crate) fn new(theta_max: f64, limit: f64, steer_until: Option<f64>) -> Self {
        Self {
            theta_max,
            limit,
            steer_until,
            last_t: f64::NEG_INFINITY,
            over_s: 0.0,
            open: None,
            figures: SunFigures {
                limit_rad: limit,
                ..SunFigures::default()
            },
        }
    }

    /// The Sun at `angle` (rad) at t, standing for `weight` s, with a turn under way or not.
    pub(crate) fn see(&mut self, t: f64, angle: f64, weight: f64, turning: bool) {
        if t <= self.last_t {
            return;
        }
        self.last_t = t;
        if self
            .steer_until
            .is_some_and(|end| t >= end && angle <= self.limit)
        {
            self.steer_until = None;
        }
        let starting = self.steer_until.is_some();
        let f = &mut self.figures;
        f.max_angle_rad = f.max_angle_rad.max(angle);
        if !starting {
            f.see_after_start(t, angle);
        }
        if angle <= self.limit {
            if let Some(i) = self.open.take() {
                f.longest_transient_s = f.longest_transient_s.max(t - f.log[i].start_s);
            }
            return;
        }
        if !starting {
            let depth = angle - self.theta_max;
            let v = f.violation.get_or_insert(SunViolation {
                t_s: t,
                angle_rad: angle,
                deepest_over_theta_max_rad: depth,
            });
            v.deepest_over_theta_max_rad = v.deepest_over_theta_max_rad.max(depth);
        }
        self.over_s += weight;
        let during = if starting {
            "start"
        } else if turning {
            "turn"
        } else {
            "tracking"
        };
        let i = *self.open.get_or_insert_with(|| {
            f.transients += 1;
            f.log.push(Transient {
                start_s: t,
                duration_s: 0.0,
                peak_rad: angle,
                during,
            });
            f.log.len() - 1
        });
        let tr = &mut f.log[i];
        tr.duration_s += weight;
        tr.peak_rad = tr.peak_rad.max(angle);
    }

    pub(crate) fn finish(mut self, t_end: f64, duration: f64) -> SunFigures {
        if let Some(i) = self.open.take() {
            let f = &mut self.figures;
            f.longest_transient_s = f.longest_transient_s.max(t_end - f.log[i].start_s);
        }
        self.figures.over_limit_fraction = self.over_s / duration;
        self.figures
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_outside_is_not_a_violation_but_a_later_excursion_is() {
        let mut w = SunWatch::new(0.1, 0.11, Some(2.5));
        w.see(0.0, 0.5, 0.0, true);
        w.see(1.0, 0.3, 1.0, true);
        w.see(2.0, 0.1, 1.0, true);
        w.see(2.2, 0.3, 0.0, true);
        w.see(3.0, 0.105, 1.0, false);
        assert!(w.figures.violation.is_none());
        w.see(4.0, 0.12, 1.0, true);
        w.see(5.0, 0.13, 1.0, false);
        w.see(6.0, 0.1, 1.0, false);
        w.see(7.0, 0.115, 1.0, false);
        let f = w.finish(8.0, 8.0);
        assert_eq!(f.transients, 4);
        let during: Vec<_> = f.log.iter().map(|t| t.during).collect();
        assert_eq!(during, ["start", "start", "turn", "tracking"]);
        let v = f.violation.unwrap();
        assert_eq!((v.t_s, v.angle_rad), (4.0, 0.12));
        assert!((v.deepest_over_theta_max_rad - 0.03).abs() < 1e-15);
        assert_eq!(f.max_angle_rad, 0.5);
        assert_eq!(f.max_angle_after_start_rad, 0.13);
        assert_eq!(f.max_angle_after_start_t_s, 5.0);
        assert_eq!(f.over_limit_fraction, 4.0 / 8.0);
        assert_eq!(f.longest_transient_s, 2.0);
    }
}
