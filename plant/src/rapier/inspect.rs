//! What tests and viewers read from the Rapier world beyond the plant's state: each body's
//! mass, pose and motion, the total angular momentum, and the compliant mount's joint.

use super::mass::{nmat, nvec};
use super::RapierPlant;
use ::nalgebra::{Matrix3, Vector3};
use lyra_controller::Attitude;
use rapier3d_f64::glamx::DMat3;

/// One body's motion, inertial axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyKinematics {
    /// kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vector3<f64>,
    /// Its velocity, m/s.
    pub com_velocity: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angvel: Vector3<f64>,
    /// Inertia tensor about the centre of mass, kg·m².
    pub inertia: Matrix3<f64>,
}

impl RapierPlant {
    /// Total angular momentum about the system's centre of mass, inertial axes, N·m·s. Valid
    /// after the first step.
    pub fn angular_momentum(&self) -> Vector3<f64> {
        let bodies = self.body_kinematics();
        let m: f64 = bodies.iter().map(|b| b.mass).sum();
        let c = bodies.iter().map(|b| b.com * b.mass).sum::<Vector3<f64>>() / m;
        bodies
            .iter()
            .map(|b| b.inertia * b.angvel + (b.com - c).cross(&(b.com_velocity * b.mass)))
            .sum()
    }

    /// Mass, centre of mass and its velocity, angular velocity and inertia tensor (all inertial
    /// axes) of every body: bus, platform (if any), wheels. Valid after the first step.
    pub fn body_kinematics(&self) -> Vec<BodyKinematics> {
        std::iter::once(self.bus)
            .chain((self.mount != self.bus).then_some(self.mount))
            .chain(self.wheels.iter().map(|w| w.body))
            .map(|h| {
                let b = &self.world.bodies[h];
                let r = DMat3::from_quat(*b.rotation());
                let i = r
                    * b.mass_properties()
                        .local_mprops
                        .reconstruct_inertia_matrix()
                    * r.transpose();
                BodyKinematics {
                    mass: b.mass(),
                    com: nvec(b.center_of_mass()),
                    com_velocity: nvec(b.linvel()),
                    angvel: nvec(b.angvel()),
                    inertia: nmat(&i),
                }
            })
            .collect()
    }

    /// The mount joint's six generalized velocities (linear, then angular), or None for a rigid
    /// mount.
    pub fn mount_velocities(&self) -> Option<[f64; 6]> {
        let (jh, _) = self.mount_joint?;
        let (mb, link) = self.world.multibody_joints.get(jh)?;
        let v = mb.joint_velocity(mb.link(link)?);
        Some([v[0], v[1], v[2], v[3], v[4], v[5]])
    }

    /// Add `velocity` to the mount joint's generalized velocity `dof` (0–2 linear, 3–5
    /// angular): a kick for free-decay tests.
    pub fn kick_mount(&mut self, dof: usize, velocity: f64) {
        let Some((jh, _)) = self.mount_joint else {
            return;
        };
        if let Some((mb, link)) = self.world.multibody_joints.get_mut(jh) {
            let first = mb.link(link).map(|l| l.assembly_id()).unwrap_or(0);
            mb.generalized_velocity_mut()[first + dof.min(5)] += velocity;
        }
    }

    /// Position (inertial, m) and attitude of every body: bus, platform (if any), wheels.
    pub fn body_poses(&self) -> Vec<(Vector3<f64>, Attitude)> {
        std::iter::once(self.bus)
            .chain((self.mount != self.bus).then_some(self.mount))
            .chain(self.wheels.iter().map(|w| w.body))
            .map(|h| {
                let p = self.world.bodies[h].position();
                let q = p.rotation;
                (
                    nvec(p.translation),
                    Attitude::from_scalar_first([q.w, q.x, q.y, q.z])
                        .unwrap_or_else(Attitude::identity),
                )
            })
            .collect()
    }
}
