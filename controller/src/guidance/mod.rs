//! Guidance: references over time for the tracking laws.
//!
//! Chapter 1 needs simple profiles ([`profiles`]); chapters 3 and 4 add `route` and
//! `desaturation` beside them, each producing [`Reference`]s through the same trait.

#[cfg(feature = "std")]
pub mod desaturation;
pub mod profiles;
#[cfg(feature = "std")]
pub mod route;

#[cfg(feature = "std")]
use crate::three_axis::BodyState;
use crate::three_axis::Reference;

/// Anything that gives the three-axis reference B(t), ω_ref(t), ω̇_ref(t).
pub trait ReferenceGenerator: Send + Sync {
    /// The reference at time `t` (s).
    fn at(&self, t: f64) -> Reference;
    /// The reference, if it never changes: a loop can then take it once.
    fn fixed(&self) -> Option<Reference> {
        None
    }
    /// When the reference ends before the run asked to, and why (a route's last waypoint):
    /// the run then ends there, complete. None: it lasts as long as the run.
    fn ends_at(&self) -> Option<(f64, &'static str)> {
        None
    }
    /// Output columns this reference adds (chapter 3: the ground point, deviations, …).
    #[cfg(feature = "std")]
    fn columns(&self) -> Vec<String> {
        Vec::new()
    }
    /// Their values at time t for the actual state (attitude, body rate and wheel momentum):
    /// exactly `columns().len()` values pushed onto `out`.
    #[cfg(feature = "std")]
    fn record(&self, _t: f64, _state: &BodyState, _out: &mut Vec<f64>) {}
}
