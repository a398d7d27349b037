//! PNG plots of a run (plotters, bitmap backend).
//!
//! Text needs a TrueType font; plotters' ab_glyph backend is given the first DejaVu or Liberation
//! sans font found on the system. Without one, plots are skipped and `summary.json` says so.

pub mod chart;
mod desat_charts;
mod run_charts;
mod sky_map;

pub use chart::{Axis, LineChart};
pub use desat_charts::desaturation_charts;
pub use lyra_sim::run::SkyMap;
pub use run_charts::{run_charts, Limits, ERROR_FLOOR_RAD};
pub use sky_map::sky_map;

use lyra_sim::recording::Recording;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// Why a plot was not drawn.
#[derive(Debug, Error)]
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
    /// plotters failed drawing, or the PNG could not be encoded or written.
    #[error("{path}: {source}")]
    Draw {
        /// The PNG's path.
        path: String,
        /// plotters', the encoder's or the file system's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// An error while drawing or writing `path`, as a [`PlotError`].
pub(crate) fn draw_error(
    path: &Path,
    source: impl std::error::Error + Send + Sync + 'static,
) -> PlotError {
    PlotError::Draw {
        path: path.display().to_string(),
        source: Box::new(source),
    }
}

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

pub(crate) fn ensure_font() -> Result<(), PlotError> {
    /// Found and registered, none found, or found and refused: settled once per process.
    #[derive(Clone, Copy)]
    enum Font {
        Registered,
        Missing,
        Unreadable,
    }
    static FONT: OnceLock<Font> = OnceLock::new();
    let font = FONT.get_or_init(|| {
        let Some(bytes) = FONT_PATHS.iter().find_map(|p| std::fs::read(p).ok()) else {
            return Font::Missing;
        };
        let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        match plotters::style::register_font("sans-serif", FontStyle::Normal, leaked) {
            Ok(()) => Font::Registered,
            Err(_) => Font::Unreadable,
        }
    });
    match font {
        Font::Registered => Ok(()),
        Font::Missing => Err(PlotError::NoFont(&FONT_PATHS)),
        Font::Unreadable => Err(PlotError::BadFont),
    }
}

pub(crate) const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draw `chart` into `dir` as its file. Each data series is drawn segment by segment: plotters
/// strokes a wide polyline as one polygon with mitred joins, and at a trace's sharp reversals
/// (a wheel momentum's steps) the mitres shot far past the data, out of the frame.
pub fn draw(dir: &Path, chart: &LineChart) -> Result<(), PlotError> {
    ensure_font()?;
    let path = dir.join(&chart.file);
    let e = |x| draw_error(&path, x);
    let frame = chart
        .frame()
        .ok_or_else(|| PlotError::Empty(path.display().to_string()))?;
    let log = matches!(chart.axis, Axis::Log { .. });
    let y_labels = if log {
        // One label a decade up to twelve; beyond that plotters picks whole steps of 2, 5, 10…
        ((frame.y.1 - frame.y.0) as usize + 1).min(12)
    } else {
        10
    };
    let y_format = |v: &f64| {
        if log {
            decade_label(*v)
        } else {
            linear_label(*v)
        }
    };
    render(&path, (1000, 600), |root| {
        root.fill(&WHITE).map_err(e)?;
        let mut plot = ChartBuilder::on(root)
            .caption(&chart.title, ("sans-serif", 24))
            .margin(12)
            // Room for the last time label, centred on the axis's right end.
            .margin_right(40)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(frame.x.0..frame.x.1, frame.y.0..frame.y.1)
            .map_err(e)?;
        plot.configure_mesh()
            .x_desc(&chart.x_label)
            .y_desc(&chart.y_label)
            .y_labels(y_labels)
            .y_label_formatter(&y_format)
            .x_label_formatter(&|v: &f64| linear_label(*v))
            .draw()
            .map_err(e)?;
        // Limits first, under the data.
        let grey = RGBColor(110, 110, 110);
        for (s, points) in chart
            .series
            .iter()
            .zip(&frame.series)
            .filter(|(s, _)| s.limit)
        {
            let drawn = plot
                .draw_series(DashedLineSeries::new(
                    points.clone(),
                    8,
                    6,
                    grey.stroke_width(2),
                ))
                .map_err(e)?;
            if !s.label.is_empty() {
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
                });
            }
        }
        let data: Vec<_> = chart
            .series
            .iter()
            .zip(&frame.series)
            .filter(|(s, _)| !s.limit)
            .collect();
        let count = data.len();
        for (i, (s, points)) in data.into_iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let width = match chart.layered {
                true => 2 + 3 * (count - 1 - i) as u32,
                false => 2,
            };
            let style = c.stroke_width(width);
            let segments = points
                .windows(2)
                .map(move |w| PathElement::new(vec![w[0], w[1]], style));
            let drawn = if points.len() == 1 {
                plot.draw_series(std::iter::once(Circle::new(points[0], 2, c.filled())))
                    .map_err(e)?
            } else {
                plot.draw_series(segments).map_err(e)?
            };
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
            });
        }
        let place = frame.legend_place(legend_size(&plot, chart));
        plot.configure_series_labels()
            .position(legend_position(place))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        Ok(())
    })
}

/// A legend's width and height as fractions of `plot`'s area, as plotters lays it out: its
/// labels in its 12-point font beside a 30-pixel key, within a 10-pixel margin (plotters'
/// defaults), and 10 pixels more each way for its offset from the area's edge.
fn legend_size<X: Ranged, Y: Ranged>(
    plot: &ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    chart: &LineChart,
) -> (f64, f64) {
    let area = plot.plotting_area();
    let font: TextStyle = ("sans-serif", 12).into_font().into();
    let labels = chart.series.iter().filter(|s| !s.label.is_empty());
    let (mut width, mut height) = (0u32, 0u32);
    for s in labels {
        let (w, h) = area.estimate_text_size(&s.label, &font).unwrap_or((0, 12));
        width = width.max(w);
        height += h.max(12) + 3;
    }
    let (area_w, area_h) = area.dim_in_pixel();
    (
        f64::from(width + 30 + 2 * 10 + 10) / f64::from(area_w.max(1)),
        f64::from(height + 2 * 10 + 10) / f64::from(area_h.max(1)),
    )
}

fn legend_position(place: chart::LegendPlace) -> SeriesLabelPosition {
    use chart::LegendPlace as P;
    match place {
        P::UpperRight => SeriesLabelPosition::UpperRight,
        P::UpperLeft => SeriesLabelPosition::UpperLeft,
        P::LowerRight => SeriesLabelPosition::LowerRight,
        P::LowerLeft => SeriesLabelPosition::LowerLeft,
        P::MiddleRight => SeriesLabelPosition::MiddleRight,
        P::MiddleLeft => SeriesLabelPosition::MiddleLeft,
        P::UpperMiddle => SeriesLabelPosition::UpperMiddle,
        P::LowerMiddle => SeriesLabelPosition::LowerMiddle,
    }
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
        root.present().map_err(|x| draw_error(path, x))?;
    }
    let file = std::fs::File::create(path).map_err(|x| draw_error(path, x))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&pixels))
        .map_err(|x| draw_error(path, x))
}

/// Draw every line plot of a closed-loop run into `dir` (see [`run_charts`]); returns the
/// files written. A log plot with nothing to show is left out; any other must draw.
pub fn time_series(dir: &Path, rec: &Recording, limits: &Limits) -> Result<Vec<String>, PlotError> {
    draw_all(dir, &run_charts(rec, limits))
}

fn draw_all(dir: &Path, charts: &[LineChart]) -> Result<Vec<String>, PlotError> {
    let mut written = Vec::new();
    for c in charts {
        match draw(dir, c) {
            Ok(()) => written.push(c.file.clone()),
            Err(PlotError::Empty(_)) if matches!(c.axis, Axis::Log { .. }) => {}
            Err(e) => return Err(e),
        }
    }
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
    let e = |x| draw_error(path, x);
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
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("runs")
            .draw()
            .map_err(e)?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, c)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, *c as f64)], COLOURS[0].filled())
            }))
            .map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::chart::Series;
    use super::{decade_label, draw, linear_label, Axis, LineChart, PlotError};

    /// A file that cannot be written is refused naming it, with the system's error kept as the
    /// source, not its message alone.
    #[test]
    fn an_unwritable_file_keeps_its_error() {
        let chart = LineChart {
            file: "line.png".into(),
            title: "a line".into(),
            x_label: "t, s".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "y".into(),
                points: vec![(0.0, 0.0), (1.0, 1.0)],
                limit: false,
                source: None,
            }],
            axis: Axis::Linear,
            x_span: None,
            layered: false,
        };
        let dir = std::env::temp_dir().join("lyra-plots-no-such-folder/inside");
        let e = match draw(&dir, &chart) {
            Err(e @ PlotError::Draw { .. }) => e,
            Err(PlotError::NoFont(_)) => return, // no font on this machine: nothing is drawn
            other => panic!("expected a refusal, got {other:?}"),
        };
        assert!(e
            .to_string()
            .starts_with(&dir.join("line.png").display().to_string()));
        let source = std::error::Error::source(&e).expect("the error behind it");
        let io = source
            .downcast_ref::<std::io::Error>()
            .expect("an I/O error");
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    }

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
