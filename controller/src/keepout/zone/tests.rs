use super::*;

#[test]
fn cubic_is_continuous_and_flat_at_both_ends() {
    assert_eq!(cubic(3.0, 0.0), (3.0, 0.0));
    assert_eq!(cubic(3.0, 1.0), (0.0, 0.0));
    let h = 1e-7;
    let fd = (cubic(3.0, 0.4 + h).0 - cubic(3.0, 0.4 - h).0) / (2.0 * h);
    assert!((fd - cubic(3.0, 0.4).1).abs() < 1e-6);
}

#[test]
fn bad_zones_are_refused() {
    let x = Vector3::x();
    assert_eq!(
        Region::cone(Vector3::zeros(), 0.1, 0.2),
        Err(ZoneError::ZeroAxis {
            field: "cone axis",
            value: [0.0; 3]
        })
    );
    assert_eq!(Region::cone(x, 0.0, 0.2), Err(ZoneError::HalfAngle(0.0)));
    assert_eq!(Region::cone(x, 3.2, 3.3), Err(ZoneError::HalfAngle(3.2)));
    assert_eq!(
        Region::cone(x, 0.3, 0.3),
        Err(ZoneError::Influence {
            alpha: 0.3,
            beta: 0.3
        })
    );
    assert_eq!(Region::ellipse(x, x, 0.5, 0.7), Err(ZoneError::Foci(0.0)));
    assert!(matches!(
        Region::ellipse(x, -x, 3.5, 3.6),
        Err(ZoneError::Foci(_))
    ));
    assert!(matches!(
        Region::ellipse(x, Vector3::y(), 1.5, 1.7),
        Err(ZoneError::Size { .. })
    ));
    assert!(matches!(
        Region::ellipse(x, Vector3::y(), 2.0, 1.9),
        Err(ZoneError::EllipseInfluence { .. })
    ));
    assert_eq!(
        Zone::new("z", Region::cone(x, 0.1, 0.2).unwrap(), -1.0, None),
        Err(ZoneError::Height(-1.0))
    );
}

/// The ellipse margin never exceeds the true angular distance to the boundary, found by
/// marching along great circles.
#[test]
fn ellipse_margin_is_a_lower_bound_on_the_distance() {
    let e = Region::ellipse(
        Vector3::new(1.0, -0.3, 0.1),
        Vector3::new(1.0, 0.4, -0.2),
        1.2,
        1.6,
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..400 {
        let a = i as f64 * 0.7;
        let b = (i as f64 * 0.37).sin() * 1.4;
        let x = Vector3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin());
        let m = e.margin(&x);
        // Distance to the boundary: the smallest step along 72 directions that flips the sign.
        let inside = m < 0.0;
        let (t1, t2) = {
            let t1 = x.cross(&Vector3::z()).normalize();
            (t1, x.cross(&t1))
        };
        let mut dist = f64::MAX;
        for k in 0..72 {
            let phi = k as f64 * PI / 36.0;
            let dir = t1 * phi.cos() + t2 * phi.sin();
            let mut s = 0.0;
            while s < PI {
                s += 1e-3;
                let y = x * s.cos() + dir * s.sin();
                if (e.margin(&y) < 0.0) != inside {
                    dist = dist.min(s);
                    break;
                }
            }
        }
        if dist < f64::MAX {
            worst = worst.max(m.abs() - dist);
        }
    }
    assert!(worst < 2e-3, "margin exceeds distance by {worst}");
}

/// The ellipse's bounding cap really contains it.
#[test]
fn ellipse_bounding_cap_contains_the_ellipse() {
    let e = Region::ellipse(Vector3::x(), Vector3::new(1.0, 1.0, 0.3), 1.9, 2.3).unwrap();
    let (c, r, ri) = e.bounding_caps();
    for i in 0..20000 {
        // A Fibonacci sphere.
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / 20000.0;
        let phi = i as f64 * PI * (3.0 - 5f64.sqrt());
        let rho = (1.0 - z * z).sqrt();
        let x = Vector3::new(rho * phi.cos(), rho * phi.sin(), z);
        if e.margin(&x) <= 0.0 {
            assert!(angle_between(&x, &c) <= r + 1e-12);
        }
        if e.lambda(&x) <= 1.0 {
            assert!(angle_between(&x, &c) <= ri + 1e-12);
        }
    }
}

/// u and ∂λ/∂t are the partial derivatives of λ: checked against finite differences for a
/// moving ellipse.
#[test]
fn zone_term_derivatives_match_finite_differences() {
    use crate::attitude::{quaternion_rate, Attitude};
    let region = Region::ellipse(Vector3::x(), Vector3::new(1.0, 0.5, 0.2), 1.1, 1.5).unwrap();
    let motion = ZoneMotion::new(Vector3::new(0.1, 0.2, 1.0), 0.03).unwrap();
    let zone = Zone::new("e", region, 2.0, Some(motion)).unwrap();
    let att = Attitude::from_axis_angle(&Vector3::new(0.3, -1.0, 0.2), 1.1).unwrap();
    let n = Vector3::z();
    let w = Vector3::new(0.02, -0.01, 0.03);
    let lam = |q: &nalgebra::Vector4<f64>, t: f64| {
        let a = Attitude::from_unit_vector4(q);
        zone.term(&n, t, |v| a.to_body(v)).lambda
    };
    let q = att.as_vector4();
    let term = zone.term(&n, 5.0, |v| att.to_body(v));
    let h = 1e-6;
    let dq = quaternion_rate(&q, &w);
    let fd_w =
        (lam(&(q + dq * h).normalize(), 5.0) - lam(&(q - dq * h).normalize(), 5.0)) / (2.0 * h);
    let fd_t = (lam(&q, 5.0 + h) - lam(&q, 5.0 - h)) / (2.0 * h);
    assert!(
        (fd_w - w.dot(&term.u)).abs() < 1e-7,
        "{fd_w} {}",
        w.dot(&term.u)
    );
    assert!(
        (fd_t - term.dlambda_dt).abs() < 1e-7,
        "{fd_t} {}",
        term.dlambda_dt
    );
}
