//! PNG plots of a run (plotters, bitmap backend).
//!
//! Text needs a TrueType font; plotters' ab_glyph backend is given the first DejaVu or Liberation
//! sans font found on the system. Without one, plots are skipped and `summary.json` says so.

mod sky_map;

pub use sky_map::{sky_map, SkyMap};

use lyra_sim::recording::Recording;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// Why a plot was not drawn.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlotError {
    /// No font for the labels.
    #[error("no TrueType font found (looked in {0:?})")]
    NoFont(&'static [&'static str]),
    /// The font file would not load.
    #[error("the font could not be loaded")]
    BadFont,
    /// The recording lacks a column the plot needs.
    #[error("no {0} column")]
    MissingColumn(&'static str),
    /// Nothing finite to plot.
    #[error("{0}: nothing to plot")]
    Empty(String),
    /// plotters failed drawing or writing the file.
    #[error("{path}: {message}")]
    Draw {
        /// The PNG's path.
        path: String,
        /// plotters' message.
        message: String,
    },
}

/// plotters' error while drawing `path`, as a [`PlotError`].
pub(crate) fn draw_error(path: &Path, x: &dyn std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.display().to_string(),
        message: x.to_string(),
    }
}

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<Result<(), PlotError>> = OnceLock::new();
    FONT.get_or_init(|| {
        let bytes = FONT_PATHS
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or(PlotError::NoFont(&FONT_PATHS))?;
        let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, leaked)
            .map_err(|_| PlotError::BadFont)
    })
    .clone()
}

/// Decades shown on a log axis.
const LOG_DECADES: i32 = 40;

/// One line series.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

pub(crate) const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draw a line plot to `path`. With `log_y`, non-positive values are left out.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| draw_error(path, x);
    let pts = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|(_, y)| y.is_finite() && (!log_y || *y > 0.0))
            .collect()
    };
    let mut all: Vec<(f64, f64)> = series.iter().flat_map(pts).collect();
    // A log axis shows at most LOG_DECADES decades below the largest value: errors that decay
    // into subnormal numbers would otherwise ask for hundreds of decades of ticks.
    let floor = if log_y {
        all.iter().map(|p| p.1).fold(0.0, f64::max) * 10f64.powi(-LOG_DECADES)
    } else {
        f64::MIN
    };
    all.retain(|p| p.1 >= floor);
    // A log axis is drawn as log10(y) on a linear one, with its ticks at whole decades where it
    // spans more than one: plotters' own log scale labels ticks such as 9.99999999997e-7 and
    // leaves tiny decades unlabelled.
    let shown = |y: f64| if log_y { y.log10() } else { y };
    let pts = |s: &Series| -> Vec<(f64, f64)> {
        pts(s)
            .into_iter()
            .filter(|p| p.1 >= floor)
            .map(|(x, y)| (x, shown(y)))
            .collect()
    };
    for p in &mut all {
        p.1 = shown(p.1);
    }
    if all.is_empty() {
        return Err(PlotError::Empty(path.display().to_string()));
    }
    let (x0, x1) = all
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = all
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if y1 <= y0 {
        let pad = if y0 == 0.0 { 1.0 } else { y0.abs() * 0.1 };
        y0 -= pad;
        y1 += pad;
    }
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let y_range = if log_y {
        let (lo, hi) = (y0.floor(), y1.ceil());
        lo..if hi > lo { hi } else { lo + 1.0 }
    } else {
        let pad = 0.05 * (y1 - y0);
        (y0 - pad)..(y1 + pad)
    };
    let y_labels = if log_y {
        // One label a decade up to twelve; beyond that plotters picks whole steps of 2, 5, 10…
        ((y_range.end - y_range.start) as usize + 1).min(12)
    } else {
        10
    };
    let y_format = |v: &f64| {
        if log_y {
            decade_label(*v)
        } else {
            linear_label(*v)
        }
    };
    render(path, (1000, 600), |root| {
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(title, ("sans-serif", 24))
            .margin(12)
            // Room for the last time label, centred on the axis's right end.
            .margin_right(40)
            .x_label_area_size(45)
            .y_label_area_size(80);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .y_labels(y_labels)
                    .y_label_formatter(&y_format)
                    .x_label_formatter(&|v: &f64| linear_label(*v))
                    .draw()
                    .map_err(|x| e(&x))?;
                for (i, s) in series.iter().enumerate() {
                    let c = COLOURS[i % COLOURS.len()];
                    chart
                        .draw_series(LineSeries::new(pts(s), c.stroke_width(2)))
                        .map_err(|x| e(&x))?
                        .label(s.label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|x| e(&x))?;
            }};
        }
        draw!(builder
            .build_cartesian_2d(x0..x1, y_range.clone())
            .map_err(|x| e(&x))?);
        Ok(())
    })
}

/// The label of a log axis's tick at log10(y) = `v`: `1e-7` at a whole decade, otherwise the
/// value to three figures (`2.5e-7`).
fn decade_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("1e{}", v.round() as i64)
    } else {
        format!("{:.2e}", 10f64.powf(v))
    }
}

/// The label of a linear axis's tick at `v`: at most six decimals, trailing zeros dropped, or
/// three significant figures in exponent form for very small or large values (a tick at
/// −0.005 would otherwise print as −0.0050000000000000001 and run off the image).
fn linear_label(v: f64) -> String {
    let trim = |s: &str| s.trim_end_matches('0').trim_end_matches('.').to_string();
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        trim(&format!("{v:.6}"))
    } else {
        let s = format!("{v:.2e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exponent}", trim(mantissa))
    }
}

/// The drawing area every plot draws on: an RGB buffer that [`render`] writes as PNG.
type Canvas<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draw a plot of `size` pixels with `draw` and write it to `path` as an 8-bit RGB PNG. The
/// `png` crate encodes it: plotters' own encoder would pull in the whole `image` crate.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|x| draw_error(path, &x))?;
    }
    let file = std::fs::File::create(path).map_err(|x| draw_error(path, &x))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&pixels))
        .map_err(|x| draw_error(path, &x))
}

/// The standard plots of a three-axis run: attitude error, rate error, wheel momentum and the
/// Lyapunov function. Returns the file names written.
pub fn time_series(dir: &Path, rec: &Recording) -> Result<Vec<String>, PlotError> {
    let t = rec.column("t").ok_or(PlotError::MissingColumn("t"))?;
    let col = |name: &str, scale: f64| -> Vec<(f64, f64)> {
        rec.column(name)
            .unwrap_or_default()
            .iter()
            .zip(&t)
            .map(|(v, t)| (*t, v * scale))
            .collect()
    };
    let deg = 180.0 / std::f64::consts::PI;
    let s = |label, points| Series { label, points };
    let plots: [(&str, &str, &str, Vec<Series>, bool); 5] = [
        (
            "attitude_error.png",
            "Attitude error",
            "error angle, deg",
            vec![s("err_angle", col("err_angle", deg))],
            false,
        ),
        (
            "attitude_error_log.png",
            "Attitude error (log)",
            "error angle, deg",
            vec![s("err_angle", col("err_angle", deg))],
            true,
        ),
        (
            "rates.png",
            "Rate error ω − Aω_ref",
            "rad/s",
            vec![
                s("x", col("w_rel_x", 1.0)),
                s("y", col("w_rel_y", 1.0)),
                s("z", col("w_rel_z", 1.0)),
            ],
            false,
        ),
        (
            "wheel_momentum.png",
            "Wheel momentum H (body axes)",
            "N·m·s",
            vec![
                s("h_x", col("h_x", 1.0)),
                s("h_y", col("h_y", 1.0)),
                s("h_z", col("h_z", 1.0)),
            ],
            false,
        ),
        (
            "lyapunov.png",
            "Lyapunov function V",
            "V, J",
            vec![s("V", col("lyapunov", 1.0))],
            true,
        ),
    ];
    let mut plots: Vec<(&str, &str, &str, Vec<Series>, bool)> = plots.into_iter().collect();
    let mut extra: Vec<(String, String, String, Vec<Series>)> = Vec::new();
    let margins: Vec<String> = rec
        .columns
        .iter()
        .filter(|c| c.starts_with("margin_"))
        .cloned()
        .collect();
    if !margins.is_empty() {
        plots.push((
            "zone_margins.png",
            "Angular margin to each keep-out zone (negative = inside)",
            "margin, deg",
            margins
                .iter()
                .map(|m| s(&m["margin_".len()..], col(m, deg)))
                .collect(),
            false,
        ));
    }
    // Estimated knowledge: each axis's estimation error against the filter's ±3σ, and each
    // star tracker's valid flag.
    if rec.columns.iter().any(|c| c == "est_err_x_rad") {
        let arcsec = deg * 3600.0;
        // From the first valid tracker sample on: the prior's σ before it (the initial
        // attitude's uncertainty, often a thousand times the tracker's) would set the scale.
        let first = rec
            .columns
            .iter()
            .filter(|c| c.starts_with("st") && c.ends_with("_valid"))
            .filter_map(|c| {
                let v = rec.column(c)?;
                v.iter().position(|x| *x == 1.0).map(|i| t[i])
            })
            .fold(f64::INFINITY, f64::min);
        let after = |points: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
            points.into_iter().filter(|(t, _)| *t >= first).collect()
        };
        for axis in ["x", "y", "z"] {
            let err = after(col(&format!("est_err_{axis}_rad"), arcsec));
            let sigma = after(col(&format!("est_sigma_{axis}_rad"), 3.0 * arcsec));
            let below: Vec<(f64, f64)> = sigma.iter().map(|(t, s)| (*t, -s)).collect();
            extra.push((
                format!("estimation_error_{axis}.png"),
                format!(
                    "Estimation error about body {axis} and the filter's ±3σ, from the first tracker sample"
                ),
                "arcsec".to_string(),
                vec![
                    s("error (truth − estimate)", err),
                    s("+3σ", sigma),
                    s("−3σ", below),
                ],
            ));
        }
        let valid: Vec<Series> = rec
            .columns
            .iter()
            .filter(|c| c.starts_with("st") && c.ends_with("_valid"))
            .map(|c| s(&c[..c.len() - "_valid".len()], col(c, 1.0)))
            .collect();
        extra.push((
            "tracker_valid.png".to_string(),
            "Star tracker samples: 1 fresh and valid, 0 blinded or stale".to_string(),
            "valid".to_string(),
            valid,
        ));
    }
    // Wheel friction: each bearing's torque on its wheel.
    let frictions: Vec<Series> = rec
        .columns
        .iter()
        .filter(|c| c.starts_with("friction_wheel_"))
        .map(|c| s(&c["friction_".len()..], col(c, 1e3)))
        .collect();
    if !frictions.is_empty() {
        extra.push((
            "friction_torque.png".to_string(),
            "Bearing friction torque on each wheel (opposes its spin relative to the bus)"
                .to_string(),
            "mN·m".to_string(),
            frictions,
        ));
    }
    if rec.columns.iter().any(|c| c == "route_lat_gd_deg") {
        let pts = |lat: &str, lon: &str| -> Vec<(f64, f64)> {
            let (la, lo) = (
                rec.column(lat).unwrap_or_default(),
                rec.column(lon).unwrap_or_default(),
            );
            lo.iter()
                .zip(&la)
                .map(|(x, y)| (*x, *y))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect()
        };
        let mut written = Vec::new();
        let map = [
            s("route", pts("route_lat_gd_deg", "route_lon_deg")),
            s("imaged track", pts("lat_gd_deg", "lon_deg")),
            s("satellite sub-point", pts("sub_lat_gd_deg", "sub_lon_deg")),
        ];
        line_plot(
            &dir.join("ground_track.png"),
            "Ground track (geodetic latitude against longitude)",
            "longitude, deg",
            "latitude, deg",
            &map,
            false,
        )?;
        written.push("ground_track.png".to_string());
        for (file, title, y, cols) in [
            (
                "route_deviation.png",
                "Boresight deviation from the route point",
                "m",
                ["dev_along_m", "dev_cross_m"],
            ),
            (
                "image_motion_error.png",
                "Image-motion speed errors on the focal plane",
                "m/s",
                ["dv2", "dv3"],
            ),
        ] {
            let series: Vec<Series> = cols.iter().map(|c| s(c, col(c, 1.0))).collect();
            line_plot(&dir.join(file), title, "t, s", y, &series, false)?;
            written.push(file.to_string());
        }
        line_plot(
            &dir.join("route_curvature.png"),
            "Route curvature",
            "t, s",
            "1/m",
            &[s("curvature", col("curvature", 1.0))],
            false,
        )?;
        written.push("route_curvature.png".to_string());
        line_plot(
            &dir.join("wheel_torque.png"),
            "Wheel torque use (realised Ḣ, body axes)",
            "t, s",
            "N·m",
            &[
                s("x", col("hdot_x", 1.0)),
                s("y", col("hdot_y", 1.0)),
                s("z", col("hdot_z", 1.0)),
            ],
            false,
        )?;
        written.push("wheel_torque.png".to_string());
        let mut rest = Vec::new();
        for (file, title, y, series, log) in plots {
            match line_plot(&dir.join(file), title, "t, s", y, &series, log) {
                Ok(()) => rest.push(file.to_string()),
                Err(_) if log => {}
                Err(e) => return Err(e),
            }
        }
        rest.extend(written);
        for (file, title, y, series) in extra {
            line_plot(&dir.join(&file), &title, "t, s", &y, &series, false)?;
            rest.push(file);
        }
        return Ok(rest);
    }
    let mut written = Vec::new();
    for (file, title, y, series, log) in plots {
        match line_plot(&dir.join(file), title, "t, s", y, &series, log) {
            Ok(()) => written.push(file.to_string()),
            // A log plot of a run that ends exactly at zero has nothing to show; others must draw.
            Err(_) if log => {}
            Err(e) => return Err(e),
        }
    }
    for (file, title, y, series) in extra {
        line_plot(&dir.join(&file), &title, "t, s", &y, &series, false)?;
        written.push(file);
    }
    Ok(written)
}

/// The plots of a desaturation run (the kinds of Figs. 4.4–4.19): total momentum K (inertial
/// components and norm), wheel momentum H (body components and norm), K along and across the
/// Sun, the Sun angle against θ_max, and the external torques. Time in days.
pub fn desaturation(dir: &Path, rec: &Recording, theta_max: f64) -> Result<Vec<String>, PlotError> {
    let t = rec.column("t").ok_or(PlotError::MissingColumn("t"))?;
    let col = |name: &str, scale: f64| -> Vec<(f64, f64)> {
        rec.column(name)
            .unwrap_or_default()
            .iter()
            .zip(&t)
            .map(|(v, t)| (t / 86_400.0, v * scale))
            .collect()
    };
    let s = |label, name, scale| Series {
        label,
        points: col(name, scale),
    };
    let mut written = Vec::new();
    let mut plot = |file: &str, title: &str, y: &str, series: Vec<Series>, log: bool| {
        line_plot(&dir.join(file), title, "t, days", y, &series, log)?;
        written.push(file.to_string());
        Ok::<(), PlotError>(())
    };
    plot(
        "total_momentum.png",
        "Total momentum K (inertial axes)",
        "N·m·s",
        vec![
            s("K_x", "k_x", 1.0),
            s("K_y", "k_y", 1.0),
            s("K_z", "k_z", 1.0),
            s("|K|", "k_norm", 1.0),
        ],
        false,
    )?;
    plot(
        "wheel_momentum.png",
        "Wheel momentum H (body axes)",
        "N·m·s",
        vec![
            s("H_x", "h_x", 1.0),
            s("H_y", "h_y", 1.0),
            s("H_z", "h_z", 1.0),
            s("|H|", "h_norm", 1.0),
        ],
        false,
    )?;
    plot(
        "momentum_sun.png",
        "K along the Sun and across it",
        "N·m·s",
        vec![s("(K, r_s)", "k_sun", 1.0), s("|K⊥|", "k_perp", 1.0)],
        false,
    )?;
    let limit = Series {
        label: "θ_max",
        points: t
            .iter()
            .map(|t| (t / 86_400.0, theta_max.to_degrees()))
            .collect(),
    };
    plot(
        "sun_angle.png",
        "Sun angle from the panels' mean normal",
        "deg",
        vec![
            s("Sun angle", "sun_angle", 180.0 / std::f64::consts::PI),
            limit,
        ],
        false,
    )?;
    plot(
        "external_torque.png",
        "External torques",
        "N·m",
        vec![
            s("|M_srp|", "m_srp_norm", 1.0),
            s("|M_gg|", "m_gg_norm", 1.0),
        ],
        true,
    )?;
    plot(
        "attitude.png",
        "Attitude quaternion (scalar first)",
        "",
        vec![
            s("q0", "q_w", 1.0),
            s("q1", "q_x", 1.0),
            s("q2", "q_y", 1.0),
            s("q3", "q_z", 1.0),
        ],
        false,
    )?;
    Ok(written)
}

/// A histogram of the finite values in `bins` equal bins.
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<(), PlotError> {
    ensure_font()?;
    let e = |x: &dyn std::fmt::Display| draw_error(path, x);
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Err(PlotError::Empty(path.display().to_string()));
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    let hi = if hi > lo {
        hi
    } else {
        lo + lo.abs().max(1.0) * 1e-6
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &v {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
    render(path, (1000, 600), |root| {
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("runs")
            .draw()
            .map_err(|x| e(&x))?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, c)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, *c as f64)], COLOURS[0].filled())
            }))
            .map_err(|x| e(&x))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::{decade_label, linear_label};

    #[test]
    fn linear_ticks_are_short() {
        assert_eq!(linear_label(-(0.1 - 0.095)), "-0.005");
        assert_eq!(linear_label(0.0), "0");
        assert_eq!(linear_label(2500.0), "2500");
        assert_eq!(linear_label(0.25), "0.25");
        assert_eq!(linear_label(1.5e-7), "1.5e-7");
        assert_eq!(linear_label(-2e6), "-2e6");
    }

    #[test]
    fn log_ticks_are_labelled_as_powers_of_ten() {
        assert_eq!(decade_label(-7.0), "1e-7");
        assert_eq!(decade_label(-40.0), "1e-40");
        assert_eq!(decade_label(0.0), "1e0");
        assert_eq!(decade_label(2.0 + 1e-12), "1e2");
        // Between decades (an axis within one decade): the value itself, 10^-6.5 = 3.16e-7.
        assert_eq!(decade_label(-6.5), "3.16e-7");
    }
}
