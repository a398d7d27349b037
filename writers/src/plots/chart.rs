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
    /// Series that may lie on one another (the trackers' valid flags, all 1 while they all
    /// see): each is drawn wider than the next, so one under another still shows.
    pub layered: bool,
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

/// Where a legend sits in the plot area, in the order they are preferred on a tie.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendPlace {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    MiddleRight,
    MiddleLeft,
    UpperMiddle,
    LowerMiddle,
}

impl LegendPlace {
    const ALL: [LegendPlace; 8] = [
        LegendPlace::UpperRight,
        LegendPlace::UpperLeft,
        LegendPlace::LowerRight,
        LegendPlace::LowerLeft,
        LegendPlace::MiddleRight,
        LegendPlace::MiddleLeft,
        LegendPlace::UpperMiddle,
        LegendPlace::LowerMiddle,
    ];

    /// The box a legend of `(w, h)` (fractions of the plot area) covers here, as
    /// `(u0, u1, v0, v1)` in the area's unit square (v up).
    fn cover(self, (w, h): (f64, f64)) -> (f64, f64, f64, f64) {
        let (left, centre, right) = ((0.0, w), (0.5 - w / 2.0, 0.5 + w / 2.0), (1.0 - w, 1.0));
        let (low, middle, high) = ((0.0, h), (0.5 - h / 2.0, 0.5 + h / 2.0), (1.0 - h, 1.0));
        let ((u0, u1), (v0, v1)) = match self {
            LegendPlace::UpperRight => (right, high),
            LegendPlace::UpperLeft => (left, high),
            LegendPlace::LowerRight => (right, low),
            LegendPlace::LowerLeft => (left, low),
            LegendPlace::MiddleRight => (right, middle),
            LegendPlace::MiddleLeft => (left, middle),
            LegendPlace::UpperMiddle => (centre, high),
            LegendPlace::LowerMiddle => (centre, low),
        };
        (u0, u1, v0, v1)
    }
}

/// Whether the segment from `a` to `b` meets the box `(u0, u1, v0, v1)`: Liang and Barsky's
/// clipping, the segment's parameter range narrowed by each of the box's four sides.
fn crosses(a: (f64, f64), b: (f64, f64), (u0, u1, v0, v1): (f64, f64, f64, f64)) -> bool {
    let (du, dv) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-du, a.0 - u0),
        (du, u1 - a.0),
        (-dv, a.1 - v0),
        (dv, v1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

impl Frame {
    /// Where a legend of `size` (its width and height as fractions of the plot area) hides
    /// the fewest of the drawn segments, the first of [`LegendPlace`]'s order on a tie.
    pub fn legend_place(&self, size: (f64, f64)) -> LegendPlace {
        let unit = |(x, y): (f64, f64)| {
            (
                (x - self.x.0) / (self.x.1 - self.x.0),
                (y - self.y.0) / (self.y.1 - self.y.0),
            )
        };
        let hidden = |place: LegendPlace| {
            let cover = place.cover(size);
            self.series
                .iter()
                .map(|points| match points.as_slice() {
                    [one] => usize::from(crosses(unit(*one), unit(*one), cover)),
                    _ => points
                        .windows(2)
                        .filter(|w| crosses(unit(w[0]), unit(w[1]), cover))
                        .count(),
                })
                .sum::<usize>()
        };
        LegendPlace::ALL
            .into_iter()
            .min_by_key(|&place| hidden(place))
            .unwrap_or(LegendPlace::UpperRight)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(series: Vec<Vec<(f64, f64)>>) -> Frame {
        Frame {
            x: (0.0, 10.0),
            y: (0.0, 1.0),
            series,
        }
    }

    fn curve(f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        (0..=100)
            .map(|k| (0.1 * k as f64, f(0.1 * k as f64)))
            .collect()
    }

    /// The legend goes where the lines are not: beside a decay from the upper left, the upper
    /// right is empty; beside a rise to the upper right, the upper left; between two flat lines
    /// along the top and bottom edges (a tracker's valid flags), the middle of the right side;
    /// and a vertical step through the middle of the right side moves it to the left.
    #[test]
    fn the_legend_sits_where_it_hides_no_line() {
        let size = (0.2, 0.15);
        let decay = frame(vec![curve(|x| (-x).exp())]);
        assert_eq!(decay.legend_place(size), LegendPlace::UpperRight);
        let rise = frame(vec![curve(|x| (x / 10.0).powi(2))]);
        assert_eq!(rise.legend_place(size), LegendPlace::UpperLeft);
        let flags = vec![
            vec![(0.0, 0.98), (10.0, 0.98)],
            vec![(0.0, 0.02), (10.0, 0.02)],
        ];
        assert_eq!(
            frame(flags.clone()).legend_place(size),
            LegendPlace::MiddleRight
        );
        let mut stepped = flags;
        stepped.push(vec![(9.5, 0.02), (9.5, 0.98)]);
        assert_eq!(frame(stepped).legend_place(size), LegendPlace::MiddleLeft);
    }

    /// The clipping test against segments whose answers are plain: through the box, beside
    /// it, ending inside it, along its edge, and a point.
    #[test]
    fn a_segment_crosses_a_box_exactly_when_it_meets_it() {
        let unit_box = (0.4, 0.6, 0.4, 0.6);
        assert!(crosses((0.0, 0.5), (1.0, 0.5), unit_box));
        assert!(!crosses((0.0, 0.3), (1.0, 0.3), unit_box));
        assert!(crosses((0.0, 0.0), (0.5, 0.5), unit_box));
        assert!(!crosses((0.0, 0.0), (0.3, 0.35), unit_box));
        assert!(crosses((0.4, 0.0), (0.4, 1.0), unit_box));
        assert!(crosses((0.5, 0.5), (0.5, 0.5), unit_box));
        assert!(!crosses((0.0, 1.0), (1.0, 0.9), unit_box));
        assert!(!crosses((0.0, 0.35), (0.35, 0.0), unit_box));
    }
}
