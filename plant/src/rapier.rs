//! The Rapier multibody plant: the bus, an optional compliant wheel platform, and N reaction
//! wheels on revolute joints, as rigid bodies of rapier3d-f64 (a reduced-coordinate multibody
//! rooted at the bus).
//!
//! # The scene
//!
//! - The **bus** is the multibody root (a free 6-DoF joint). Its mass properties come from
//!   parry3d shapes and densities (boxes, cylinders, balls: bus, panels…) or are given
//!   explicitly.
//! - The **mount**: either rigid (the wheels sit on the bus), or a **platform** body on a
//!   6-DoF joint with a passive spring on every axis (stiffness and damping per axis, integrated
//!   implicitly by the multibody solver).
//! - Each **wheel** is a thin disc (or any given mass properties) on a revolute joint about its
//!   axis, at its position on the mount, with optional **static imbalance** (a point mass m at
//!   radius r from the axis) and **dynamic imbalance** (a product of inertia between the axis
//!   and a transverse direction). These are the jitter sources the analytic plant cannot have.
//!
//! # Coupling to the controller
//!
//! The controller commands each wheel's relative axial momentum rate ḣ_i (h_i = I_a Ω_i, Ω_i the
//! wheel's rate relative to its mount). The motor torque that achieves it is not ḣ_i: the
//! wheel's absolute axial momentum is `I_a(a_iᵀω + Ω_i)`, so
//!
//! ```text
//! τ_i = ḣ_i + I_a a_iᵀ ω̇,    ω̇ = J⁻¹(M_ext − Ḣ − ω × (Jω + H))      (1.7)
//! ```
//!
//! evaluated every Rapier step with the current ω and H, J being the whole spacecraft with the
//! wheels locked. For a rigid mount and balanced wheels this makes Rapier's motion that of the
//! analytic plant (tested against it). By default τ_i goes through the motor of the wheel's
//! revolute joint: a velocity motor whose target lies far out of reach, so that every step it
//! pushes at its force limit, set to |τ_i|, and delivers exactly τ_i. The reference drive
//! `Torque` applies the same τ_i as equal and opposite torques on the wheel and its mount;
//! Rapier integrates joint-motor impulses with its plain mass matrix and body torques with its
//! semi-implicit Coriolis one, so the two drives differ at first order in dt, by less than
//! either's error against the analytic plant (tested). The optional speed servo instead drives
//! each joint's velocity motor to the commanded Ω_i(t).
//!
//! # The root
//!
//! With nothing but torques on it, the spacecraft's centre of mass moves uniformly, and
//! translation does not couple into rotation. When that centre is also fixed in the bus (a
//! rigid mount and no static imbalance; a dynamic imbalance keeps each wheel's centre on its
//! axis), the bus turns on a spherical joint at that point, fixed in the world, instead of a
//! free joint: the pivot carries no force and the rotation is the same, with 3 DoF fewer
//! (3 + n for n wheels instead of 6 + n). Rapier rebuilds and factorises the multibody's mass
//! matrix every substep, at a cost that grows with the square of the DoF: about a quarter of a
//! substep's cost is saved (BENCHMARKS.md). The bus's origin then circles the pivot instead of
//! drifting with the centre of mass: a uniform translation, seen only in the exported scene.
//!
//! # Facts about rapier3d-f64 0.36 this relies on (see ARCHITECTURE.md)
//!
//! Multibody joints, not impulse joints (those lose angular momentum once wheels spin); the
//! multibody's default 0.1 damping on every DoF zeroed; sleeping off and fast rotation allowed;
//! user torques persist and are reset every step; initial rates go in through the generalized
//! velocities; wheel speed is read from `joint_velocity`. Rapier's integration is first order
//! in dt, and it takes the gyroscopic and Coriolis terms by linearised backward Euler, which
//! damps a gyrostat's nutation: with fast wheels ½ωᵀJω falls while |K| is kept (tested;
//! BENCHMARKS.md has the figures).

mod build;
mod inspect;
mod mass;
mod scene;
mod snapshot;
mod step;

pub use step::{default_step, mount_frequencies, DEFAULT_DT, DEFAULT_SUBSTEPS};

pub use inspect::BodyKinematics;
pub use mass::bus_for_locked_inertia;
pub use snapshot::SavedStateError;

pub use scene::{
    MassModel, Mount, Part, PartShape, RapierSpec, RapierWheel, SceneError, WheelDrive,
};

use crate::env::torque::TorqueModel;
use crate::{Plant, PlantError, WheelCommand};
use ::nalgebra::{Matrix3, Vector3};
use lyra_controller::{Attitude, BodyState};
use mass::{body_mass, dvec, nmat, nvec, proxy_box, wheel_mass};
use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::prelude::*;
use scene::{non_negative, positive, validate_mass};

/// The most solver substeps a scene may ask for.
pub const MAX_SUBSTEPS: usize = 64;
/// The most Rapier steps one `advance` runs (tens of seconds at the cost of a flexible scene's
/// step): a longer period, or a smaller step, is refused rather than left to run for hours.
pub const MAX_STEPS_PER_ADVANCE: u64 = 100_000;

/// How far beyond the wheel's rate the joint motor's target lies, rad/s: out of reach within a
/// step by many orders of magnitude, so the motor always pushes at its force limit |τ|.
const UNREACHABLE_RATE: f64 = 1e4;
/// The joint motor's velocity gain, 1/s: with the target out of reach, any gain that asks for
/// more than the limit gives the same, limited, impulse.
const MOTOR_GAIN: f64 = 1e3;

/// The Rapier plant.
pub struct RapierPlant {
    world: PhysicsWorld,
    bus: RigidBodyHandle,
    mount: RigidBodyHandle,
    wheels: Vec<WheelLink>,
    /// The scene's Rapier step, s: the longest step `advance` takes.
    step: f64,
    /// Whole-spacecraft inertia with the wheels locked, bus frame, about the system CoM.
    inertia: Matrix3<f64>,
    /// The system CoM, bus frame, m.
    centre_of_mass: Vector3<f64>,
    inertia_inv: Matrix3<f64>,
    wheel_momenta: Vec<f64>,
    t: f64,
    steps: u64,
    drive: WheelDrive,
    /// Lower bounds of the mount's natural frequencies, Hz.
    mount_frequencies_hz: Vec<f64>,
    /// The mount joint, if the mount is compliant.
    mount_joint: Option<(MultibodyJointHandle, ())>,
    /// What a viewer draws.
    scene: Vec<crate::SceneBody>,
    /// The spherical joint the bus turns on, when it has one (see `new`).
    pivot: Option<MultibodyJointHandle>,
    /// The wheels' bearing friction, if any wheel has it: a torque between each wheel and
    /// its mount, evaluated every Rapier step from the wheel's rate relative to the mount.
    friction: Option<crate::friction::WheelFrictions>,
}

struct WheelLink {
    body: RigidBodyHandle,
    joint: MultibodyJointHandle,
    /// Axis in the mount frame, unit.
    axis: Vector3<f64>,
    /// Axial inertia about the joint axis including any imbalance mass, kg·m².
    axial_inertia: f64,
}

impl RapierPlant {
    /// Build the scene, at attitude `attitude`, bus rate `w0` (body axes, rad/s) and wheel
    /// momenta `h0` (N·m·s). When nothing moves the spacecraft's centre of mass in the bus (a
    /// rigid mount and no static imbalance) the bus turns on a spherical pivot there, fixed in
    /// the world, instead of a free joint: the same motion with three DoF fewer (the crate
    /// documentation says why), held equal to [`RapierPlant::with_free_root`] by a test.
    pub fn new(
        spec: &RapierSpec,
        attitude: Attitude,
        w0: Vector3<f64>,
        h0: &[f64],
    ) -> Result<Self, SceneError> {
        Self::build(spec, attitude, w0, h0, true)
    }

    /// The scene of [`RapierPlant::new`] with the bus always on a free 6-DoF joint: the plain
    /// form of the multibody, against which the pivot is tested.
    pub fn with_free_root(
        spec: &RapierSpec,
        attitude: Attitude,
        w0: Vector3<f64>,
        h0: &[f64],
    ) -> Result<Self, SceneError> {
        Self::build(spec, attitude, w0, h0, false)
    }

    /// True if the bus turns on the pivot at the centre of mass (see [`RapierPlant::new`]).
    pub fn turns_on_a_pivot(&self) -> bool {
        self.pivot.is_some()
    }

    fn build(
        spec: &RapierSpec,
        attitude: Attitude,
        w0: Vector3<f64>,
        h0: &[f64],
        pivot_allowed: bool,
    ) -> Result<Self, SceneError> {
        build::check(spec)?;
        let mut world = PhysicsWorld::new();
        world.gravity = DVec3::ZERO;
        world.integration_parameters.dt = spec.dt;
        world.integration_parameters.num_solver_iterations = spec.substeps;
        let q = attitude.scalar_first();
        let rot = DQuat::from_xyzw(q[1], q[2], q[3], q[0]);

        let (bus, mut total) = build::bus(&mut world, spec, rot);
        let mount = build::mount(&mut world, spec, bus, rot, &mut total)?;
        let wheels = build::wheels(&mut world, spec, &mount, rot, &mut total);
        // The pivot (see `new`).
        let pivot_ok = pivot_allowed
            && matches!(spec.mount, Mount::Rigid)
            && spec.wheels.iter().all(|w| w.static_imbalance.is_none());
        let pivot = (pivot_ok && !wheels.is_empty())
            .then(|| build::pivot(&mut world, bus, total.local_com, rot));
        let mount_joint = mount.spring.as_ref().map(|s| (s.0, ()));
        build::damping_and_springs(&mut world, &wheels, mount.spring);

        // Initial rates through the generalized velocities: the root's angular DoFs, then
        // each wheel joint's.
        let inertia = nmat(&total.reconstruct_inertia_matrix());
        let inertia_inv = inertia.try_inverse().ok_or(SceneError::SingularAssembly {
            field: "rapier".into(),
        })?;
        let mut plant = Self {
            world,
            bus,
            mount: mount.body,
            wheels,
            step: spec.dt,
            inertia,
            inertia_inv,
            centre_of_mass: nvec(total.local_com),
            wheel_momenta: h0.to_vec(),
            t: 0.0,
            steps: 0,
            drive: spec.drive,
            mount_frequencies_hz: mount.frequencies_hz,
            mount_joint,
            scene: build::scene_bodies(spec),
            pivot,
            friction: None,
        };
        plant.set_rates(&w0, h0);
        Ok(plant)
    }

    /// The plant with bearing friction on its wheels (one entry per wheel).
    pub fn with_friction(
        mut self,
        frictions: crate::friction::WheelFrictions,
    ) -> Result<Self, PlantError> {
        if frictions.len() != self.wheels.len() {
            return Err(PlantError::Mismatch {
                what: "the wheels' frictions and the plant's wheels",
            });
        }
        let mut frictions = frictions;
        let rates = self.wheel_momenta.iter().zip(&self.wheels);
        frictions.note_end(rates.map(|(h, w)| h / w.axial_inertia));
        self.friction = Some(frictions);
        Ok(self)
    }

    fn set_rates(&mut self, w0: &Vector3<f64>, h0: &[f64]) {
        let rot = *self.world.bodies[self.bus].rotation();
        let w_world = rot * dvec(w0);
        let Some(first) = self.wheels.first().map(|w| w.joint) else {
            self.world.bodies[self.bus].set_angvel(w_world, true);
            return;
        };
        let links: Vec<(usize, f64)> = self
            .wheels
            .iter()
            .zip(h0)
            .map(|(w, h)| {
                let (mb, link) = self.world.multibody_joints.get(w.joint).expect("joint");
                (
                    mb.link(link).expect("link").assembly_id(),
                    h / w.axial_inertia,
                )
            })
            .collect();
        let at = self.bus_rate_dof();
        let (mb, _) = self.world.multibody_joints.get_mut(first).expect("joint");
        let mut v = mb.generalized_velocity_mut();
        v.fill(0.0);
        v[at] = w_world.x;
        v[at + 1] = w_world.y;
        v[at + 2] = w_world.z;
        for (dof, rate) in links {
            v[dof] = rate;
        }
    }

    /// Where the bus's three angular rates (world axes) sit in the multibody's generalized
    /// velocity: after the free root's three linear ones, or at the pivot's link. Read each
    /// time: Rapier drops the fixed ground's DoFs from the multibody on its first step.
    fn bus_rate_dof(&self) -> usize {
        match self.pivot {
            None => 3,
            Some(h) => {
                let (mb, link) = self.world.multibody_joints.get(h).expect("joint");
                mb.link(link).expect("link").assembly_id()
            }
        }
    }

    /// The whole spacecraft's inertia with the wheels locked (bus frame), kg·m².
    pub fn inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    /// The whole spacecraft's centre of mass (bus frame, from the bus origin), m.
    pub fn centre_of_mass(&self) -> Vector3<f64> {
        self.centre_of_mass
    }

    /// Lower bounds of the mount's natural frequencies (per DoF), Hz; empty for a rigid mount.
    pub fn mount_frequencies_hz(&self) -> &[f64] {
        &self.mount_frequencies_hz
    }

    fn wheel_rate(&self, w: &WheelLink) -> f64 {
        let (mb, link) = self.world.multibody_joints.get(w.joint).expect("joint");
        mb.joint_velocity(mb.link(link).expect("link"))[0]
    }

    fn refresh_momenta(&mut self) {
        for i in 0..self.wheels.len() {
            self.wheel_momenta[i] = self.wheels[i].axial_inertia * self.wheel_rate(&self.wheels[i]);
        }
    }

    /// The bus's attitude, its rate (body axes) and its rapier rotation. The rate is read from
    /// the multibody's generalized velocities (the root's angular DoFs, world axes), which are
    /// current even before the first step.
    fn attitude_and_rate(&self) -> (Attitude, Vector3<f64>, DQuat) {
        let b = &self.world.bodies[self.bus];
        let r = *b.rotation();
        let w_world = match self.wheels.first() {
            Some(w) => {
                let (mb, _) = self.world.multibody_joints.get(w.joint).expect("joint");
                let v = mb.generalized_velocity();
                let at = self.bus_rate_dof();
                DVec3::new(v[at], v[at + 1], v[at + 2])
            }
            None => b.angvel(),
        };
        (attitude_of(&r), nvec(r.inverse() * w_world), r)
    }

    /// H in bus axes from the wheels' current momenta and axes.
    fn body_momentum(&self, bus_rot: &DQuat) -> Vector3<f64> {
        let mount_rot = *self.world.bodies[self.mount].rotation();
        let to_bus = bus_rot.inverse() * mount_rot;
        self.wheels
            .iter()
            .zip(&self.wheel_momenta)
            .map(|(w, h)| nvec(to_bus * dvec(&w.axis)) * *h)
            .sum()
    }
}

/// Conversions kept in one place: the bus's rapier rotation is the attitude Λ (body → inertial,
/// active), scalar last in glam.
pub fn attitude_of(rot: &DQuat) -> Attitude {
    Attitude::from_scalar_first([rot.w, rot.x, rot.y, rot.z]).unwrap_or_else(Attitude::identity)
}
