//! A random case's draw (the parent module's docs list what it draws): cones and an ellipse,
//! a target and a start clear of them, a rate, a period and a wheel torque, from case i's
//! Xoshiro256++ stream.

use super::{
    actuation, wheels, StartKind, CLEARANCE_RAD, ELLIPSE_P, MAX_DURATION, MAX_RATE, PERIODS,
    WHEEL_TORQUE, WHEEL_TORQUE_MIN,
};
use crate::scenario::shortest_turn;
use lyra_controller::keepout::plan::gains::{Gain, GainRequest};
use lyra_controller::keepout::plan::{SlewSpec, ZoneSpec};
use lyra_controller::keepout::Region;
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Unit, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

/// The sec. 2.4.3 worked example's inertia, kg·m².
fn inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
}

/// A random unit vector.
pub(super) fn direction(rng: &mut Xoshiro256PlusPlus) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..1.0);
    let phi: f64 = rng.random_range(0.0..2.0 * PI);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A draw uniform in ln x over [lo, hi]: the wheels' torque, whose effect scales with its
/// ratio to the law's demand.
pub(super) fn log_uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.random_range(0.0..1.0f64) * (hi / lo).ln()).exp()
}

/// A unit vector perpendicular to `x`, uniform in angle.
pub(super) fn perpendicular(rng: &mut Xoshiro256PlusPlus, x: &Vector3<f64>) -> Vector3<f64> {
    loop {
        let p = direction(rng).cross(x);
        if p.norm() > 1e-6 {
            return p.normalize();
        }
    }
}

/// A spherical ellipse whose nearest point to `target` is `gap` away: foci `c` apart across the
/// direction `u` from the target, size A = c + `extra`, influence B = A + 10°. Its minor
/// semi-axis b obeys `cos(A/2) = cos b cos(c/2)`, so its centre sits b + gap from the target.
pub(super) fn ellipse_near(
    target: &Vector3<f64>,
    u: &Vector3<f64>,
    c: f64,
    extra: f64,
    gap: f64,
) -> Region {
    let size = c + extra;
    let b = ((size / 2.0).cos() / (c / 2.0).cos()).acos();
    let d = b + gap;
    let centre = target * d.cos() + u * d.sin();
    let across = target.cross(u).normalize();
    let (f1, f2) = (
        centre * (c / 2.0).cos() + across * (c / 2.0).sin(),
        centre * (c / 2.0).cos() - across * (c / 2.0).sin(),
    );
    Region::ellipse(f1, f2, size, size + 10f64.to_radians()).expect("drawn ellipses are valid")
}

/// A drawn case, before planning.
pub(super) struct Draw {
    pub(super) zones: Vec<ZoneSpec>,
    pub(super) spec: SlewSpec,
    /// The gains, given or left to the planner.
    pub(super) gains: GainRequest,
    pub(super) start: StartKind,
    pub(super) ellipse: bool,
    pub(super) control_period: f64,
    pub(super) wheel_torque: f64,
}

/// Draw case `index` of the campaign with `seed` (module docs).
pub(super) fn draw(index: usize, seed: u64) -> Draw {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed.wrapping_add(index as u64));
    let cones = rng.random_range(1..=3usize);
    let mut zones: Vec<ZoneSpec> = (0..cones)
        .map(|k| {
            let alpha = rng.random_range(5.0..40.0f64).to_radians();
            ZoneSpec {
                name: format!("cone{}", k + 1),
                region: Region::cone(direction(&mut rng), alpha, alpha + 10f64.to_radians())
                    .expect("drawn cones are valid"),
                height: None,
                motion: None,
            }
        })
        .collect();
    let clear = |zones: &[ZoneSpec], x: &Vector3<f64>| {
        zones.iter().all(|z| z.region.margin(x) > CLEARANCE_RAD)
    };
    // Three cones of at most 50° cannot cover the sphere; the bound only rules out a hang.
    let point = |rng: &mut Xoshiro256PlusPlus, zones: &[ZoneSpec]| {
        let mut x = direction(rng);
        for _ in 0..10_000 {
            if clear(zones, &x) {
                break;
            }
            x = direction(rng);
        }
        x
    };
    let target = point(&mut rng, &zones);
    let ellipse = rng.random_bool(ELLIPSE_P);
    if ellipse {
        let u = perpendicular(&mut rng, &target);
        let c = rng.random_range(5.0..20.0f64).to_radians();
        let extra = rng.random_range(4.0..12.0f64).to_radians();
        let gap = rng.random_range(1.0..10.0f64).to_radians();
        zones.push(ZoneSpec {
            name: "ellipse".into(),
            region: ellipse_near(&target, &u, c, extra, gap),
            height: None,
            motion: None,
        });
    }
    let kind = match rng.random_range(0.0..1.0f64) {
        p if p < 0.5 => StartKind::Clear,
        p if p < 0.85 => StartKind::NearCone,
        _ => StartKind::Antipode,
    };
    let start = match kind {
        StartKind::Clear => point(&mut rng, &zones[..cones]),
        StartKind::NearCone => {
            let Region::Cone { axis, alpha, .. } = zones[rng.random_range(0..cones)].region else {
                unreachable!("the first zones are cones")
            };
            let delta = (0.01f64.ln() + rng.random_range(0.0..1.0f64) * 200f64.ln()).exp();
            let angle = alpha + delta.to_radians();
            axis.into_inner() * angle.cos() + perpendicular(&mut rng, &axis) * angle.sin()
        }
        StartKind::Antipode => -target,
        StartKind::GrazingRing => unreachable!("the random cases do not graze"),
    };
    let roll = rng.random_range(0.0..2.0 * PI);
    let attitude = shortest_turn(&Vector3::z(), &start)
        .compose(&Attitude::from_axis_angle(&Vector3::z(), roll).expect("z is a unit axis"));
    let w0 = if rng.random_bool(0.5) {
        Vector3::zeros()
    } else {
        direction(&mut rng) * rng.random_range(0.0..MAX_RATE)
    };
    let control_period = PERIODS[rng.random_range(0..PERIODS.len())];
    let wheel_torque = log_uniform(&mut rng, WHEEL_TORQUE_MIN, WHEEL_TORQUE);
    let array = wheels(wheel_torque);
    let spec = SlewSpec {
        k_r: 0.002,
        k_w: 0.2,
        body_axis: Vector3::z_axis(),
        target: Unit::new_normalize(target),
        zones: zones.clone(),
        start: attitude,
        w0,
        inertia: inertia(),
        merge: true,
        height_margin: 0.25,
        escape: Some((5e-3, 5f64.to_radians())),
        duration: MAX_DURATION,
        actuation: Some(actuation(&array, control_period)),
    };
    let gains = GainRequest {
        k_r: Gain::Given(spec.k_r),
        k_w: Gain::Given(spec.k_w),
        escape: spec.escape.map(|(m, radius)| (Gain::Given(m), radius)),
    };
    Draw {
        zones,
        spec,
        gains,
        start: kind,
        ellipse,
        control_period,
        wheel_torque,
    }
}
