//! Every law reaches the reference from random attitudes and rates (property tests), and the DCM
//! law's 180° equilibrium behaves as the pendulum argument of sec. 1.6 says.

use crate::common;

use common::{diag, Loop};
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::{Attitude, ThreeAxisLaw, Unwinding};
use nalgebra::Vector3;
use proptest::prelude::*;
use std::path::Path;

fn arb_start() -> impl Strategy<Value = (Attitude, Vector3<f64>)> {
    (
        prop::array::uniform4(-1.0f64..1.0),
        prop::array::uniform3(-0.05f64..0.05),
    )
        .prop_filter_map("non-zero quaternion", |(q, w)| {
            Attitude::from_scalar_first(q).map(|a| (a, Vector3::from(w)))
        })
}

fn converges(
    law: ThreeAxisLaw,
    attitude: Attitude,
    w: Vector3<f64>,
    duration: f64,
) -> Result<(), TestCaseError> {
    let mut l = Loop::regulate(diag(2.0, 3.0, 4.0), law, attitude, w);
    l.duration = duration;
    let (_, stats) = l.run();
    prop_assert!(
        stats.final_err_angle_rad < 1e-4,
        "{law:?} from {:.1}°: final error {:e}",
        attitude.angle().to_degrees(),
        stats.final_err_angle_rad
    );
    prop_assert!(stats.final_w_rel_rad_s < 1e-5);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn quaternion_law_converges_from_anywhere((att, w) in arb_start()) {
        converges(ThreeAxisLaw::Quaternion { k_q: 0.2, k_w: 1.0, unwinding: Unwinding::PositiveScalar }, att, w, 600.0)?;
    }

    #[test]
    fn sign_q0_quaternion_law_converges_from_anywhere((att, w) in arb_start()) {
        converges(ThreeAxisLaw::Quaternion { k_q: 0.2, k_w: 1.0, unwinding: Unwinding::SignQ0 }, att, w, 600.0)?;
    }

    #[test]
    fn mrp_law_converges_from_anywhere((att, w) in arb_start()) {
        converges(ThreeAxisLaw::Mrp { k: 0.1, p: 1.0 }, att, w, 600.0)?;
    }

    /// The DCM law has an unstable equilibrium at 180°; from anywhere else it converges, slowly
    /// from near 180°, so it gets a longer run.
    #[test]
    fn dcm_law_converges_from_anywhere_but_180((att, w) in arb_start()) {
        converges(ThreeAxisLaw::Dcm { k_a: 0.05, k_w: 1.0 }, att, w, 2000.0)?;
    }
}

/// Started exactly at 180° and at rest, S = 4 q0 q = 0: the DCM law applies no torque and the
/// body stays there.
#[test]
fn dcm_law_started_at_180_deg_stays_there() {
    let att = Attitude::from_scalar_first([0.0, 0.0, 0.0, 1.0]).unwrap();
    let mut l = Loop::regulate(
        diag(2.0, 3.0, 4.0),
        ThreeAxisLaw::Dcm {
            k_a: 0.05,
            k_w: 1.0,
        },
        att,
        Vector3::zeros(),
    );
    l.duration = 600.0;
    let (rec, _) = l.run();
    let err = rec.column("err_angle").unwrap();
    assert!(err.iter().all(|e| (e - std::f64::consts::PI).abs() < 1e-12));
}

fn shipped(name: &str) -> lyra::recording::Recording {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    let mut sim = Simulation::from_scenario(Scenario::load(&path).unwrap()).unwrap();
    sim.run(|_| {}).unwrap().0
}

fn first_time_below(rec: &lyra::recording::Recording, deg: f64) -> f64 {
    let t = rec.column("t").unwrap();
    let e = rec.column("err_angle").unwrap();
    t[e.iter()
        .position(|x| *x < deg.to_radians())
        .expect("never got there")]
}

/// From 179° the DCM law leaves slowly, at the rate of the linearised unstable pendulum
/// `C δ̈ + k_ω δ̇ − 2k_a δ = 0`; the quaternion law (same small-angle gains, k_q = 4k_a) leaves
/// much faster because its torque k_q sin(α/2) is largest there. Scenarios dcm_179 and
/// quaternion_179.
#[test]
fn quaternion_law_leaves_179_deg_much_faster_than_dcm_law() {
    let dcm = shipped("dcm_179.toml");
    let quat = shipped("quaternion_179.toml");
    let (c, k_a, k_w): (f64, f64, f64) = (4.0, 0.05, 1.0);
    let lambda = (-k_w + (k_w * k_w + 8.0 * k_a * c).sqrt()) / (2.0 * c);
    // From 1° to 10° away from 180° on the unstable manifold: δ grows as e^{λt}.
    let predicted = 10f64.ln() / lambda;
    let t170_dcm = first_time_below(&dcm, 170.0);
    assert!(
        (t170_dcm - predicted).abs() < 0.2 * predicted,
        "DCM left 170° at {t170_dcm} s, predicted {predicted} s"
    );
    let t170_q = first_time_below(&quat, 170.0);
    assert!(t170_dcm > 5.0 * t170_q, "{t170_dcm} vs {t170_q}");
    let (t90_d, t90_q) = (first_time_below(&dcm, 90.0), first_time_below(&quat, 90.0));
    assert!(t90_d > 4.0 * t90_q, "{t90_d} vs {t90_q}");
    let (t1_d, t1_q) = (first_time_below(&dcm, 1.0), first_time_below(&quat, 1.0));
    assert!(t1_d > 1.8 * t1_q, "{t1_d} vs {t1_q}");
}
