//! The sky map of a keep-out slew: the body axis's path over the sphere of inertial directions,
//! with the zones, in the Hammer equal-area projection of the whole sphere (longitude
//! `atan2(y, x)`, latitude `asin z`, inertial axes; x at the centre, z up).

use super::{draw_error, ensure_font, render, PlotError, COLOURS};
use lyra_controller::keepout::Region;
use lyra_sim::run::SkyMap;
use nalgebra::Vector3;
use plotters::prelude::*;
use std::f64::consts::PI;
use std::path::Path;

/// Hammer projection of a unit vector.
fn hammer(v: &Vector3<f64>) -> (f64, f64) {
    let lon = v.y.atan2(v.x);
    let lat = v.z.clamp(-1.0, 1.0).asin();
    let d = (1.0 + lat.cos() * (lon / 2.0).cos()).sqrt();
    (
        2.0 * 2f64.sqrt() * lat.cos() * (lon / 2.0).sin() / d,
        2f64.sqrt() * lat.sin() / d,
    )
}

/// Split a path of directions into projected runs that do not jump across the map's seam.
fn projected_runs(points: &[Vector3<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let mut last_lon: Option<f64> = None;
    for p in points {
        let lon = p.y.atan2(p.x);
        if let Some(l) = last_lon {
            if (lon - l).abs() > PI {
                runs.push(Vec::new());
            }
        }
        last_lon = Some(lon);
        runs.last_mut()
            .expect("runs is never empty")
            .push(hammer(p));
    }
    runs.retain(|r| r.len() > 1);
    runs
}

/// Points on the boundary `inside(x) = false → true` of a region star-shaped about `centre`,
/// found by bisection along 360 great-circle rays.
fn boundary(centre: &Vector3<f64>, inside: impl Fn(&Vector3<f64>) -> bool) -> Vec<Vector3<f64>> {
    let seed = if centre.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = centre.cross(&seed).normalize();
    let e2 = centre.cross(&e1);
    (0..=360)
        .map(|k| {
            let a = (k as f64).to_radians();
            let dir = e1 * a.cos() + e2 * a.sin();
            let at = |r: f64| centre * r.cos() + dir * r.sin();
            let (mut lo, mut hi) = (0.0, PI);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if inside(&at(mid)) {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            at(lo)
        })
        .collect()
}

fn outline(region: &Region, influence: bool) -> Vec<Vector3<f64>> {
    let (c, _, _) = region.bounding_caps();
    if influence {
        boundary(&c, |x| region.lambda(x) <= 1.0)
    } else {
        boundary(&c, |x| region.margin(x) <= 0.0)
    }
}

/// Draw the sky map of the path `n` (unit inertial directions, in time order) to `path`.
pub fn sky_map(
    path: &Path,
    title: &str,
    n: &[Vector3<f64>],
    map: &SkyMap,
) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x| draw_error(path, x);
    render(path, (1100, 620), |root| {
        root.fill(&WHITE).map_err(e)?;
        let s2 = 2f64.sqrt();
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .build_cartesian_2d(-2.0 * s2 * 1.02..2.0 * s2 * 1.02, -s2 * 1.04..s2 * 1.04)
            .map_err(e)?;
        let grey = RGBColor(200, 200, 200);
        // Graticule every 30°, and the outline.
        for lat in (-60..=60).step_by(30) {
            let pts: Vec<Vector3<f64>> = (-180..=180)
                .map(|lon| {
                    let (la, lo) = ((lat as f64).to_radians(), (lon as f64).to_radians());
                    Vector3::new(la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts.iter().map(hammer).collect::<Vec<_>>(),
                    grey,
                )))
                .map_err(e)?;
        }
        for lon in (-180i32..=180).step_by(30) {
            let pts: Vec<(f64, f64)> = (-90..=90)
                .map(|lat| {
                    let (la, lo) = ((lat as f64).to_radians(), (lon as f64).to_radians());
                    let lo = lo.clamp(-PI + 1e-9, PI - 1e-9);
                    hammer(&Vector3::new(
                        la.cos() * lo.cos(),
                        la.cos() * lo.sin(),
                        la.sin(),
                    ))
                })
                .collect();
            let colour = if lon.abs() == 180 { BLACK } else { grey };
            chart
                .draw_series(std::iter::once(PathElement::new(pts, colour)))
                .map_err(e)?;
        }
        // The graticule's labels: longitude atan2(y, x) along the equator, latitude asin z
        // along the central meridian (inertial axes), and what the two axes are.
        let label_style = ("sans-serif", 13).into_font().color(&RGBColor(90, 90, 90));
        let at = |lat: f64, lon: f64| {
            let (la, lo) = (lat.to_radians(), lon.to_radians());
            hammer(&Vector3::new(
                la.cos() * lo.cos(),
                la.cos() * lo.sin(),
                la.sin(),
            ))
        };
        for lon in (-150i32..=150).step_by(30) {
            let (x, y) = at(0.0, lon as f64);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{lon}°"),
                    (x, y),
                    label_style.clone(),
                )))
                .map_err(e)?;
        }
        for lat in [-60i32, -30, 30, 60] {
            let (x, y) = at(lat as f64, 0.0);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{lat}°"),
                    (x, y),
                    label_style.clone(),
                )))
                .map_err(e)?;
        }
        let (x, y) = at(-80.0, 0.0);
        chart
            .draw_series(std::iter::once(Text::new(
                "longitude atan2(y, x) along the equator, latitude asin z up the centre (inertial axes; +x at the centre)",
                (x - 2.4, y - 0.12),
                label_style.clone(),
            )))
            .map_err(e)?;
        const ZONE_COLOURS: [RGBColor; 4] = [
            RGBColor(214, 39, 40),
            RGBColor(148, 103, 189),
            RGBColor(140, 86, 75),
            RGBColor(227, 119, 194),
        ];
        let orange = RGBColor(255, 127, 14);
        for (i, (name, start, end)) in map.zones.iter().enumerate() {
            let red = ZONE_COLOURS[i % ZONE_COLOURS.len()];
            let pale = red.mix(0.35);
            for run in projected_runs(&outline(start, true)) {
                chart
                    .draw_series(std::iter::once(PathElement::new(run, pale.stroke_width(1))))
                    .map_err(e)?;
            }
            let mut first = true;
            for run in projected_runs(&outline(start, false)) {
                let series = chart
                    .draw_series(std::iter::once(PathElement::new(run, red.stroke_width(2))))
                    .map_err(e)?;
                if first {
                    series.label(format!("zone {name}")).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2))
                    });
                    first = false;
                }
            }
            if end != start {
                for run in projected_runs(&outline(end, false)) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            run,
                            red.mix(0.4).stroke_width(2),
                        )))
                        .map_err(e)?;
                }
            }
        }
        for (name, region) in &map.merged {
            let mut first = true;
            for run in projected_runs(&outline(region, false)) {
                let series = chart
                    .draw_series(std::iter::once(PathElement::new(
                        run,
                        orange.stroke_width(2),
                    )))
                    .map_err(e)?;
                if first {
                    series
                        .label(format!("merged {name}"))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], orange.stroke_width(2))
                        });
                    first = false;
                }
            }
        }
        let blue = COLOURS[0];
        let mut first = true;
        for run in projected_runs(n) {
            let series = chart
                .draw_series(std::iter::once(PathElement::new(run, blue.stroke_width(2))))
                .map_err(e)?;
            if first {
                series.label("axis n").legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
                });
                first = false;
            }
        }
        let green = COLOURS[2];
        if let Some(p0) = n.first() {
            chart
                .draw_series(std::iter::once(Circle::new(hammer(p0), 6, blue.filled())))
                .map_err(e)?
                .label("start")
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, blue.filled()));
        }
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                hammer(&map.target),
                9,
                green.filled(),
            )))
            .map_err(e)?
            .label("target")
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, green.filled()));
        if !map.saddles.is_empty() {
            chart
                .draw_series(
                    map.saddles
                        .iter()
                        .map(|s| Cross::new(hammer(s), 7, BLACK.stroke_width(2))),
                )
                .map_err(e)?
                .label("saddle")
                .legend(move |(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hammer_maps_the_sphere_into_its_ellipse() {
        assert_eq!(hammer(&Vector3::x()), (0.0, 0.0));
        let (x, y) = hammer(&Vector3::z());
        assert!(x.abs() < 1e-12 && (y - 2f64.sqrt()).abs() < 1e-12);
        for k in 0..1000 {
            let a = k as f64 * 0.37;
            let b = (k as f64 * 0.11).sin() * 1.5;
            let (x, y) = hammer(&Vector3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin()));
            assert!(x * x / 8.0 + y * y / 2.0 <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn cone_outline_is_at_the_half_angle() {
        let c = Region::cone(Vector3::new(1.0, 1.0, 0.2), 0.3, 0.5).unwrap();
        let axis = Vector3::new(1.0, 1.0, 0.2).normalize();
        for p in outline(&c, false) {
            assert!((p.dot(&axis).acos() - 0.3).abs() < 1e-9);
        }
        for p in outline(&c, true) {
            assert!((p.dot(&axis).acos() - 0.5).abs() < 1e-9);
        }
    }
}
