//! What a run records: the output columns (ARCHITECTURE.md's stable schema: add, never
//! rename), the rows, and each scene body's pose at the recorded instants.
//!
//! A run may stream its rows to a [`RowSink`] (`lyra run` writes `timeseries.csv` as it
//! goes): then only every [`Recording::kept_every`]-th row, and the last, stays in memory,
//! for the plots, and memory does not grow with the duration. The figures formed from the
//! rows ([`RowFigures`]) see every row either way.

use lyra_controller::{Attitude, BodyState};
use nalgebra::Vector3;

/// Names of the fixed columns of `timeseries.csv`.
pub const BASE_COLUMNS: [&str; 16] = [
    "t",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "w_x",
    "w_y",
    "w_z",
    "h_x",
    "h_y",
    "h_z",
    "m_ctrl_x",
    "m_ctrl_y",
    "m_ctrl_z",
    "err_angle",
    "lyapunov",
];

/// Columns added after the base ones.
/// `err_x,err_y,err_z` is the rotation vector (axis × angle, rad, body axes) of the attitude
/// error, the per-axis δα of the accuracy bounds.
pub const EXTRA_COLUMNS: [&str; 11] = [
    "w_rel_x",
    "w_rel_y",
    "w_rel_z",
    "hdot_x",
    "hdot_y",
    "hdot_z",
    "sat_torque",
    "sat_momentum",
    "err_x",
    "err_y",
    "err_z",
];

/// Columns a slew adds: the axis in inertial axes, and M_add.
pub const SLEW_COLUMNS: [&str; 7] = [
    "n_x",
    "n_y",
    "n_z",
    "m_add_x",
    "m_add_y",
    "m_add_z",
    "near_saddle",
];

/// Columns an estimated run adds (ARCHITECTURE.md's sensor and estimator names): the gyro's
/// reading, the estimate, its error against the truth (the rotation vector of `Λ̂̃∘Λ`, body
/// axes) and its 1σ, the bias estimate, its 1σ and the truth. Then [`tracker_columns`] for
/// each star tracker.
pub const ESTIMATION_COLUMNS: [&str; 22] = [
    "gyro_x_rad_s",
    "gyro_y_rad_s",
    "gyro_z_rad_s",
    "q_est_w",
    "q_est_x",
    "q_est_y",
    "q_est_z",
    "est_err_x_rad",
    "est_err_y_rad",
    "est_err_z_rad",
    "est_sigma_x_rad",
    "est_sigma_y_rad",
    "est_sigma_z_rad",
    "bias_est_x_rad_s",
    "bias_est_y_rad_s",
    "bias_est_z_rad_s",
    "bias_sigma_x_rad_s",
    "bias_sigma_y_rad_s",
    "bias_sigma_z_rad_s",
    "bias_x_rad_s",
    "bias_y_rad_s",
    "bias_z_rad_s",
];

/// Star tracker `i`'s columns (from 1): `st<i>_valid` (1 while its last sample is fresh and
/// saw the stars), `st<i>_q_w..z` (the attitude it reported, held; NaN before the first),
/// `st<i>_t` (the time that sample describes), `st<i>_margin_rad` (how far the true
/// boresight is outside its nearest exclusion cone, negative inside; NaN without exclusions).
pub fn tracker_columns(i: usize) -> [String; 7] {
    [
        format!("st{i}_valid"),
        format!("st{i}_q_w"),
        format!("st{i}_q_x"),
        format!("st{i}_q_y"),
        format!("st{i}_q_z"),
        format!("st{i}_t"),
        format!("st{i}_margin_rad"),
    ]
}

/// Push the first 15 of [`BASE_COLUMNS`] (`t` to `err_angle`) for one instant.
pub fn push_state_columns(
    out: &mut Vec<f64>,
    t: f64,
    state: &BodyState,
    m_ctrl: &Vector3<f64>,
    err_angle: f64,
) {
    let q = state.attitude.scalar_first();
    out.extend_from_slice(&[
        t, q[0], q[1], q[2], q[3], state.w.x, state.w.y, state.w.z, state.h.x, state.h.y,
        state.h.z, m_ctrl.x, m_ctrl.y, m_ctrl.z, err_angle,
    ]);
}

/// One recorded instant of a plant with a scene: t, and each body's origin (inertial, m) and
/// attitude, in the plant's scene order.
pub type Frame = (f64, Vec<(Vector3<f64>, Attitude)>);

/// Where a streamed run's rows go as they are recorded.
pub trait RowSink {
    /// The columns, once, before the first row. False: it cannot take them.
    fn columns(&mut self, names: &[String]) -> bool;
    /// Take one row, in the recording's columns. False: it cannot take more (a full disk),
    /// and the run stops; the sink keeps its error for its owner.
    fn row(&mut self, values: &[f64]) -> bool;
}

/// Recorded instants, row-major, with the column names.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values: every recorded row, or for a streamed run every
    /// `kept_every`-th one and the last.
    pub data: Vec<f64>,
    /// Each scene body's pose at the rows in `data` (plants with a scene only).
    pub frames: Vec<Frame>,
    /// 1 when `data` holds every recorded row; else the rows it holds are the recorded rows
    /// 0, k, 2k, … and the last, k being this.
    pub kept_every: u64,
    /// Rows recorded in all (in `data` or not).
    pub recorded_rows: u64,
    /// The time of the last recorded row, s.
    pub last_t: Option<f64>,
    /// The rows went to a sink as they were recorded ([`Stream`]).
    pub streamed: bool,
    /// The figures of every recorded row.
    pub figures: RowFigures,
}

impl Recording {
    /// An empty recording with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        let figures = RowFigures::new(&columns);
        Self {
            columns,
            kept_every: 1,
            figures,
            ..Default::default()
        }
    }

    /// Record one more row, whose values were just pushed onto `data` (with its frame, if any,
    /// onto `frames`): its figures are taken, it goes to `sink` if there is one, and when the
    /// run streams it stays in memory only if it is a kept row (or `last`). Past `keep_rows`
    /// rows in memory every other one is let go and `kept_every` doubles. False: the sink
    /// refused the row.
    pub fn commit_row(&mut self, last: bool, stream: Option<&mut Stream>) -> bool {
        let width = self.columns.len().max(1);
        let start = self.data.len() - width;
        self.figures.add(&self.data[start..]);
        self.last_t = self.data.get(start).copied();
        let index = self.recorded_rows;
        self.recorded_rows += 1;
        let Some(stream) = stream else {
            return true;
        };
        if !self.start_stream(stream) {
            return false;
        }
        let taken = stream.sink.row(&self.data[start..]);
        if !index.is_multiple_of(self.kept_every) && !last {
            self.data.truncate(start);
            self.frames.truncate(self.rows());
        } else if self.rows() > stream.keep_rows.max(2) {
            // The rows held are the recorded rows 0, k, 2k, …: keep 0, 2k, 4k, ….
            let rows = self.rows();
            let mut kept = 0;
            for i in (0..rows).step_by(2) {
                self.data
                    .copy_within(i * width..(i + 1) * width, kept * width);
                if !self.frames.is_empty() {
                    self.frames.swap(i, kept);
                }
                kept += 1;
            }
            self.data.truncate(kept * width);
            self.frames.truncate(kept.min(self.frames.len()));
            self.kept_every *= 2;
        }
        taken
    }

    /// Hand `stream`'s sink the columns, once: before the first row, or earlier (the recorder
    /// does it before the loop's clock starts, so that the sink's set-up is not the loop's
    /// time). False: the sink cannot take them.
    pub fn start_stream(&mut self, stream: &mut Stream) -> bool {
        if self.streamed {
            return true;
        }
        self.streamed = true;
        stream.sink.columns(&self.columns)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        let n = self.columns.len();
        Some(self.data.iter().skip(k).step_by(n).copied().collect())
    }

    /// One row.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[i * n..(i + 1) * n]
    }
}

/// A streamed run's sink, and how many rows it keeps in memory at the most.
pub struct Stream<'a> {
    /// Where every row goes.
    pub sink: &'a mut (dyn RowSink + 'static),
    /// The most rows held in memory (at least 2: the first and the last).
    pub keep_rows: usize,
}

/// The threshold of the settling time `summary.json` reports, rad (1°).
pub const SETTLE_THRESHOLD_RAD: f64 = 1.745_329_251_994_329_5e-2;

/// Figures of every recorded row, formed row by row: the 1° settling time (as
/// [`settling_time`] gives it from the columns, which a test holds equal) and a route's
/// deviation.
#[derive(Clone, Debug, Default)]
pub struct RowFigures {
    /// The `err_angle` column, if the recording has one.
    err_column: Option<usize>,
    /// The `dev_along_m` and `dev_cross_m` columns, if the recording has them.
    route_columns: Option<(usize, usize)>,
    first_t: Option<f64>,
    /// The last row seen was at or above the threshold.
    above: bool,
    /// Some row was at or above the threshold.
    ever_above: bool,
    /// The time of the row after the last one at or above the threshold.
    below_from: Option<f64>,
    deviation: DeviationSums,
}

#[derive(Clone, Copy, Debug, Default)]
struct DeviationSums {
    samples: usize,
    sum_squares: f64,
    max: f64,
    max_along: f64,
    max_cross: f64,
}

/// How far the boresight's ground point strays from the route point the reference aims at,
/// over the recorded samples where it meets the Earth (`dev_along_m`, `dev_cross_m`), m.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RouteDeviation {
    /// Largest √(along² + cross²).
    pub max_deviation_m: f64,
    /// Root mean square of √(along² + cross²).
    pub rms_deviation_m: f64,
    /// Largest |along|.
    pub max_along_m: f64,
    /// Largest |cross|.
    pub max_cross_m: f64,
    /// The recorded samples these are over.
    pub samples: usize,
}

impl RowFigures {
    fn new(columns: &[String]) -> Self {
        let at = |name: &str| columns.iter().position(|c| c == name);
        Self {
            err_column: at("err_angle"),
            route_columns: at("dev_along_m").zip(at("dev_cross_m")),
            ..Default::default()
        }
    }

    fn add(&mut self, row: &[f64]) {
        let t = row.first().copied().unwrap_or(f64::NAN);
        self.first_t.get_or_insert(t);
        if let Some(k) = self.err_column {
            if row[k] >= SETTLE_THRESHOLD_RAD {
                (self.above, self.ever_above, self.below_from) = (true, true, None);
            } else if self.above {
                (self.above, self.below_from) = (false, Some(t));
            }
        }
        if let Some((a, c)) = self.route_columns {
            let (along, cross) = (row[a], row[c]);
            if along.is_finite() && cross.is_finite() {
                let d = &mut self.deviation;
                let norm = along.hypot(cross);
                d.samples += 1;
                d.sum_squares += norm * norm;
                d.max = d.max.max(norm);
                d.max_along = d.max_along.max(along.abs());
                d.max_cross = d.max_cross.max(cross.abs());
            }
        }
    }

    /// The first time after which the attitude error stays below 1°, s; None if it never
    /// does (or the recording has no error column).
    pub fn settle_1deg_s(&self) -> Option<f64> {
        self.err_column?;
        if self.ever_above {
            self.below_from
        } else {
            self.first_t
        }
    }

    /// A route run's deviation figures (None without route columns, or with no sample on the
    /// Earth).
    pub fn route(&self) -> Option<RouteDeviation> {
        let d = self.deviation;
        (d.samples > 0).then(|| RouteDeviation {
            max_deviation_m: d.max,
            rms_deviation_m: (d.sum_squares / d.samples as f64).sqrt(),
            max_along_m: d.max_along,
            max_cross_m: d.max_cross,
            samples: d.samples,
        })
    }
}

/// The first time after which `err` stays below `threshold` (rad), or None if it never
/// settles; `t` and `err` are a recording's columns.
pub fn settling_time(t: &[f64], err: &[f64], threshold: f64) -> Option<f64> {
    match err.iter().rposition(|e| *e >= threshold) {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The route figures by their definitions, over whole columns: the plain form the
    /// row-by-row [`RowFigures`] is held equal to.
    fn route_from_columns(along: &[f64], cross: &[f64]) -> Option<RouteDeviation> {
        let norms: Vec<(f64, f64, f64)> = along
            .iter()
            .zip(cross)
            .filter(|(a, c)| a.is_finite() && c.is_finite())
            .map(|(a, c)| (a.hypot(*c), a.abs(), c.abs()))
            .collect();
        if norms.is_empty() {
            return None;
        }
        let max = |f: fn(&(f64, f64, f64)) -> f64| norms.iter().map(f).fold(0.0, f64::max);
        let sum2: f64 = norms.iter().map(|n| n.0 * n.0).sum();
        Some(RouteDeviation {
            max_deviation_m: max(|n| n.0),
            rms_deviation_m: (sum2 / norms.len() as f64).sqrt(),
            max_along_m: max(|n| n.1),
            max_cross_m: max(|n| n.2),
            samples: norms.len(),
        })
    }

    /// A recording of `t`, `err_angle`, `dev_along_m`, `dev_cross_m`, row by row.
    fn recorded(rows: &[[f64; 4]], stream: Option<&mut Stream>) -> Recording {
        let columns = ["t", "err_angle", "dev_along_m", "dev_cross_m"].map(String::from);
        let mut rec = Recording::new(columns.to_vec());
        let mut stream = stream;
        for (i, row) in rows.iter().enumerate() {
            rec.data.extend_from_slice(row);
            rec.commit_row(i + 1 == rows.len(), stream.as_deref_mut());
        }
        rec
    }

    /// Error sequences that settle, never settle, never rise, and cross the threshold with
    /// NaNs among them; route columns with samples off the Earth (NaN).
    #[test]
    fn row_figures_equal_the_figures_of_the_whole_columns() {
        let deg = SETTLE_THRESHOLD_RAD;
        let cases: [&[f64]; 5] = [
            &[2.0 * deg, 1.5 * deg, 0.5 * deg, 0.2 * deg, 0.1 * deg],
            &[0.5 * deg, 2.0 * deg, 0.1 * deg, deg, 0.9 * deg],
            &[0.1 * deg; 4],
            &[2.0 * deg, 0.5 * deg, 3.0 * deg],
            &[2.0 * deg, f64::NAN, 0.5 * deg, f64::NAN],
        ];
        for err in cases {
            let rows: Vec<[f64; 4]> = err
                .iter()
                .enumerate()
                .map(|(i, e)| {
                    let along = if i % 3 == 1 {
                        f64::NAN
                    } else {
                        10.0 - i as f64
                    };
                    [0.5 * i as f64, *e, along, 3.0 * i as f64 - 4.0]
                })
                .collect();
            let rec = recorded(&rows, None);
            let (t, e) = (rec.column("t").unwrap(), rec.column("err_angle").unwrap());
            assert_eq!(
                rec.figures.settle_1deg_s(),
                settling_time(&t, &e, deg),
                "{err:?}"
            );
            let (a, c) = (
                rec.column("dev_along_m").unwrap(),
                rec.column("dev_cross_m").unwrap(),
            );
            assert_eq!(rec.figures.route(), route_from_columns(&a, &c), "{err:?}");
        }
    }

    struct Collect(Vec<f64>, usize);
    impl RowSink for Collect {
        fn columns(&mut self, names: &[String]) -> bool {
            self.1 = names.len();
            true
        }
        fn row(&mut self, values: &[f64]) -> bool {
            self.0.extend_from_slice(values);
            true
        }
    }

    /// Streamed, every row reaches the sink and the figures; memory holds the recorded rows
    /// 0, k, 2k, … and the last, never more than `keep_rows` + 1 of them, k doubling as the
    /// run goes; the frames follow the rows they belong to.
    #[test]
    fn a_streamed_recording_keeps_every_kth_row_and_the_last() {
        let n = 1000;
        let rows: Vec<[f64; 4]> = (0..n)
            .map(|i| [i as f64, if i < 700 { 1.0 } else { 0.0 }, i as f64, 1.0])
            .collect();
        let mut sink = Collect(Vec::new(), 0);
        let mut stream = Stream {
            sink: &mut sink,
            keep_rows: 50,
        };
        let columns = ["t", "err_angle", "dev_along_m", "dev_cross_m"].map(String::from);
        let mut rec = Recording::new(columns.to_vec());
        for (i, row) in rows.iter().enumerate() {
            rec.data.extend_from_slice(row);
            rec.frames.push((row[0], Vec::new()));
            rec.commit_row(i + 1 == n, Some(&mut stream));
            assert!(rec.rows() <= 51, "{} rows held at row {i}", rec.rows());
        }
        let whole = recorded(&rows, None);
        assert_eq!(sink.1, 4);
        assert_eq!(sink.0, whole.data, "the sink has every row");
        assert_eq!(rec.recorded_rows, n as u64);
        assert!(rec.streamed && !whole.streamed);
        // 1000 rows into at most 50: k = 32 keeps 0, 32, …, 992 (32 rows) and the last.
        assert_eq!(rec.kept_every, 32);
        let t = rec.column("t").unwrap();
        let expected: Vec<f64> = (0..n)
            .step_by(32)
            .map(|i| i as f64)
            .chain([(n - 1) as f64])
            .collect();
        assert_eq!(t, expected);
        let frame_t: Vec<f64> = rec.frames.iter().map(|f| f.0).collect();
        assert_eq!(frame_t, expected);
        assert_eq!(rec.figures.settle_1deg_s(), Some(700.0));
        assert_eq!(rec.figures.settle_1deg_s(), whole.figures.settle_1deg_s());
        assert_eq!(rec.figures.route(), whole.figures.route());
    }
}
