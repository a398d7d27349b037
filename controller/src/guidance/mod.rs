//! Guidance: references over time for the tracking laws.
//!
//! Chapter 1 needs simple profiles ([`profiles`]); chapters 3 and 4 add `route` and
//! `desaturation` beside them, each producing [`Reference`]s through the same trait.

pub mod profiles;
pub mod route;

use crate::three_axis::Reference;

/// Anything that gives the three-axis reference B(t), ω_ref(t), ω̇_ref(t).
pub trait ReferenceGenerator: Send + Sync {
    /// The reference at time `t` (s).
    fn at(&self, t: f64) -> Reference;
}
