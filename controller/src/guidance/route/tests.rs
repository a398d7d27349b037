use super::*;
use crate::attitude::Attitude;
use crate::guidance::ReferenceGenerator;
use crate::jet::Jet;
use core::f64::consts::{FRAC_PI_2, PI};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// δr_p = M δx against finite differences of the full ray–ellipsoid geometry, and the
/// near-nadir approximation |δr_p| ≈ ρ|δψ| against M, with its error stated.
#[test]
fn ground_point_map_matches_the_nonlinear_geometry() {
    let earth = Ellipsoid::krasovsky();
    let r_s = Vector3::new(1.2e6, -0.8e6, 6.8e6);
    let ground = |att: &Attitude, rs: &Vector3<f64>| {
        let d = att.to_inertial(&Vector3::x());
        rs + d * earth.ray_hit(rs, &d).unwrap()
    };
    for (k, off_nadir_deg) in [0.5f64, 10.0, 30.0].iter().enumerate() {
        // Point body x (the boresight) off nadir by the given angle.
        let nadir = -r_s.normalize();
        let tilt =
            Rotation3::from_axis_angle(&Vector3::y_axis(), off_nadir_deg.to_radians()) * nadir;
        let att =
            Attitude::from_axis_angle(&Vector3::x().cross(&tilt), Vector3::x().dot(&tilt).acos())
                .unwrap();
        assert!((att.to_inertial(&Vector3::x()) - tilt).norm() < 1e-12);
        let m = ground_point_map(&earth, &r_s, &att, &Vector3::x()).unwrap();
        let g0 = ground(&att, &r_s);
        let h = 1e-6;
        for j in 0..6 {
            let fd = if j < 3 {
                let small = Attitude::from_axis_angle(&Vector3::ith(j, 1.0), h).unwrap();
                let small_m = Attitude::from_axis_angle(&Vector3::ith(j, 1.0), -h).unwrap();
                (ground(&att.compose(&small), &r_s) - ground(&att.compose(&small_m), &r_s))
                    / (2.0 * h)
            } else {
                // 1 m steps: the map is near-linear, and metre steps keep round-off small.
                let e = Vector3::ith(j - 3, 1.0);
                (ground(&att, &(r_s + e)) - ground(&att, &(r_s - e))) / 2.0
            };
            let col = m.column(j).into_owned();
            let scale = if j < 3 { 1e3 } else { 1.0 };
            assert!(
                (fd - col).norm() <= 1e-6 * col.norm().max(scale),
                "case {k}, column {j}: {fd:?} vs {col:?}"
            );
        }
        // Near nadir |δr_p| ≈ ρ|δψ| for δψ across the line of sight.
        let rho = (g0 - r_s).norm();
        let dpsi = Vector3::new(0.0, 1e-4, 0.0);
        let exact = (m.fixed_view::<3, 3>(0, 0) * dpsi).norm();
        let approx = rho * dpsi.norm();
        let rel = (approx / exact - 1.0).abs();
        println!("off nadir {off_nadir_deg}°: |δr_p| = {exact:.3} m, ρ|δψ| = {approx:.3} m, error {:.1}%", 100.0 * rel);
        if *off_nadir_deg < 1.0 {
            assert!(rel < 1e-3, "{rel}");
        }
    }
}

/// The δV map against finite differences of the full image-motion geometry, off the
/// reference (a small attitude and rate error) where it matters.
#[test]
fn image_motion_map_matches_the_nonlinear_geometry() {
    let r = seed_pass(1000.0);
    for t in [20.0, 150.0, 280.0] {
        let reference = r.at(t);
        let att = reference
            .attitude
            .compose(&Attitude::from_axis_angle(&Vector3::new(1.0, -2.0, 0.5), 1e-3).unwrap());
        let w = reference.w + Vector3::new(1e-5, -2e-5, 3e-5);
        let m = r.image_motion_map(t, &att, &w).unwrap();
        let dv = |a: &Attitude, w: &Vector3<f64>| {
            let im = r.imaging(t, a, w).unwrap();
            (im.dv2, im.dv3)
        };
        for j in 0..6 {
            let (p, q) = if j < 3 {
                let h = 1e-6;
                let a = dv(
                    &att.compose(&Attitude::from_axis_angle(&Vector3::ith(j, 1.0), h).unwrap()),
                    &w,
                );
                let b = dv(
                    &att.compose(&Attitude::from_axis_angle(&Vector3::ith(j, 1.0), -h).unwrap()),
                    &w,
                );
                ((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h))
            } else {
                let h = 1e-7;
                let a = dv(&att, &(w + Vector3::ith(j - 3, h)));
                let b = dv(&att, &(w - Vector3::ith(j - 3, h)));
                ((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h))
            };
            let scale = m.column(j).norm().max(1e-3);
            assert!(
                (p - m[(0, j)]).abs() < 1e-5 * scale && (q - m[(1, j)]).abs() < 1e-5 * scale,
                "t {t}, column {j}: ({p}, {q}) vs ({}, {})",
                m[(0, j)],
                m[(1, j)]
            );
        }
        // The rate part is f times the rate error across the line of sight: |δV| ≈ f|δω|.
        assert!(
            (m.fixed_view::<2, 3>(0, 3).norm() / (6.0 * 2f64.sqrt()) - 1.0).abs() < 0.05,
            "{}",
            m.fixed_view::<2, 3>(0, 3)
        );
    }
}

/// The near-nadir estimates of sec. 3.5 against the exact linear map on the reference,
/// over the part of the pass within 10° of nadir:
/// `|δV2| ≈ f|δψ|(|ω⁰| + |Ω_E|) + f|δω|`, `|δV3| ≈ f|δψ|(|ω⁰| + |Ω_E|) + f|δω| + V|δψ|`.
/// Per term, as the worst-case gain over error directions: the rate gain of each row is f
/// (exact on the reference, where δω × ρ·c f/ρ = f (δω × e1)·c). The attitude estimates add
/// the norms of terms that the exact map sums as vectors, so by the triangle inequality they
/// bound the exact gain from above: exact/estimate ≤ 1. They are used to size the allowed
/// attitude error, which is only useful if they are not loose by more than a factor of two:
/// exact/estimate ≥ 1/2 is the claim guarded below (δV3's terms point along different δψ
/// directions, so its estimate is the looser of the two).
#[test]
fn near_nadir_image_motion_estimates_match_the_exact_map_within_stated_error() {
    let r = seed_pass(1000.0);
    let cam = camera();
    let (f, v) = (cam.focal_length, cam.image_speed);
    let mut worst_rate: f64 = 0.0;
    let (mut v2, mut v3) = ((f64::MAX, 0.0f64), (f64::MAX, 0.0f64));
    let mut samples = 0;
    for k in 0..300 {
        let t = 0.5 + k as f64;
        let pt = r.at_time(t).unwrap();
        if pt.off_nadir > 10f64.to_radians() {
            continue;
        }
        samples += 1;
        let reference = r.at(t);
        let m = r
            .image_motion_map(t, &reference.attitude, &reference.w)
            .unwrap();
        let attitude_term = f * (pt.w.norm() + EARTH_RATE);
        let gain = |row: usize, from: usize| m.fixed_view::<1, 3>(row, from).norm();
        for row in 0..2 {
            worst_rate = worst_rate.max((gain(row, 3) / f - 1.0).abs());
        }
        let (r2, r3) = (gain(0, 0) / attitude_term, gain(1, 0) / (attitude_term + v));
        v2 = (v2.0.min(r2), v2.1.max(r2));
        v3 = (v3.0.min(r3), v3.1.max(r3));
    }
    println!(
        "near nadir ({samples} s within 10°): rate gain = f to {:.2} %; exact/estimate δV2 {:.3}–{:.3}, δV3 {:.3}–{:.3}",
        100.0 * worst_rate, v2.0, v2.1, v3.0, v3.1
    );
    assert!(samples > 50, "{samples}");
    assert!(worst_rate < 1e-6, "{worst_rate}");
    assert!(v2.1 <= 1.0 + 1e-12 && v3.1 <= 1.0 + 1e-12, "{v2:?} {v3:?}");
    assert!(v2.0 >= 0.5 && v3.0 >= 0.5, "{v2:?} {v3:?}");
}

/// Errata 4: with the sec. 3.7 spacecraft (M0 = 1e-3 N·m) and ρ ≈ 620 km, (3.9) gives
/// ω_max ≈ 0.071 rad/s and κ ≲ 9e-6 1/m, not the 1e-6 the text states.
#[test]
fn curvature_limit_of_the_worked_example_is_errata_4s() {
    let j = Matrix3::new(0.7, 0.002, 0.005, 0.002, 0.579, 0.009, 0.005, 0.009, 0.5);
    let w = max_rate(&j, 1e-3);
    assert!((w - 0.0707).abs() < 1e-3, "{w}");
    let k = curvature_limit(&j, 1e-3, 620e3, &camera());
    println!("sec. 3.7 curvature limit (3.9): {k:.3e} 1/m");
    assert!((k / 9e-6 - 1.0).abs() < 0.1, "{k:e}");
}

/// A circular polar orbit of radius r (m): node at `raan`, argument of latitude u0 at t = 0.
fn polar_orbit(r: f64, raan: f64, u0: f64) -> Box<Ephemeris> {
    let mu = 3.986_004_418e14;
    let n = (mu / (r * r * r)).sqrt();
    Box::new(move |t: f64| {
        let u = u0 + n * t;
        let plane = Rotation3::from_axis_angle(&Vector3::z_axis(), raan)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        (
            plane * Vector3::new(u.cos(), u.sin(), 0.0) * r,
            plane * Vector3::new(-u.sin(), u.cos(), 0.0) * (r * n),
        )
    })
}

fn camera() -> Camera {
    Camera {
        focal_length: 6.0,
        image_speed: 0.05,
        to_body: Matrix3::identity(),
        max_off_nadir: 60f64.to_radians(),
    }
}

/// Sec. 3.7: route (3.10) with α = 0.05, k = 100 and the given l, from p0 = 0.003 (72.8°N),
/// imaged from a 7000 km polar orbit passing over it, for 300 s.
fn seed_pass(l: f64) -> RouteReference {
    let lat0 = FRAC_PI_2 - 100.0 * 0.003;
    RouteReference::synthesise(
        Box::new(SeedRoute {
            alpha: 0.05,
            l,
            k: 100.0,
        }),
        Ellipsoid::krasovsky(),
        camera(),
        polar_orbit(7.0e6, PI, PI - lat0 - 0.01),
        0.0,
        0.0,
        0.003,
        300.0,
    )
    .unwrap()
}

#[test]
fn reference_frame_is_orthonormal_and_kinematically_consistent() {
    let r = seed_pass(1000.0);
    let d = 1e-3;
    let mut worst: f64 = 0.0;
    for k in 0..60 {
        let t = 2.0 + 4.9 * k as f64;
        let pt = r.at_time(t).unwrap();
        assert!((pt.b * pt.b.transpose() - Matrix3::identity()).norm() < 1e-13);
        assert!((pt.b.determinant() - 1.0).abs() < 1e-13);
        let (a, b) = (r.at_time(t + d).unwrap(), r.at_time(t - d).unwrap());
        let b_dot = (a.b - b.b) / (2.0 * d);
        let w = pt.w;
        let skew = Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
        worst = worst.max((b_dot + skew * pt.b).amax());
    }
    assert!(worst < 1e-9, "Ḃ + [ω]×B = {worst:e}");
}

/// The image-motion conditions (3.2) hold on the reference, and ω2, ω3 equal (3.3).
#[test]
fn image_motion_conditions_hold_on_the_reference() {
    let r = seed_pass(1000.0);
    for k in 0..30 {
        let pt = r.at_time(1.0 + 9.9 * k as f64).unwrap();
        let (a, b) = r.image_motion_residuals(&pt);
        assert!(a.abs() < 1e-9 * 7.5e3, "(V_rel, e3) = {a:e} m/s");
        assert!(
            b.abs() < 1e-9 * r.camera().image_speed,
            "(V_rel, e2) f/ρ + V = {b:e}"
        );
        let (_, vs) = (r.ephemeris)(pt.t);
        let ve = Vector3::z().cross(&pt.route_point) * r.earth_rate - vs;
        let rho = pt.rho.norm();
        let w2 = -ve.dot(&pt.b.row(2).transpose()) / rho;
        let w3 = ve.dot(&pt.b.row(1).transpose()) / rho + 0.05 / 6.0;
        assert!(
            (pt.w.y - w2).abs() < 1e-9 * pt.w.norm(),
            "{} vs {w2}",
            pt.w.y
        );
        assert!(
            (pt.w.z - w3).abs() < 1e-9 * pt.w.norm(),
            "{} vs {w3}",
            pt.w.z
        );
    }
}

/// Errata 4: route (3.10) peaks near 8e-7 1/m with l = 1000 and near 7e-6 1/m with l = 3000.
#[test]
fn route_curvature_peaks_as_errata_4_states() {
    for (l, expected) in [(1000.0, 8e-7), (3000.0, 7e-6)] {
        let r = seed_pass(l);
        let peak = (0..3000)
            .filter_map(|k| r.at_time(0.1 * k as f64))
            .map(|p| p.curvature)
            .fold(0.0, f64::max);
        println!("l = {l}: peak curvature {peak:.3e} 1/m");
        assert!((peak / expected - 1.0).abs() < 0.25, "l = {l}: {peak:e}");
    }
}

/// Waypoints at points of route (3.10), converted from its geocentric latitude to geodetic by
/// `tan φ = (a/b)² tan ψ` on the same ellipsoid, give a route through the same Greenwich
/// points, whose reference also meets (3.2); bad waypoint sets are refused clearly.
#[test]
fn waypoint_route_interpolates_geodetic_waypoints_and_is_refused_when_bad() {
    let seed = SeedRoute {
        alpha: 0.05,
        l: 1000.0,
        k: 100.0,
    };
    let earth = Ellipsoid::krasovsky();
    let params: Vec<f64> = (0..40).map(|i| 0.003 + 0.0001 * i as f64).collect();
    let points: Vec<Waypoint> = params
        .iter()
        .map(|&p| {
            let (psi, lon) = seed.lat_lon(Jet::constant(p));
            let ratio = (earth.a / earth.b).powi(2);
            Waypoint {
                lat: (ratio * psi.value().tan()).atan(),
                lon: lon.value(),
                height: 0.0,
            }
        })
        .collect();
    let route = WaypointRoute::new(&points).unwrap();
    for (i, &p) in params.iter().enumerate() {
        let a = route.point(Jet::constant(route.waypoint_parameter(i).unwrap()), &earth);
        let b = seed.point(Jet::constant(p), &earth);
        let gap = (0..3)
            .map(|k| (a[k].value() - b[k].value()).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(gap < 1e-6, "waypoint {i}: {gap} m from route (3.10)");
    }
    let lat0 = FRAC_PI_2 - 0.3;
    let r = RouteReference::synthesise(
        Box::new(route),
        earth,
        camera(),
        polar_orbit(7.0e6, PI, PI - lat0 - 0.01),
        0.0,
        0.0,
        0.0,
        100.0,
    )
    .unwrap();
    for k in 0..10 {
        let pt = r.at_time(5.0 + 9.0 * k as f64).unwrap();
        let (a, b) = r.image_motion_residuals(&pt);
        assert!(a.abs() < 1e-9 * 7.5e3 && b.abs() < 1e-9 * 0.05, "{a} {b}");
    }
    // Heights are interpolated too: each waypoint's point is at its height above the Earth.
    let raised: Vec<Waypoint> = points
        .iter()
        .enumerate()
        .map(|(i, w)| Waypoint {
            height: 100.0 * i as f64,
            ..*w
        })
        .collect();
    let raised_route = WaypointRoute::new(&raised).unwrap();
    for (i, w) in raised.iter().enumerate() {
        let g = raised_route.point(
            Jet::constant(raised_route.waypoint_parameter(i).unwrap()),
            &earth,
        );
        let (lat, lon, height) =
            earth.to_geodetic(&Vector3::new(g[0].value(), g[1].value(), g[2].value()));
        assert!((height - w.height).abs() < 1e-6, "waypoint {i}: {height} m");
        assert!((lat - w.lat).abs() < 1e-12 && (lon - w.lon).abs() < 1e-12);
    }
    let at = |lat: f64| Waypoint {
        lat,
        lon: 0.1,
        height: 0.0,
    };
    let few = [at(0.1), at(0.2), at(0.3)];
    assert!(WaypointRoute::new(&few)
        .unwrap_err()
        .to_string()
        .contains("at least 4"));
    let dup = [at(0.1), at(0.2), at(0.2), at(0.3)];
    assert!(WaypointRoute::new(&dup)
        .unwrap_err()
        .to_string()
        .contains("coincide"));
    let uneven = [at(0.1), at(0.2), at(0.201), at(0.3)];
    assert!(WaypointRoute::new(&uneven)
        .unwrap_err()
        .to_string()
        .contains("not smooth enough"));
}

/// On WGS-84 the surface point at geodetic 60° has geocentric latitude
/// `atan((b/a)² tan 60°)` = 59.83…°, derived from the meridian ellipse; and geodetic
/// coordinates survive the round trip through Greenwich axes, poles, depths and orbit
/// heights included.
#[test]
fn geodetic_coordinates_convert_by_the_ellipse_and_round_trip() {
    let earth = Ellipsoid::wgs84();
    let c = |x: f64| Jet::constant(x);
    let x = earth.geodetic_point(c(60f64.to_radians()), c(0.0), c(0.0));
    let geocentric = x[2].value().atan2(x[0].value()).to_degrees();
    let expected = ((earth.b / earth.a).powi(2) * 60f64.to_radians().tan())
        .atan()
        .to_degrees();
    assert!(
        (geocentric - expected).abs() < 1e-12,
        "{geocentric} vs {expected}"
    );
    assert!((59.83..59.84).contains(&geocentric), "{geocentric}");
    // The point is on the ellipsoid.
    let on = (x[0].value().powi(2) + x[1].value().powi(2)) / earth.a.powi(2)
        + x[2].value().powi(2) / earth.b.powi(2);
    assert!((on - 1.0).abs() < 1e-15, "{on}");
    for lat_deg in [
        -90.0, -89.999, -60.0, -1.0, 0.0, 0.5, 45.0, 60.0, 89.9, 90.0,
    ] {
        for lon_deg in [-179.5, 0.0, 37.6, 180.0] {
            for height in [-1.0e4, 0.0, 350.0, 7.0e5, 3.6e7] {
                let lat = f64::to_radians(lat_deg);
                let lon = f64::to_radians(lon_deg);
                let g = earth.geodetic_point(c(lat), c(lon), c(height));
                let g = Vector3::new(g[0].value(), g[1].value(), g[2].value());
                let (la, lo, h) = earth.to_geodetic(&g);
                assert!(
                    (la - lat).abs() < 1e-12,
                    "{lat_deg} {lon_deg} {height}: lat {la}"
                );
                if lat_deg.abs() < 90.0 {
                    let dlon = (lo - lon + PI).rem_euclid(2.0 * PI) - PI;
                    assert!(dlon.abs() < 1e-12, "{lat_deg} {lon_deg} {height}: lon {lo}");
                }
                assert!(
                    (h - height).abs() < 1e-6,
                    "{lat_deg} {lon_deg} {height}: h {h}"
                );
            }
        }
    }
}

#[test]
fn bad_passes_are_refused_with_where() {
    let lat0 = FRAC_PI_2 - 0.3;
    let make = |cam: Camera, radius: f64, raan: f64| {
        RouteReference::synthesise(
            Box::new(SeedRoute {
                alpha: 0.05,
                l: 1000.0,
                k: 100.0,
            }),
            Ellipsoid::krasovsky(),
            cam,
            polar_orbit(radius, raan, PI - lat0 - 0.01),
            0.0,
            0.0,
            0.003,
            300.0,
        )
    };
    let mut cam = camera();
    cam.focal_length = 0.0;
    assert!(matches!(
        make(cam, 7.0e6, PI),
        Err(RouteError::Input {
            field: "camera.focal_length",
            ..
        })
    ));
    let mut cam = camera();
    cam.image_speed = -1.0;
    assert!(matches!(
        make(cam, 7.0e6, PI),
        Err(RouteError::Input {
            field: "camera.image_speed",
            ..
        })
    ));
    assert!(matches!(
        make(camera(), 6.3e6, PI),
        Err(RouteError::Input {
            field: "orbit radius",
            ..
        })
    ));
    // The satellite on the far side of the Earth: the route is not visible.
    assert!(matches!(
        make(camera(), 7.0e6, 0.0),
        Err(RouteError::NotVisible { .. })
    ));
    // A tight off-nadir limit is broken as the satellite passes the route.
    let mut cam = camera();
    cam.max_off_nadir = 5f64.to_radians();
    let e = make(cam, 7.0e6, PI).err().unwrap();
    assert!(matches!(e, RouteError::OffNadir { .. }), "{e}");
    assert!(e.to_string().contains("t = "), "{e}");
}

/// A densely sampled ground track: 100 000 waypoints (a GeoJSON export's worth) along a
/// meandering line, each 1e-5 rad from the last. Its fit is banded (each knot reaches about 80
/// others), where a dense solve would ask for 80 GB; every waypoint is on the route to 1e-9
/// rad, and the route's end is its last waypoint.
#[test]
fn a_densely_sampled_route_is_fitted_through_every_waypoint() {
    let n = 100_000;
    let points: Vec<Waypoint> = (0..n)
        .map(|i| {
            let s = i as f64 * 1e-5;
            Waypoint {
                lat: 0.3 + s,
                lon: 0.1 + 0.01 * (200.0 * s).sin(),
                height: 0.0,
            }
        })
        .collect();
    let route = WaypointRoute::new(&points).unwrap();
    for i in (0..n).step_by(997).chain([n - 1]) {
        let p = route.waypoint_parameter(i).unwrap();
        let (lat, lon, _) = route.geodetic(Jet::constant(p));
        let w = points[i];
        assert!(
            (lat.value() - w.lat).abs() < 1e-9 && (lon.value() - w.lon).abs() < 1e-9,
            "waypoint {i}: ({}, {}) against ({}, {})",
            lat.value(),
            lon.value(),
            w.lat,
            w.lon
        );
    }
    assert_eq!(route.end(), route.waypoint_parameter(n - 1));
}
