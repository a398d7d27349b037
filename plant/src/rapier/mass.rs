//! Mass properties of the scene's bodies: from parts (through parry's colliders), from explicit
//! tensors, and the wheels with their imbalances.

use super::scene::{MassModel, Mount, Part, PartShape, RapierWheel};
use ::nalgebra::{Matrix3, Vector3};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::prelude::*;

pub(super) fn dvec(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

pub(super) fn nvec(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(super) fn nmat(m: &DMat3) -> Matrix3<f64> {
    Matrix3::from_columns(&[nvec(m.x_axis), nvec(m.y_axis), nvec(m.z_axis)])
}

pub(super) fn collider_of(part: &Part) -> Collider {
    let builder = match part.shape {
        PartShape::Cuboid { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
        PartShape::Cylinder {
            axis,
            radius,
            half_height,
        } => {
            let rot = DQuat::from_rotation_arc(DVec3::Y, dvec(&axis.normalize()));
            ColliderBuilder::cylinder(half_height, radius).rotation(rot.to_scaled_axis())
        }
        PartShape::Ball { radius } => ColliderBuilder::ball(radius),
    };
    builder
        .translation(dvec(&part.position))
        .density(part.density)
        .collision_groups(InteractionGroups::none())
        .build()
}

/// Shapes that stand for a body given only by its mass properties: the box with the same mass
/// and principal moments (`a² = 6(I_y + I_z − I_x)/m`, …), clamped to a small size.
pub(super) fn proxy_box(model: &MassModel) -> Vec<(PartShape, Vector3<f64>)> {
    match model {
        MassModel::Parts(parts) => parts.iter().map(|p| (p.shape, p.position)).collect(),
        MassModel::Explicit { mass, com, inertia } => {
            let d = inertia.diagonal();
            let side = |a: f64, b: f64, c: f64| (6.0 * (b + c - a) / mass).max(1e-4).sqrt();
            let half = Vector3::new(
                side(d.x, d.y, d.z),
                side(d.y, d.z, d.x),
                side(d.z, d.x, d.y),
            ) / 2.0;
            vec![(PartShape::Cuboid { half_extents: half }, *com)]
        }
    }
}

/// Mass properties from an inertia tensor about `com`, through its principal frame (computed
/// here with nalgebra, right-handed), since parry's own decomposition of a tensor with repeated
/// principal moments does not keep it.
pub(super) fn mass_properties(com: DVec3, mass: f64, inertia: &Matrix3<f64>) -> MassProperties {
    let eig = ::nalgebra::SymmetricEigen::new(*inertia);
    let mut frame = eig.eigenvectors;
    if frame.determinant() < 0.0 {
        let c = -frame.column(2);
        frame.set_column(2, &c);
    }
    let rot = ::nalgebra::UnitQuaternion::from_matrix(&frame);
    let q = rot.quaternion();
    MassProperties::with_principal_inertia_frame(
        com,
        mass,
        dvec(&eig.eigenvalues),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// Mass properties of a body model, and the colliders that carry them (if any).
pub(super) fn body_mass(model: &MassModel) -> (MassProperties, Vec<Collider>) {
    match model {
        MassModel::Parts(parts) => {
            let colliders: Vec<Collider> = parts.iter().map(collider_of).collect();
            let total = colliders
                .iter()
                .map(|c| c.mass_properties())
                .fold(MassProperties::default(), |a, b| a + b);
            (total, colliders)
        }
        MassModel::Explicit { mass, com, inertia } => {
            (mass_properties(dvec(com), *mass, inertia), Vec::new())
        }
    }
}

pub(super) fn wheel_mass(w: &RapierWheel) -> MassProperties {
    let a = w.axis.normalize();
    let seed = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = a.cross(&seed).normalize();
    // Inertia in the wheel frame (origin at its centre), with the product of inertia between a
    // and t1 for dynamic imbalance.
    let mut i = Matrix3::identity() * w.transverse_inertia
        + a * a.transpose() * (w.axial_inertia - w.transverse_inertia);
    i -= (a * t1.transpose() + t1 * a.transpose()) * w.dynamic_imbalance;
    let mut mp = mass_properties(DVec3::ZERO, w.mass, &i);
    if let Some((m, r)) = w.static_imbalance {
        mp += MassProperties::new(dvec(&(t1 * r)), m, DVec3::ZERO);
    }
    mp
}

/// `S(d) = |d|² E − d dᵀ`: what a point mass of 1 kg at d adds to an inertia about the origin
/// (the parallel-axis theorem).
fn parallel_axis(d: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * d.norm_squared() - d * d.transpose()
}

/// Everything but the bus, locked, in the bus frame: the platform at its place and each wheel
/// at its place on the mount, with its imbalances.
fn scene_without_bus(mount: &Mount, wheels: &[RapierWheel]) -> MassProperties {
    let (mut total, offset) = match mount {
        Mount::Rigid => (MassProperties::default(), Vector3::zeros()),
        Mount::Spring {
            platform, position, ..
        } => (
            body_mass(platform)
                .0
                .transform_by(&Pose::from_parts(dvec(position), DQuat::IDENTITY)),
            *position,
        ),
    };
    for w in wheels {
        let place = Pose::from_parts(dvec(&(offset + w.position)), DQuat::IDENTITY);
        total += wheel_mass(w).transform_by(&place);
    }
    total
}

/// The explicit bus that makes the locked spacecraft (bus, platform, wheels) have exactly the
/// inertia `target` about its centre of mass, with that centre at the bus frame's origin: the
/// analytic plant's body for any geometry.
///
/// With the rest of the scene of mass m_A, centre r_A and inertia I_A about r_A, the bus
/// (mass m_b) is centred at `r_b = −m_A r_A / m_b`, so the whole centre is the origin, and by
/// the parallel-axis theorem `J = I_b + m_b S(r_b) + I_A + m_A S(r_A)`, so
///
/// ```text
/// I_b = J − I_A − m_A S(r_A) − m_b S(r_b),    S(d) = |d|² E − d dᵀ
/// ```
///
/// The caller checks that I_b is a body's inertia (the wheels may be too heavy or too far out
/// for the target).
pub fn bus_for_locked_inertia(
    target: &Matrix3<f64>,
    bus_mass: f64,
    mount: &Mount,
    wheels: &[RapierWheel],
) -> MassModel {
    let rest = scene_without_bus(mount, wheels);
    let (m_a, r_a) = (rest.mass(), nvec(rest.local_com));
    let i_a = nmat(&rest.reconstruct_inertia_matrix());
    let r_b = -r_a * (m_a / bus_mass);
    let inertia = target - i_a - parallel_axis(&r_a) * m_a - parallel_axis(&r_b) * bus_mass;
    MassModel::Explicit {
        mass: bus_mass,
        com: r_b,
        // Symmetric by construction; rounding is removed so validation sees it exactly.
        inertia: (inertia + inertia.transpose()) * 0.5,
    }
}
