//! A Rapier plant's state, to save it and carry on from it later (the plant FMU's FMU states):
//! Rapier's own snapshot of its world (`PhysicsWorld` through serde: bodies, joints with their
//! motors and generalized velocities, islands, broad and narrow phases; its workspaces are left
//! out and rebuilt), the plant's clock and step count, and the bearings' friction states. Its
//! size is the scene's, whatever the time flown. A plant built from the same scene and resumed
//! from it flies on bit for bit (tested).

use super::RapierPlant;
use crate::friction::FrictionState;
use crate::PlantError;
use rapier3d_f64::prelude::PhysicsWorld;
use serde::{Deserialize, Serialize};

/// A saved Rapier plant, as [`RapierPlant::resume`] takes it.
#[derive(Deserialize)]
pub struct RapierSnapshot {
    world: PhysicsWorld,
    t: f64,
    steps: u64,
    friction: Option<(Vec<FrictionState>, Vec<f64>)>,
}

/// A Rapier plant's state as [`RapierPlant::snapshot`] lends it, to be serialized: the fields
/// of [`RapierSnapshot`], borrowed.
#[derive(Serialize)]
pub struct RapierSnapshotRef<'a> {
    world: &'a PhysicsWorld,
    t: f64,
    steps: u64,
    friction: Option<(&'a [FrictionState], &'a [f64])>,
}

impl RapierPlant {
    /// The plant's state, to serialize (the scene it was built from aside).
    pub fn snapshot(&self) -> RapierSnapshotRef<'_> {
        RapierSnapshotRef {
            world: &self.world,
            t: self.t,
            steps: self.steps,
            friction: self.friction.as_ref().map(|f| f.saved()),
        }
    }

    /// Carry on from `snapshot`, a plant's of the same scene: refused, the plant unchanged,
    /// when its bodies, joints or wheels are not this scene's.
    pub fn resume(&mut self, snapshot: RapierSnapshot) -> Result<(), PlantError> {
        let w = &snapshot.world;
        let bodies = [self.bus, self.mount]
            .into_iter()
            .chain(self.wheels.iter().map(|l| l.body));
        let joints = self
            .wheels
            .iter()
            .map(|l| l.joint)
            .chain(self.pivot)
            .chain(self.mount_joint.map(|(j, ())| j));
        let same_scene = w.bodies.len() == self.world.bodies.len()
            && w.multibody_joints.iter().count() == self.world.multibody_joints.iter().count()
            && bodies.into_iter().all(|h| w.bodies.get(h).is_some())
            && joints
                .into_iter()
                .all(|j| w.multibody_joints.get(j).is_some());
        let friction = match (&mut self.friction, &snapshot.friction) {
            (None, None) => true,
            (Some(f), Some((states, last))) => f.restore(states, last),
            _ => false,
        };
        if !(same_scene && friction && snapshot.t.is_finite()) {
            return Err(PlantError::Mismatch {
                what: "the saved Rapier world's bodies, joints or wheels and this scene's",
            });
        }
        self.world = snapshot.world;
        self.t = snapshot.t;
        self.steps = snapshot.steps;
        self.refresh_momenta();
        Ok(())
    }
}
