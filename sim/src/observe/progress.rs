//! Progress: a callback with the fraction done, about a hundred times a run.

use super::{Flow, Observer, SampleView};
use lyra_plant::Plant;

/// Calls `report` with the fraction of samples done.
pub struct Progress<'a> {
    report: &'a mut dyn FnMut(f64),
    samples: u64,
    tick: u64,
    next: u64,
}

impl<'a> Progress<'a> {
    /// Progress over `samples` samples.
    pub fn new(report: &'a mut dyn FnMut(f64), samples: u64) -> Self {
        let tick = (samples / 100).max(1);
        Self {
            report,
            samples,
            tick,
            next: tick,
        }
    }

    /// The run is over.
    pub fn done(&mut self) {
        (self.report)(1.0);
    }
}

impl Observer for Progress<'_> {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, _plant: &P) -> Flow {
        if at.k == self.next {
            self.next += self.tick;
            (self.report)(at.k as f64 / self.samples as f64);
        }
        Flow::Continue
    }
}
