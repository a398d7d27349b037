use super::*;
use core::f64::consts::PI;

fn polar(theta_deg: f64, phi_deg: f64) -> Vector3<f64> {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vector3::new(p.cos() * t.sin(), p.sin() * t.sin(), t.cos())
}

/// An attitude whose body z axis points along `n` (the shortest turn from inertial z).
fn pointing(n: &Vector3<f64>) -> Attitude {
    let axis = Vector3::z().cross(n);
    if axis.norm() < 1e-12 {
        return Attitude::identity();
    }
    Attitude::from_axis_angle(&axis, n.z.clamp(-1.0, 1.0).acos()).unwrap()
}

fn cone(name: &str, axis: Vector3<f64>, alpha_deg: f64, beta_deg: f64) -> ZoneSpec {
    ZoneSpec {
        name: name.into(),
        region: Region::cone(axis, alpha_deg.to_radians(), beta_deg.to_radians()).unwrap(),
        height: None,
        motion: None,
    }
}

fn spec(zones: Vec<ZoneSpec>, start: Vector3<f64>, merge: bool) -> SlewSpec {
    SlewSpec {
        k_r: 0.002,
        k_w: 0.2,
        body_axis: Vector3::z_axis(),
        target: Vector3::z_axis(),
        zones,
        start: pointing(&start),
        w0: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
        merge,
        height_margin: 0.25,
        escape: Some((5e-3, 5f64.to_radians())),
        duration: 3000.0,
        actuation: None,
    }
}

/// The rule puts the least V inside the zone at (1 + ε) V(0), for the worked example.
#[test]
fn heights_put_the_zone_above_the_start_by_the_margin() {
    let p = plan(&spec(
        vec![cone("sun", Vector3::x(), 15.0, 25.0)],
        polar(162.0, 1.0),
        true,
    ))
    .unwrap();
    let (_, h, v_in) = &p.report.heights[0];
    assert!((v_in / p.report.v0 - 1.25).abs() < 1e-12);
    // g_min = 1 − cos 75°, V(0)/k_r = 1 − cos 162°.
    let expected =
        1.25 * (1.0 - 162f64.to_radians().cos()) / (1.0 - 75f64.to_radians().cos()) - 1.0;
    assert!((h - expected).abs() < 1e-12, "{h} vs {expected}");
    // Sampling the cone confirms V there exceeds V(0).
    let min_inside = (0..20000)
        .filter_map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
            let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
            let x = Vector3::new(
                (1.0 - z * z).sqrt() * phi.cos(),
                (1.0 - z * z).sqrt() * phi.sin(),
                z,
            );
            (p.law.zones[0].region.margin(&x) <= 0.0).then(|| 0.002 * p.law.potential_at(&x, 0.0))
        })
        .fold(f64::INFINITY, f64::min);
    assert!(min_inside > p.report.v0, "{min_inside} vs {}", p.report.v0);
    assert_eq!(p.report.saddles.len(), 1);
    assert!(!p.report.saddles[0].stable);
}

/// A start deep in a ring on the far side of the zone gets a narrowed ring and a warning.
#[test]
fn start_deep_in_a_ring_narrows_it() {
    // The cone at 90° from the target, the start 16° beyond its axis (α = 15°, β = 40°).
    let p = plan(&spec(
        vec![cone("c", Vector3::x(), 15.0, 40.0)],
        polar(106.0, 0.0),
        true,
    ))
    .unwrap();
    assert!(
        p.report.warnings.iter().any(|w| w.contains("narrowed")),
        "{:?}",
        p.report.warnings
    );
    assert!(p.report.heights[0].2 > p.report.v0);
}

/// Fig. 2.8: two cones with intersecting influence make a stable spurious equilibrium;
/// merged into one ellipse they do not.
#[test]
fn intersecting_cones_make_a_stable_equilibrium_unless_merged() {
    let g = 20f64.to_radians();
    let zones = || {
        vec![
            cone("a", Vector3::new(g.cos(), -g.sin(), 0.0), 12.0, 25.0),
            cone("b", Vector3::new(g.cos(), g.sin(), 0.0), 12.0, 25.0),
        ]
    };
    let apart = plan(&spec(zones(), polar(162.0, 0.0), false)).unwrap();
    assert!(
        apart.report.saddles.iter().any(|s| s.stable),
        "{:?}",
        apart.report.saddles
    );
    assert!(apart
        .report
        .warnings
        .iter()
        .any(|w| w.contains("not merged")));
    let merged = plan(&spec(zones(), polar(162.0, 0.0), true)).unwrap();
    assert_eq!(merged.law.zones.len(), 1);
    assert!(matches!(merged.law.zones[0].region, Region::Ellipse { .. }));
    assert!(
        merged.report.saddles.iter().all(|s| !s.stable),
        "{:?}",
        merged.report.saddles
    );
    // The merged ellipse holds both cones.
    for i in 0..20000 {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
        let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
        let x = Vector3::new(
            (1.0 - z * z).sqrt() * phi.cos(),
            (1.0 - z * z).sqrt() * phi.sin(),
            z,
        );
        if zones().iter().any(|c| c.region.margin(&x) <= 0.0) {
            assert!(merged.law.zones[0].region.margin(&x) <= 0.0);
        }
    }
}

#[test]
fn bad_slews_are_refused() {
    let start_inside = plan(&spec(
        vec![cone("sun", Vector3::x(), 15.0, 25.0)],
        polar(85.0, 3.0),
        true,
    ));
    assert!(
        matches!(
            start_inside,
            Err(PlanError::StartInside { index: Some(0), .. })
        ),
        "{start_inside:?}"
    );
    let target_inside = plan(&spec(
        vec![cone("earth", Vector3::z(), 10.0, 20.0)],
        polar(120.0, 0.0),
        true,
    ));
    assert!(matches!(
        target_inside,
        Err(PlanError::TargetInside { index: Some(0), .. })
    ));
    // A moving zone that drifts over the target during the run.
    let mut drifting = cone("moon", polar(30.0, 0.0), 10.0, 20.0);
    drifting.motion = Some(ZoneMotion::new(Vector3::y(), -(30f64.to_radians()) / 1000.0).unwrap());
    let e = plan(&spec(vec![drifting], polar(120.0, 180.0), true));
    assert!(
        matches!(e, Err(PlanError::TargetInside { t, .. }) if t > 0.0),
        "{e:?}"
    );
    // A closed belt of cones around the equator separates the poles.
    let belt: Vec<ZoneSpec> = (0..12)
        .map(|k| cone(&format!("b{k}"), polar(90.0, 30.0 * k as f64), 17.0, 20.0))
        .collect();
    assert_eq!(
        plan(&spec(belt.clone(), polar(170.0, 0.0), false)).unwrap_err(),
        PlanError::NoPath
    );
    // Merged, the belt is larger than any convex ellipse; unmerged, neighbouring cones (17°
    // each, 30° apart) overlap, so no narrowing of their rings separates them either.
    let e = plan(&spec(belt, polar(170.0, 0.0), true)).unwrap_err();
    assert!(
        matches!(&e, PlanError::Merged(inner) if matches!(**inner, PlanError::MergeTooLarge { .. })),
        "{e:?}"
    );
    assert!(e
        .to_string()
        .contains("unmerged, the zones cannot be planned either"));
}

/// A zone turning slowly gets a finite guaranteed time, which shrinks as it turns faster.
#[test]
fn moving_zones_get_a_safe_time() {
    let mut sun = cone("sun", Vector3::x(), 15.0, 25.0);
    sun.motion = Some(ZoneMotion::new(Vector3::z(), 2e-7).unwrap());
    let slow = plan(&spec(vec![sun.clone()], polar(162.0, 1.0), true)).unwrap();
    let t_slow = slow.report.safe_time.unwrap();
    assert!(t_slow > 3e4, "{t_slow}");
    sun.motion = Some(ZoneMotion::new(Vector3::z(), 2e-4).unwrap());
    let fast = plan(&spec(vec![sun], polar(162.0, 1.0), true)).unwrap();
    let t_fast = fast.report.safe_time.unwrap();
    assert!((t_slow / t_fast - 1000.0).abs() < 50.0, "{t_slow} {t_fast}");
}
