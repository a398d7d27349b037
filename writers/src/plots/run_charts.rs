//! The line plots of a closed-loop run (chapters 1–3), as [`LineChart`]s: what each shows, from
//! which columns, with which limits.
//!
//! Log axes are floored where nothing physical is left to see: the attitude error at 1e-10 rad
//! (2e-5″, far below any attitude sensor: a star tracker's noise is of order 1″), the Lyapunov
//! function at 1e-16 of its start (the rounding of V itself).

use super::chart::{from_columns, limit, Axis, LineChart, Series};
use lyra_sim::recording::{settling_time, Recording};
pub use lyra_sim::run::Limits;

/// The floor of the attitude error's log axis, rad.
pub const ERROR_FLOOR_RAD: f64 = 1e-10;

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn chart(file: &str, title: &str, y_label: &str, series: Vec<Series>, axis: Axis) -> LineChart {
    LineChart {
        file: file.to_string(),
        title: title.to_string(),
        x_label: "t, s".to_string(),
        y_label: y_label.to_string(),
        series,
        axis,
        x_span: None,
        layered: false,
    }
}

/// Every line plot of a run's recording, in the order they are drawn: a desaturation run's
/// (chapter 4, [`super::desaturation_charts`]) when the limits have a Sun angle.
pub fn run_charts(rec: &Recording, limits: &Limits) -> Vec<LineChart> {
    if let Some(theta_max) = limits.sun_angle {
        return super::desaturation_charts(rec, theta_max);
    }
    let t = rec.column("t").unwrap_or_default();
    let span = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    );
    let has = |c: &str| rec.columns.iter().any(|n| n == c);
    let col =
        |label: &str, name: &str, scale: f64| from_columns(rec, label, ("t", 1.0), (name, scale));
    let mut charts = Vec::new();
    let error = || vec![col("err_angle", "err_angle", DEG)];
    charts.push(chart(
        "attitude_error.png",
        "Attitude error",
        "error angle, deg",
        error(),
        Axis::Linear,
    ));
    charts.push(chart(
        "attitude_error_log.png",
        "Attitude error (log; floored at 1e-10 rad)",
        "error angle, deg",
        error(),
        Axis::Log {
            floor: ERROR_FLOOR_RAD * DEG,
        },
    ));
    // A transient that is over in the first fifth of the run gets a panel of its own, three
    // settling times wide: on the whole run it is squeezed against the axis.
    let err = rec.column("err_angle").unwrap_or_default();
    if let Some(settle) = settling_time(&t, &err, 1f64.to_radians()) {
        if settle > span.0 && settle < span.0 + 0.2 * (span.1 - span.0) {
            let mut zoom = chart(
                "attitude_error_transient.png",
                "Attitude error: the transient (to three times the 1° settling time)",
                "error angle, deg",
                error(),
                Axis::Linear,
            );
            zoom.x_span = Some((span.0, span.0 + 3.0 * (settle - span.0)));
            charts.push(zoom);
        }
    }
    charts.push(chart(
        "rates.png",
        "Rate error ω − Aω_ref",
        "rad/s",
        ["x", "y", "z"]
            .map(|a| col(a, &format!("w_rel_{a}"), 1.0))
            .to_vec(),
        Axis::Linear,
    ));
    // Each wheel against its own limit; one pair of lines when the limits are equal.
    let mut wheels: Vec<Series> = (1..=limits.wheel_momentum.len())
        .map(|i| col(&format!("wheel {i}"), &format!("h_wheel_{i}"), 1.0))
        .collect();
    let mut distinct: Vec<f64> = limits.wheel_momentum.clone();
    distinct.dedup();
    let title = with_limits(
        "Each wheel's momentum h_i",
        &mut wheels,
        &distinct,
        "h_max",
        "N·m·s",
        span,
    );
    charts.push(chart(
        "wheel_momentum.png",
        &title,
        "N·m·s",
        wheels,
        Axis::Linear,
    ));
    charts.push(chart(
        "body_momentum.png",
        "Wheel momentum H (body axes)",
        "N·m·s",
        ["x", "y", "z"]
            .map(|a| col(&format!("h_{a}"), &format!("h_{a}"), 1.0))
            .to_vec(),
        Axis::Linear,
    ));
    let mut torque: Vec<Series> = ["x", "y", "z"]
        .map(|a| col(a, &format!("hdot_{a}"), 1.0))
        .to_vec();
    let body_torque: Vec<f64> = [limits.body_torque]
        .into_iter()
        .filter(|m| m.is_finite() && *m > 0.0)
        .collect();
    let title = with_limits(
        "Wheel torque (realised Ḣ, body axes)",
        &mut torque,
        &body_torque,
        "M0",
        "N·m",
        span,
    );
    charts.push(chart(
        "wheel_torque.png",
        &title,
        "N·m",
        torque,
        Axis::Linear,
    ));
    let v0 = rec
        .column("lyapunov")
        .and_then(|v| v.first().copied())
        .unwrap_or(0.0);
    if v0 > 0.0 {
        charts.push(chart(
            "lyapunov.png",
            "Lyapunov function V (log; floored at 1e-16 of its start)",
            "V, J",
            vec![col("V", "lyapunov", 1.0)],
            Axis::Log { floor: 1e-16 * v0 },
        ));
    }
    let margins: Vec<Series> = rec
        .columns
        .iter()
        .filter_map(|c| Some(col(c.strip_prefix("margin_")?, c, DEG)))
        .collect();
    if !margins.is_empty() {
        let mut margins = margins;
        margins.push(limit("zone edge", 0.0, span));
        charts.push(chart(
            "zone_margins.png",
            "Angular margin to each keep-out zone (negative = inside)",
            "margin, deg",
            margins,
            Axis::Linear,
        ));
    }
    if has("est_err_x_rad") {
        charts.extend(estimation_charts(rec, span));
    }
    let frictions: Vec<Series> = rec
        .columns
        .iter()
        .filter_map(|c| {
            Some(col(
                &format!("wheel {}", c.strip_prefix("friction_wheel_")?),
                c,
                1e3,
            ))
        })
        .collect();
    if !frictions.is_empty() {
        charts.push(chart(
            "friction_torque.png",
            "Bearing friction torque on each wheel (opposes its spin relative to the bus)",
            "mN·m",
            frictions,
            Axis::Linear,
        ));
    }
    if has("route_lat_gd_deg") {
        charts.extend(route_charts(rec));
    }
    charts
}

/// Add ±limit lines to `series` where the data comes within a tenth of them; a limit the data
/// stays far below would set the scale and flatten the data, so it is named in the title
/// instead. Returns the title.
fn with_limits(
    title: &str,
    series: &mut Vec<Series>,
    limits: &[f64],
    name: &str,
    unit: &str,
    span: (f64, f64),
) -> String {
    let reach = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut far = Vec::new();
    for (k, h) in limits.iter().enumerate() {
        let label = if limits.len() == 1 {
            format!("±{name}")
        } else {
            format!("±{name} {}", k + 1)
        };
        if reach >= 0.1 * h {
            series.push(limit(&label, *h, span));
            series.push(limit("", -h, span));
        } else {
            far.push(format!("{h}"));
        }
    }
    if far.is_empty() {
        format!("{title}, with the limit")
    } else {
        format!(
            "{title} (limit ±{} {unit}, beyond the frame)",
            far.join(", ±")
        )
    }
}

/// Each axis's estimation error against the filter's ±3σ, from the first valid tracker sample
/// (the prior's σ before it, often a thousand times the tracker's, would set the scale), each
/// tracker's valid flag, and, where a tracker has exclusions, its margin to the nearest.
fn estimation_charts(rec: &Recording, span: (f64, f64)) -> Vec<LineChart> {
    let t = rec.column("t").unwrap_or_default();
    let valid: Vec<&String> = rec
        .columns
        .iter()
        .filter(|c| c.starts_with("st") && c.ends_with("_valid"))
        .collect();
    let first = valid
        .iter()
        .filter_map(|c| rec.column(c)?.iter().position(|x| *x == 1.0).map(|i| t[i]))
        .fold(f64::INFINITY, f64::min);
    let arcsec = DEG * 3600.0;
    let col =
        |label: &str, name: &str, scale: f64| from_columns(rec, label, ("t", 1.0), (name, scale));
    let mut charts: Vec<LineChart> = ["x", "y", "z"]
        .map(|axis| {
            let sigma = format!("est_sigma_{axis}_rad");
            let mut c = chart(
                &format!("estimation_error_{axis}.png"),
                &format!("Estimation error about body {axis} and the filter's ±3σ, from the first tracker sample"),
                "arcsec",
                vec![
                    col("error (truth − estimate)", &format!("est_err_{axis}_rad"), arcsec),
                    col("+3σ", &sigma, 3.0 * arcsec),
                    col("−3σ", &sigma, -3.0 * arcsec),
                ],
                Axis::Linear,
            );
            if first.is_finite() {
                c.x_span = Some((first, span.1.max(first)));
            }
            c
        })
        .to_vec();
    charts.push(LineChart {
        layered: true,
        ..chart(
            "tracker_valid.png",
            "Star tracker samples: 1 fresh and valid, 0 blinded or stale",
            "valid",
            valid
                .iter()
                .map(|c| col(&c[..c.len() - "_valid".len()], c, 1.0))
                .collect(),
            Axis::Linear,
        )
    });
    // The margins of the trackers that have exclusions (a tracker without is all NaN).
    let margins: Vec<&String> = rec
        .columns
        .iter()
        .filter(|c| c.starts_with("st") && c.ends_with("_margin_rad"))
        .filter(|c| {
            rec.column(c)
                .is_some_and(|m| m.iter().any(|x| x.is_finite()))
        })
        .collect();
    if !margins.is_empty() {
        let mut series: Vec<Series> = margins
            .iter()
            .map(|c| col(&c[..c.len() - "_margin_rad".len()], c, DEG))
            .collect();
        series.push(limit("exclusion edge", 0.0, span));
        charts.push(chart(
            "tracker_margin.png",
            "Star trackers' margin to the nearest exclusion cone (negative = blinded)",
            "margin, deg",
            series,
            Axis::Linear,
        ));
    }
    charts
}

/// A route run's ground track (latitude against longitude) and its deviations.
fn route_charts(rec: &Recording) -> Vec<LineChart> {
    let map = |label: &str, lat: &str, lon: &str| from_columns(rec, label, (lon, 1.0), (lat, 1.0));
    let col = |name: &str| from_columns(rec, name, ("t", 1.0), (name, 1.0));
    let mut track = chart(
        "ground_track.png",
        "Ground track (geodetic latitude against longitude)",
        "latitude, deg",
        vec![
            map("route", "route_lat_gd_deg", "route_lon_deg"),
            map("imaged track", "lat_gd_deg", "lon_deg"),
            map("satellite sub-point", "sub_lat_gd_deg", "sub_lon_deg"),
        ],
        Axis::Linear,
    );
    track.x_label = "longitude, deg".to_string();
    vec![
        track,
        chart(
            "route_deviation.png",
            "Boresight deviation from the route point",
            "m",
            vec![col("dev_along_m"), col("dev_cross_m")],
            Axis::Linear,
        ),
        chart(
            "image_motion_error.png",
            "Image-motion speed errors on the focal plane",
            "m/s",
            vec![col("dv2"), col("dv3")],
            Axis::Linear,
        ),
        chart(
            "route_curvature.png",
            "Route curvature",
            "1/m",
            vec![col("curvature")],
            Axis::Linear,
        ),
    ]
}
