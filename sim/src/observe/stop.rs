//! The stop rule: end a run once it has stayed converged for a while.

use super::{Flow, Observer, SampleView};
use crate::control::StopRule;
use lyra_plant::Plant;

/// Watches for [`StopRule`]'s condition.
pub struct StopWatch {
    rule: StopRule,
    settled_since: Option<f64>,
    /// True once the rule has ended the run.
    pub fired: bool,
}

impl StopWatch {
    /// A watch for `rule`.
    pub fn new(rule: StopRule) -> Self {
        Self {
            rule,
            settled_since: None,
            fired: false,
        }
    }
}

impl Observer for StopWatch {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, _plant: &P) -> Flow {
        let f = at.figures();
        if f.err_angle < self.rule.err_angle && f.w_rel.norm() < self.rule.rate {
            let since = *self.settled_since.get_or_insert(at.t);
            if at.t - since >= self.rule.hold {
                self.fired = true;
                return Flow::Stop;
            }
        } else {
            self.settled_since = None;
        }
        Flow::Continue
    }
}
