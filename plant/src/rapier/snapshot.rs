//! A Rapier plant's state, to save it and carry on from it later (the plant FMU's FMU states):
//! Rapier's own snapshot of its world (`PhysicsWorld` through serde: bodies, joints with their
//! motors and generalized velocities, islands, broad and narrow phases; its workspaces are left
//! out and rebuilt), the plant's clock and step count, and the bearings' friction states, as
//! CBOR bytes. Its size is the scene's, whatever the time flown. A plant built from the same
//! scene and resumed from it flies on bit for bit (tested).
//!
//! The bytes are written and read here, not by the caller through serde: serde's code for
//! Rapier's world is generic over the format, and is compiled once for each crate that
//! instantiates it, a large share of a build each time.

use super::RapierPlant;
use crate::friction::FrictionState;
use rapier3d_f64::prelude::PhysicsWorld;
use serde::{Deserialize, Serialize};

/// Why a Rapier plant's state could not be saved, or a saved one resumed.
#[derive(Debug, thiserror::Error)]
pub enum SavedStateError {
    #[error("the Rapier plant's state could not be written")]
    Write(#[source] ciborium::ser::Error<std::io::Error>),
    #[error("the bytes are not a saved Rapier plant's state")]
    Read(#[source] ciborium::de::Error<std::io::Error>),
    #[error("the saved Rapier world's bodies, joints or wheels are not this scene's")]
    OtherScene,
}

/// A saved Rapier plant, as [`RapierPlant::resume`] reads it.
#[derive(Deserialize)]
struct RapierSnapshot {
    world: PhysicsWorld,
    t: f64,
    steps: u64,
    friction: Option<(Vec<FrictionState>, Vec<f64>)>,
}

/// A Rapier plant's state as [`RapierPlant::save`] writes it: the fields of
/// [`RapierSnapshot`], borrowed.
#[derive(Serialize)]
struct RapierSnapshotRef<'a> {
    world: &'a PhysicsWorld,
    t: f64,
    steps: u64,
    friction: Option<(&'a [FrictionState], &'a [f64])>,
}

impl RapierPlant {
    /// The plant's state as CBOR bytes (the scene it was built from aside), for
    /// [`RapierPlant::resume`].
    pub fn save(&self) -> Result<Vec<u8>, SavedStateError> {
        let snapshot = RapierSnapshotRef {
            world: &self.world,
            t: self.t,
            steps: self.steps,
            friction: self.friction.as_ref().map(|f| f.saved()),
        };
        let mut bytes = Vec::new();
        ciborium::into_writer(&snapshot, &mut bytes).map_err(SavedStateError::Write)?;
        Ok(bytes)
    }

    /// Carry on from `saved`, what [`RapierPlant::save`] wrote for a plant of the same scene:
    /// refused, the plant unchanged, when the bytes are not such a state, or its bodies, joints
    /// or wheels are not this scene's.
    pub fn resume(&mut self, saved: &[u8]) -> Result<(), SavedStateError> {
        let snapshot: RapierSnapshot =
            ciborium::from_reader(saved).map_err(SavedStateError::Read)?;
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
            return Err(SavedStateError::OtherScene);
        }
        self.world = snapshot.world;
        self.t = snapshot.t;
        self.steps = snapshot.steps;
        self.refresh_momenta();
        Ok(())
    }
}
