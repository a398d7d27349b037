//! The Sun watcher of the desaturation loop: the Sun's angle from the panels' mean normal at
//! the instants it is shown, in time order, and its excursions over θ_max (the keep-in cone of
//! chapter 4's planner, plus a tolerance).

/// One interval with the Sun over θ_max.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Transient {
    /// Start, s (the first watched instant over the limit).
    pub start_s: f64,
    /// Time over the limit, s: each watched instant over it counts the time it stands for
    /// (a record period for recorded instants, the step for integration steps).
    pub duration_s: f64,
    /// Largest Sun angle seen, rad.
    pub peak_rad: f64,
    /// What preceded it: "plan" (a re-plan or regime switch within one record period before
    /// it, so a slew), or "tracking".
    pub after: &'static str,
}

/// The Sun's excursions over θ_max as one watcher saw them.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SunFigures {
    /// Largest Sun angle from the mean normal seen, rad.
    pub max_angle_rad: f64,
    /// Fraction of the run's time over the limit.
    pub over_limit_fraction: f64,
    /// Intervals over the limit.
    pub transients: usize,
    /// Of them, how many did not start within a record period after a plan change.
    pub transients_not_after_a_plan: usize,
    /// The longest of them, s.
    pub longest_transient_s: f64,
    /// Each of them.
    pub log: Vec<Transient>,
}

/// Watches the Sun angle at the instants it is shown, in time order, and keeps the
/// transients over θ_max. Each instant stands for `weight` seconds of the run.
pub(crate) struct SunWatch {
    limit: f64,
    /// A transient starting within this long after a plan counts as that plan's slew, s.
    after_plan_window: f64,
    last_t: f64,
    over_s: f64,
    open: Option<usize>,
    figures: SunFigures,
}

impl SunWatch {
    pub(crate) fn new(limit: f64, after_plan_window: f64) -> Self {
        Self {
            limit,
            after_plan_window,
            last_t: f64::NEG_INFINITY,
            over_s: 0.0,
            open: None,
            figures: SunFigures::default(),
        }
    }

    pub(crate) fn see(&mut self, t: f64, angle: f64, weight: f64, last_plan_t: f64) {
        if t <= self.last_t {
            return;
        }
        self.last_t = t;
        let f = &mut self.figures;
        f.max_angle_rad = f.max_angle_rad.max(angle);
        if angle > self.limit {
            self.over_s += weight;
            let i = *self.open.get_or_insert_with(|| {
                let after_plan = t - last_plan_t <= self.after_plan_window + 1e-9;
                f.transients += 1;
                if !after_plan {
                    f.transients_not_after_a_plan += 1;
                }
                f.log.push(Transient {
                    start_s: t,
                    duration_s: 0.0,
                    peak_rad: angle,
                    after: if after_plan { "plan" } else { "tracking" },
                });
                f.log.len() - 1
            });
            let tr = &mut f.log[i];
            tr.duration_s += weight;
            tr.peak_rad = tr.peak_rad.max(angle);
        } else if let Some(i) = self.open.take() {
            f.longest_transient_s = f.longest_transient_s.max(t - f.log[i].start_s);
        }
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
