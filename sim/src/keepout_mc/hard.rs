//! The hard cases (`lyra keepout-mc --hard`): feasible slews made to stress the certificate,
//! planned with every gain "auto".
//!
//! A case draws:
//! - 4 or 5 cones, half-angles uniform in [5°, 20°], rings 5°–10° wide, whose influence caps
//!   keep at least 1° apart (so no merging is needed: the case is feasible as drawn); with
//!   probability [`MOVING_P`] one of them turns about a random axis at up to
//!   [`MAX_ZONE_RATE`];
//! - a target at least 2° outside every cone over the whole run (a moving zone that would come
//!   nearer is held still instead);
//! - a grazing start: at rest, 0.01°–0.5° (log-uniform) outside one cone's ring, and outside
//!   every other;
//! - an off-diagonal inertia, `R diag(λ) Rᵀ` with λ uniform in [1.5, 5] kg·m² and R a uniform
//!   rotation;
//! - tight wheels: three orthogonal, each log-uniform in [0.005, 0.02] N·m;
//! - a control period from 0.1, 0.2 or 0.5 s.

use super::draw::{direction, log_uniform, perpendicular, Draw};
use super::{actuation, wheels, StartKind, MAX_DURATION};
use crate::observe::slew::region_at;
use crate::scenario::shortest_turn;
use lyra_controller::keepout::plan::gains::{Gain, GainRequest};
use lyra_controller::keepout::plan::{SlewSpec, ZoneSpec};
use lyra_controller::keepout::{Region, ZoneMotion};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

/// The probability that one zone moves.
pub const MOVING_P: f64 = 0.3;
/// The fastest zone rate drawn, rad/s: ten times the Moon's, 10° over the longest slew.
pub const MAX_ZONE_RATE: f64 = 2.9e-5;
/// The weakest and strongest per-wheel torques, N·m.
pub const WHEEL_TORQUES: (f64, f64) = (0.005, 0.02);
/// The control periods drawn, s.
pub const PERIODS: [f64; 3] = [0.1, 0.2, 0.5];

/// A cone's axis, half-angle and ring edge (rad).
fn cone_parts(region: &Region) -> (Vector3<f64>, f64, f64) {
    match region {
        Region::Cone { axis, alpha, beta } => (axis.into_inner(), *alpha, *beta),
        Region::Ellipse { .. } => unreachable!("hard cases draw cones only"),
    }
}

/// Draw hard case `index` with `seed` (module docs).
pub(super) fn draw(index: usize, seed: u64) -> Draw {
    // A stream of its own, apart from the random cases' (seed + index).
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(
        seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(index as u64)
            ^ 0x4841_5244,
    );
    let count = rng.random_range(4..=5usize);
    let mut zones: Vec<ZoneSpec> = Vec::new();
    // Five caps of at most 30° fit with room; the bound only rules out a hang.
    for _ in 0..10_000 {
        if zones.len() == count {
            break;
        }
        let alpha = rng.random_range(5.0..20.0f64).to_radians();
        let beta = alpha + rng.random_range(5.0..10.0f64).to_radians();
        let axis = direction(&mut rng);
        let apart = zones.iter().all(|z| {
            let (other, _, other_beta) = cone_parts(&z.region);
            axis.dot(&other).clamp(-1.0, 1.0).acos() > beta + other_beta + 1f64.to_radians()
        });
        if apart {
            zones.push(ZoneSpec {
                name: format!("cone{}", zones.len() + 1),
                region: Region::cone(axis, alpha, beta).expect("drawn cones are valid"),
                height: None,
                motion: None,
            });
        }
    }
    if rng.random_bool(MOVING_P) {
        let k = rng.random_range(0..zones.len());
        let rate = rng.random_range(0.0..MAX_ZONE_RATE);
        zones[k].motion =
            Some(ZoneMotion::new(direction(&mut rng), rate).expect("a finite rate is valid"));
    }
    let mut target = direction(&mut rng);
    for _ in 0..10_000 {
        if zones
            .iter()
            .all(|z| z.region.margin(&target) > 2f64.to_radians())
        {
            break;
        }
        target = direction(&mut rng);
    }
    for z in zones.iter_mut().filter(|z| z.motion.is_some()) {
        let clear = (0..=60).all(|k| {
            let t = MAX_DURATION * k as f64 / 60.0;
            region_at(z, t).margin(&target) > 2f64.to_radians()
        });
        if !clear {
            z.motion = None;
        }
    }
    let outside = |x: &Vector3<f64>, margin: f64, skip: Option<usize>| {
        zones.iter().enumerate().all(|(i, z)| {
            Some(i) == skip || {
                let (axis, _, beta) = cone_parts(&z.region);
                axis.dot(x).clamp(-1.0, 1.0).acos() > beta + margin
            }
        })
    };
    // Grazing: just outside one ring, and outside every other ring.
    let mut start = -target;
    for _ in 0..10_000 {
        let k = rng.random_range(0..zones.len());
        let (axis, _, beta) = cone_parts(&zones[k].region);
        let delta = (0.01f64.ln() + rng.random_range(0.0..1.0f64) * 50f64.ln()).exp();
        let angle = beta + delta.to_radians();
        let x = axis * angle.cos() + perpendicular(&mut rng, &axis) * angle.sin();
        if outside(&x, 0.0, Some(k)) && x.dot(&target) < 0.999 {
            start = x;
            break;
        }
    }
    let roll = rng.random_range(0.0..2.0 * PI);
    let attitude = shortest_turn(&Vector3::z(), &start)
        .compose(&Attitude::from_axis_angle(&Vector3::z(), roll).expect("z is a unit axis"));
    let principal = Vector3::from_fn(|_, _| rng.random_range(1.5..5.0));
    let turn = Rotation3::from_axis_angle(
        &Unit::new_normalize(direction(&mut rng)),
        rng.random_range(0.0..PI),
    );
    let inertia = turn.matrix() * Matrix3::from_diagonal(&principal) * turn.matrix().transpose();
    let control_period = PERIODS[rng.random_range(0..PERIODS.len())];
    let (weak, strong) = WHEEL_TORQUES;
    let wheel_torque = log_uniform(&mut rng, weak, strong);
    let array = wheels(wheel_torque);
    let spec = SlewSpec {
        // Chosen by the planner (`gains`).
        k_r: 0.0,
        k_w: 0.0,
        body_axis: Vector3::z_axis(),
        target: Unit::new_normalize(target),
        zones: zones.clone(),
        start: attitude,
        w0: Vector3::zeros(),
        inertia,
        merge: true,
        height_margin: 0.25,
        escape: None,
        duration: MAX_DURATION,
        actuation: Some(actuation(&array, control_period)),
    };
    Draw {
        zones,
        spec,
        gains: GainRequest {
            k_r: Gain::Auto,
            k_w: Gain::Auto,
            escape: Some((Gain::Auto, 5f64.to_radians())),
        },
        start: StartKind::GrazingRing,
        ellipse: false,
        control_period,
        wheel_torque,
    }
}
