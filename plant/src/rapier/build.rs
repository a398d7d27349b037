//! Building the Rapier scene, one concept at a time (see the parent module): the scene's
//! checks, the bus, the mount (the bus itself, or a platform on a 6-DoF spring joint), the
//! wheels on revolute joints, the pivot at the centre of mass, the joints' damping and
//! springs, and the bodies a viewer draws. Every value a scenario sets is checked here first
//! and refused by field; the `expect`s left are on handles this module has just made.

use super::*;

/// The mount as built.
pub(super) struct BuiltMount {
    /// The body the wheels sit on: the bus, or the platform.
    pub body: RigidBodyHandle,
    /// Its origin in the bus frame, m.
    pub offset: Vector3<f64>,
    /// The platform's spring joint, with stiffness and damping per axis (linear, then angular).
    pub spring: Option<(MultibodyJointHandle, [f64; 6], [f64; 6])>,
    /// Lower bounds of its natural frequencies, Hz (none for a rigid mount).
    pub frequencies_hz: Vec<f64>,
}

/// Refuse a scene whose step, substeps, bus or wheels are out of their domain, by field.
pub(super) fn check(spec: &RapierSpec) -> Result<(), SceneError> {
    positive("rapier.dt", spec.dt)?;
    if spec.substeps == 0 {
        return Err(SceneError::NotPositive {
            field: "rapier.substeps".into(),
            value: 0.0,
        });
    }
    if spec.substeps > MAX_SUBSTEPS {
        return Err(SceneError::TooLarge {
            field: "rapier.substeps".into(),
            value: spec.substeps as f64,
            limit: MAX_SUBSTEPS as f64,
            why: "each substep re-solves the whole multibody, and the accuracy gained past a few dozen is below Rapier's first-order step error",
        });
    }
    validate_mass("rapier.bus", &spec.bus)?;
    for (i, w) in spec.wheels.iter().enumerate() {
        if !(w.axis.iter().all(|x| x.is_finite()) && w.axis.norm() > 1e-12) {
            return Err(SceneError::ZeroAxis {
                index: i,
                axis: w.axis.into(),
            });
        }
        let f = |n: &str| format!("wheels[{i}].{n}");
        positive(f("mass"), w.mass)?;
        positive(f("axial_inertia"), w.axial_inertia)?;
        positive(f("transverse_inertia"), w.transverse_inertia)?;
        if let Some((m, r)) = w.static_imbalance {
            positive(f("static_imbalance_mass"), m)?;
            positive(f("static_imbalance_radius"), r)?;
        }
        if !w.dynamic_imbalance.is_finite() {
            return Err(SceneError::Negative {
                field: f("dynamic_imbalance"),
                value: w.dynamic_imbalance,
            });
        }
    }
    Ok(())
}

/// The bus at the world origin, turned by `rot`: its handle and mass properties.
pub(super) fn bus(
    world: &mut PhysicsWorld,
    spec: &RapierSpec,
    rot: DQuat,
) -> (RigidBodyHandle, MassProperties) {
    let pose = Pose::from_parts(DVec3::ZERO, rot);
    let (bus_mass, bus_colliders) = body_mass(&spec.bus);
    let mut bus_builder = RigidBodyBuilder::dynamic().pose(pose).can_sleep(false);
    if bus_colliders.is_empty() {
        bus_builder = bus_builder.additional_mass_properties(bus_mass);
    }
    let bus = world.bodies.insert(bus_builder.build());
    world.bodies[bus].set_allow_fast_rotation(true);
    for c in bus_colliders {
        world
            .colliders
            .insert_with_parent(c, bus, &mut world.bodies);
    }
    (bus, bus_mass)
}

/// The mount the wheels sit on, its mass added to `total` (bus frame).
pub(super) fn mount(
    world: &mut PhysicsWorld,
    spec: &RapierSpec,
    bus: RigidBodyHandle,
    rot: DQuat,
    total: &mut MassProperties,
) -> Result<BuiltMount, SceneError> {
    let mut mount_frequencies_hz = Vec::new();
    let (mount, mount_offset, spring) = match &spec.mount {
        Mount::Rigid => (bus, Vector3::zeros(), None),
        Mount::Spring {
            platform,
            position,
            linear_stiffness,
            angular_stiffness,
            linear_damping,
            angular_damping,
        } => {
            validate_mass("rapier.mount.platform", platform)?;
            for k in 0..3 {
                non_negative(
                    format!("rapier.mount.linear_stiffness[{k}]"),
                    linear_stiffness[k],
                )?;
                non_negative(
                    format!("rapier.mount.angular_stiffness[{k}]"),
                    angular_stiffness[k],
                )?;
                non_negative(
                    format!("rapier.mount.linear_damping[{k}]"),
                    linear_damping[k],
                )?;
                non_negative(
                    format!("rapier.mount.angular_damping[{k}]"),
                    angular_damping[k],
                )?;
            }
            let (pm, pc) = body_mass(platform);
            let world_pos = rot * dvec(position);
            let mut b = RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(world_pos, rot))
                .can_sleep(false);
            if pc.is_empty() {
                b = b.additional_mass_properties(pm);
            }
            let h = world.bodies.insert(b.build());
            world.bodies[h].set_allow_fast_rotation(true);
            for c in pc {
                world.colliders.insert_with_parent(c, h, &mut world.bodies);
            }
            *total += pm.transform_by(&Pose::from_parts(dvec(position), DQuat::IDENTITY));
            mount_frequencies_hz = mount_frequencies(&spec.mount);
            let joint = GenericJointBuilder::new(JointAxesMask::empty())
                .local_anchor1(dvec(position))
                .local_anchor2(DVec3::ZERO)
                .contacts_enabled(false)
                .build();
            let jh = world
                .multibody_joints
                .insert(bus, h, joint, true)
                .expect("a platform joins the bus's multibody");
            (
                h,
                *position,
                Some((
                    jh,
                    [
                        linear_stiffness.x,
                        linear_stiffness.y,
                        linear_stiffness.z,
                        angular_stiffness.x,
                        angular_stiffness.y,
                        angular_stiffness.z,
                    ],
                    [
                        linear_damping.x,
                        linear_damping.y,
                        linear_damping.z,
                        angular_damping.x,
                        angular_damping.y,
                        angular_damping.z,
                    ],
                )),
            )
        }
    };
    if let Some(f) = mount_frequencies_hz
        .iter()
        .copied()
        .fold(None, |a: Option<f64>, f| Some(a.map_or(f, |a| a.max(f))))
    {
        let period = 1.0 / f;
        if spec.dt > period / 20.0 {
            return Err(SceneError::StepTooLarge {
                dt: spec.dt,
                frequency_hz: f,
                period,
                suggested: period / 20.0,
            });
        }
    }
    Ok(BuiltMount {
        body: mount,
        offset: mount_offset,
        spring,
        frequencies_hz: mount_frequencies_hz,
    })
}

/// Each wheel on its revolute joint at its position on the mount, its mass added to `total`.
pub(super) fn wheels(
    world: &mut PhysicsWorld,
    spec: &RapierSpec,
    mount: &BuiltMount,
    rot: DQuat,
    total: &mut MassProperties,
) -> Vec<WheelLink> {
    let (mount_offset, mount) = (mount.offset, mount.body);
    let mut wheels = Vec::new();
    for w in &spec.wheels {
        let axis = w.axis.normalize();
        let mp = wheel_mass(w);
        let in_bus = mount_offset + w.position;
        let b = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(rot * dvec(&in_bus), rot))
            .additional_mass_properties(mp)
            .can_sleep(false)
            .build();
        let body = world.bodies.insert(b);
        world.bodies[body].set_allow_fast_rotation(true);
        *total += mp.transform_by(&Pose::from_parts(dvec(&in_bus), DQuat::IDENTITY));
        let joint = RevoluteJointBuilder::new(dvec(&axis))
            .local_anchor1(dvec(&w.position))
            .local_anchor2(DVec3::ZERO)
            .contacts_enabled(false);
        let jh = world
            .multibody_joints
            .insert(mount, body, joint, true)
            .expect("a wheel joins the bus's multibody");
        let imbalance = w.static_imbalance.map_or(0.0, |(m, r)| m * r * r);
        wheels.push(WheelLink {
            body,
            joint: jh,
            axis,
            axial_inertia: w.axial_inertia + imbalance,
        });
    }
    wheels
}

/// What a viewer draws: the bus, the platform and each wheel as a disc.
pub(super) fn scene_bodies(spec: &RapierSpec) -> Vec<crate::SceneBody> {
    let mut scene = vec![crate::SceneBody {
        name: "bus".into(),
        parts: proxy_box(&spec.bus),
    }];
    if let Mount::Spring { platform, .. } = &spec.mount {
        scene.push(crate::SceneBody {
            name: "platform".into(),
            parts: proxy_box(platform),
        });
    }
    for (i, w) in spec.wheels.iter().enumerate() {
        // A disc with the wheel's mass and axial inertia: I_a = ½ m r².
        let radius = (2.0 * w.axial_inertia / w.mass).sqrt();
        scene.push(crate::SceneBody {
            name: format!("wheel{}", i + 1),
            parts: vec![(
                PartShape::Cylinder {
                    axis: w.axis.normalize(),
                    radius,
                    half_height: 0.1 * radius,
                },
                Vector3::zeros(),
            )],
        });
    }
    scene
}

/// The spherical joint the bus turns on at the centre of mass `com` (bus frame): the ground is
/// a fixed body at the world origin, its joint frame at the centre of mass with the world's
/// axes (so the joint's rates are world rates, as the free root's are), the bus's frame there
/// turned by the initial attitude `rot`.
pub(super) fn pivot(
    world: &mut PhysicsWorld,
    bus: RigidBodyHandle,
    com: DVec3,
    rot: DQuat,
) -> MultibodyJointHandle {
    let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());
    let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_SPHERICAL_AXES)
        .local_frame1(Pose::from_parts(rot * com, DQuat::IDENTITY))
        .local_frame2(Pose::from_parts(com, rot.inverse()))
        .contacts_enabled(false)
        .build();
    world
        .multibody_joints
        .insert(ground, bus, joint, true)
        .expect("the bus turns on its pivot")
}

/// Zero every DoF's default damping, then set the mount's springs and dampers.
pub(super) fn damping_and_springs(
    world: &mut PhysicsWorld,
    wheels: &[WheelLink],
    spring: Option<(MultibodyJointHandle, [f64; 6], [f64; 6])>,
) {
    let any = wheels
        .first()
        .map(|w| w.joint)
        .or(spring.as_ref().map(|s| s.0));
    if let Some(h) = any {
        let (mb, _) = world.multibody_joints.get_mut(h).expect("joint exists");
        mb.damping_mut().fill(0.0);
    }
    if let Some((jh, k, c)) = spring {
        let (mb, link) = world.multibody_joints.get_mut(jh).expect("joint exists");
        let first_dof = mb.link(link).expect("link exists").assembly_id();
        for axis in 0..6 {
            mb.link_mut(link)
                .expect("link exists")
                .joint
                .set_spring(axis, k[axis], 0.0);
            mb.damping_mut()[first_dof + axis] = c[axis];
        }
    }
}
