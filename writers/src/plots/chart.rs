//! What a line plot shows, apart from drawing it: its series, each with the recording column
//! it is drawn from, its axes, and the frame and points [`LineChart::frame`] gives the drawing.
//! A test holds every plot of a run to its data this way (`tests/integration/plot_data.rs`).

/// A y axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis {
    Linear,
    /// log10, drawn on a linear axis with its ticks at whole decades. Values below `floor`
    /// (zero included: an error that has reached rounding) are drawn at the floor, so a trace
    /// runs to the run's end instead of stopping where it leaves the axis. Each plot's floor is
    /// a physical level below anything it could resolve (see `run_charts`).
    Log {
        floor: f64,
    },
}

/// Where a series' points come from: `(x, y) = (x_scale·x_column, y_scale·y_column)` at each
/// row of the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    pub x: String,
    pub x_scale: f64,
    pub y: String,
    pub y_scale: f64,
}

/// One line of a plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points, in data units (before the axis's transform).
    pub points: Vec<(f64, f64)>,
    /// A limit line (a wheel's capacity, θ_max): drawn first, dashed and grey, under the data.
    pub limit: bool,
    /// The recording columns it shows (None for limits and derived curves).
    pub source: Option<Source>,
}

/// A line plot: file, labels, series and axes.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    pub file: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub axis: Axis,
    /// Only this span of x is shown (a zoomed panel); None: all of it.
    pub x_span: Option<(f64, f64)>,
}

/// What a chart draws: the frame (x and y ranges, y after the axis's transform) and each
/// series' points inside it, in the chart's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub series: Vec<Vec<(f64, f64)>>,
}

impl LineChart {
    /// y as drawn: the axis's transform, None where nothing is drawn (non-finite).
    pub fn shown(&self, y: f64) -> Option<f64> {
        match self.axis {
            Axis::Linear => y.is_finite().then_some(y),
            Axis::Log { floor } => {
                (!y.is_nan() && y != f64::INFINITY).then(|| y.max(floor).log10())
            }
        }
    }

    /// The points drawn and the frame around them (None when nothing is finite).
    pub fn frame(&self) -> Option<Frame> {
        let inside = |x: f64| self.x_span.is_none_or(|(a, b)| (a..=b).contains(&x));
        let series: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .filter(|(x, _)| x.is_finite() && inside(*x))
                    .filter_map(|(x, y)| Some((*x, self.shown(*y)?)))
                    .collect()
            })
            .collect();
        let all = || series.iter().flatten();
        let (x0, x1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        let (y0, y1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        if x0 > x1 {
            return None;
        }
        let x = match self.x_span {
            Some(span) => span,
            None if x1 > x0 => (x0, x1),
            None => (x0, x0 + 1.0),
        };
        let y = match self.axis {
            Axis::Log { .. } => {
                let (lo, hi) = (y0.floor(), y1.ceil());
                (lo, if hi > lo { hi } else { lo + 1.0 })
            }
            Axis::Linear if y1 > y0 => {
                let pad = 0.05 * (y1 - y0);
                (y0 - pad, y1 + pad)
            }
            Axis::Linear => {
                let pad = if y0 == 0.0 { 1.0 } else { y0.abs() * 0.1 };
                (y0 - pad, y1 + pad)
            }
        };
        Some(Frame { x, y, series })
    }
}

/// A series of recording columns `x`, `y` scaled, as a [`Source`] says.
pub fn from_columns(
    rec: &lyra_sim::recording::Recording,
    label: &str,
    (x, x_scale): (&str, f64),
    (y, y_scale): (&str, f64),
) -> Series {
    let (xs, ys) = (
        rec.column(x).unwrap_or_default(),
        rec.column(y).unwrap_or_default(),
    );
    Series {
        label: label.to_string(),
        points: xs
            .iter()
            .zip(&ys)
            .map(|(a, b)| (a * x_scale, b * y_scale))
            .collect(),
        limit: false,
        source: Some(Source {
            x: x.to_string(),
            x_scale,
            y: y.to_string(),
            y_scale,
        }),
    }
}

/// A horizontal limit line at `y` over `x0..x1`.
pub fn limit(label: &str, y: f64, (x0, x1): (f64, f64)) -> Series {
    Series {
        label: label.to_string(),
        points: vec![(x0, y), (x1, y)],
        limit: true,
        source: None,
    }
}
