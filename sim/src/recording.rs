//! What a run records: the output columns (ARCHITECTURE.md's stable schema: add, never
//! rename), the rows, and each scene body's pose at the recorded instants.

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
/// `st<i>_t` (the time that sample describes).
pub fn tracker_columns(i: usize) -> [String; 6] {
    [
        format!("st{i}_valid"),
        format!("st{i}_q_w"),
        format!("st{i}_q_x"),
        format!("st{i}_q_y"),
        format!("st{i}_q_z"),
        format!("st{i}_t"),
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

/// Recorded instants, row-major, with the column names.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
    /// Each scene body's pose at the recorded instants (plants with a scene only).
    pub frames: Vec<Frame>,
}

impl Recording {
    /// An empty recording with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            ..Default::default()
        }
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

/// The first time after which `err` stays below `threshold` (rad), or None if it never
/// settles; `t` and `err` are a recording's columns.
pub fn settling_time(t: &[f64], err: &[f64], threshold: f64) -> Option<f64> {
    match err.iter().rposition(|e| *e >= threshold) {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}
