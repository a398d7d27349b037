//! Chapter 3 in closed loop: the sec. 3.7 scenarios through the wheels, with the seed's claims.

use lyra::runner::{Recording, RunStats, Simulation};
use lyra::scenario::Scenario;
use std::path::Path;

fn run(name: &str) -> (Recording, RunStats) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    Simulation::from_scenario(Scenario::load(&path).unwrap())
        .unwrap()
        .run(|_| {})
        .unwrap()
}

fn max_abs(rec: &Recording, c: &str) -> f64 {
    rec.column(c)
        .unwrap()
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
}

/// l = 1000: the boresight stays within 15 m of the route point over the pass (the seed's
/// claim), the image-motion errors are small, and the 1e-3 N·m wheels never saturate.
#[test]
fn route_l1000_keeps_the_pointing_deviation_under_15_m() {
    let (rec, stats) = run("route_l1000.toml");
    let along = rec.column("dev_along_m").unwrap();
    let cross = rec.column("dev_cross_m").unwrap();
    assert!(along.iter().all(|v| v.is_finite()));
    let dev = along
        .iter()
        .zip(&cross)
        .map(|(a, c)| a.hypot(*c))
        .fold(0.0, f64::max);
    let (dv2, dv3) = (max_abs(&rec, "dv2"), max_abs(&rec, "dv3"));
    println!("l = 1000: deviation ≤ {dev:.2} m, |δV2| ≤ {dv2:.2e} m/s, |δV3| ≤ {dv3:.2e} m/s, curvature ≤ {:.2e} 1/m", max_abs(&rec, "curvature"));
    assert!(dev < 15.0, "{dev} m");
    // Against the 5e-2 m/s image speed.
    assert!(dv2 < 1e-5 && dv3 < 1e-5, "{dv2} {dv3}");
    assert_eq!(stats.torque_saturation_samples, 0);
    assert!(max_abs(&rec, "off_nadir_deg") < 45.0);
}

/// l = 3000 curves nine times more sharply: the wheels saturate and the errors grow.
#[test]
fn route_l3000_saturates_the_wheels_and_the_errors_grow() {
    let (rec, stats) = run("route_l3000.toml");
    let along = rec.column("dev_along_m").unwrap();
    let cross = rec.column("dev_cross_m").unwrap();
    let dev = along
        .iter()
        .zip(&cross)
        .filter(|(a, _)| a.is_finite())
        .map(|(a, c)| a.hypot(*c))
        .fold(0.0, f64::max);
    println!(
        "l = 3000: {} saturated samples, deviation up to {dev:.0} m",
        stats.torque_saturation_samples
    );
    assert!(stats.torque_saturation_samples > 100);
    assert!(dev > 15.0, "{dev}");
    assert!(max_abs(&rec, "curvature") > 5e-6);
}
