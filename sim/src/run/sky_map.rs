//! What a keep-out slew's sky map shows besides the axis's path: the zones at the start and
//! the end of the run, the planner's merged zones, the target and the saddles. The writers
//! draw it.

use crate::control::Slew;
use crate::observe::slew::region_at;
use lyra_controller::keepout::Region;
use nalgebra::Vector3;

/// What the sky map shows besides the path.
pub struct SkyMap {
    /// The user's zones (name, region at the start, region at the end of the run).
    pub zones: Vec<(String, Region, Region)>,
    /// Zones the planner made by merging (name, region).
    pub merged: Vec<(String, Region)>,
    /// The target direction.
    pub target: Vector3<f64>,
    /// Spurious equilibria.
    pub saddles: Vec<Vector3<f64>>,
}

impl SkyMap {
    /// What a slew's sky map shows: the user's zones at the start and at `end` (s), the
    /// planner's merged zones, the target and the saddles.
    pub fn of(slew: &Slew, end: f64) -> Self {
        SkyMap {
            zones: slew
                .user_zones
                .iter()
                .map(|z| (z.name.clone(), z.region, region_at(z, end)))
                .collect(),
            merged: slew
                .report
                .merged
                .iter()
                .filter_map(|m| {
                    let z = slew.law.zones.iter().find(|z| z.name.as_str() == m.name)?;
                    Some((m.name.clone(), z.region))
                })
                .collect(),
            target: slew.law.target.into_inner(),
            saddles: slew
                .report
                .saddles
                .iter()
                .map(|s| s.direction.into_inner())
                .collect(),
        }
    }
}
