//! Chapter 3 in closed loop: the sec. 3.7 scenarios through the wheels, with the seed's claims.

use crate::cli_run::lyra_run_ok;
use crate::refused;

use lyra::observe::tally::RunStats;
use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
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

/// `lyra run` on a route writes the planned route and the imaged track as GeoJSON LineStrings
/// ([lon, lat] degrees) beside the ground-track map.
#[test]
fn route_run_writes_geojson_tracks_and_a_ground_track_map() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join("route_l1000.toml");
    lyra_run_ok(&path, &out);
    let (rec, _) = run("route_l1000.toml");
    for (file, lat, lon) in [
        ("route.geojson", "route_lat_gd_deg", "route_lon_deg"),
        ("imaged_track.geojson", "lat_gd_deg", "lon_deg"),
    ] {
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(file)).unwrap()).unwrap();
        let g = &doc["features"][0]["geometry"];
        assert_eq!(g["type"], "LineString");
        let coords = g["coordinates"].as_array().unwrap();
        assert_eq!(coords.len(), rec.rows());
        let (la, lo) = (rec.column(lat).unwrap(), rec.column(lon).unwrap());
        for (k, c) in coords.iter().enumerate().step_by(97) {
            assert!((c[0].as_f64().unwrap() - lo[k]).abs() < 1e-9);
            assert!((c[1].as_f64().unwrap() - la[k]).abs() < 1e-9);
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let plots: Vec<&str> = summary["plots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    if !plots.iter().any(|p| p.starts_with("skipped")) {
        for png in [
            "ground_track.png",
            "route_deviation.png",
            "image_motion_error.png",
            "route_curvature.png",
            "wheel_torque.png",
        ] {
            assert!(plots.contains(&png), "{plots:?}");
        }
    }
}

/// A route read from a GeoJSON LineString (60 points of route (3.10)) is imaged as well as the
/// analytic route (3.10) itself: within 15 m, no saturation.
#[test]
fn geojson_route_is_imaged_like_the_analytic_one() {
    let (rec, stats) = run("route_geojson.toml");
    let along = rec.column("dev_along_m").unwrap();
    let cross = rec.column("dev_cross_m").unwrap();
    let dev = along
        .iter()
        .zip(&cross)
        .map(|(a, c)| a.hypot(*c))
        .fold(0.0, f64::max);
    println!(
        "GeoJSON route: deviation ≤ {dev:.2} m, curvature ≤ {:.2e} 1/m",
        max_abs(&rec, "curvature")
    );
    assert!(dev < 15.0, "{dev}");
    assert_eq!(stats.torque_saturation_samples, 0);
}

/// GIS tools place lyra's tracks where the input route is: the waypoints of a GeoJSON route
/// (geodetic WGS-84 in) lie on the `route.geojson` lyra writes (geodetic out). The distance is
/// measured to the written polyline's segments in a local east–north plane; reading the
/// latitude as geocentric instead would put the route 18–21 km off at these latitudes.
#[test]
fn geojson_route_waypoints_lie_on_the_written_route() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    lyra_run_ok(&scenarios.join("route_geojson.toml"), &out);
    let positions = |path: &Path| -> Vec<(f64, f64)> {
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["features"][0]["geometry"]["coordinates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
            .collect()
    };
    let input = positions(&scenarios.join("data/meander.geojson"));
    let written = positions(&out.join("route.geojson"));
    // Metres east and north of (lon0, lat0) on a sphere of the mean radius: ample for the
    // sub-kilometre segments and the metre-level distances compared here.
    let local = |(lon, lat): (f64, f64), (lon0, lat0): (f64, f64)| {
        let r = 6.371e6;
        (
            (lon - lon0).to_radians() * lat0.to_radians().cos() * r,
            (lat - lat0).to_radians() * r,
        )
    };
    let mut checked = 0;
    for &w in &input {
        // The nearest point of the written polyline, and whether it is the polyline's far
        // end: a waypoint past the pass's end projects there.
        let (mut best, mut at_end) = (f64::INFINITY, false);
        let segments = written.len() - 1;
        for (k, pair) in written.windows(2).enumerate() {
            let (a, b) = (local(pair[0], w), local(pair[1], w));
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let s = (-(a.0 * dx + a.1 * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let d = (a.0 + s * dx).hypot(a.1 + s * dy);
            if d < best {
                (best, at_end) = (d, k + 1 == segments && s == 1.0);
            }
        }
        if !at_end {
            assert!(
                best < 30.0,
                "waypoint {w:?} is {best:.1} m from the written route"
            );
            checked += 1;
        }
    }
    // The pass starts on the first waypoint.
    let (x, y) = local(written[0], input[0]);
    assert!(
        x.hypot(y) < 30.0,
        "the pass starts {:.1} m from the first waypoint",
        x.hypot(y)
    );
    assert!(checked >= 10, "only {checked} waypoints fall on the pass");
}

fn run_text(text: &str) -> (Recording, RunStats) {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    Simulation::from_scenario(Scenario::from_toml(text, "edited.toml", &base).unwrap())
        .unwrap()
        .run(|_| {})
        .unwrap()
}

fn max_deviation(rec: &Recording) -> f64 {
    let along = rec.column("dev_along_m").unwrap();
    let cross = rec.column("dev_cross_m").unwrap();
    along
        .iter()
        .zip(&cross)
        .map(|(a, c)| a.hypot(*c))
        .fold(0.0, f64::max)
}

/// A Keplerian orbit (e = 0.001) and a camera mounted along body z (G ≠ E) still meet the 15 m
/// claim. The camera matrix is really used: the body attitude differs from the G = E run by
/// G's 120° turn, while the boresight's inertial direction Dᵀ G x̂ agrees with that run's to
/// the tracking error.
#[test]
fn keplerian_orbit_and_mounted_camera_meet_the_15_m_claim() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/route_kepler_camera.toml"),
    )
    .unwrap();
    let g_line = "camera_to_body = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]\n";
    assert!(text.contains(g_line));
    let (mounted, stats) = run_text(&text);
    let (plain, _) = run_text(&text.replace(g_line, ""));
    let dev = max_deviation(&mounted);
    println!(
        "Keplerian orbit, camera along body z: deviation ≤ {dev:.2} m (G = E: {:.2} m)",
        max_deviation(&plain)
    );
    assert!(dev < 15.0, "{dev}");
    assert_eq!(stats.torque_saturation_samples, 0);
    let g = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
    let quaternion = |rec: &Recording, i: usize| {
        let c = |n: &str| rec.column(n).unwrap()[i];
        lyra_controller::attitude::Attitude::from_scalar_first([
            c("q_w"),
            c("q_x"),
            c("q_y"),
            c("q_z"),
        ])
        .unwrap()
    };
    let mut worst: f64 = 0.0;
    for i in (0..mounted.rows()).step_by(100) {
        let (a, b) = (quaternion(&mounted, i), quaternion(&plain, i));
        let turn = a.relative_to(&b).angle();
        assert!(
            (turn - 2.0 * std::f64::consts::FRAC_PI_3).abs() < 1e-3,
            "{turn}"
        );
        let boresight_a = a.to_inertial(&(g * nalgebra::Vector3::x()));
        let boresight_b = b.to_inertial(&nalgebra::Vector3::x());
        worst = worst.max(boresight_a.angle(&boresight_b));
    }
    assert!(worst < 1e-4, "boresights differ by {worst} rad");
}

/// With e = 0 a Keplerian orbit is the circular one (phase = argument of perigee + mean
/// anomaly), and the whole closed loop agrees with the circular run.
#[test]
fn keplerian_orbit_with_zero_eccentricity_reproduces_the_circular_run() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/route_l1000.toml"),
    )
    .unwrap();
    let circular = "orbit = { radius = 7.0e6, inclination_deg = 90.0, raan_deg = 180.0, arg_latitude_deg = 106.61577605879387 }";
    let kepler = "orbit = { semi_major_axis = 7.0e6, eccentricity = 0.0, inclination_deg = 90.0, raan_deg = 180.0, arg_perigee_deg = 100.0, mean_anomaly_deg = 6.61577605879387 }";
    assert_eq!(text.matches(circular).count(), 3);
    let (a, _) = run_text(&text);
    let (b, _) = run_text(&text.replace(circular, kepler));
    let worst = ["q_w", "q_x", "q_y", "q_z"]
        .iter()
        .map(|c| {
            a.column(c)
                .unwrap()
                .iter()
                .zip(b.column(c).unwrap())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn bad_routes_are_refused_naming_the_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/route_geojson.toml"),
    )
    .unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/data/meander.geojson"),
        dir.path().join("data/meander.geojson"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("poly.geojson"),
        r#"{"type": "Polygon", "coordinates": [[[0,0],[1,0],[1,1],[0,0]]]}"#,
    )
    .unwrap();
    // The Earth's Hill sphere, AU (μ_E/3μ_S)^(1/3) with μ_S = 4π² AU³/year²: 1.497e9 m.
    let cases: [(&str, &str, &[&str]); 13] = [
        (
            "file = \"data/meander.geojson\"",
            "file = \"poly.geojson\"",
            &["reference.route.file", "Polygon, not a LineString"],
        ),
        (
            "focal_length = 6.0",
            "focal_length = -6.0",
            &["reference.focal_length", "must be positive"],
        ),
        (
            "image_speed = 0.05",
            "image_speed = 0.0",
            &["reference.image_speed", "must be positive"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { radius = 6.3e6",
            &["reference.orbit.radius", "inside the Earth"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { radius = 1.0e300",
            &["reference.orbit.radius", "past its Hill sphere (1.497e9 m)"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { semi_major_axis = 1.0e9, eccentricity = 0.6",
            &["reference.orbit.semi_major_axis", "reaches 1.6e9 m"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { perigee_radius = 7.0e6, apogee_radius = 2.0e9",
            &["reference.orbit.apogee_radius", "Hill sphere"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { semi_major_axis = 7.0e6, eccentricity = 1.0",
            &["reference.orbit.eccentricity", "must be in [0, 1)"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { radius = 7.0e6, eccentricity = 0.1",
            &["reference.orbit", "exactly one of"],
        ),
        (
            "orbit = { radius = 7.0e6",
            "orbit = { perigee_radius = 6.0e6, apogee_radius = 8.0e6",
            &["reference.orbit.perigee_radius", "under the body's radius"],
        ),
        (
            "image_speed = 0.05\n",
            "image_speed = 0.05\ncamera_to_body = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]\n",
            &["reference.camera_to_body", "reflection"],
        ),
        (
            "image_speed = 0.05\n",
            "image_speed = 0.05\ncamera_to_body = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n",
            &["reference.camera_to_body", "not orthonormal"],
        ),
        (
            "image_speed = 0.05\n",
            "image_speed = 0.05\ncamera_to_body = [[nan, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n",
            &["reference.camera_to_body", "finite"],
        ),
    ];
    for (from, to, needles) in cases {
        refused::assert_refused(dir.path(), &base, from, to, needles);
    }
}

/// The pass flies the route as given: it starts on the first waypoint, and a run longer than
/// the route ends at the last one, complete, with the reason and time in `summary.json`
/// (once the run went on past it, and failed later on the off-nadir limit). The summary's
/// deviation figures are the recorded columns', and the waypoint route is imaged as closely as
/// the analytic route (3.10) it samples.
#[test]
fn a_waypoint_route_is_flown_from_its_first_waypoint_to_its_last() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let text = std::fs::read_to_string(scenarios.join("route_geojson.toml"))
        .unwrap()
        .replace("duration = 300.0", "duration = 900.0")
        .replace(
            "data/meander.geojson",
            &scenarios.join("data/meander.geojson").display().to_string(),
        );
    let file = dir.path().join("long.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    lyra_run_ok(&file, &out);
    let waypoints: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(scenarios.join("data/meander.geojson")).unwrap(),
    )
    .unwrap();
    let coords = waypoints["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap()
        .clone();
    let lon_lat = |c: &serde_json::Value| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
    let (first, last) = (lon_lat(&coords[0]), lon_lat(&coords[coords.len() - 1]));
    let mut csv = crate::common::csv_columns(&out.join("timeseries.csv"));
    let (lon, lat) = (
        csv.remove("route_lon_deg").unwrap(),
        csv.remove("route_lat_gd_deg").unwrap(),
    );
    let t = csv.remove("t").unwrap();
    assert!((lon[0] - first.0).abs() < 1e-9 && (lat[0] - first.1).abs() < 1e-9);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "complete");
    assert!(summary["status_reason"]
        .as_str()
        .unwrap()
        .contains("last waypoint"));
    let t_end = summary["status_t_s"].as_f64().unwrap();
    println!("900 s asked: the pass reached the last waypoint at t = {t_end} s");
    let n = t.len() - 1;
    assert_eq!(t[n], t_end);
    assert!(t_end < 900.0);
    // The last sample is within one control period of the last waypoint: at most the ground
    // track's 0.1 s of travel (under 1 km at 7 km/s) away, in a local plane.
    let east = (lon[n] - last.0).to_radians() * last.1.to_radians().cos() * 6.371e6;
    let north = (lat[n] - last.1).to_radians() * 6.371e6;
    assert!(
        east.hypot(north) < 1.0e3,
        "{east} m east, {north} m north of the last waypoint"
    );
    // The summary's figures are the columns'.
    let (along, cross) = (
        csv.remove("dev_along_m").unwrap(),
        csv.remove("dev_cross_m").unwrap(),
    );
    let dev: Vec<f64> = along.iter().zip(&cross).map(|(a, c)| a.hypot(*c)).collect();
    let max = dev.iter().copied().fold(0.0, f64::max);
    let rms = (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt();
    let route = &summary["route"];
    assert!((route["max_deviation_m"].as_f64().unwrap() - max).abs() < 1e-9 * max);
    assert!((route["rms_deviation_m"].as_f64().unwrap() - rms).abs() < 1e-9 * rms);
    // As closely as the analytic route: within twice route_l1000's largest deviation.
    let (analytic, _) = run("route_l1000.toml");
    let analytic_max = analytic
        .column("dev_along_m")
        .unwrap()
        .iter()
        .zip(&analytic.column("dev_cross_m").unwrap())
        .map(|(a, c)| a.hypot(*c))
        .fold(0.0, f64::max);
    assert!(
        max < 2.0 * analytic_max,
        "{max} m against the analytic route's {analytic_max} m"
    );
}
